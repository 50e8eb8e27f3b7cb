//! `lawer compact`: a snapshot shrunk to a support budget ([`crate::compact`]).

use super::plumbing::{self, read_snapshot, write_atomic, CliError};
use crate::compact::compact;
use crate::policy::LawerPolicy;
use crate::tasks::{dispatch, DimsJob, TaskJob};
use crate::train::evaluate;
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};
use serde_json::json;
use std::path::PathBuf;

/// `lawer compact SNAPSHOT --budget M`.
#[derive(clap::Args, Debug)]
pub struct CompactArgs {
    /// The snapshot file.
    pub snapshot: PathBuf,
    /// Support points to keep.
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub budget: usize,
    /// Output file (default: SNAPSHOT with `-mM` before the extension).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer compact`.
pub fn run(args: CompactArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    let (task, s, a) = crate::snapshot::shape(&bytes)
        .map_err(|e| CliError::input(format!("{}: {e}", args.snapshot.display())))?;
    let id =
        TaskId::from_code(task).ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
    let budget = args.budget;
    let out = args.out.unwrap_or_else(|| {
        let stem = args
            .snapshot
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("policy");
        args.snapshot
            .with_file_name(format!("{stem}-m{budget}.lawer"))
    });
    let job = CompactJob {
        bytes,
        budget,
        out,
        json: args.json,
    };
    // A built-in task's plant also reports the returns; a custom one has none.
    let job = match dispatch(id, job) {
        Ok(done) => return done,
        Err(job) => job,
    };
    plumbing::for_dims(s, a, job)
}

struct CompactJob {
    bytes: Vec<u8>,
    budget: usize,
    out: PathBuf,
    json: bool,
}

impl TaskJob for CompactJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        _settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        self.compact::<S, A>(Some(&|p| evaluate(task, p)))
    }
}

impl DimsJob for CompactJob {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        self.compact::<S, A>(None)
    }
}

impl CompactJob {
    fn compact<const S: usize, const A: usize>(
        self,
        plant: Option<&dyn Fn(&LawerPolicy<S, A>) -> f64>,
    ) -> Result<(), CliError> {
        let full = LawerPolicy::<S, A>::from_snapshot(&self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
        let small = compact(&full, self.budget);
        let bytes = small.to_snapshot();
        write_atomic(&self.out, &bytes)?;
        let report = json!({
            "task": full.task.name(),
            "budget": self.budget,
            "support_points": small.support.len(),
            "full_support_points": full.support.len(),
            "bytes": bytes.len(),
            "full_bytes": self.bytes.len(),
            "full_return": plant.map(|f| f(&full)),
            "return": plant.map(|f| f(&small)),
            "out": self.out.display().to_string(),
        });
        if self.json {
            println!("{report}");
        } else {
            let returns = match plant {
                Some(_) => format!(
                    "; return {:.2} -> {:.2}",
                    report["full_return"].as_f64().unwrap_or(f64::NAN),
                    report["return"].as_f64().unwrap_or(f64::NAN)
                ),
                None => String::new(),
            };
            println!(
                "{} support points -> {} ({} -> {} bytes){returns}; wrote {}",
                full.support.len(),
                small.support.len(),
                self.bytes.len(),
                bytes.len(),
                self.out.display()
            );
        }
        Ok(())
    }
}
