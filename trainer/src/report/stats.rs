//! The statistics of a report: 95% Student-t intervals of the mean over trials, the summary
//! row per (task, algorithm) and the learning curve bands.

use super::figures::Band;
use crate::experiment::TrialResult;
use serde::Serialize;
use std::collections::BTreeMap;

/// The paper's seconds per trial on a 3.2 GHz Pentium 4 (section 5): `(task, LAWER, CE-Tree)`.
pub const PAPER_SECONDS: [(&str, f64, f64); 4] = [
    ("pendulum", 2780.0, 59900.0),
    ("acrobot", 17600.0, 201900.0),
    ("puddle-2d", 13700.0, 134400.0),
    ("puddle-3d", 24200.0, 212000.0),
];

/// Two-sided 97.5% quantiles of Student's t for 1..=30 degrees of freedom.
const T975: [f64; 30] = [
    12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228, 2.201, 2.179, 2.160,
    2.145, 2.131, 2.120, 2.110, 2.101, 2.093, 2.086, 2.080, 2.074, 2.069, 2.064, 2.060, 2.056,
    2.052, 2.048, 2.045, 2.042,
];

/// Mean and half-width of its 95% confidence interval (0 for a single value).
pub fn mean_ci(xs: &[f64]) -> (f64, f64) {
    let n = xs.len();
    if n == 0 {
        return (f64::NAN, f64::NAN);
    }
    let mean = xs.iter().sum::<f64>() / n as f64;
    if n == 1 {
        return (mean, 0.0);
    }
    let var = xs.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64;
    let t = T975.get(n - 2).copied().unwrap_or(1.96);
    (mean, t * (var / n as f64).sqrt())
}

/// One (task, algorithm) row of the summary.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Summary {
    /// Task.
    pub task: String,
    /// Algorithm.
    pub algorithm: String,
    /// Trials found.
    pub trials: usize,
    /// Collections per trial (the shortest trial's).
    pub cycles: usize,
    /// Mean final (kept policy's) return.
    pub final_return: f64,
    /// Half-width of its 95% interval.
    pub final_ci: f64,
    /// Mean return after the last collection.
    pub last_return: f64,
    /// Mean `|u_t - u_{t-1}|`.
    pub smoothness: f64,
    /// Half-width of its 95% interval.
    pub smoothness_ci: f64,
    /// Fraction of trials that reach and hold the goal without a forbidden state.
    pub success_rate: f64,
    /// Mean wall seconds per trial.
    pub seconds: f64,
    /// Mean plant steps a trial's learning cost (data, evaluation, probes; `None` for files
    /// written before they were counted).
    pub plant_steps: Option<f64>,
    /// Mean resets per trial (the plant set to a state other than a task start).
    pub resets: Option<f64>,
    /// Mean held-out return of the policy held after the last collection (`--held-out`).
    pub held_out: Option<f64>,
}

/// The mean of `f` over the trials that have it, if all of them do.
fn mean_of(trials: &[&TrialResult], f: impl Fn(&TrialResult) -> Option<f64>) -> Option<f64> {
    let xs: Option<Vec<f64>> = trials.iter().map(|r| f(r)).collect();
    xs.filter(|x| !x.is_empty()).map(|x| mean_ci(&x).0)
}

/// Groups results by task, then algorithm (sorted).
pub fn group(results: &[TrialResult]) -> BTreeMap<&str, BTreeMap<&str, Vec<&TrialResult>>> {
    let mut g: BTreeMap<&str, BTreeMap<&str, Vec<&TrialResult>>> = BTreeMap::new();
    for r in results {
        g.entry(&r.task)
            .or_default()
            .entry(&r.algorithm)
            .or_default()
            .push(r);
    }
    g
}

/// The summary rows.
pub fn summarise(results: &[TrialResult]) -> Vec<Summary> {
    let mut rows = Vec::new();
    for (task, algos) in group(results) {
        for (algo, trials) in algos {
            let finals: Vec<f64> = trials.iter().map(|r| r.final_return).collect();
            let lasts: Vec<f64> = trials
                .iter()
                .filter_map(|r| r.curve.last().copied())
                .collect();
            let smooth: Vec<f64> = trials.iter().map(|r| r.smoothness).collect();
            let (final_return, final_ci) = mean_ci(&finals);
            let (smoothness, smoothness_ci) = mean_ci(&smooth);
            rows.push(Summary {
                task: task.to_string(),
                algorithm: algo.to_string(),
                trials: trials.len(),
                cycles: trials.iter().map(|r| r.curve.len()).min().unwrap_or(0),
                final_return,
                final_ci,
                last_return: mean_ci(&lasts).0,
                smoothness,
                smoothness_ci,
                success_rate: trials.iter().filter(|r| r.success).count() as f64
                    / trials.len() as f64,
                seconds: mean_ci(&trials.iter().map(|r| r.seconds).collect::<Vec<_>>()).0,
                plant_steps: mean_of(&trials, |r| r.plant.map(|p| p.learning() as f64)),
                resets: mean_of(&trials, |r| r.plant.map(|p| p.resets as f64)),
                held_out: mean_of(&trials, |r| r.held_out.as_ref()?.last().copied()),
            });
        }
    }
    rows
}

/// `(collection, mean, lo, hi)` of the learning curve of `trials`.
pub(super) fn curve(trials: &[&TrialResult]) -> Vec<Band> {
    let n = trials.iter().map(|r| r.curve.len()).min().unwrap_or(0);
    (0..n)
        .map(|c| {
            let xs: Vec<f64> = trials.iter().map(|r| r.curve[c]).collect();
            let (m, h) = mean_ci(&xs);
            ((c + 1) as f64, m, m - h, m + h)
        })
        .collect()
}
