//! `lawer run --starts FILE | --random-starts N`: a snapshot flown by the `f32` runtime from
//! many starts, judged by the mean, median and worst return (one fixed-start episode moves by
//! tens between equally good policies).

use super::plumbing::CliError;
use crate::flight::{fly, FlightError};
use crate::starts::held_out_starts;
use lawer_shared::Task;
use rayon::prelude::*;
use serde_json::json;
use std::path::Path;

/// Most start states `--starts` reads.
pub const MAX_STARTS: usize = 100_000;

/// Where `lawer run` starts its episodes.
#[derive(Debug)]
pub(super) enum Starts {
    /// The task's fixed start: one episode.
    Fixed,
    /// `n` random starts from the stream of a seed.
    Random(usize, u64),
    /// The states of a file.
    File(Vec<Vec<f64>>),
}

impl Starts {
    /// The start states for `task`; `None` for the fixed start alone.
    pub(super) fn states<T: Task<S, A>, const S: usize, const A: usize>(
        &self,
        task: &T,
    ) -> Result<Option<Vec<[f64; S]>>, CliError> {
        match self {
            Starts::Fixed => Ok(None),
            Starts::Random(n, seed) => Ok(Some(held_out_starts(task, *seed, *n))),
            Starts::File(rows) => rows
                .iter()
                .enumerate()
                .map(|(i, row)| {
                    <[f64; S]>::try_from(row.as_slice()).map_err(|_| {
                        CliError::input(format!(
                            "--starts: start {} has {} values, {} has {S} state dims",
                            i + 1,
                            row.len(),
                            task.id().name()
                        ))
                    })
                })
                .collect::<Result<Vec<_>, _>>()
                .map(Some),
        }
    }
}

/// The start states of a CSV file: numbers separated by commas, one state per line; a first
/// line that does not parse as numbers is a header. Empty lines are skipped.
pub(super) fn read_starts(path: &Path) -> Result<Vec<Vec<f64>>, CliError> {
    let text = std::fs::read_to_string(path)
        .map_err(|e| CliError::input(format!("cannot read {}: {e}", path.display())))?;
    let mut rows = Vec::new();
    for (i, line) in text.lines().enumerate() {
        let line = line.trim();
        if line.is_empty() {
            continue;
        }
        let values: Result<Vec<f64>, _> = line.split(',').map(|v| v.trim().parse()).collect();
        match values {
            Ok(v) if v.iter().all(|x: &f64| x.is_finite()) => rows.push(v),
            _ if i == 0 => continue,
            _ => {
                return Err(CliError::input(format!(
                    "{}: line {}: a start state is finite numbers separated by commas",
                    path.display(),
                    i + 1
                )))
            }
        }
        if rows.len() > MAX_STARTS {
            return Err(CliError::input(format!(
                "{}: more than {MAX_STARTS} start states",
                path.display()
            )));
        }
    }
    if rows.is_empty() {
        return Err(CliError::input(format!(
            "{}: no start states",
            path.display()
        )));
    }
    Ok(rows)
}

/// The `q`-quantile of sorted values by linear interpolation.
fn quantile(sorted: &[f64], q: f64) -> f64 {
    let x = q * (sorted.len() - 1) as f64;
    let (lo, hi) = (x.floor() as usize, x.ceil() as usize);
    sorted[lo] + (sorted[hi] - sorted[lo]) * (x - lo as f64)
}

impl super::run::RunJob {
    /// Flies the snapshot from every start (in parallel, each episode on its own) and
    /// prints the returns' mean, median and worst.
    pub(super) fn fly_many<T: Task<S, A>, const S: usize, const A: usize>(
        &self,
        task: &T,
        starts: &[[f64; S]],
    ) -> Result<(), CliError> {
        let flown: Result<Vec<(f64, usize)>, FlightError> = starts
            .par_iter()
            .map(|s| {
                fly(&self.bytes, task, Some(*s), self.steps)
                    .map(|ep| (ep.total_return, ep.low_support_steps))
            })
            .collect();
        let flown = flown.map_err(|e| match e {
            FlightError::Load(e) => CliError::input(format!("{}: {e}", self.path.display())),
            e => CliError::other(e.to_string()),
        })?;
        let returns: Vec<f64> = flown.iter().map(|f| f.0).collect();
        let mut sorted = returns.clone();
        sorted.sort_by(f64::total_cmp);
        let n = returns.len();
        let mean = returns.iter().sum::<f64>() / n as f64;
        let sd = (returns.iter().map(|r| (r - mean) * (r - mean)).sum::<f64>()
            / (n.max(2) - 1) as f64)
            .sqrt();
        let low: usize = flown.iter().map(|f| f.1).sum();
        let out = json!({
            "task": task.id().name(),
            "starts": n,
            "steps": self.steps.unwrap_or_else(|| task.episode_steps()),
            "mean_return": mean,
            "standard_error": sd / (n as f64).sqrt(),
            "median_return": quantile(&sorted, 0.5),
            "worst_return": sorted[0],
            "best_return": sorted[n - 1],
            "low_support_steps": low,
            "returns": returns,
        });
        if self.json {
            say!("{out}");
        } else {
            say!(
                "{}: mean return {mean:.3} (standard error {:.3}) over {n} starts; median {:.3}, worst {:.3}, best {:.3}; {low} steps below support",
                task.id().name(),
                sd / (n as f64).sqrt(),
                quantile(&sorted, 0.5),
                sorted[0],
                sorted[n - 1],
            );
        }
        Ok(())
    }
}
