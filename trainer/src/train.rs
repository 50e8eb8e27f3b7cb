//! Online LAWER (paper section 2, last paragraph): collect episodes with the current
//! stochastic policy, forget locally, run FQI by AWR on the history, rebuild the policy,
//! evaluate it exploration-free from the fixed start; repeat.

use crate::collect::collect;
use crate::history::Dataset;
use crate::lawer;
use crate::params::{Export, TrainParams};
use crate::policy::LawerPolicy;
use crate::problem::Problem;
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
    /// Exploration-free return from the fixed start after this collection's FQI run.
    #[serde(rename = "return")]
    pub return_: f64,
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
    /// The history that policy was fitted on (refitting it reproduces the policy).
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
    let mut policy = LawerPolicy::initial(problem, &config.lawer);
    let mut data = Dataset::new();
    let mut cycles: Vec<CycleReport> = Vec::with_capacity(config.cycles);
    let mut kept: Option<(LawerPolicy<S, A>, usize, f64, Dataset<S, A>)> = None;
    for cycle in 1..=config.cycles {
        let t0 = Instant::now();
        data.extend(collect(task, settings, &policy, config.seed, cycle));
        data.forget(&sk, &config.forgetting);
        let transitions: Vec<_> = data.transitions().copied().collect();
        policy = lawer::fit::<S, A, SA>(&config.lawer, problem, &transitions, iterations);
        let report = CycleReport {
            cycle,
            transitions: data.len(),
            return_: evaluate(task, &policy),
            seconds: t0.elapsed().as_secs_f64(),
        };
        progress(&report);
        let better = match (&kept, config.export) {
            (None, _) | (_, Export::Last) => true,
            (Some((_, _, best, _)), Export::Best) => report.return_ >= *best,
        };
        if better {
            kept = Some((policy.clone(), cycle, report.return_, data.clone()));
        }
        cycles.push(report);
    }
    let (policy, exported_cycle, exported_return, exported_data) =
        kept.unwrap_or((policy, 0, f64::NEG_INFINITY, Dataset::new()));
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
