//! Online LAWER (paper section 2, last paragraph): collect episodes with the current
//! stochastic policy, forget locally, run FQI by AWR on the history, rebuild the policy,
//! evaluate it exploration-free from the fixed start; repeat. With [`Variant::Guard`] the
//! rebuilt policy replaces the held one only when it passes [`crate::guard`]'s test; with
//! [`Variant::GuardLq`] the candidates include the local LQR relabelling of [`crate::lq`].

use crate::collect::collect;
use crate::guard::Guard;
use crate::history::{Dataset, Transition};
use crate::lawer;
use crate::params::{Export, TrainParams, Variant};
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use crate::starts::{returns_from_starts, StartReturns};
use lawer_shared::settings::TaskSettings;
use lawer_shared::Task;
use serde::Serialize;
use std::time::Instant;

/// One line of the learning curve.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct CycleReport {
    /// 1-based collection number.
    pub cycle: usize,
    /// Transitions in the history after forgetting.
    pub transitions: usize,
    /// Exploration-free return from the fixed start of the policy held after this
    /// collection (for the paper's LAWER, the one its FQI run gave).
    #[serde(rename = "return")]
    pub return_: f64,
    /// The held policy's mean return over the fixed start and the others of
    /// [`crate::starts`], where it was computed (robust export, the guard).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub mean_from_starts: Option<f64>,
    /// For a variant with an acceptance test ([`crate::guard`]): whether this collection's
    /// policy replaced the held one.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub accepted: Option<bool>,
    /// For the guard: the greediness multiplier `kappa` of the held policy.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kappa: Option<f64>,
    /// For the guard: the multiplier `beta` of the held policy's kernel `D`.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub beta: Option<f64>,
    /// For `lawer-guard-lq`: whether the held policy's support actions are the local LQR
    /// controllers' ([`crate::lq`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub local: Option<bool>,
    /// For `lawer-guard-lq`: how many of this collection's support points the local models
    /// relabelled.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub relabelled: Option<usize>,
    /// For `lawer-guard-catch`: whether the held policy carries the set point's catch
    /// ([`crate::catch`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub caught: Option<bool>,
    /// Wall time of this collection, FQI run and evaluation.
    pub seconds: f64,
}

/// The result of [`train`].
pub struct TrainOutcome<const S: usize, const A: usize> {
    /// The exported policy (see [`Export`]).
    pub policy: LawerPolicy<S, A>,
    /// The collection (1-based) whose policy is exported.
    pub exported_cycle: usize,
    /// Its exploration-free return.
    pub exported_return: f64,
    /// The history that policy was fitted on (refitting it reproduces the policy; for the
    /// guard, the FQI run whose eq. 15 the held `kappa` and `beta` then change).
    pub exported_data: Dataset<S, A>,
    /// The learning curve.
    pub cycles: Vec<CycleReport>,
    /// The history at the end.
    pub data: Dataset<S, A>,
    /// Total wall time.
    pub seconds: f64,
}

/// The exploration-free return of `policy` from the task's fixed start (the paper's figure;
/// [`crate::starts`] gives the others).
pub fn evaluate<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
) -> f64 {
    crate::starts::return_from(task, policy, task.fixed_start())
}

/// Trains LAWER on `task` with the kernels of its `settings` (the paper's `D`, `D_A`); `progress`
/// sees every collection's report as it finishes.
pub fn train<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
    task: &T,
    settings: &TaskSettings<S, A>,
    params: &TrainParams,
    progress: impl FnMut(&CycleReport),
) -> TrainOutcome<S, A> {
    let problem = Problem::of(task, settings);
    train_on::<T, S, A, SA>(task, settings, &problem, params, progress)
}

/// Whether the policy held after collection `cycle` is new, and its returns from the starts
/// where they were needed: the paper's LAWER takes every FQI run's policy, a guard variant
/// offers it to `guard` (which probes the set point first, for the catch).
fn hold<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    config: &TrainParams,
    guard: &mut Guard<S, A>,
    fitted: &LawerPolicy<S, A>,
    transitions: &[Transition<S, A>],
    cycle: usize,
) -> (bool, Option<StartReturns>) {
    match config.variant {
        Variant::Paper => {
            let robust = config.export == Export::Robust;
            (true, robust.then(|| returns_from_starts(task, fitted)))
        }
        Variant::Guard | Variant::GuardLq | Variant::GuardCatch => {
            guard.probe(task, &fitted.params.kernel, config.seed, cycle);
            let accepted = guard.offer(task, fitted, transitions);
            (accepted, guard.returns().cloned())
        }
    }
}

/// Trains LAWER on `task` with the kernels of `problem` (e.g. chosen by
/// [`crate::bandwidth::select_for_task`]); local forgetting uses the same state kernel.
pub fn train_on<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
    task: &T,
    settings: &TaskSettings<S, A>,
    problem: &Problem<S, A>,
    config: &TrainParams,
    mut progress: impl FnMut(&CycleReport),
) -> TrainOutcome<S, A> {
    let start = Instant::now();
    let sk = problem.state_kernel();
    let iterations = config.iterations.unwrap_or(settings.fqi_iterations);
    // The policy the collections run: the newest FQI run's, as in the paper.
    let mut explorer = LawerPolicy::initial(problem, &config.lawer);
    let mut data = Dataset::new();
    let mut cycles: Vec<CycleReport> = Vec::with_capacity(config.cycles);
    let mut guard = Guard::for_variant(config.variant);
    let mut kept: Option<(LawerPolicy<S, A>, usize, f64, Dataset<S, A>)> = None;
    let mut kept_score = f64::NEG_INFINITY;
    for cycle in 1..=config.cycles {
        let t0 = Instant::now();
        data.extend(collect(task, settings, &explorer, config.seed, cycle));
        data.forget(&sk, &config.forgetting);
        let transitions: Vec<_> = data.transitions().copied().collect();
        let fitted = lawer::fit::<S, A, SA>(&config.lawer, problem, &transitions, iterations);
        let (accepted, from_starts) = hold(task, config, &mut guard, &fitted, &transitions, cycle);
        // The policy held after this collection: the newest for the paper's LAWER (the guard
        // holds none), the guard's otherwise.
        let held = guard.policy().unwrap_or(&fitted);
        let return_ = from_starts
            .as_ref()
            .map_or_else(|| evaluate(task, held), |r| r.fixed);
        let report = CycleReport {
            cycle,
            transitions: data.len(),
            return_,
            mean_from_starts: from_starts.as_ref().map(|r| r.mean),
            accepted: (config.variant != Variant::Paper).then_some(accepted),
            kappa: guard.kappa(),
            beta: guard.beta(),
            local: guard.local(),
            relabelled: guard.relabelled(),
            caught: guard.caught(),
            seconds: t0.elapsed().as_secs_f64(),
        };
        progress(&report);
        let score = match config.export {
            Export::Best => report.return_,
            Export::Last => f64::INFINITY,
            Export::Robust => from_starts.map_or(f64::NEG_INFINITY, |r| r.mean),
        };
        // A held policy that was not replaced keeps the history it was fitted on.
        if kept.is_none() || (accepted && score >= kept_score) {
            kept = Some((held.clone(), cycle, report.return_, data.clone()));
            kept_score = score;
        }
        cycles.push(report);
        explorer = fitted;
    }
    let (policy, exported_cycle, exported_return, exported_data) =
        kept.unwrap_or((explorer, 0, f64::NEG_INFINITY, Dataset::new()));
    TrainOutcome {
        policy,
        exported_cycle,
        exported_return,
        exported_data,
        cycles,
        data,
        seconds: start.elapsed().as_secs_f64(),
    }
}
