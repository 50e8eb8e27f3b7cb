//! The `lawer` command line (design.md, command-line contract): arguments, errors and
//! dispatch here; the work of each subcommand in [`train_cmd`] and [`snapshot_cmd`].

mod fit_cmd;
mod snapshot_cmd;
mod train_cmd;

use fit_cmd::FitJob;
use snapshot_cmd::{CompactJob, InspectJob, RunJob};
use train_cmd::TrainJob;

use crate::data::Forgetting;
use crate::lawer::LawerConfig;
use crate::tasks::dispatch;
use crate::train::{Export, TrainConfig};
use clap::{Parser, Subcommand};
use lawer_runtime::Policy;
use lawer_shared::snapshot;
use lawer_shared::TaskId;
use std::path::{Path, PathBuf};

/// Support capacity of the runtime policies the host commands load.
pub const HOST_CAPACITY: usize = 16_384;

/// `lawer`: learn smooth continuous-action controllers with LAWER and run them.
#[derive(Parser, Debug)]
#[command(name = "lawer", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Subcommand, Debug)]
pub enum Command {
    /// Train LAWER on a task; writes DIR/policy.lawer and DIR/report.json.
    Train {
        /// pendulum, pendulum-c2-0.025, acrobot, puddle-2d or puddle-3d.
        task: String,
        /// Seed of every random stream.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Data collections.
        #[arg(long, default_value_t = 20)]
        cycles: usize,
        /// Greediness tau of the soft-max policy.
        #[arg(long, default_value_t = LawerConfig::default().tau)]
        tau: f64,
        /// FQI iterations per collection (default: the task's L).
        #[arg(long)]
        iterations: Option<usize>,
        /// Local forgetting: transitions kept per half-kernel-width state cell.
        #[arg(long, default_value_t = Forgetting::default().per_cell)]
        per_cell: usize,
        /// Local forgetting: transitions kept in all (default: 12000; puddle-2d 5000,
        /// puddle-3d 3000).
        #[arg(long)]
        max_transitions: Option<usize>,
        /// Ridge of the V regression (eq. 14), relative to the local weight mass.
        #[arg(long, default_value_t = LawerConfig::default().ridge_v)]
        ridge_v: f64,
        /// Ridge of the Q smoother (eq. 13), relative to the local weight mass.
        #[arg(long, default_value_t = LawerConfig::default().ridge_q)]
        ridge_q: f64,
        /// Ridge of the policy mean (eq. 15), relative to the local weight mass.
        #[arg(long, default_value_t = LawerConfig::default().ridge_policy)]
        ridge_policy: f64,
        /// Which collection's policy to export: the best evaluated one, or the last.
        #[arg(long, value_enum, default_value_t = ExportArg::Best)]
        export: ExportArg,
        /// Export at most this many support points (see `lawer compact`).
        #[arg(long)]
        budget: Option<usize>,
        /// Also write the transitions the exported policy was fitted on (CSV, for `lawer fit`).
        #[arg(long)]
        save_data: Option<PathBuf>,
        /// Output folder (default: out/TASK-seedN).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object (the report) on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Shrink a snapshot to at most M support points, changing the policy as little as possible.
    Compact {
        /// The snapshot file.
        snapshot: PathBuf,
        /// Support points to keep.
        #[arg(long)]
        budget: usize,
        /// Output file (default: SNAPSHOT with `-mM` before the extension).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Load a snapshot with the runtime and print a summary.
    Inspect {
        /// The snapshot file.
        snapshot: PathBuf,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Run a snapshot with the runtime in the simulated control loop.
    Run {
        /// The snapshot file.
        snapshot: PathBuf,
        /// The plant to control.
        #[arg(long)]
        task: String,
        /// Steps (default: the task's episode length).
        #[arg(long)]
        steps: Option<usize>,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Fit LAWER to a file of logged transitions (no data collection) and export a snapshot.
    Fit {
        /// CSV or whitespace-separated transitions with a header: s.., a.., r, s'.., terminal.
        #[arg(long)]
        data: PathBuf,
        /// The task whose dims, bounds, kernels and L apply (and whose plant evaluates the result).
        #[arg(long)]
        task: String,
        /// FQI iterations (default: the task's L).
        #[arg(long)]
        iterations: Option<usize>,
        /// Greediness tau of the soft-max policy.
        #[arg(long, default_value_t = LawerConfig::default().tau)]
        tau: f64,
        /// Output folder (default: out/fit-TASK).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only read and validate the file; fit nothing.
        #[arg(long)]
        check: bool,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Regenerate fixtures/: the compact pendulum snapshot, golden vectors, runtime return.
    Fixtures {
        /// Folder to write into.
        #[arg(long, default_value = "fixtures")]
        dir: PathBuf,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Time the sparse LAWER regressors against the dense reference on pendulum data.
    Bench {
        /// Transitions of pendulum data.
        #[arg(long, default_value_t = 15_000)]
        transitions: usize,
        /// FQI iterations each implementation runs.
        #[arg(long, default_value_t = 10)]
        iterations: usize,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
}

/// `--export` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportArg {
    /// The policy with the best exploration-free return over the collections.
    Best,
    /// The policy after the last collection.
    Last,
}

/// A failure with its exit status: 2 for bad input, 1 for anything else.
#[derive(Debug)]
pub struct CliError {
    /// Exit status.
    pub code: i32,
    /// One-line message.
    pub message: String,
}

impl CliError {
    /// Bad input from the user: exit status 2.
    pub fn input(message: impl Into<String>) -> Self {
        CliError {
            code: 2,
            message: message.into(),
        }
    }
    /// An internal or I/O failure: exit status 1.
    pub fn other(message: impl Into<String>) -> Self {
        CliError {
            code: 1,
            message: message.into(),
        }
    }
}

fn parse_task(name: &str) -> Result<TaskId, CliError> {
    TaskId::from_name(name).ok_or_else(|| {
        let names: Vec<&str> = TaskId::ALL.iter().map(|t| t.name()).collect();
        CliError::input(format!(
            "unknown task '{name}' (known: {})",
            names.join(", ")
        ))
    })
}

fn read_snapshot(path: &Path) -> Result<Vec<u8>, CliError> {
    std::fs::read(path).map_err(|e| CliError::input(format!("cannot read {}: {e}", path.display())))
}

/// Writes `bytes` to `path` through a temporary file and a rename, so an existing file is
/// never lost or left half-written.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<(), CliError> {
    let dir = path.parent().unwrap_or(Path::new("."));
    let name = path.file_name().and_then(|n| n.to_str()).unwrap_or("out");
    let tmp = dir.join(format!(".{name}.{}.tmp", std::process::id()));
    std::fs::write(&tmp, bytes)
        .and_then(|_| std::fs::rename(&tmp, path))
        .map_err(|e| {
            let _ = std::fs::remove_file(&tmp);
            CliError::other(format!("cannot write {}: {e}", path.display()))
        })
}

/// Runs the parsed command line.
pub fn run(cli: Cli) -> Result<(), CliError> {
    match cli.command {
        Command::Train {
            task,
            seed,
            cycles,
            tau,
            iterations,
            per_cell,
            max_transitions,
            ridge_v,
            ridge_q,
            ridge_policy,
            export,
            budget,
            save_data,
            out,
            json,
        } => {
            if budget == Some(0) {
                return Err(CliError::input("--budget must be at least 1"));
            }
            for (name, x) in [
                ("--ridge-v", ridge_v),
                ("--ridge-q", ridge_q),
                ("--ridge-policy", ridge_policy),
            ] {
                if !(x.is_finite() && x > 0.0) {
                    return Err(CliError::input(format!("{name} must be positive, got {x}")));
                }
            }
            let id = parse_task(&task)?;
            let max_transitions = max_transitions.unwrap_or(Forgetting::for_task(id).max_total);
            if per_cell == 0 || max_transitions == 0 || max_transitions > HOST_CAPACITY {
                return Err(CliError::input(format!(
                    "--per-cell must be positive and --max-transitions in 1..={HOST_CAPACITY}"
                )));
            }
            if !(tau.is_finite() && tau > 0.0) {
                return Err(CliError::input(format!(
                    "--tau must be positive, got {tau}"
                )));
            }
            if cycles == 0 {
                return Err(CliError::input("--cycles must be at least 1"));
            }
            let out = out.unwrap_or_else(|| PathBuf::from(format!("out/{}-seed{seed}", id.name())));
            std::fs::create_dir_all(&out)
                .map_err(|e| CliError::input(format!("cannot create {}: {e}", out.display())))?;
            let config = TrainConfig {
                seed,
                cycles,
                lawer: LawerConfig {
                    tau,
                    ridge_v,
                    ridge_q,
                    ridge_policy,
                    ..LawerConfig::default()
                },
                forgetting: Forgetting {
                    per_cell,
                    max_total: max_transitions,
                    ..Forgetting::default()
                },
                iterations,
                export: match export {
                    ExportArg::Best => Export::Best,
                    ExportArg::Last => Export::Last,
                },
            };
            dispatch(
                id,
                TrainJob {
                    config,
                    budget,
                    save_data,
                    out,
                    json,
                },
            )
        }
        Command::Inspect { snapshot, json } => {
            let bytes = read_snapshot(&snapshot)?;
            let payload = snapshot::parse(&bytes)
                .map_err(|e| CliError::input(format!("{}: {e}", snapshot.display())))?;
            let id = TaskId::from_code(payload.task)
                .ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
            dispatch(id, InspectJob { bytes, json })
        }
        Command::Run {
            snapshot,
            task,
            steps,
            json,
        } => {
            let id = parse_task(&task)?;
            let bytes = read_snapshot(&snapshot)?;
            dispatch(
                id,
                RunJob {
                    bytes,
                    path: snapshot,
                    steps,
                    json,
                },
            )
        }
        Command::Compact {
            snapshot,
            budget,
            out,
            json,
        } => {
            if budget == 0 {
                return Err(CliError::input("--budget must be at least 1"));
            }
            let bytes = read_snapshot(&snapshot)?;
            let payload = snapshot::parse(&bytes)
                .map_err(|e| CliError::input(format!("{}: {e}", snapshot.display())))?;
            let id = TaskId::from_code(payload.task)
                .ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
            let out = out.unwrap_or_else(|| {
                let stem = snapshot
                    .file_stem()
                    .and_then(|s| s.to_str())
                    .unwrap_or("policy");
                snapshot.with_file_name(format!("{stem}-m{budget}.lawer"))
            });
            dispatch(
                id,
                CompactJob {
                    bytes,
                    budget,
                    out,
                    json,
                },
            )
        }
        Command::Fit {
            data,
            task,
            iterations,
            tau,
            out,
            check,
            json,
        } => {
            let id = parse_task(&task)?;
            if !(tau.is_finite() && tau > 0.0) {
                return Err(CliError::input(format!(
                    "--tau must be positive, got {tau}"
                )));
            }
            if iterations == Some(0) {
                return Err(CliError::input("--iterations must be at least 1"));
            }
            let file = std::fs::File::open(&data)
                .map_err(|e| CliError::input(format!("cannot read {}: {e}", data.display())))?;
            let out = out.unwrap_or_else(|| PathBuf::from(format!("out/fit-{}", id.name())));
            std::fs::create_dir_all(&out)
                .map_err(|e| CliError::input(format!("cannot create {}: {e}", out.display())))?;
            dispatch(
                id,
                FitJob {
                    file,
                    path: data,
                    config: LawerConfig {
                        tau,
                        ..LawerConfig::default()
                    },
                    iterations,
                    out,
                    check,
                    json,
                },
            )
        }
        Command::Fixtures { dir, json } => crate::fixtures::regenerate(&dir, json),
        Command::Bench {
            transitions,
            iterations,
            json,
        } => crate::bench::run(transitions, iterations, json),
    }
}

/// Loads snapshot bytes into a boxed host-capacity runtime policy.
pub fn load_runtime<const S: usize, const A: usize>(
    bytes: &[u8],
) -> Result<Box<Policy<S, A, HOST_CAPACITY>>, snapshot::SnapshotError> {
    let mut p = Box::new(Policy::<S, A, HOST_CAPACITY>::empty());
    p.load_into(bytes)?;
    Ok(p)
}
