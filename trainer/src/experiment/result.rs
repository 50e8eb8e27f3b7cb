//! What a trial records: the settings it ran with, its result file, and the success and
//! smoothness measures of its trajectory.

use crate::params::Forgetting;
use crate::plant::{PlantNoise, PlantSteps};
use lawer_shared::Task;
use serde::{Deserialize, Serialize};

/// Settings shared by every trial of an experiment (`None`: the task's or paper's default).
#[derive(Clone, Copy, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct TrialSettings {
    /// Data collections.
    pub cycles: usize,
    /// FQI iterations per collection.
    pub iterations: Option<usize>,
    /// Rprop epochs of CE-Net.
    pub net_epochs: Option<usize>,
    /// Local forgetting's cap on the history, for every algorithm alike (default: the
    /// task's, [`TaskSettings::max_transitions`]). Absent from files written before it
    /// existed.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub max_transitions: Option<usize>,
    /// The plant's action noise as a fraction of the bound (`--plant-noise`,
    /// [`crate::plant::PlantNoise`]; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant_noise: Option<f64>,
    /// The plant's start jitter in radians (`--start-jitter`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_jitter: Option<f64>,
    /// Held-out starts per collection for reporting (`--held-out`; none when absent).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out: Option<usize>,
    /// `lawer-safe`'s candidates also run on the plant for reporting (`--diagnose`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnose: Option<bool>,
}

impl TrialSettings {
    /// The plant noise of trial `seed` under these settings (its seed is the trial's).
    pub fn noise(&self, seed: u64) -> Option<PlantNoise> {
        let (torque, start_jitter) = (
            self.plant_noise.unwrap_or(0.0),
            self.start_jitter.unwrap_or(0.0),
        );
        (torque > 0.0 || start_jitter > 0.0).then_some(PlantNoise {
            torque,
            start_jitter,
            seed,
        })
    }

    /// The local forgetting of these settings on a task whose own cap is `task_cap`.
    pub fn forgetting(&self, task_cap: usize) -> Forgetting {
        Forgetting::with_cap(self.max_transitions.unwrap_or(task_cap))
    }
}

/// The exploration-free episode of a trial's final policy.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Trajectory {
    /// `s_t`.
    pub states: Vec<Vec<f64>>,
    /// `a_t` (clipped).
    pub actions: Vec<Vec<f64>>,
}

/// One trial's result file.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct TrialResult {
    /// Task name.
    pub task: String,
    /// Algorithm name.
    pub algorithm: String,
    /// Trial number (its seed).
    pub trial: usize,
    /// The settings it ran with.
    pub settings: TrialSettings,
    /// FQI iterations per collection actually used.
    pub iterations: usize,
    /// Exploration-free return after every collection.
    pub curve: Vec<f64>,
    /// Wall seconds of every collection.
    pub cycle_seconds: Vec<f64>,
    /// The return of the kept (best evaluated) policy.
    pub final_return: f64,
    /// Which collection that was.
    pub best_cycle: usize,
    /// Total wall seconds.
    pub seconds: f64,
    /// Mean `|a_t - a_{t-1}|` along the trajectory (averaged over action dims).
    pub smoothness: f64,
    /// Whether the trajectory ends in the goal region, held for the last tenth of the
    /// episode, without entering a forbidden state.
    pub success: bool,
    /// The kept policy's exploration-free episode.
    pub trajectory: Trajectory,
    /// LAWER's kernel diagonals, `D` then `D_A` (absent for the CE baselines and in files
    /// written before it was recorded).
    #[serde(default)]
    pub bandwidth: Option<Vec<f64>>,
    /// For the guard ([`crate::guard`]): the greediness multiplier `kappa` of the policy held
    /// after every collection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub kappa: Option<Vec<f64>>,
    /// For the guard: the multiplier `beta` of the held policy's kernel after every collection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub beta: Option<Vec<f64>>,
    /// For `lawer-guard-lq` ([`crate::lq`]): whether the held policy's support actions were
    /// the local LQR ones after every collection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub local: Option<Vec<bool>>,
    /// For `lawer-guard-lq`: support points the local models relabelled in every collection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub relabelled: Option<Vec<usize>>,
    /// For `lawer-guard-catch` ([`crate::catch`]): whether the held policy carried the set
    /// point's catch after every collection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub caught: Option<Vec<bool>>,
    /// Every plant step of the trial by use, the kernel choice's exploring episodes counted
    /// as probes ([`crate::plant`]; absent in files written before it was counted).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub plant: Option<PlantSteps>,
    /// The plant steps of every collection.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub cycle_plant: Option<Vec<PlantSteps>>,
    /// The held policy's mean return from every collection's held-out starts
    /// (`--held-out`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub held_out: Option<Vec<f64>>,
    /// Wall seconds of learning: every collection's, and choosing the kernels, without
    /// the reporting (held-out starts, diagnostics, the final trajectory).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub learning_seconds: Option<f64>,
    /// For `lawer-safe --diagnose`: every collection's rank correlation of the offline
    /// scores with the candidates' true returns, and the regret of the choice.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub diagnosis: Option<Vec<(f64, f64)>>,
    /// For the variants with an acceptance test: whether each collection's candidate was
    /// accepted.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub accepted: Option<Vec<bool>>,
}

/// Mean `|a_t - a_{t-1}|` over steps and action dims.
pub fn smoothness(actions: &[Vec<f64>]) -> f64 {
    let mut total = 0.0;
    let mut count = 0usize;
    for w in actions.windows(2) {
        for (a, b) in w[1].iter().zip(&w[0]) {
            total += (a - b).abs();
            count += 1;
        }
    }
    if count == 0 {
        0.0
    } else {
        total / count as f64
    }
}

/// Success per [`TrialResult::success`].
pub fn succeeded<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    states: &[[f64; S]],
) -> bool {
    let hold = (states.len() / 10).max(1);
    states.len() >= hold
        && states[states.len() - hold..]
            .iter()
            .all(|s| task.at_goal(s))
        && !states.iter().any(|s| task.forbidden(s))
}
