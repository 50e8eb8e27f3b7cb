//! The `lawer` command line (design.md, command-line contract): arguments, errors and
//! dispatch here; the work of each subcommand in `train_cmd` and `snapshot_cmd`.

mod experiment_cmd;
mod fit_cmd;
mod snapshot_cmd;
mod train_cmd;

use fit_cmd::{Bandwidth, CustomFit, FitJob, SampleJob};
use snapshot_cmd::{CompactJob, InspectJob, RunJob};
use train_cmd::TrainJob;

use crate::data::Forgetting;
use crate::experiment::{Algorithm, TrialSettings};
use crate::lawer::LawerConfig;
use crate::tasks::{dispatch, dispatch_dims, MAX_CUSTOM_ACTION_DIMS, MAX_CUSTOM_STATE_DIMS};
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
        /// Kernels: `paper` (the task's D and D_A, default), `auto` (chosen by leave-one-out
        /// error on exploring data of the task before training, see `lawer fit`) or the
        /// diagonals `D1,..,DA1,..` (state then action).
        #[arg(long)]
        bandwidth: Option<String>,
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
    /// Fit LAWER to a file of logged transitions (no data collection) and export a snapshot:
    /// for a built-in task (`--task`), or for your own system (`--state-dims` and
    /// `--action-bounds`).
    Fit {
        /// CSV or whitespace-separated transitions with a header: s.., a.., r, s'.., terminal.
        #[arg(long)]
        data: PathBuf,
        /// A built-in task whose dims, bounds, kernels, gamma and L apply, and whose plant
        /// evaluates the result.
        #[arg(long, conflicts_with_all = ["state_dims", "action_bounds", "angle_dims", "gamma"])]
        task: Option<String>,
        /// Your system's state dims (1-6).
        #[arg(long, requires = "action_bounds")]
        state_dims: Option<usize>,
        /// Your system's action bounds, one LOW:HIGH per action dim (1-3), comma-separated,
        /// e.g. -2:2,0:1.
        #[arg(long, requires = "state_dims", allow_hyphen_values = true)]
        action_bounds: Option<String>,
        /// 0-based indices of the state dims that are angles (wrapped), e.g. 0,2.
        #[arg(long)]
        angle_dims: Option<String>,
        /// Kernel diagonals: S state values then A action values (comma-separated), or
        /// `auto` to choose them from the data by leave-one-out error. Default: the task's
        /// own with --task, `auto` otherwise.
        #[arg(long)]
        bandwidth: Option<String>,
        /// Discount factor of a custom task (a built-in task fixes its own).
        #[arg(long)]
        gamma: Option<f64>,
        /// FQI iterations (default: the task's L; 100 for a custom task).
        #[arg(long)]
        iterations: Option<usize>,
        /// Greediness tau of the soft-max policy.
        #[arg(long, default_value_t = LawerConfig::default().tau)]
        tau: f64,
        /// Output folder (default: out/fit-TASK, out/fit-custom).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Only read and validate the file; fit nothing.
        #[arg(long)]
        check: bool,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Write batch data of a built-in task from an untrained, exploring controller (episodes
    /// from random starts with random actions), in the format `lawer fit` reads.
    Sample {
        /// pendulum, pendulum-c2-0.025, acrobot, puddle-2d or puddle-3d.
        task: String,
        /// Episodes (each of the task's length).
        #[arg(long, default_value_t = 100)]
        episodes: usize,
        /// Seed of the random starts and actions.
        #[arg(long, default_value_t = 1)]
        seed: u64,
        /// Output file (CSV).
        #[arg(long)]
        out: PathBuf,
    },
    /// Run independent trials of LAWER and the CE baselines on a task, one result file per
    /// (task, algorithm, trial) under DIR/TASK/ALGORITHM/trial-K.json; finished trials are
    /// skipped, so a killed run resumes.
    Experiment {
        /// pendulum, pendulum-c2-0.025, acrobot, puddle-2d or puddle-3d.
        task: String,
        /// Algorithms: lawer, lawer-tauX (LAWER with tau = X), lawer-auto[-tauX] (kernels
        /// chosen from exploring data), ce-tree, ce-net, ce-lwr.
        #[arg(
            long,
            value_delimiter = ',',
            default_value = "lawer,ce-tree,ce-net,ce-lwr"
        )]
        algo: Vec<String>,
        /// Trials per algorithm (trial K uses seed K).
        #[arg(long, default_value_t = 10)]
        trials: usize,
        /// Data collections per trial.
        #[arg(long, default_value_t = 20)]
        cycles: usize,
        /// FQI iterations per collection (default: the task's L).
        #[arg(long)]
        iterations: Option<usize>,
        /// Rprop epochs of CE-Net (default: the paper's 600).
        #[arg(long)]
        net_epochs: Option<usize>,
        /// Local forgetting: transitions kept in all, for every algorithm (default: 12000;
        /// puddle-2d 5000, puddle-3d 3000).
        #[arg(long)]
        max_transitions: Option<usize>,
        /// Trials run at once, each on its share of the threads (default: one per thread of
        /// RAYON_NUM_THREADS or the cores; 1 gives each trial all of them, for timings).
        #[arg(long)]
        jobs: Option<usize>,
        /// Run only shard I of N (0 <= I < N) of the trial list, e.g. --shard
        /// $SLURM_ARRAY_TASK_ID/8 in a job array of 8.
        #[arg(long)]
        shard: Option<String>,
        /// Results folder.
        #[arg(long, default_value = "out/experiments")]
        out: PathBuf,
        /// Print one JSON object on stdout.
        #[arg(long)]
        json: bool,
    },
    /// Aggregate experiment results into CSV, figures (PNG and SVG) and report.md.
    Report {
        /// The results folder of `lawer experiment`.
        dir: PathBuf,
        /// Output folder (default: DIR/report).
        #[arg(long)]
        out: Option<PathBuf>,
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
    TaskId::ALL
        .into_iter()
        .find(|t| t.name() == name)
        .ok_or_else(|| {
            let names: Vec<&str> = TaskId::ALL.iter().map(|t| t.name()).collect();
            CliError::input(format!(
                "unknown task '{name}' (known: {})",
                names.join(", ")
            ))
        })
}

/// Runs `job` on a built-in task ([`parse_task`] never yields [`TaskId::Custom`]).
fn builtin<J: crate::tasks::TaskJob<Output = Result<(), CliError>>>(
    id: TaskId,
    job: J,
) -> Result<(), CliError> {
    dispatch(id, job).unwrap_or_else(|_| {
        Err(CliError::input(format!(
            "'{}' has no built-in plant",
            id.name()
        )))
    })
}

fn parse_shard(text: Option<&str>) -> Result<(usize, usize), CliError> {
    let Some(text) = text else {
        return Ok((0, 1));
    };
    let bad = || CliError::input(format!("--shard: '{text}' is not I/N with 0 <= I < N"));
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n): (usize, usize) = (
        i.trim().parse().map_err(|_| bad())?,
        n.trim().parse().map_err(|_| bad())?,
    );
    if n == 0 || i >= n {
        return Err(bad());
    }
    Ok((i, n))
}

fn parse_numbers(flag: &str, text: &str) -> Result<Vec<f64>, CliError> {
    text.split(',')
        .map(|v| {
            v.trim()
                .parse::<f64>()
                .ok()
                .filter(|x| x.is_finite())
                .ok_or_else(|| CliError::input(format!("{flag}: '{v}' is not a finite number")))
        })
        .collect()
}

fn parse_bandwidth(text: Option<&str>, has_task: bool) -> Result<Bandwidth, CliError> {
    match text {
        None if has_task => Ok(Bandwidth::Task),
        None | Some("auto") => Ok(Bandwidth::Select),
        Some(t) => {
            let d = parse_numbers("--bandwidth", t)?;
            if let Some(x) = d.iter().find(|x| **x <= 0.0) {
                return Err(CliError::input(format!(
                    "--bandwidth values must be positive, got {x}"
                )));
            }
            Ok(Bandwidth::Given(d))
        }
    }
}

fn parse_action_bounds(text: &str) -> Result<(Vec<f64>, Vec<f64>), CliError> {
    let mut low = Vec::new();
    let mut high = Vec::new();
    for pair in text.split(',') {
        let bad = || {
            CliError::input(format!(
                "--action-bounds: '{pair}' is not LOW:HIGH with finite LOW < HIGH"
            ))
        };
        let (l, h) = pair.split_once(':').ok_or_else(bad)?;
        let l: f64 = l.trim().parse().map_err(|_| bad())?;
        let h: f64 = h.trim().parse().map_err(|_| bad())?;
        if !(l.is_finite() && h.is_finite() && l < h) {
            return Err(bad());
        }
        low.push(l);
        high.push(h);
    }
    Ok((low, high))
}

fn parse_angle_dims(text: Option<&str>, state_dims: usize) -> Result<Vec<usize>, CliError> {
    let Some(text) = text.filter(|t| !t.trim().is_empty()) else {
        return Ok(Vec::new());
    };
    let mut dims = Vec::new();
    for v in text.split(',') {
        let k: usize = v
            .trim()
            .parse()
            .map_err(|_| CliError::input(format!("--angle-dims: '{v}' is not a state index")))?;
        if k >= state_dims || dims.contains(&k) {
            return Err(CliError::input(format!(
                "--angle-dims: {k} is repeated or not below --state-dims {state_dims}"
            )));
        }
        dims.push(k);
    }
    Ok(dims)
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
            bandwidth,
            budget,
            save_data,
            out,
            json,
        } => {
            let bandwidth = match bandwidth.as_deref() {
                None | Some("paper") => Bandwidth::Task,
                other => parse_bandwidth(other, false)?,
            };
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
            builtin(
                id,
                TrainJob {
                    config,
                    bandwidth,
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
            let (s, a) = (payload.state_dim as usize, payload.action_dim as usize);
            let task = TaskId::from_code(payload.task)
                .ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
            dispatch_dims(s, a, InspectJob { bytes, task, json }).unwrap_or_else(|_| {
                Err(CliError::input(format!(
                    "{}: {s} state and {a} action dims are not supported by this build",
                    snapshot.display()
                )))
            })
        }
        Command::Run {
            snapshot,
            task,
            steps,
            json,
        } => {
            let id = parse_task(&task)?;
            let bytes = read_snapshot(&snapshot)?;
            builtin(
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
            let (s, a) = (payload.state_dim as usize, payload.action_dim as usize);
            let job = CompactJob {
                bytes,
                budget,
                out,
                json,
            };
            // A built-in task's plant also reports the returns; a custom one has none.
            let job = match dispatch(id, job) {
                Ok(done) => return done,
                Err(job) => job,
            };
            dispatch_dims(s, a, job).unwrap_or_else(|_| {
                Err(CliError::input(format!(
                    "{s} state and {a} action dims are not supported by this build"
                )))
            })
        }
        Command::Fit {
            data,
            task,
            state_dims,
            action_bounds,
            angle_dims,
            bandwidth,
            gamma,
            iterations,
            tau,
            out,
            check,
            json,
        } => {
            if !(tau.is_finite() && tau > 0.0) {
                return Err(CliError::input(format!(
                    "--tau must be positive, got {tau}"
                )));
            }
            if iterations == Some(0) {
                return Err(CliError::input("--iterations must be at least 1"));
            }
            let bandwidth = parse_bandwidth(bandwidth.as_deref(), task.is_some())?;
            let id = match &task {
                Some(name) => Some(parse_task(name)?),
                None => None,
            };
            let file = std::fs::File::open(&data)
                .map_err(|e| CliError::input(format!("cannot read {}: {e}", data.display())))?;
            let name = id.map_or("custom", TaskId::name);
            let out = out.unwrap_or_else(|| PathBuf::from(format!("out/fit-{name}")));
            let job = FitJob {
                file,
                path: data,
                config: LawerConfig {
                    tau,
                    ..LawerConfig::default()
                },
                iterations,
                bandwidth,
                out: out.clone(),
                check,
                json,
            };
            let make_out = || {
                std::fs::create_dir_all(&out)
                    .map_err(|e| CliError::input(format!("cannot create {}: {e}", out.display())))
            };
            match id {
                Some(id) => {
                    make_out()?;
                    builtin(id, job)
                }
                None => {
                    let Some(s) = state_dims else {
                        return Err(CliError::input(
                            "give --task TASK, or --state-dims N and --action-bounds LOW:HIGH,.. for your own system",
                        ));
                    };
                    let (low, high) = parse_action_bounds(action_bounds.as_deref().unwrap_or(""))?;
                    let angle_dims = parse_angle_dims(angle_dims.as_deref(), s)?;
                    let gamma = gamma.unwrap_or(0.99);
                    if !(gamma > 0.0 && gamma < 1.0) {
                        return Err(CliError::input(format!(
                            "--gamma must be in (0, 1), got {gamma}"
                        )));
                    }
                    let a = low.len();
                    if !(1..=MAX_CUSTOM_STATE_DIMS).contains(&s)
                        || !(1..=MAX_CUSTOM_ACTION_DIMS).contains(&a)
                    {
                        return Err(CliError::input(format!(
                            "{s} state and {a} action dims are not supported: state dims 1-{MAX_CUSTOM_STATE_DIMS}, action dims 1-{MAX_CUSTOM_ACTION_DIMS}"
                        )));
                    }
                    make_out()?;
                    let custom = CustomFit {
                        job,
                        angle_dims,
                        action_low: low,
                        action_high: high,
                        gamma,
                    };
                    dispatch_dims(s, a, custom)
                        .unwrap_or_else(|_| Err(CliError::input("unsupported dims")))
                }
            }
        }
        Command::Sample {
            task,
            episodes,
            seed,
            out,
        } => {
            let id = parse_task(&task)?;
            if episodes == 0 {
                return Err(CliError::input("--episodes must be at least 1"));
            }
            builtin(
                id,
                SampleJob {
                    episodes,
                    seed,
                    out,
                },
            )
        }
        Command::Experiment {
            task,
            algo,
            trials,
            cycles,
            iterations,
            net_epochs,
            max_transitions,
            jobs,
            shard,
            out,
            json,
        } => {
            let id = parse_task(&task)?;
            if jobs == Some(0) {
                return Err(CliError::input("--jobs must be at least 1"));
            }
            let algorithms = algo
                .iter()
                .map(|a| {
                    Algorithm::parse(a).ok_or_else(|| {
                        CliError::input(format!(
                            "unknown algorithm '{a}' (known: lawer, lawer-tauX, lawer-auto, lawer-auto-tauX, ce-tree, ce-net, ce-lwr)"
                        ))
                    })
                })
                .collect::<Result<Vec<_>, _>>()?;
            if trials == 0 || cycles == 0 || iterations == Some(0) || net_epochs == Some(0) {
                return Err(CliError::input(
                    "--trials, --cycles, --iterations and --net-epochs must be at least 1",
                ));
            }
            if max_transitions.is_some_and(|n| n == 0 || n > HOST_CAPACITY) {
                return Err(CliError::input(format!(
                    "--max-transitions must be in 1..={HOST_CAPACITY}"
                )));
            }
            let shard = parse_shard(shard.as_deref())?;
            let settings = TrialSettings {
                cycles,
                iterations,
                net_epochs,
                max_transitions,
            };
            experiment_cmd::run(
                experiment_cmd::ExperimentArgs {
                    task: id,
                    algorithms,
                    trials,
                    settings,
                    shard,
                    jobs,
                },
                &out,
                json,
            )
        }
        Command::Report { dir, out, json } => {
            let results = crate::report::load(&dir).map_err(CliError::input)?;
            let out = out.unwrap_or_else(|| dir.join("report"));
            let files = crate::report::write(&results, &out).map_err(CliError::other)?;
            if json {
                println!(
                    "{}",
                    serde_json::json!({"trials": results.len(), "files": files})
                );
            } else {
                println!(
                    "{} trials -> {}, {}, {} and {} figures{}",
                    results.len(),
                    files.summary_csv.display(),
                    files.curves_csv.display(),
                    files.markdown.display(),
                    files.figures.len(),
                    if files.png {
                        ""
                    } else {
                        " (SVG only: no TrueType font found; set LAWER_FONT)"
                    }
                );
            }
            Ok(())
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
