//! Compaction: a policy with at most `M` support points that changes the policy as little as
//! possible, so it fits a microcontroller.
//!
//! 1. Centres: weighted-free k-means (Lloyd, from farthest-point seeding, deterministic) of
//!    the support states in kernel-scaled coordinates, angles by wrapped difference and
//!    circular means. The centres follow the density of the visited states.
//! 2. Each centre gets the log of its cluster's summed advantage weight
//!    (`ln sum_j u_j`, so its pull on eq. 15 and on the `alpha_0` blend of the variance is
//!    the cluster's), and the cluster's `u`-weighted mean squared residual.
//! 3. Its action starts at the full policy's mean `mu(c_k)` and is corrected a few times by
//!    `a_k += mu_full(c_k) - mu_compact(c_k)`, so that the compact policy's mean matches the
//!    full one at every centre (the local linear regression is a smoother, not an
//!    interpolator; the correction undoes its shrinkage).

use crate::policy::LawerPolicy;
use lawer_shared::policy::SupportPoint;
use rayon::prelude::*;

/// Lloyd iterations of the k-means step.
const LLOYD_ITERATIONS: usize = 12;
/// Mean-matching corrections of the actions.
const CORRECTIONS: usize = 8;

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
    let kernel = policy.params.kernel;
    let dist2 = |a: &[f64; S], b: &[f64; S]| kernel.distance2(&kernel.scaled_difference(a, b));
    let states: Vec<[f64; S]> = policy.support.iter().map(|p| p.state).collect();

    // Farthest-point seeding from the first support point.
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
            .zip(&states)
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
        let mut sum = vec![[0.0; S]; budget];
        let mut sin = vec![[0.0; S]; budget];
        let mut count = vec![0usize; budget];
        for (s, &k) in states.iter().zip(&owner) {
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
        owner = assign(&centres);
    }

    // Cluster weights and residuals.
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); budget];
    for (j, &k) in owner.iter().enumerate() {
        members[k].push(j);
    }
    let support: Vec<SupportPoint<f64, S, A>> = members
        .par_iter()
        .zip(&centres)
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
        .collect();

    let targets: Vec<[f64; A]> = support.iter().map(|p| p.action).collect();
    let mut small = LawerPolicy {
        params: policy.params,
        support,
        task: policy.task,
    };
    for _ in 0..CORRECTIONS {
        let now: Vec<[f64; A]> = small
            .support
            .par_iter()
            .map(|p| small.mean(&p.state))
            .collect();
        let (lo, hi) = (policy.params.action_low, policy.params.action_high);
        for ((p, t), m) in small.support.iter_mut().zip(&targets).zip(&now) {
            for k in 0..A {
                p.action[k] = (p.action[k] + t[k] - m[k]).clamp(lo[k], hi[k]);
            }
        }
    }
    small
}
