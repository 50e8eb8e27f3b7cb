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
use crate::plant::{Plant, PlantSteps, Use, View};
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use crate::safe::{diagnose, Choice, Diagnosis, Episodes, Safe};
use crate::starts::{
    held_out_starts, other_starts, return_from, returns_from_starts, StartReturns,
};
use lawer_shared::settings::TaskSettings;
use lawer_shared::Task;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// One line of the learning curve.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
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
    /// The mean exploration-free return of the held policy from the run's held-out starts
    /// ([`held_out_starts`], `--held-out`): starts no selection sees, whose episodes are
    /// counted as `report` steps and never influence learning.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub held_out: Option<f64>,
    /// For `lawer-safe`: the offline scores and what they decided ([`crate::safe`]).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offline: Option<Choice>,
    /// For `lawer-safe --diagnose`: the candidates' true returns against their scores.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub diagnosis: Option<Diagnosis>,
    /// The plant steps of this collection, by use ([`crate::plant`]).
    pub plant: PlantSteps,
    /// Wall time of this collection, FQI run and evaluation (not the held-out reporting).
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
    /// Every plant step of the run, by use.
    pub plant: PlantSteps,
    /// Total wall time.
    pub seconds: f64,
}

/// The exploration-free return of `policy` from the task's fixed start (the paper's figure;
/// [`crate::starts`] gives the others).
pub fn evaluate<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
) -> f64 {
    return_from(task, policy, task.fixed_start())
}

/// [`evaluate`] on `plant`, as the paper's one evaluation episode of collection `cycle`
/// (counted as evaluation; with start jitter, from a jittered fixed start).
fn evaluate_on<T: Task<S, A>, const S: usize, const A: usize>(
    plant: &Plant<'_, T>,
    policy: &LawerPolicy<S, A>,
    seed: u64,
    cycle: usize,
) -> f64 {
    let view = plant.view(Use::Evaluation);
    let salt = seed.wrapping_mul(0xA24B_AED4_963E_E407) ^ ((cycle as u64) << 40) ^ 0xE7A1;
    return_from(&view, policy, view.start::<S, A>(view.fixed_start(), salt))
}

/// The mean exploration-free return of `policy` on `plant` from the `n` held-out starts
/// ([`held_out_starts`], jittered with the plant's start jitter), counted as reporting.
pub fn held_out_mean<T: Task<S, A>, const S: usize, const A: usize>(
    plant: &Plant<'_, T>,
    policy: &LawerPolicy<S, A>,
    seed: u64,
    n: usize,
) -> f64 {
    let view = plant.view(Use::Report);
    let starts = held_out_starts(plant.task(), seed, n);
    let sum: f64 = starts
        .par_iter()
        .enumerate()
        .map(|(i, s)| return_from(&view, policy, view.start::<S, A>(*s, i as u64)))
        .collect::<Vec<f64>>()
        .iter()
        .sum();
    sum / n.max(1) as f64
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
/// offers it to `guard` (which probes the set point first, for the catch; each probe and each
/// episode restarted mid-way is a reset of the plant).
fn hold<T: Task<S, A>, const S: usize, const A: usize>(
    plant: &Plant<'_, T>,
    config: &TrainParams,
    guard: &mut Guard<S, A>,
    fitted: &LawerPolicy<S, A>,
    transitions: &[Transition<S, A>],
    cycle: usize,
) -> (bool, Option<StartReturns>) {
    let evaluation: View<'_, '_, T> = plant.view(Use::Evaluation);
    match config.variant {
        Variant::Paper => {
            let robust = config.export == Export::Robust;
            (
                true,
                robust.then(|| returns_from_starts(&evaluation, fitted)),
            )
        }
        // The guard variants (`lawer-safe` is offered its policy without the plant).
        _ => {
            let probe = plant.view(Use::Probe);
            let probes = guard.probe(&probe, &fitted.params.kernel, config.seed, cycle);
            let restarts = guard.restarts();
            let accepted = guard.offer(&evaluation, fitted, transitions);
            plant.note_resets((probes + guard.restarts() - restarts) as u64);
            (accepted, guard.returns().cloned())
        }
    }
}

/// The variant's choice of the held policy: the guard's, `lawer-safe`'s, or none (the
/// paper's LAWER holds the newest FQI run's).
struct Selection<const S: usize, const A: usize> {
    guard: Guard<S, A>,
    safe: Safe<S, A>,
    others: Vec<[f64; S]>,
}

impl<const S: usize, const A: usize> Selection<S, A> {
    fn new<T: Task<S, A>>(task: &T, variant: Variant) -> Self {
        Selection {
            guard: Guard::for_variant(variant),
            safe: match variant {
                Variant::SafeLq => Safe::with_local_models(task),
                Variant::SafeCatch => Safe::with_catch(task),
                _ => Safe::default(),
            },
            others: other_starts(task),
        }
    }

    /// Offers collection `cycle`'s policy `fitted`: `lawer-safe` judges it on the history
    /// alone, the others on `plant` ([`hold`]).
    #[allow(clippy::too_many_arguments)]
    fn offer<T: Task<S, A>, const SA: usize>(
        &mut self,
        plant: &Plant<'_, T>,
        config: &TrainParams,
        problem: &Problem<S, A>,
        fitted: &LawerPolicy<S, A>,
        transitions: &[Transition<S, A>],
        cycle: usize,
    ) -> (bool, Option<StartReturns>) {
        if !config.variant.is_offline() {
            return hold(plant, config, &mut self.guard, fitted, transitions, cycle);
        }
        let task = plant.task();
        let forbidden = |s: &[f64; S]| task.forbidden(s);
        let episodes = Episodes {
            start: task.fixed_start(),
            others: &self.others,
            steps: task.episode_steps(),
            forbidden: Some(&forbidden),
        };
        let seed = config.seed.wrapping_mul(0x2545_F491_4F6C_DD1D) ^ cycle as u64;
        let accepted =
            self.safe
                .offer::<SA>(problem, &config.lawer, fitted, transitions, episodes, seed);
        (accepted, None)
    }

    /// The policy held after this collection: `fitted` for the paper's LAWER.
    fn held<'a>(&'a self, fitted: &'a LawerPolicy<S, A>) -> &'a LawerPolicy<S, A> {
        self.guard.policy().or(self.safe.policy()).unwrap_or(fitted)
    }

    /// What the plant says of `held` for reporting only (never an input to learning): its
    /// held-out mean (`--held-out`) and, for `lawer-safe --diagnose`, the candidates' truth.
    fn reporting<T: Task<S, A>>(
        &self,
        plant: &Plant<'_, T>,
        config: &TrainParams,
        held: &LawerPolicy<S, A>,
    ) -> (Option<f64>, Option<Diagnosis>) {
        let held_out =
            (config.held_out > 0).then(|| held_out_mean(plant, held, config.seed, config.held_out));
        let report = plant.view(Use::Report);
        let start = plant.task().fixed_start();
        let diagnosis = config
            .diagnose
            .then(|| diagnose(&report, &self.safe, start));
        (held_out, diagnosis.flatten())
    }

    /// `report` with the variant's own fields.
    fn describe(&self, report: CycleReport) -> CycleReport {
        let (guard, safe) = (&self.guard, &self.safe);
        CycleReport {
            kappa: guard.kappa().or(safe.multipliers().map(|m| m.0)),
            beta: guard.beta().or(safe.multipliers().map(|m| m.1)),
            local: guard.local().or(safe.local()),
            relabelled: guard.relabelled().or(safe.relabelled()),
            caught: guard.caught().or(safe.caught()),
            offline: safe.last_choice().cloned(),
            ..report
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
    let plant = Plant::new(task, config.noise);
    let sk = problem.state_kernel();
    let iterations = config.iterations.unwrap_or(settings.fqi_iterations);
    // The policy the collections run: the newest FQI run's, as in the paper.
    let mut explorer = LawerPolicy::initial(problem, &config.lawer);
    let mut data = Dataset::new();
    let mut cycles: Vec<CycleReport> = Vec::with_capacity(config.cycles);
    let mut selection = Selection::new(task, config.variant);
    let mut kept: Option<(LawerPolicy<S, A>, usize, f64, Dataset<S, A>)> = None;
    let mut kept_score = f64::NEG_INFINITY;
    for cycle in 1..=config.cycles {
        let t0 = Instant::now();
        let before = plant.steps();
        let collector = plant.view(Use::Data);
        data.extend(collect(&collector, settings, &explorer, config.seed, cycle));
        data.forget(&sk, &config.forgetting);
        let transitions: Vec<_> = data.transitions().copied().collect();
        let fitted = lawer::fit::<S, A, SA>(&config.lawer, problem, &transitions, iterations);
        let (accepted, from_starts) =
            selection.offer::<T, SA>(&plant, config, problem, &fitted, &transitions, cycle);
        let held = selection.held(&fitted);
        let return_ = from_starts.as_ref().map_or_else(
            || evaluate_on(&plant, held, config.seed, cycle),
            |r| r.fixed,
        );
        let seconds = t0.elapsed().as_secs_f64();
        let (held_out, diagnosis) = selection.reporting(&plant, config, held);
        let report = selection.describe(CycleReport {
            cycle,
            transitions: data.len(),
            return_,
            mean_from_starts: from_starts.as_ref().map(|r| r.mean),
            accepted: (config.variant != Variant::Paper).then_some(accepted),
            held_out,
            diagnosis,
            plant: plant.steps().since(&before),
            seconds,
            ..CycleReport::default()
        });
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
        plant: plant.steps(),
        seconds: start.elapsed().as_secs_f64(),
    }
}
