//! Compaction: a policy with at most `M` support points that changes the policy as little as
//! possible, so it fits a microcontroller.
//!
//! 1. Centres: weighted-free k-means (Lloyd, from farthest-point seeding, deterministic) of
//!    the support states in kernel-scaled coordinates, angles by wrapped difference and
//!    circular means. The centres follow the density of the visited states.
//! 2. Each centre gets the log of its cluster's summed advantage weight
//!    (`ln sum_j u_j`, so its pull on eq. 15 and on the `alpha_0` blend of the variance is
//!    the cluster's), and the cluster's `u`-weighted mean squared residual.
//! 3. The centres' actions are chosen by least squares so that the compact policy's mean
//!    matches the full policy's mean at every original support state: with the weights
//!    fixed, eq. 15's mean is linear in the support actions, `mu_c(s_j) = sum_k h_k(s_j) a_k`
//!    (the smoother row of [`lawer_shared::ridge::LocalRidge`]), so
//!    `min_a sum_j |H a - mu_full(s_j)|^2` is a small `M x M` system. Matching at the
//!    centres alone (an interpolation) left steady-state offsets near the goal, where the
//!    closed loop spends its time.
//!
//!    The fit is shrunk towards the full policy's mean at each centre:
//!    `min_a sum_j |H a - mu_full(s_j)|^2 + lambda g sum_k |a_k - mu_full(c_k)|^2`, with
//!    `g` the mean diagonal of `H^T H` and `lambda` = [`PRIOR_WEIGHT`]. When the budget nears
//!    the support's size, neighbouring centres have nearly the same smoother rows, `H^T H` is
//!    nearly singular, and the unshrunk solution traded actions of hundreds of newton-metres
//!    against each other; clipped to the bounds, they no longer cancelled (the pendulum
//!    fixture's policy, 6,181 points: returns -253 at M = 2048 and -329 at 4096 against
//!    -180 uncompacted). Shrunk, every M from 256 to 4096 flies within 1% of the full policy
//!    (docs/compaction.md).

use crate::policy::LawerPolicy;
use lawer_shared::kernel::Kernel;
use lawer_shared::policy::SupportPoint;
use lawer_shared::ridge::LocalRidge;
use rayon::prelude::*;

/// Lloyd iterations of the k-means step.
const LLOYD_ITERATIONS: usize = 12;
/// Weight of the pull of each centre's action towards the full policy's mean there, relative
/// to the mean diagonal of the least-squares system (step 3 of the module docs).
pub const PRIOR_WEIGHT: f64 = 1e-2;

fn log_sum_exp(xs: impl Iterator<Item = f64> + Clone) -> f64 {
    let max = xs.clone().fold(f64::NEG_INFINITY, f64::max);
    if !max.is_finite() {
        return max;
    }
    max + xs.map(|x| (x - max).exp()).sum::<f64>().ln()
}

/// Returns `policy` with at most `budget` support points (itself if it already fits).
pub fn compact<const S: usize, const A: usize>(
    policy: &LawerPolicy<S, A>,
    budget: usize,
) -> LawerPolicy<S, A> {
    let n = policy.support.len();
    if n <= budget || budget == 0 {
        return policy.clone();
    }
    let states: Vec<[f64; S]> = policy.support.iter().map(|p| p.state).collect();
    let kernel = policy.params.kernel;
    let (centres, owner) = k_means(&kernel, &states, budget);
    let support = cluster_support(policy, &centres, &owner);
    let mut small = LawerPolicy {
        params: policy.params,
        support,
        task: policy.task,
        settings: format!("{} compact={budget}", policy.settings)
            .trim()
            .to_string(),
        catch: policy.catch,
    };
    fit_actions(policy, &mut small);
    small
}

/// Step 1: `budget` centres of `states` (farthest-point seeding from the first state, then
/// Lloyd iterations) and the centre each state belongs to.
fn k_means<const S: usize>(
    kernel: &Kernel<f64, S>,
    states: &[[f64; S]],
    budget: usize,
) -> (Vec<[f64; S]>, Vec<usize>) {
    let dist2 = |a: &[f64; S], b: &[f64; S]| kernel.distance2(&kernel.scaled_difference(a, b));
    let mut centres = vec![states[0]];
    let mut nearest: Vec<f64> = states.iter().map(|s| dist2(s, &states[0])).collect();
    while centres.len() < budget {
        let (far, _) =
            nearest.iter().enumerate().fold(
                (0, -1.0),
                |best, (i, d)| if *d > best.1 { (i, *d) } else { best },
            );
        let c = states[far];
        centres.push(c);
        nearest
            .par_iter_mut()
            .zip(states)
            .for_each(|(d, s)| *d = d.min(dist2(s, &c)));
    }
    let assign = |centres: &[[f64; S]]| -> Vec<usize> {
        states
            .par_iter()
            .map(|s| {
                let mut best = (0, f64::INFINITY);
                for (k, c) in centres.iter().enumerate() {
                    let d = dist2(s, c);
                    if d < best.1 {
                        best = (k, d);
                    }
                }
                best.0
            })
            .collect()
    };
    let mut owner = assign(&centres);
    for _ in 0..LLOYD_ITERATIONS {
        recentre(kernel, states, &owner, &mut centres);
        owner = assign(&centres);
    }
    (centres, owner)
}

/// One Lloyd update: each centre moves to the mean of its members (circular mean on angles).
fn recentre<const S: usize>(
    kernel: &Kernel<f64, S>,
    states: &[[f64; S]],
    owner: &[usize],
    centres: &mut [[f64; S]],
) {
    let budget = centres.len();
    let mut sum = vec![[0.0; S]; budget];
    let mut sin = vec![[0.0; S]; budget];
    let mut count = vec![0usize; budget];
    for (s, &k) in states.iter().zip(owner) {
        count[k] += 1;
        for d in 0..S {
            if kernel.angle[d] {
                sum[k][d] += s[d].cos();
                sin[k][d] += s[d].sin();
            } else {
                sum[k][d] += s[d];
            }
        }
    }
    for k in 0..budget {
        if count[k] == 0 {
            continue;
        }
        for d in 0..S {
            centres[k][d] = if kernel.angle[d] {
                sin[k][d].atan2(sum[k][d])
            } else {
                sum[k][d] / count[k] as f64
            };
        }
    }
}

/// Step 2: one support point per non-empty cluster, with the cluster's summed advantage
/// weight and `u`-weighted mean squared residual; its action is the full policy's mean (step 3
/// refits it).
fn cluster_support<const S: usize, const A: usize>(
    policy: &LawerPolicy<S, A>,
    centres: &[[f64; S]],
    owner: &[usize],
) -> Vec<SupportPoint<f64, S, A>> {
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); centres.len()];
    for (j, &k) in owner.iter().enumerate() {
        members[k].push(j);
    }
    members
        .par_iter()
        .zip(centres)
        .filter(|(m, _)| !m.is_empty())
        .map(|(m, c)| {
            let lw = m.iter().map(|&j| policy.support[j].log_weight);
            let log_weight = log_sum_exp(lw.clone());
            let mut residual = [0.0; A];
            let mut mass = 0.0;
            for &j in m {
                let p = &policy.support[j];
                let u = (p.log_weight - log_weight).exp();
                mass += u;
                for k in 0..A {
                    residual[k] += u * p.residual[k];
                }
            }
            for r in residual.iter_mut() {
                *r /= mass.max(f64::MIN_POSITIVE);
            }
            SupportPoint {
                state: *c,
                action: policy.mean(c),
                log_weight,
                residual,
            }
        })
        .collect()
}

/// The smoother row of the compact policy's mean at `s`: `mu_c(s) = sum_k row[k] a_k`
/// (before clipping), computed like eq. 15 relative to the largest log weight.
fn smoother_row<const S: usize, const A: usize>(
    small: &LawerPolicy<S, A>,
    s: &[f64; S],
) -> Vec<f64> {
    let kernel = &small.params.kernel;
    let zs: Vec<[f64; S]> = small
        .support
        .iter()
        .map(|p| kernel.scaled_difference(&p.state, s))
        .collect();
    let es: Vec<f64> = small
        .support
        .iter()
        .zip(&zs)
        .map(|(p, z)| p.log_weight - kernel.distance2(z))
        .collect();
    let max = es.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let mut reg = LocalRidge::<f64, S, 0>::new();
    for (e, z) in es.iter().zip(&zs) {
        reg.push((e - max).exp(), z, &[]);
    }
    match reg.smoother(small.params.ridge) {
        Some(sm) => es
            .iter()
            .zip(&zs)
            .map(|(e, z)| sm.coefficient((e - max).exp(), z))
            .collect(),
        None => vec![0.0; small.support.len()],
    }
}

/// Least-squares actions of the compact support shrunk towards its current actions (the full
/// policy's mean at each centre, see the module docs), clipped to the bounds.
fn fit_actions<const S: usize, const A: usize>(
    full: &LawerPolicy<S, A>,
    small: &mut LawerPolicy<S, A>,
) {
    let m = small.support.len();
    let rows: Vec<(Vec<f64>, [f64; A])> = full
        .support
        .par_iter()
        .map(|p| (smoother_row(small, &p.state), full.mean(&p.state)))
        .collect();
    let (mut gram, mut rhs) = normal_equations(&rows, m);
    let scale = (0..m).map(|i| gram[i * m + i]).sum::<f64>() / m as f64;
    let pull = PRIOR_WEIGHT * scale.max(f64::MIN_POSITIVE);
    for (i, p) in small.support.iter().enumerate() {
        gram[i * m + i] += pull;
        for k in 0..A {
            rhs[i][k] += pull * p.action[k];
        }
    }
    if let Some(sol) = cholesky_solve(gram, m, rhs) {
        let (lo, hi) = (full.params.action_low, full.params.action_high);
        for (p, a) in small.support.iter_mut().zip(sol) {
            for k in 0..A {
                p.action[k] = a[k].clamp(lo[k], hi[k]);
            }
        }
    }
}

/// Gram rows computed together in one pass over the smoother rows (a block of `H^T H` that
/// stays in cache while the rows stream by).
const GRAM_BLOCK: usize = 32;

/// `H^T H` (row-major, `m x m`) and `H^T y` of the rows `(h_j, y_j)`. Blocks of rows run in
/// parallel; every entry is summed over `j` in order, the upper triangle computed and mirrored,
/// so the result is the same whatever the thread count (and the same as the plain triple loop).
fn normal_equations<const A: usize>(
    rows: &[(Vec<f64>, [f64; A])],
    m: usize,
) -> (Vec<f64>, Vec<[f64; A]>) {
    let mut gram = vec![0.0; m * m];
    let mut rhs = vec![[0.0; A]; m];
    gram.par_chunks_mut(m * GRAM_BLOCK)
        .zip(rhs.par_chunks_mut(GRAM_BLOCK))
        .enumerate()
        .for_each(|(block, (g, r))| {
            let first = block * GRAM_BLOCK;
            for (h, target) in rows {
                for (i, ri) in r.iter_mut().enumerate() {
                    let a = first + i;
                    let ha = h[a];
                    if ha == 0.0 {
                        continue;
                    }
                    let row = &mut g[i * m..(i + 1) * m];
                    for (gb, hb) in row[a..].iter_mut().zip(&h[a..]) {
                        *gb += ha * hb;
                    }
                    for k in 0..A {
                        ri[k] += ha * target[k];
                    }
                }
            }
        });
    for a in 0..m {
        for b in 0..a {
            gram[a * m + b] = gram[b * m + a];
        }
    }
    (gram, rhs)
}

/// Solves `G x = b` for a symmetric positive definite `m x m` matrix `G` (row-major), one
/// column of `b` per action component; `None` if `G` is not positive definite.
fn cholesky_solve<const A: usize>(
    mut g: Vec<f64>,
    m: usize,
    mut b: Vec<[f64; A]>,
) -> Option<Vec<[f64; A]>> {
    // In place: the lower triangle becomes L with G = L L^T.
    for j in 0..m {
        let mut d = g[j * m + j];
        for k in 0..j {
            d -= g[j * m + k] * g[j * m + k];
        }
        if d <= 0.0 || !d.is_finite() {
            return None;
        }
        let d = d.sqrt();
        g[j * m + j] = d;
        // Column j below the diagonal: each row on its own (in parallel, each entry summed in
        // the same order whatever the thread count).
        let (top, below) = g.split_at_mut((j + 1) * m);
        let lj = &top[j * m..j * m + j];
        below.par_chunks_mut(m).for_each(|row| {
            let v = row[..j]
                .iter()
                .zip(lj)
                .fold(row[j], |v, (gik, gjk)| v - gik * gjk);
            row[j] = v / d;
        });
    }
    for c in 0..A {
        for i in 0..m {
            let mut v = b[i][c];
            for k in 0..i {
                v -= g[i * m + k] * b[k][c];
            }
            b[i][c] = v / g[i * m + i];
        }
        for i in (0..m).rev() {
            let mut v = b[i][c];
            for k in i + 1..m {
                v -= g[k * m + i] * b[k][c];
            }
            b[i][c] = v / g[i * m + i];
        }
    }
    Some(b)
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// The blocked, parallel normal equations equal the plain triple loop entry for entry
    /// (blocks that do not divide `m`, zero entries skipped), whatever the thread count.
    #[test]
    fn normal_equations_match_the_plain_sums_on_any_thread_count() {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let m = 2 * GRAM_BLOCK + 5;
        let rows: Vec<(Vec<f64>, [f64; 2])> = (0..150)
            .map(|_| {
                let h = (0..m)
                    .map(|_| {
                        if rng.gen_bool(0.3) {
                            0.0
                        } else {
                            rng.gen_range(-2.0..2.0)
                        }
                    })
                    .collect();
                (h, [rng.gen_range(-5.0..5.0), rng.gen_range(-5.0..5.0)])
            })
            .collect();
        let mut gram = vec![0.0; m * m];
        let mut rhs = vec![[0.0; 2]; m];
        for (h, y) in &rows {
            for a in 0..m {
                if h[a] == 0.0 {
                    continue;
                }
                for b in 0..m {
                    gram[a * m + b] += h[a] * h[b];
                }
                for k in 0..2 {
                    rhs[a][k] += h[a] * y[k];
                }
            }
        }
        for threads in [1, 3] {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let (g, r) = pool.install(|| normal_equations(&rows, m));
            assert_eq!(g, gram, "{threads} threads");
            assert_eq!(r, rhs, "{threads} threads");
        }
    }
}
