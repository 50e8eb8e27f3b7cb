//! `lawer experiment`: the planned trials not yet on disk, run in parallel.

use super::{write_atomic, CliError};
use crate::experiment::{plan, result_path, Algorithm, TrialJob, TrialResult, TrialSettings};
use crate::tasks::dispatch;
use indicatif::{ProgressBar, ProgressStyle};
use lawer_shared::TaskId;
use rayon::prelude::*;
use serde_json::json;
use std::path::Path;

/// What `lawer experiment` was asked to run.
pub(super) struct ExperimentArgs {
    pub(super) task: TaskId,
    pub(super) algorithms: Vec<Algorithm>,
    pub(super) trials: usize,
    pub(super) settings: TrialSettings,
    pub(super) shard: (usize, usize),
    pub(super) jobs: Option<usize>,
}

/// Runs, `jobs` at a time, the trials of `algorithms` x `1..=trials` in `shard` that have no
/// result file yet.
pub(super) fn run(args: ExperimentArgs, out: &Path, json: bool) -> Result<(), CliError> {
    let ExperimentArgs {
        task,
        algorithms,
        trials,
        settings,
        shard,
        jobs,
    } = args;
    let planned = plan(&algorithms, trials, shard);
    let mut pending = Vec::new();
    for (algo, trial) in &planned {
        let path = result_path(out, task, algo, *trial);
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let done: TrialResult = serde_json::from_str(&text).map_err(|e| {
                    CliError::input(format!("{}: not a trial result: {e}", path.display()))
                })?;
                if done.settings != settings {
                    return Err(CliError::input(format!(
                        "{} was run with other settings ({:?}); use another --out",
                        path.display(),
                        done.settings
                    )));
                }
            }
            Err(_) => pending.push((*algo, *trial, path)),
        }
    }
    let skipped = planned.len() - pending.len();
    let bar = if json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(pending.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} trials {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(task.name());
    let jobs = jobs.unwrap_or(pending.len()).max(1);
    let run_one = |(algo, trial, path): &(Algorithm, usize, std::path::PathBuf)| {
        let job = TrialJob {
            algorithm: *algo,
            trial: *trial,
            settings,
        };
        let result = dispatch(task, job)
            .map_err(|_| CliError::input(format!("'{}' has no built-in plant", task.name())))?;
        let text = serde_json::to_string(&result).map_err(|e| CliError::other(e.to_string()))?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .map_err(|e| CliError::other(format!("cannot create {}: {e}", dir.display())))?;
        }
        write_atomic(path, text.as_bytes())?;
        bar.set_message(format!("{algo} trial {trial}: {:.2}", result.final_return));
        bar.inc(1);
        Ok(())
    };
    let mut results: Vec<Result<(), CliError>> = Vec::new();
    for chunk in pending.chunks(jobs) {
        results.extend(chunk.par_iter().map(run_one).collect::<Vec<_>>());
    }
    bar.finish_and_clear();
    results.into_iter().collect::<Result<Vec<()>, _>>()?;
    let summary = json!({
        "task": task.name(),
        "planned": planned.len(),
        "skipped": skipped,
        "ran": pending.len(),
        "shard": format!("{}/{}", shard.0, shard.1),
        "dir": out.display().to_string(),
    });
    if json {
        println!("{summary}");
    } else {
        println!(
            "{}: {} trials planned (shard {}/{}), {} already done, {} run -> {}",
            task.name(),
            planned.len(),
            shard.0,
            shard.1,
            skipped,
            pending.len(),
            out.display()
        );
    }
    Ok(())
}
