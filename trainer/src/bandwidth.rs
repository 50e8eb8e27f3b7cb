//! Choosing the kernel matrices `D` (state) and `D_A` (action) from data.
//!
//! The paper fixes `D` by hand per task and names that as LAWER's weakness (section 6). Here
//! `D` is chosen by the leave-one-out error of the Q smoother of eq. 13 itself: the same
//! local linear regression over `[1, s, a]` with weights `w_j(s) w_j^a(a)`, the same ridge and
//! cut-off, asked to predict what the Q-function's targets are made of, the reward and the
//! state change `s' - s` of each transition (angles wrapped, each target standardised). A
//! kernel that predicts both well from the neighbours of `(s, a)` is one in which
//! `r + gamma V(s')` can be regressed.
//!
//! For a smoother row `h_i` at data point `i`, the leave-one-out residual is
//! `(y_i - h_i . y) / (1 - h_ii)` (the deletion formula of weighted least squares, exact for
//! a fixed-weight ridge fit). A point whose only support is itself (`1 - h_ii` near zero)
//! is scored by its distance from the global mean, so kernels too narrow for the data lose.
//!
//! The search: every dim starts from `1 / var` of its data; a geometric grid of common
//! multipliers picks the overall width, then passes over the dims try each dim narrower and
//! wider (a factor 2) and keep what lowers the error, until a pass changes nothing.
//!
//! One-step targets are often smoother than the value function (a pendulum's state change is
//! linear in the velocity and the torque), so they choose kernels too wide for Q. Hence the
//! rounds of [`select`]: with the kernels chosen so far, run FQI, and choose again by the
//! leave-one-out error on the Bellman targets `r + gamma V(s')` of that run, which are fixed
//! while the candidates are scored.

use crate::collect::explore;
use crate::history::Transition;
use crate::lawer::{q_smoother_row_at, run_fqi};
use crate::neighbours::GridIndex;
use crate::params::{Forgetting, LawerParams};
use lawer_shared::angle::wrap;
use lawer_shared::kernel::Kernel;
use lawer_shared::settings::TaskSettings;
use lawer_shared::Task;
use rayon::prelude::*;
use serde::Serialize;

/// Multipliers of the `1 / var` base tried for the overall width (kernel width
/// `std / sqrt(c)`): `2^k` for `k = -2..=12`.
pub const MULTIPLIERS: [f64; 15] = [
    0.25, 0.5, 1.0, 2.0, 4.0, 8.0, 16.0, 32.0, 64.0, 128.0, 256.0, 512.0, 1024.0, 2048.0, 4096.0,
];

/// Factors tried per dim in the refinement passes.
pub const DIM_FACTORS: [f64; 2] = [0.5, 2.0];

/// Most refinement passes over the dims (a pass that changes nothing ends the search).
pub const MAX_PASSES: usize = 4;

/// Rounds of Bellman-target scoring `lawer fit` runs after the one-step round.
pub const ROUNDS: usize = 2;

/// Data points the leave-one-out error is averaged over (evenly spaced through the data).
pub const LOO_POINTS: usize = 2000;

/// One candidate `(D, D_A)` and its score.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Candidate {
    /// 0: scored on the one-step targets; `k > 0`: on the Bellman targets of round `k`.
    pub round: usize,
    /// Diagonal of `D`.
    pub state: Vec<f64>,
    /// Diagonal of `D_A`.
    pub action: Vec<f64>,
    /// Mean squared standardised leave-one-out residual.
    pub loo_error: f64,
}

/// The chosen kernels and every candidate scored on the way.
#[derive(Clone, Debug, PartialEq)]
pub struct Selection<const S: usize, const A: usize> {
    /// Diagonal of the chosen `D`.
    pub state: [f64; S],
    /// Diagonal of the chosen `D_A`.
    pub action: [f64; A],
    /// Its leave-one-out error.
    pub loo_error: f64,
    /// Every candidate in the order tried.
    pub tried: Vec<Candidate>,
}

fn spread(values: impl Iterator<Item = f64> + Clone) -> f64 {
    let n = values.clone().count().max(1) as f64;
    let mean = values.clone().sum::<f64>() / n;
    let var = values.map(|x| (x - mean) * (x - mean)).sum::<f64>() / n;
    var.sqrt()
}

/// Each column shifted to mean 0 and scaled to std 1; constant columns are dropped.
fn standardise(cols: Vec<Vec<f64>>) -> Vec<Vec<f64>> {
    cols.into_iter()
        .filter_map(|c| {
            let sd = spread(c.iter().copied());
            (sd > 1e-12).then(|| {
                let mean = c.iter().sum::<f64>() / c.len() as f64;
                c.iter().map(|x| (x - mean) / sd).collect()
            })
        })
        .collect()
}

/// The one-step targets of every transition, standardised: the reward, then the state
/// change (angles wrapped).
pub fn one_step_targets<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    angle: &[bool; S],
) -> Vec<Vec<f64>> {
    let mut cols: Vec<Vec<f64>> = vec![data.iter().map(|t| t.r).collect()];
    for k in 0..S {
        cols.push(
            data.iter()
                .map(|t| {
                    let d = t.next[k] - t.s[k];
                    if angle[k] {
                        wrap(d)
                    } else {
                        d
                    }
                })
                .collect(),
        );
    }
    standardise(cols)
}

/// The leave-one-out error of the eq. 13 smoother with kernels `(state, action)` on the
/// standardised target columns `ys`.
pub fn loo_error<const S: usize, const A: usize, const SA: usize>(
    config: &LawerParams,
    data: &[Transition<S, A>],
    angle: [bool; S],
    ys: &[Vec<f64>],
    state: &[f64; S],
    action: &[f64; A],
) -> f64 {
    if ys.is_empty() {
        return 0.0;
    }
    let sk = Kernel::from_bandwidth(state, angle);
    let ak = Kernel::from_bandwidth(action, [false; A]);
    let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
    let index = GridIndex::new(&sk, &points, (1.0 / config.cutoff).ln());
    let m = data.len().min(LOO_POINTS);
    let picks: Vec<usize> = (0..m).map(|k| k * data.len() / m).collect();
    // Per-point errors are collected, then summed in order: the same result on any number
    // of threads.
    let errors: Vec<f64> = picks
        .par_iter()
        .map_init(Vec::new, |buf, &i| {
            index.query(&data[i].s, buf);
            let (idx, w): (Vec<u32>, Vec<f64>) = buf.iter().map(|n| (n.index, n.weight)).unzip();
            let row = q_smoother_row_at::<S, A, SA>(config, data, i, (&idx, &w), &sk, &ak);
            let h_ii: f64 = row
                .iter()
                .filter(|(j, _)| *j as usize == i)
                .map(|(_, h)| h)
                .sum();
            let alone = row.is_empty() || 1.0 - h_ii < 1e-6;
            ys.iter()
                .map(|y| {
                    // Targets are standardised: the global mean is 0.
                    let e = if alone {
                        y[i]
                    } else {
                        let fit: f64 = row.iter().map(|&(j, h)| h * y[j as usize]).sum();
                        (y[i] - fit) / (1.0 - h_ii)
                    };
                    e * e
                })
                .sum::<f64>()
        })
        .collect();
    errors.iter().sum::<f64>() / (m * ys.len()) as f64
}

/// The search's starting point: `1 / var` of every state and action dim of `data` (1 for a
/// constant dim).
pub fn base<const S: usize, const A: usize>(data: &[Transition<S, A>]) -> ([f64; S], [f64; A]) {
    let base = |values: &dyn Fn(&Transition<S, A>) -> f64| {
        let sd = spread(data.iter().map(values));
        if sd > 1e-12 {
            1.0 / (sd * sd)
        } else {
            1.0
        }
    };
    (
        std::array::from_fn(|k| base(&|t| t.s[k])),
        std::array::from_fn(|k| base(&|t| t.a[k])),
    )
}

/// Multiplier of [`base`] for the state kernel that thins a large file before the kernels are
/// chosen (`lawer fit --bandwidth auto`, [`crate::thinning`]). With cells of 0.5 scaled units
/// a provisional cell is a sixteenth of each dim's standard deviation: on `lawer sample`
/// pendulum data 0.14 rad and 0.30 rad/s, finer than the paper's kernel widths `D^-1/2`
/// (0.18 rad, 0.58 rad/s). The pilot only has to show the selection the data's scales; the
/// final thinning, with the chosen kernel, decides what the fit keeps.
pub const PROVISIONAL_MULTIPLIER: f64 = 64.0;

/// The grid search of the module docs for target columns `ys`; `round` tags the candidates.
pub fn search<const S: usize, const A: usize, const SA: usize>(
    config: &LawerParams,
    data: &[Transition<S, A>],
    angle: [bool; S],
    ys: &[Vec<f64>],
    round: usize,
) -> Selection<S, A> {
    let (base_s, base_a) = base(data);
    let mut tried = Vec::new();
    let mut score = |state: [f64; S], action: [f64; A]| {
        let e = loo_error::<S, A, SA>(config, data, angle, ys, &state, &action);
        tried.push(Candidate {
            round,
            state: state.to_vec(),
            action: action.to_vec(),
            loo_error: e,
        });
        e
    };
    let mut best = (f64::INFINITY, base_s, base_a);
    for c in MULTIPLIERS {
        let (s, a) = (base_s.map(|d| d * c), base_a.map(|d| d * c));
        let e = score(s, a);
        if e < best.0 {
            best = (e, s, a);
        }
    }
    for _ in 0..MAX_PASSES {
        let before = best.0;
        for k in 0..S + A {
            let (_, s0, a0) = best;
            for f in DIM_FACTORS {
                let (mut s, mut a) = (s0, a0);
                if k < S {
                    s[k] *= f;
                } else {
                    a[k - S] *= f;
                }
                let e = score(s, a);
                if e < best.0 {
                    best = (e, s, a);
                }
            }
        }
        if best.0 >= before {
            break;
        }
    }
    Selection {
        state: best.1,
        action: best.2,
        loo_error: best.0,
        tried,
    }
}

/// Chooses `(D, D_A)` for FQI on `data` (see the module docs): round 0 scores the one-step
/// targets; each of the `rounds` after it runs FQI (`iterations` iterations) with the kernels
/// chosen so far and scores its Bellman targets `r + gamma V_L(s')`.
pub fn select<const S: usize, const A: usize, const SA: usize>(
    config: &LawerParams,
    data: &[Transition<S, A>],
    angle: [bool; S],
    gamma: f64,
    iterations: usize,
    rounds: usize,
) -> Selection<S, A> {
    let mut sel = search::<S, A, SA>(config, data, angle, &one_step_targets(data, &angle), 0);
    for round in 1..=rounds {
        let sk = Kernel::from_bandwidth(&sel.state, angle);
        let ak = Kernel::from_bandwidth(&sel.action, [false; A]);
        let (_, bellman) = run_fqi::<S, A, SA>(config, gamma, data, (&sk, &ak), iterations);
        let ys = standardise(vec![bellman]);
        let mut next = search::<S, A, SA>(config, data, angle, &ys, round);
        let mut tried = std::mem::take(&mut sel.tried);
        tried.append(&mut next.tried);
        next.tried = tried;
        sel = next;
    }
    sel
}

/// Chooses `(D, D_A)` for online LAWER on a built-in task, before any training: [`select`]
/// on as many exploring transitions as the history may hold (`forgetting.max_total`, rounded
/// up to whole episodes) from random starts ([`crate::collect::explore`] with `seed`), with the
/// task's `L` for the pilot FQI runs. This is what `lawer train --bandwidth auto` and the
/// `lawer-auto` algorithm of `lawer experiment` use instead of the paper's hand-set kernels.
pub fn select_for_task<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
    task: &T,
    settings: &TaskSettings<S, A>,
    config: &LawerParams,
    seed: u64,
    forgetting: &Forgetting,
) -> Selection<S, A> {
    let episodes = forgetting
        .max_total
        .div_ceil(task.episode_steps().max(1))
        .max(1);
    let data = explore(task, settings, seed, episodes);
    select::<S, A, SA>(
        config,
        &data,
        task.angle_mask(),
        task.gamma(),
        settings.fqi_iterations,
        ROUNDS,
    )
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    /// A 1-D plant whose next state and reward vary on a length scale of about 0.1: the
    /// selection must not pick kernels far wider than that, nor ones with no neighbours.
    fn wiggly(n: usize) -> Vec<Transition<1, 1>> {
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        (0..n)
            .map(|_| {
                let s: f64 = rng.gen_range(-1.0..1.0);
                let a: f64 = rng.gen_range(-1.0..1.0);
                Transition {
                    s: [s],
                    a: [a],
                    r: (10.0 * s).sin(),
                    next: [s + 0.1 * a + 0.05 * (10.0 * s).cos()],
                    terminal: false,
                }
            })
            .collect()
    }

    #[test]
    fn loo_error_is_lowest_near_the_data_length_scale() {
        let data = wiggly(3000);
        let config = LawerParams::default();
        let ys = one_step_targets(&data, &[false]);
        let sel = search::<1, 1, 2>(&config, &data, [false], &ys, 0);
        // Kernel width 1/sqrt(D): the wiggles have period 0.63 (features ~0.1).
        let width = 1.0 / sel.state[0].sqrt();
        assert!(width > 0.01 && width < 0.3, "state width {width}");
        let too_wide = loo_error::<1, 1, 2>(&config, &data, [false], &ys, &[0.1], &sel.action);
        let too_narrow = loo_error::<1, 1, 2>(&config, &data, [false], &ys, &[1e7], &sel.action);
        assert!(sel.loo_error < too_wide && sel.loo_error < too_narrow);
        // One state and one action dim refined, in at most MAX_PASSES passes.
        let refined = sel.tried.len() - MULTIPLIERS.len();
        assert!(refined > 0 && refined <= MAX_PASSES * 2 * DIM_FACTORS.len());
    }

    #[test]
    fn selection_is_deterministic_across_thread_counts() {
        let data = wiggly(1500);
        let config = LawerParams::default();
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap()
            .install(|| select::<1, 1, 2>(&config, &data, [false], 0.9, 5, 1));
        let many = select::<1, 1, 2>(&config, &data, [false], 0.9, 5, 1);
        assert_eq!(one, many);
    }
}
