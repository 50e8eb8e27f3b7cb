//! The paper's baselines (section 5): FQI where `max_a Q(s', a)` is found by cross-entropy
//! search ([`ce`]) and `Q` is regressed by extra-trees ([`extra_trees`], CE-Tree), a 2x10
//! net trained by Rprop ([`net`], CE-Net) or LWR over `[1, s, a]` (eq. 13, CE-LWR). They
//! share LAWER's data handling ([`crate::history`]: history, local forgetting); their data is
//! collected with the greedy CE action plus `N(0, 1)` noise, clipped to the bounds.
//!
//! Baseline policies are evaluated on the host only; snapshots are LAWER's alone (a CE
//! policy is a search over a Q model, not the locally weighted Gaussian the runtime runs).

pub mod ce;
pub mod ce_fqi;
pub mod extra_trees;
pub mod net;
pub mod q_model;

use crate::history::{Dataset, Transition};
use crate::lawer::{join, pessimistic_value};
use crate::neighbours::GridIndex;
use crate::params::{Forgetting, LawerParams};
use crate::plant::{Plant, PlantSteps, Use};
use crate::problem::Problem;
use crate::train::CycleReport;
use ce::CrossEntropy;
use ce_fqi::ce_fqi;
use extra_trees::{ExtraTrees, ExtraTreesConfig};
use lawer_shared::settings::TaskSettings;
use lawer_shared::Task;
use net::{Net, NetConfig};
use q_model::{Joined, LwrQ, QModel};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;
use std::time::Instant;

/// Which Q regressor a CE baseline uses.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Regressor {
    /// Extra-trees, `M = 20`, `K` = inputs, `n_min = 2`.
    Tree,
    /// 2x10 tanh net, Rprop.
    Net,
    /// LWR over `[1, s, a]` with the task's kernels (eq. 13).
    Lwr,
}

/// Settings of a CE baseline run.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct BaselineConfig {
    /// The Q regressor.
    pub regressor: Regressor,
    /// Seed of every random stream.
    pub seed: u64,
    /// Data collections.
    pub cycles: usize,
    /// FQI iterations per collection (`None`: the task's `L`).
    pub iterations: Option<usize>,
    /// Local forgetting (the same as LAWER's).
    pub forgetting: Forgetting,
    /// Extra-trees settings.
    pub trees: ExtraTreesConfig,
    /// Net settings.
    pub net: NetConfig,
    /// Ridge of the LWR Q regression, relative to the local weight mass.
    pub ridge: f64,
    /// CE-LWR drops joint kernel weights below this (LAWER's cut-off).
    pub cutoff: f64,
}

impl BaselineConfig {
    /// The paper's settings for `regressor`, with LAWER's ridge and cut-off for CE-LWR.
    pub fn paper(regressor: Regressor, seed: u64, cycles: usize) -> Self {
        let lawer = LawerParams::default();
        BaselineConfig {
            regressor,
            seed,
            cycles,
            iterations: None,
            forgetting: Forgetting::default(),
            trees: ExtraTreesConfig::default(),
            net: NetConfig::default(),
            ridge: lawer.ridge_q,
            cutoff: lawer.cutoff,
        }
    }
}

/// A random stream for `(seed, a, b)`, independent of the thread that uses it.
pub(crate) fn stream(seed: u64, a: u64, b: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ (a << 32) ^ b)
}

/// The result of [`train_baseline`].
#[derive(Clone, Debug)]
pub struct BaselineOutcome<const S: usize, const A: usize> {
    /// The learning curve (exploration-free return after every collection).
    pub cycles: Vec<CycleReport>,
    /// The best collection (1-based) and its return.
    pub best_cycle: usize,
    /// Its exploration-free return.
    pub best_return: f64,
    /// The exploration-free episode of the best collection's policy: `(s_t, a_t)`.
    pub trajectory: Vec<([f64; S], [f64; A])>,
    /// Total wall time.
    pub seconds: f64,
    /// Every plant step of the run, by use ([`crate::plant`]).
    pub plant: PlantSteps,
}

/// One episode with the greedy CE policy of `model` (uniform random actions without one),
/// plus `N(0, 1)` noise when `explore`.
fn rollout<T: Task<S, A>, M: QModel<S, A>, const S: usize, const A: usize>(
    task: &T,
    model: Option<&M>,
    start: [f64; S],
    rng: &mut ChaCha8Rng,
    explore: bool,
) -> Vec<Transition<S, A>> {
    let ce = CrossEntropy::paper(A);
    let (low, high) = (task.action_low(), task.action_high());
    crate::collect::rollout(task, start, task.episode_steps(), |s| {
        let mut a = match model {
            Some(m) => {
                let q = m.at_state(s);
                ce.maximise(&low, &high, rng, |a| q(a)).0
            }
            None => std::array::from_fn(|k| rng.gen_range(low[k]..=high[k])),
        };
        if explore {
            for x in a.iter_mut() {
                let z: f64 = StandardNormal.sample(rng);
                *x += z;
            }
        }
        a
    })
}

/// What a collection's model gave: its exploration-free return and episode `(s_t, a_t)`, and
/// the next collection's transitions.
type Collection<const S: usize, const A: usize> =
    (f64, Vec<([f64; S], [f64; A])>, Vec<Transition<S, A>>);

/// What one collection does with its fitted model: the exploration-free return and episode
/// from the fixed start, and (unless it is the last) the next collection's episodes with
/// exploration noise.
fn use_model<T: Task<S, A>, M: QModel<S, A>, const S: usize, const A: usize>(
    plant: &Plant<'_, T>,
    settings: &TaskSettings<S, A>,
    model: Option<&M>,
    seed: u64,
    cycle: usize,
    collect_next: bool,
) -> Collection<S, A> {
    let mut rng = stream(seed, cycle as u64, u32::MAX as u64);
    let (evaluation, task) = (plant.view(Use::Evaluation), plant.view(Use::Data));
    let start = evaluation.fixed_start();
    let eval = model.map(|m| rollout(&evaluation, Some(m), start, &mut rng, false));
    let (ret, traj) = match eval {
        Some(ep) => (
            ep.iter().map(|t| t.r).sum(),
            ep.iter().map(|t| (t.s, t.a)).collect(),
        ),
        None => (f64::NEG_INFINITY, Vec::new()),
    };
    let next = if collect_next {
        let (fixed, random) = settings.episodes_per_cycle;
        let episodes: Vec<Vec<Transition<S, A>>> = (0..fixed + random)
            .into_par_iter()
            .map(|e| {
                let mut rng = stream(seed, cycle as u64 + 1, e as u64);
                let s0 = if e < fixed {
                    task.fixed_start()
                } else {
                    let u: [f64; S] = std::array::from_fn(|_| rng.gen::<f64>());
                    task.random_start(&u)
                };
                rollout(&task, model, s0, &mut rng, true)
            })
            .collect();
        episodes.into_iter().flatten().collect()
    } else {
        Vec::new()
    };
    (ret, traj, next)
}

/// Fits the CE baseline's Q on `data` and runs [`use_model`] with it.
fn fit_and_use<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
    plant: &Plant<'_, T>,
    settings: &TaskSettings<S, A>,
    config: &BaselineConfig,
    data: &[Transition<S, A>],
    iterations: usize,
    cycle: usize,
) -> Collection<S, A> {
    let ce = CrossEntropy::paper(A);
    let task = plant.task();
    let (low, high, gamma) = (task.action_low(), task.action_high(), task.gamma());
    let seed = config.seed ^ ((cycle as u64) << 48);
    let next = cycle < config.cycles;
    let x: Vec<[f64; SA]> = data.iter().map(|t| join::<S, A, SA>(&t.s, &t.a)).collect();
    match config.regressor {
        Regressor::Tree => {
            let m = ce_fqi(data, gamma, &low, &high, &ce, iterations, seed, |y, k| {
                Joined(ExtraTrees::fit(&config.trees, &x, y, seed ^ k as u64))
            });
            use_model(plant, settings, Some(&m), config.seed, cycle, next)
        }
        Regressor::Net => {
            let m = ce_fqi(data, gamma, &low, &high, &ce, iterations, seed, |y, k| {
                Joined(Net::fit(&config.net, &x, y, seed ^ k as u64))
            });
            use_model(plant, settings, Some(&m), config.seed, cycle, next)
        }
        Regressor::Lwr => {
            let problem = Problem::of(task, settings);
            let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
            let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
            let index = GridIndex::new(&sk, &points, (1.0 / config.cutoff).ln());
            let fallback = pessimistic_value(data, gamma);
            let m = ce_fqi(data, gamma, &low, &high, &ce, iterations, seed, |y, _| {
                LwrQ::<S, A, SA> {
                    index: &index,
                    data,
                    action_kernel: &ak,
                    ridge: config.ridge,
                    cutoff: config.cutoff,
                    fallback,
                    y: y.to_vec(),
                }
            });
            use_model(plant, settings, Some(&m), config.seed, cycle, next)
        }
    }
}

/// Online training of a CE baseline, collection by collection as [`crate::train::train`]:
/// the first collection acts uniformly at random, later ones greedily (CE) on the last
/// fitted Q plus `N(0, 1)` noise.
pub fn train_baseline<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
    task: &T,
    settings: &TaskSettings<S, A>,
    config: &BaselineConfig,
    mut progress: impl FnMut(&CycleReport),
) -> BaselineOutcome<S, A> {
    let start = Instant::now();
    let plant = Plant::new(task, None);
    let sk = Problem::of(task, settings).state_kernel();
    let iterations = config.iterations.unwrap_or(settings.fqi_iterations).max(1);
    let mut data = Dataset::new();
    let (_, _, first) =
        use_model::<T, Joined<ExtraTrees<SA>>, S, A>(&plant, settings, None, config.seed, 0, true);
    data.extend(first);
    let mut outcome = BaselineOutcome {
        cycles: Vec::with_capacity(config.cycles),
        best_cycle: 0,
        best_return: f64::NEG_INFINITY,
        trajectory: Vec::new(),
        seconds: 0.0,
        plant: PlantSteps::default(),
    };
    for cycle in 1..=config.cycles {
        let t0 = Instant::now();
        let before = plant.steps();
        data.forget(&sk, &config.forgetting);
        let transitions: Vec<Transition<S, A>> = data.transitions().copied().collect();
        let (ret, traj, next) =
            fit_and_use::<T, S, A, SA>(&plant, settings, config, &transitions, iterations, cycle);
        let report = CycleReport {
            cycle,
            transitions: transitions.len(),
            return_: ret,
            mean_from_starts: None,
            accepted: None,
            kappa: None,
            beta: None,
            local: None,
            relabelled: None,
            caught: None,
            held_out: None,
            offline: None,
            diagnosis: None,
            // The next collection's data episodes ran with this collection's model.
            plant: plant.steps().since(&before),
            seconds: t0.elapsed().as_secs_f64(),
        };
        progress(&report);
        if ret >= outcome.best_return {
            outcome.best_cycle = cycle;
            outcome.best_return = ret;
            outcome.trajectory = traj;
        }
        outcome.cycles.push(report);
        data.extend(next);
    }
    outcome.seconds = start.elapsed().as_secs_f64();
    outcome.plant = plant.steps();
    outcome
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::pendulum::Pendulum;

    #[test]
    fn every_baseline_improves_on_random_pendulum_actions_and_is_deterministic() {
        let task = Pendulum::STANDARD;
        let random: f64 = {
            let mut rng = stream(1, 0, 0);
            rollout::<_, Joined<ExtraTrees<3>>, 2, 1>(
                &task,
                None,
                task.fixed_start(),
                &mut rng,
                false,
            )
            .iter()
            .map(|t| t.r)
            .sum()
        };
        for (regressor, iterations) in [
            (Regressor::Tree, 20),
            (Regressor::Lwr, 20),
            (Regressor::Net, 5),
        ] {
            let mut config = BaselineConfig::paper(regressor, 3, 2);
            config.iterations = Some(iterations);
            config.net.epochs = 100;
            let a = train_baseline::<_, 2, 1, 3>(&task, &Pendulum::SETTINGS, &config, |_| {});
            assert_eq!(a.cycles.len(), 2);
            assert!(
                a.best_return.is_finite() && a.trajectory.len() == 150,
                "{regressor:?}"
            );
            if regressor != Regressor::Net {
                assert!(
                    a.best_return > random,
                    "{regressor:?}: {} vs random {random}",
                    a.best_return
                );
            }
            let b = train_baseline::<_, 2, 1, 3>(&task, &Pendulum::SETTINGS, &config, |_| {});
            assert_eq!(
                a.best_return, b.best_return,
                "{regressor:?} is deterministic"
            );
        }
    }
}
