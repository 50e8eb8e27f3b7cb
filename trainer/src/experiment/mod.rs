//! Independent trials of LAWER and the CE baselines (paper section 5): one result file per
//! (task, algorithm, trial), resumable and shardable over machines.
//!
//! Trial `k` uses seed `k`. A result file is written through a temporary file and a rename
//! once the trial ends, so a killed run leaves only whole files, and a rerun skips them.
//! `--shard I/N` keeps the trials whose position in the plan is `I` modulo `N`, so a job
//! array of `N` tasks (Slurm `--array=0-(N-1)`, Kubernetes indexed jobs) covers the grid
//! once; the grid itself is recorded beside the trial files ([`Grid`]), so that `lawer
//! report` can tell which trials are missing and which shard runs them again.

mod grid;
mod result;

use crate::bandwidth::select_for_task;
use crate::baselines::{train_baseline, BaselineConfig, Regressor};
use crate::collect::evaluation_episode;
use crate::params::{LawerParams, TrainParams, Variant};
use crate::plant::{Plant, PlantSteps, Use};
use crate::problem::Problem;
use crate::tasks::TaskJob;
use crate::train::train_on;
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};
use std::fmt;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// An algorithm of the comparison.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Algorithm {
    /// LAWER (the paper's or a variant) with greediness `tau`.
    Lawer {
        /// The paper's LAWER or a variant beyond it.
        variant: Variant,
        /// Greediness of eq. 11.
        tau: f64,
        /// Kernels chosen from exploring data ([`crate::bandwidth::select_for_task`]) instead
        /// of the paper's `D`, `D_A`.
        auto: bool,
    },
    /// A CE baseline.
    Ce(Regressor),
}

impl Algorithm {
    /// Parses `lawer`, `lawer-tauX`, `lawer-auto`, `lawer-auto-tauX`, the same after a
    /// variant's name instead of `lawer` (`lawer-guard`, `lawer-guard-auto-tau8`, ..),
    /// `ce-tree`, `ce-net`, `ce-lwr`.
    pub fn parse(name: &str) -> Option<Algorithm> {
        match name {
            "ce-tree" => return Some(Algorithm::Ce(Regressor::Tree)),
            "ce-net" => return Some(Algorithm::Ce(Regressor::Net)),
            "ce-lwr" => return Some(Algorithm::Ce(Regressor::Lwr)),
            _ => {}
        }
        // The longest variant name that prefixes `name` (`lawer-guard` before `lawer`).
        let (variant, rest) = Variant::ALL
            .into_iter()
            .rev()
            .find_map(|v| name.strip_prefix(v.name()).map(|r| (v, r)))?;
        let (auto, rest) = match rest.strip_prefix("-auto") {
            Some(r) => (true, r),
            None => (false, rest),
        };
        let tau = match rest {
            "" => LawerParams::default().tau,
            t => t.strip_prefix("-tau")?.parse().ok()?,
        };
        (tau.is_finite() && tau > 0.0).then_some(Algorithm::Lawer { variant, tau, auto })
    }
}

impl fmt::Display for Algorithm {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            Algorithm::Lawer { variant, tau, auto } => {
                f.write_str(variant.name())?;
                if *auto {
                    f.write_str("-auto")?;
                }
                if *tau != LawerParams::default().tau {
                    write!(f, "-tau{tau}")?;
                }
                Ok(())
            }
            Algorithm::Ce(Regressor::Tree) => f.write_str("ce-tree"),
            Algorithm::Ce(Regressor::Net) => f.write_str("ce-net"),
            Algorithm::Ce(Regressor::Lwr) => f.write_str("ce-lwr"),
        }
    }
}

pub use grid::{Grid, Planned, MAX_TRIALS};
pub use result::{smoothness, succeeded, Trajectory, TrialResult, TrialSettings};

/// Runs one trial of `algorithm` on a task (see [`TaskJob`]).
pub struct TrialJob {
    /// The algorithm.
    pub algorithm: Algorithm,
    /// Trial number and seed.
    pub trial: usize,
    /// Shared settings.
    pub settings: TrialSettings,
}

/// What a trial's learner leaves: its learning curve, kept policy's return and episode.
struct Run<const S: usize> {
    curve: Vec<f64>,
    cycle_seconds: Vec<f64>,
    final_return: f64,
    best_cycle: usize,
    seconds: f64,
    states: Vec<[f64; S]>,
    actions: Vec<Vec<f64>>,
    bandwidth: Option<Vec<f64>>,
    kappa: Option<Vec<f64>>,
    beta: Option<Vec<f64>>,
    local: Option<Vec<bool>>,
    relabelled: Option<Vec<usize>>,
    caught: Option<Vec<bool>>,
    plant: PlantSteps,
    cycle_plant: Vec<PlantSteps>,
    held_out: Option<Vec<f64>>,
    learning_seconds: f64,
    diagnosis: Option<Vec<(f64, f64)>>,
    accepted: Option<Vec<bool>>,
}

impl TrialJob {
    /// Online LAWER with the paper's kernels or ones chosen from exploring data.
    fn run_lawer<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        &self,
        task: &T,
        settings: &TaskSettings<S, A>,
        (variant, tau, auto): (Variant, f64, bool),
        iterations: usize,
    ) -> Run<S> {
        let seed = self.trial as u64;
        let mut params = TrainParams::new(seed, self.settings.cycles, settings.max_transitions);
        params.lawer.tau = tau;
        params.variant = variant;
        params.export = variant.default_export();
        params.forgetting = self.settings.forgetting(settings.max_transitions);
        params.iterations = Some(iterations);
        params.noise = self.settings.noise(seed);
        params.held_out = self.settings.held_out.unwrap_or(0);
        params.diagnose = self.settings.diagnose.unwrap_or(false);
        let t0 = Instant::now();
        let mut problem = Problem::of(task, settings);
        // The kernel choice's exploring episodes are plant steps that enter no history.
        let choice = Plant::new(task, params.noise);
        if auto {
            let sel = select_for_task::<_, S, A, SA>(
                &choice.view(Use::Probe),
                settings,
                &params.lawer,
                seed,
                &params.forgetting,
            );
            problem.state_bandwidth = sel.state;
            problem.action_bandwidth = sel.action;
        }
        let selection_seconds = t0.elapsed().as_secs_f64();
        let bandwidth = problem
            .state_bandwidth
            .iter()
            .chain(&problem.action_bandwidth)
            .copied()
            .collect();
        let out = train_on::<T, S, A, SA>(task, settings, &problem, &params, |_| {});
        // The trajectory that judges success is reporting, on the noise-free task.
        let ep = evaluation_episode(&choice.view(Use::Report), &out.policy);
        let with_held_out = params.held_out > 0;
        Run {
            curve: out.cycles.iter().map(|c| c.return_).collect(),
            cycle_seconds: out.cycles.iter().map(|c| c.seconds).collect(),
            final_return: out.exported_return,
            best_cycle: out.exported_cycle,
            // The trial's cost includes choosing the kernels.
            seconds: t0.elapsed().as_secs_f64(),
            states: ep.iter().map(|t| t.s).collect(),
            actions: ep.iter().map(|t| t.a.to_vec()).collect(),
            bandwidth: Some(bandwidth),
            kappa: out.cycles.iter().map(|c| c.kappa).collect(),
            beta: out.cycles.iter().map(|c| c.beta).collect(),
            local: out.cycles.iter().map(|c| c.local).collect(),
            relabelled: out.cycles.iter().map(|c| c.relabelled).collect(),
            caught: out.cycles.iter().map(|c| c.caught).collect(),
            plant: out.plant.plus(&choice.steps()),
            cycle_plant: out.cycles.iter().map(|c| c.plant).collect(),
            held_out: with_held_out.then(|| out.cycles.iter().filter_map(|c| c.held_out).collect()),
            learning_seconds: selection_seconds + out.cycles.iter().map(|c| c.seconds).sum::<f64>(),
            diagnosis: params.diagnose.then(|| {
                let d = out.cycles.iter().filter_map(|c| c.diagnosis.as_ref());
                d.map(|d| (d.rank_correlation, d.regret)).collect()
            }),
            accepted: out.cycles.iter().map(|c| c.accepted).collect(),
        }
    }

    /// A CE baseline with the paper's settings.
    fn run_baseline<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        &self,
        task: &T,
        settings: &TaskSettings<S, A>,
        regressor: Regressor,
        iterations: usize,
    ) -> Run<S> {
        let mut config = BaselineConfig::paper(regressor, self.trial as u64, self.settings.cycles);
        config.iterations = Some(iterations);
        config.forgetting = self.settings.forgetting(settings.max_transitions);
        if let Some(e) = self.settings.net_epochs {
            config.net.epochs = e;
        }
        let out = train_baseline::<T, S, A, SA>(task, settings, &config, |_| {});
        Run {
            curve: out.cycles.iter().map(|c| c.return_).collect(),
            cycle_seconds: out.cycles.iter().map(|c| c.seconds).collect(),
            final_return: out.best_return,
            best_cycle: out.best_cycle,
            seconds: out.seconds,
            states: out.trajectory.iter().map(|(s, _)| *s).collect(),
            actions: out.trajectory.iter().map(|(_, a)| a.to_vec()).collect(),
            bandwidth: None,
            kappa: None,
            beta: None,
            local: None,
            relabelled: None,
            caught: None,
            plant: out.plant,
            cycle_plant: out.cycles.iter().map(|c| c.plant).collect(),
            held_out: None,
            learning_seconds: out.seconds,
            diagnosis: None,
            accepted: None,
        }
    }
}

impl TaskJob for TrialJob {
    type Output = TrialResult;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> TrialResult {
        let iterations = self.settings.iterations.unwrap_or(settings.fqi_iterations);
        let run = match self.algorithm {
            Algorithm::Lawer { variant, tau, auto } => {
                self.run_lawer::<T, S, A, SA>(task, settings, (variant, tau, auto), iterations)
            }
            Algorithm::Ce(regressor) => {
                self.run_baseline::<T, S, A, SA>(task, settings, regressor, iterations)
            }
        };
        // The trajectory's states after each step, for the success test.
        let mut after: Vec<[f64; S]> = run.states.iter().skip(1).copied().collect();
        if let (Some(s), Some(a)) = (run.states.last(), run.actions.last()) {
            let a: [f64; A] = std::array::from_fn(|k| a[k]);
            after.push(task.step(s, &a).next);
        }
        TrialResult {
            task: task.id().name().to_string(),
            algorithm: self.algorithm.to_string(),
            trial: self.trial,
            settings: self.settings,
            iterations,
            curve: run.curve,
            cycle_seconds: run.cycle_seconds,
            final_return: run.final_return,
            best_cycle: run.best_cycle,
            seconds: run.seconds,
            smoothness: smoothness(&run.actions),
            success: !after.is_empty() && succeeded(task, &after),
            trajectory: Trajectory {
                states: run.states.iter().map(|s| s.to_vec()).collect(),
                actions: run.actions,
            },
            bandwidth: run.bandwidth,
            kappa: run.kappa,
            beta: run.beta,
            local: run.local,
            relabelled: run.relabelled,
            caught: run.caught,
            plant: Some(run.plant),
            cycle_plant: Some(run.cycle_plant),
            held_out: run.held_out,
            learning_seconds: Some(run.learning_seconds),
            diagnosis: run.diagnosis,
            accepted: run.accepted,
        }
    }
}

/// Where the result of `(task, algorithm, trial)` lives under `dir`.
pub fn result_path(dir: &Path, task: TaskId, algorithm: &Algorithm, trial: usize) -> PathBuf {
    dir.join(task.name())
        .join(algorithm.to_string())
        .join(format!("trial-{trial}.json"))
}

/// The trials of an experiment in a fixed order, restricted to shard `index` of `count`.
pub fn plan(
    algorithms: &[Algorithm],
    trials: usize,
    shard: (usize, usize),
) -> Vec<(Algorithm, usize)> {
    let (index, count) = shard;
    algorithms
        .iter()
        .flat_map(|a| (1..=trials).map(move |t| (*a, t)))
        .enumerate()
        .filter(|(i, _)| i % count.max(1) == index)
        .map(|(_, x)| x)
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::Forgetting;

    #[test]
    fn algorithm_names_round_trip() {
        for name in [
            "lawer",
            "lawer-tau8",
            "lawer-tau2.5",
            "lawer-auto",
            "lawer-auto-tau8",
            "lawer-guard",
            "lawer-guard-tau8",
            "lawer-guard-auto",
            "lawer-guard-lq",
            "lawer-guard-lq-auto-tau8",
            "lawer-guard-catch",
            "lawer-guard-catch-auto",
            "ce-tree",
            "ce-net",
            "ce-lwr",
        ] {
            assert_eq!(Algorithm::parse(name).unwrap().to_string(), name);
        }
        assert_eq!(Algorithm::parse("lawer-tau4").unwrap().to_string(), "lawer");
        assert!(matches!(
            Algorithm::parse("lawer-guard-auto"),
            Some(Algorithm::Lawer {
                variant: Variant::Guard,
                auto: true,
                ..
            })
        ));
        assert!(matches!(
            Algorithm::parse("lawer-guard-lq-auto"),
            Some(Algorithm::Lawer {
                variant: Variant::GuardLq,
                auto: true,
                ..
            })
        ));
        assert_eq!(
            Algorithm::parse("lawer-auto-tau4").unwrap().to_string(),
            "lawer-auto"
        );
        for bad in [
            "lawer-tau-1",
            "dqn",
            "lawer-",
            "lawer-autotau2",
            "lawer-tau2-auto",
            "lawer-guardx",
            "lawer-auto-guard",
        ] {
            assert!(Algorithm::parse(bad).is_none(), "{bad}");
        }
    }

    #[test]
    fn shards_cover_the_plan_exactly_once() {
        let algos = [
            Algorithm::Lawer {
                variant: Variant::Paper,
                tau: 4.0,
                auto: false,
            },
            Algorithm::Ce(Regressor::Tree),
        ];
        let all = plan(&algos, 5, (0, 1));
        assert_eq!(all.len(), 10);
        let mut joined: Vec<_> = (0..3).flat_map(|i| plan(&algos, 5, (i, 3))).collect();
        assert_eq!(joined.len(), 10);
        joined.sort_by_key(|(a, t)| (a.to_string(), *t));
        let mut sorted = all.clone();
        sorted.sort_by_key(|(a, t)| (a.to_string(), *t));
        assert_eq!(joined, sorted);
    }

    #[test]
    fn success_needs_the_goal_held_at_the_end_and_no_forbidden_state() {
        use lawer_shared::pendulum::Pendulum;
        use lawer_shared::puddle::Puddle;
        let p = Pendulum::STANDARD;
        let mut states = vec![[3.0, 0.0]; 50];
        states.extend(vec![[0.05, 0.0]; 100]);
        assert!(succeeded(&p, &states));
        states[140] = [0.5, 0.0]; // leaves the goal in the last tenth
        assert!(!succeeded(&p, &states));
        let world = Puddle::<2>;
        let goal = [0.9, 0.9, 0.0, 0.0];
        let mut path = vec![[0.2, 0.2, 0.0, 0.0], goal, goal, goal, goal, goal];
        assert!(succeeded(&world, &path));
        path[0] = [0.45, 0.6, 0.0, 0.0]; // inside the vertical puddle
        assert!(!succeeded(&world, &path));
    }

    #[test]
    fn the_history_cap_is_the_tasks_unless_set_and_old_files_still_match() {
        let default = TrialSettings {
            cycles: 5,
            ..TrialSettings::default()
        };
        let puddle = lawer_shared::puddle::Puddle::<3>::SETTINGS.max_transitions;
        assert_eq!(puddle, 3_000);
        assert_eq!(default.forgetting(puddle), Forgetting::with_cap(puddle));
        let keep = TrialSettings {
            max_transitions: Some(10_000),
            ..default
        };
        let rule = keep.forgetting(puddle);
        assert_eq!(rule.max_total, 10_000);
        assert_eq!(rule.per_cell, Forgetting::default().per_cell);
        // Files written before the setting existed read as the default (so they resume),
        // and the default is written the same way as before.
        let old = r#"{"cycles":5,"iterations":50,"net_epochs":100}"#;
        let read: TrialSettings = serde_json::from_str(old).unwrap();
        assert_eq!(read.max_transitions, None);
        assert_eq!(serde_json::to_string(&read).unwrap(), old);
        let text = serde_json::to_string(&keep).unwrap();
        assert!(text.contains(r#""max_transitions":10000"#), "{text}");
        assert_eq!(serde_json::from_str::<TrialSettings>(&text).unwrap(), keep);
    }

    #[test]
    fn smoothness_is_the_mean_absolute_step() {
        let a = vec![vec![0.0, 1.0], vec![1.0, 1.0], vec![3.0, 0.0]];
        assert_eq!(smoothness(&a), (1.0 + 0.0 + 2.0 + 1.0) / 4.0);
        assert_eq!(smoothness(&a[..1]), 0.0);
    }
}
