//! `lawer run`: a snapshot flown by the `f32` runtime in the simulated control loop.

use super::plumbing::{self, builtin, read_snapshot, CliError};
use super::run_starts::{read_starts, Starts};
use crate::flight::{fly_traced, FlightError};
use crate::tasks::TaskJob;
use lawer_runtime::controller::DEFAULT_SUPPORT_THRESHOLD;
use lawer_shared::quant;
use lawer_shared::settings::TaskSettings;
use lawer_shared::snapshot::{self, SnapshotError};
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
    /// Fly a snapshot made for another task (or for a custom one) on this plant, with a
    /// warning; without it, that is refused.
    #[arg(long)]
    pub any_task: bool,
    /// Steps (default: the task's episode length).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub steps: Option<usize>,
    /// Fly from `N` random starts of the task (its own random-start map, drawn from a
    /// stream of `--seed`) and report their mean, median and worst return.
    #[arg(long, value_parser = plumbing::at_least_one, conflicts_with = "starts")]
    pub random_starts: Option<usize>,
    /// Seed of `--random-starts`.
    #[arg(long, default_value_t = 0, requires = "random_starts")]
    pub seed: u64,
    /// Fly from every start state in this CSV file (one state per line, the state's values
    /// comma-separated; a first line that is not numbers is a header) and report their mean,
    /// median and worst return.
    #[arg(long)]
    pub starts: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer run`.
pub fn run(args: RunArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    check_task(&bytes, &args)?;
    let starts = match (&args.starts, args.random_starts) {
        (Some(path), _) => Starts::File(read_starts(path)?),
        (None, Some(n)) => Starts::Random(n, args.seed),
        (None, None) => Starts::Fixed,
    };
    let job = RunJob {
        bytes,
        path: args.snapshot,
        steps: args.steps,
        json: args.json,
        starts,
    };
    builtin(args.task, job)
}

/// Refuses a snapshot made for another task than `--task` (a custom one included) unless
/// `--any-task` is given, then warns; a snapshot whose dims are not the task's is refused
/// either way.
fn check_task(bytes: &[u8], args: &RunArgs) -> Result<(), CliError> {
    let path = args.snapshot.display();
    let (code, s, a) = snapshot_task(bytes).map_err(|e| CliError::input(format!("{path}: {e}")))?;
    let wanted = args.task;
    let found = TaskId::from_code(code);
    if found == Some(wanted) {
        return Ok(());
    }
    let made_for = match found {
        Some(TaskId::Custom) => "a custom task".to_string(),
        Some(t) => t.name().to_string(),
        None => format!("an unknown task (code {code})"),
    };
    let (ts, ta) = wanted.dims().unwrap_or((0, 0));
    if (s, a) != (ts, ta) {
        return Err(CliError::input(format!(
            "{path}: a snapshot for {made_for} with {s} state and {a} action dims cannot fly {} ({ts} state and {ta} action dims)",
            wanted.name()
        )));
    }
    if !args.any_task {
        return Err(CliError::input(format!(
            "{path}: a snapshot for {made_for}, not {}: give --any-task to fly it on this plant anyway",
            wanted.name()
        )));
    }
    eprintln!(
        "lawer: warning: {path}: a snapshot for {made_for} flown on {} (--any-task)",
        wanted.name()
    );
    Ok(())
}

/// The task code and the state and action dims a snapshot (`f32` or fixed-point) names.
fn snapshot_task(bytes: &[u8]) -> Result<(u8, usize, usize), SnapshotError> {
    let frame = snapshot::frame(bytes)?;
    let (task, s, a) = if frame.quantized {
        let p = quant::decode_frame(&frame)?;
        (p.task, p.state_dim, p.action_dim)
    } else {
        let p = snapshot::decode_frame(&frame)?;
        (p.task, p.state_dim, p.action_dim)
    };
    Ok((task, s.into(), a.into()))
}

pub(super) struct RunJob {
    pub(super) bytes: Vec<u8>,
    pub(super) path: PathBuf,
    pub(super) steps: Option<usize>,
    pub(super) json: bool,
    starts: Starts,
}

impl TaskJob for RunJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        _settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        if let Some(starts) = self.starts.states(task)? {
            return self.fly_many(task, &starts);
        }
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
