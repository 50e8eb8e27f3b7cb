//! `lawer sample`: exploring batch data of a built-in task, in the format `lawer fit` reads.

use super::plumbing::{self, builtin, write_atomic, CliError};
use crate::tasks::TaskJob;
use crate::transitions_file;
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};
use std::path::PathBuf;

/// `lawer sample TASK --out FILE`.
#[derive(clap::Args, Debug)]
pub struct SampleArgs {
    /// pendulum, pendulum-c2-0.025, acrobot, puddle-2d or puddle-3d.
    #[arg(value_parser = plumbing::task)]
    pub task: TaskId,
    /// Episodes (each of the task's length).
    #[arg(long, default_value_t = 100, value_parser = plumbing::at_least_one)]
    pub episodes: usize,
    /// Seed of the random starts and actions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Output file (CSV).
    #[arg(long)]
    pub out: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer sample`.
pub fn run(args: SampleArgs) -> Result<(), CliError> {
    let job = SampleJob {
        episodes: args.episodes,
        seed: args.seed,
        out: args.out,
        json: args.json,
    };
    builtin(args.task, job)
}

struct SampleJob {
    episodes: usize,
    seed: u64,
    out: PathBuf,
    json: bool,
}

impl TaskJob for SampleJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        let data = crate::collect::explore(task, settings, self.seed, self.episodes);
        let mut buf = Vec::new();
        transitions_file::write(&mut buf, &data).map_err(|e| CliError::other(e.to_string()))?;
        write_atomic(&self.out, &buf)?;
        if self.json {
            let summary = serde_json::json!({
                "task": task.id().name(),
                "transitions": data.len(),
                "episodes": self.episodes,
                "out": self.out.display().to_string(),
            });
            say!("{summary}");
        } else {
            say!(
                "{}: {} transitions from {} exploring episodes -> {}",
                task.id().name(),
                data.len(),
                self.episodes,
                self.out.display()
            );
        }
        Ok(())
    }
}
