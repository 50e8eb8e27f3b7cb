//! The `lawer` command line (design.md, command-line contract).

use crate::compact::compact;
use crate::data::Forgetting;
use crate::lawer::LawerConfig;
use crate::policy::LawerPolicy;
use crate::tasks::{dispatch, TaskJob};
use crate::train::{evaluate, train, Export, TrainConfig};
use clap::{Parser, Subcommand};
use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::Policy;
use lawer_shared::snapshot;
use lawer_shared::{Task, TaskId};
use serde_json::json;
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

struct TrainJob {
    config: TrainConfig,
    budget: Option<usize>,
    out: PathBuf,
    json: bool,
}

impl TaskJob for TrainJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        let bar = indicatif::ProgressBar::new(self.config.cycles as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {prefix} [{bar:30}] {pos}/{len} collections {msg} ({elapsed})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(task.id().name());
        let outcome = train::<T, S, A, SA>(task, &self.config, |c| {
            bar.set_message(format!(
                "return {:.1}, {} transitions",
                c.return_, c.transitions
            ));
            bar.inc(1);
        });
        bar.finish_and_clear();
        let exported = match self.budget {
            Some(m) => compact(&outcome.policy, m),
            None => outcome.policy.clone(),
        };
        let final_return = evaluate(task, &exported);
        let bytes = exported.to_snapshot();
        let policy_path = self.out.join("policy.lawer");
        write_atomic(&policy_path, &bytes)?;
        // The main job: the exported snapshot, loaded and flown by the f32 runtime.
        let rt = load_runtime::<S, A>(&bytes)
            .map_err(|e| CliError::other(format!("exported snapshot does not load: {e}")))?;
        let ep = run_episode(
            &*rt,
            task,
            task.fixed_start(),
            task.episode_steps(),
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .map_err(|e| CliError::other(format!("runtime evaluation failed: {e}")))?;
        let last_return = outcome.cycles.last().map(|c| c.return_).unwrap_or(f64::NAN);
        let report = json!({
            "task": task.id().name(),
            "algorithm": "lawer",
            "seed": self.config.seed,
            "tau": self.config.lawer.tau,
            "cycles": outcome.cycles,
            "final_return": final_return,
            "exported_cycle": outcome.exported_cycle,
            "export": match self.config.export { Export::Best => "best", Export::Last => "last" },
            "exported_full_return": outcome.exported_return,
            "last_cycle_return": last_return,
            "budget": self.budget,
            "runtime_return": ep.total_return,
            "train_seconds": outcome.seconds,
            "snapshot_bytes": bytes.len(),
            "support_points": exported.support.len(),
        });
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::other(e.to_string()))?;
        write_atomic(&self.out.join("report.json"), text.as_bytes())?;
        if self.json {
            println!(
                "{}",
                serde_json::to_string(&report).map_err(|e| CliError::other(e.to_string()))?
            );
        } else {
            for c in &outcome.cycles {
                println!(
                    "collection {:>3}: return {:>9.2}  transitions {:>6}  {:>6.1} s",
                    c.cycle, c.return_, c.transitions, c.seconds
                );
            }
            println!(
                "{}: exported the policy of collection {} ({}): return {:.2} (trainer, f64), {:.2} (runtime, f32); {} support points, {} bytes -> {}",
                task.id().name(),
                outcome.exported_cycle,
                match self.config.export { Export::Best => "best", Export::Last => "last" },
                final_return,
                ep.total_return,
                exported.support.len(),
                bytes.len(),
                policy_path.display()
            );
        }
        Ok(())
    }
}

struct InspectJob {
    bytes: Vec<u8>,
    json: bool,
}

impl TaskJob for InspectJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        let rt = load_runtime::<S, A>(&self.bytes).map_err(|e| CliError::input(e.to_string()))?;
        let m = rt.support_len();
        let ram = core::mem::size_of::<Policy<S, A, 0>>()
            + m * core::mem::size_of::<lawer_shared::policy::SupportPoint<f32, S, A>>();
        let p = rt.params();
        let summary = json!({
            "task": task.id().name(),
            "state_dim": S,
            "action_dim": A,
            "support_points": m,
            "bytes": self.bytes.len(),
            "format_version": snapshot::VERSION,
            "policy_ram_bytes": ram,
            "ridge": p.ridge,
            "alpha0": p.alpha0,
            "sigma_init": p.sigma_init.to_vec(),
            "action_low": p.action_low.to_vec(),
            "action_high": p.action_high.to_vec(),
        });
        if self.json {
            println!("{summary}");
        } else {
            println!(
                "{} snapshot v{}: {} bytes, state dims {S}, action dims {A}, {m} support points, policy RAM {ram} bytes",
                task.id().name(),
                snapshot::VERSION,
                self.bytes.len()
            );
        }
        Ok(())
    }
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
    ) -> Self::Output {
        let rt = load_runtime::<S, A>(&self.bytes)
            .map_err(|e| CliError::input(format!("{}: {e}", self.path.display())))?;
        let steps = self.steps.unwrap_or(task.episode_steps());
        let ep = run_episode(
            &*rt,
            task,
            task.fixed_start(),
            steps,
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .map_err(|e| CliError::other(format!("runtime evaluation failed: {e}")))?;
        let out = json!({
            "task": task.id().name(),
            "steps": ep.steps,
            "return": ep.total_return,
            "low_support_steps": ep.low_support_steps,
            "final_state": ep.final_state.to_vec(),
        });
        if self.json {
            println!("{out}");
        } else {
            println!(
                "{}: return {:.3} over {} steps, {} steps below support {}, final state {:?}",
                task.id().name(),
                ep.total_return,
                ep.steps,
                ep.low_support_steps,
                DEFAULT_SUPPORT_THRESHOLD,
                ep.final_state
            );
        }
        Ok(())
    }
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
    ) -> Self::Output {
        let full = LawerPolicy::<S, A>::from_snapshot(&self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
        let small = compact(&full, self.budget);
        let bytes = small.to_snapshot();
        write_atomic(&self.out, &bytes)?;
        let report = json!({
            "task": task.id().name(),
            "budget": self.budget,
            "support_points": small.support.len(),
            "full_support_points": full.support.len(),
            "bytes": bytes.len(),
            "full_bytes": self.bytes.len(),
            "full_return": evaluate(task, &full),
            "return": evaluate(task, &small),
            "out": self.out.display().to_string(),
        });
        if self.json {
            println!("{report}");
        } else {
            println!(
                "{} support points -> {} ({} -> {} bytes); return {:.2} -> {:.2}; wrote {}",
                full.support.len(),
                small.support.len(),
                self.bytes.len(),
                bytes.len(),
                report["full_return"].as_f64().unwrap_or(f64::NAN),
                report["return"].as_f64().unwrap_or(f64::NAN),
                self.out.display()
            );
        }
        Ok(())
    }
}
