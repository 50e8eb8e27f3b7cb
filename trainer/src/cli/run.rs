//! `lawer run`: a snapshot flown by the `f32` runtime in the simulated control loop.

use super::plumbing::{self, builtin, read_snapshot, CliError};
use crate::flight::{fly_traced, FlightError};
use crate::tasks::TaskJob;
use lawer_runtime::controller::DEFAULT_SUPPORT_THRESHOLD;
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};
use serde_json::json;
use std::path::PathBuf;

/// `lawer run SNAPSHOT --task TASK`.
#[derive(clap::Args, Debug)]
pub struct RunArgs {
    /// The snapshot file.
    pub snapshot: PathBuf,
    /// The plant to control.
    #[arg(long, value_parser = plumbing::task)]
    pub task: TaskId,
    /// Steps (default: the task's episode length).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub steps: Option<usize>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer run`.
pub fn run(args: RunArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    let job = RunJob {
        bytes,
        path: args.snapshot,
        steps: args.steps,
        json: args.json,
    };
    builtin(args.task, job)
}

struct RunJob {
    bytes: Vec<u8>,
    path: PathBuf,
    steps: Option<usize>,
    json: bool,
}

impl TaskJob for RunJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        _settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        let (ep, reads) = fly_traced(&self.bytes, task, None, self.steps).map_err(|e| match e {
            FlightError::Load(e) => CliError::input(format!("{}: {e}", self.path.display())),
            e => CliError::other(e.to_string()),
        })?;
        let out = json!({
            "task": task.id().name(),
            "steps": ep.steps,
            "return": ep.total_return,
            "low_support_steps": ep.low_support_steps,
            "final_state": ep.final_state.to_vec(),
            "cells_per_evaluation": reads.per_evaluation(reads.cells),
            "points_read_per_evaluation": reads.per_evaluation(reads.points),
            "within_cutoff_per_evaluation": reads.per_evaluation(reads.within),
            "nearest_cell_evaluations": reads.nearest,
        });
        if self.json {
            say!("{out}");
        } else {
            say!(
                "{}: return {:.3} over {} steps, {} steps below support {}, final state {:?}",
                task.id().name(),
                ep.total_return,
                ep.steps,
                ep.low_support_steps,
                DEFAULT_SUPPORT_THRESHOLD,
                ep.final_state
            );
            say!(
                "per evaluation along the episode: {:.1} cells, {:.1} support points read, {:.1} within the cut-off ({} answered from the nearest cells)",
                reads.per_evaluation(reads.cells),
                reads.per_evaluation(reads.points),
                reads.per_evaluation(reads.within),
                reads.nearest
            );
        }
        Ok(())
    }
}
