//! `lawer fit`: LAWER from a file of logged transitions (batch mode, no data collection).

use super::{write_atomic, CliError};
use crate::data::Dataset;
use crate::lawer::LawerConfig;
use crate::tasks::TaskJob;
use crate::train::{evaluate, fit_policy};
use crate::transitions_file;
use lawer_shared::Task;
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

pub(super) struct FitJob {
    pub(super) file: std::fs::File,
    pub(super) path: PathBuf,
    pub(super) config: LawerConfig,
    pub(super) iterations: Option<usize>,
    pub(super) out: PathBuf,
    pub(super) check: bool,
    pub(super) json: bool,
}

impl TaskJob for FitJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        let start = Instant::now();
        let reader = std::io::BufReader::new(self.file);
        let transitions =
            transitions_file::read::<S, A>(reader, &task.action_low(), &task.action_high())
                .map_err(|e| CliError::input(format!("{}: {e}", self.path.display())))?;
        let n = transitions.len();
        if self.check {
            let summary =
                json!({"data": self.path.display().to_string(), "transitions": n, "valid": true});
            if self.json {
                println!("{summary}");
            } else {
                println!("{}: {n} valid transitions", self.path.display());
            }
            return Ok(());
        }
        let data = Dataset::from_transitions(transitions);
        let iterations = self.iterations.unwrap_or(task.fqi_iterations());
        let policy = fit_policy::<T, S, A, SA>(task, &data, &self.config, iterations);
        let seconds = start.elapsed().as_secs_f64();
        let bytes = policy.to_snapshot();
        write_atomic(&self.out.join("policy.lawer"), &bytes)?;
        let report = json!({
            "task": task.id().name(),
            "algorithm": "lawer-fit",
            "data": self.path.display().to_string(),
            "transitions": n,
            "iterations": iterations,
            "tau": self.config.tau,
            "return": evaluate(task, &policy),
            "fit_seconds": seconds,
            "snapshot_bytes": bytes.len(),
            "support_points": policy.support.len(),
        });
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::other(e.to_string()))?;
        write_atomic(&self.out.join("report.json"), text.as_bytes())?;
        if self.json {
            println!("{report}");
        } else {
            println!(
                "{}: fitted {n} transitions in {iterations} FQI iterations ({seconds:.1} s); exploration-free return {:.2}; {} bytes -> {}",
                task.id().name(),
                report["return"].as_f64().unwrap_or(f64::NAN),
                bytes.len(),
                self.out.join("policy.lawer").display()
            );
        }
        Ok(())
    }
}
