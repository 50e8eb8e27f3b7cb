//! `lawer fit`: LAWER from a file of logged transitions (batch mode, no data collection),
//! for a built-in task (whose plant then evaluates the result) or for a custom one given by
//! its dims, action bounds and angle dims.

use super::kernels::{self, Bandwidth};
use super::plumbing::{self, builtin, create_dir, write_atomic, write_json, CliError};
use super::progress;
use crate::bandwidth;
use crate::lawer;
use crate::params::LawerParams;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use crate::tasks::{dispatch_dims, DimsJob, TaskJob};
use crate::tasks::{MAX_CUSTOM_ACTION_DIMS, MAX_CUSTOM_STATE_DIMS};
use crate::train::evaluate;
use crate::transitions_file::{self, Columns};
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};
use serde_json::{json, Value};
use std::path::PathBuf;
use std::time::Instant;

/// `lawer fit --data FILE`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// CSV or whitespace-separated transitions whose header names the columns, in any
    /// order: state (s0, s1, ..), action (a0, ..), r (or reward), next_<state column> and
    /// terminal (or done).
    #[arg(long)]
    pub data: PathBuf,
    /// The state columns' names in the header, in state order (default s0,s1,..); the
    /// next-state columns are next_NAME.
    #[arg(long, value_delimiter = ',')]
    pub state: Vec<String>,
    /// The action columns' names in the header, in action order (default a0,a1,..).
    #[arg(long, value_delimiter = ',')]
    pub action: Vec<String>,
    /// A built-in task whose dims, bounds, kernels, gamma and L apply, and whose plant
    /// evaluates the result.
    #[arg(long, value_parser = plumbing::task,
          conflicts_with_all = ["state_dims", "action_bounds", "angle_dims", "gamma"])]
    pub task: Option<TaskId>,
    /// Your system's state dims (1-6).
    #[arg(long, requires = "action_bounds")]
    pub state_dims: Option<usize>,
    /// Your system's action bounds, one LOW:HIGH per action dim (1-3), comma-separated,
    /// e.g. -2:2,0:1.
    #[arg(long, requires = "state_dims", allow_hyphen_values = true, value_delimiter = ',',
          value_parser = plumbing::action_bound)]
    pub action_bounds: Vec<(f64, f64)>,
    /// 0-based indices of the state dims that are angles (wrapped), e.g. 0,2.
    #[arg(long, value_delimiter = ',')]
    pub angle_dims: Vec<usize>,
    /// Kernel diagonals: S state values then A action values (comma-separated), `auto` to
    /// choose them from the data by leave-one-out error, or `paper` (a built-in task's).
    /// Default: the task's own with --task, `auto` otherwise.
    #[arg(long, value_parser = kernels::parse)]
    pub bandwidth: Option<Bandwidth>,
    /// Discount factor of a custom task (a built-in task fixes its own), in (0, 1).
    #[arg(long)]
    pub gamma: Option<f64>,
    /// FQI iterations (default: the task's L; 100 for a custom task).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub iterations: Option<usize>,
    /// Greediness tau of the soft-max policy.
    #[arg(long, default_value_t = LawerParams::default().tau, value_parser = plumbing::positive)]
    pub tau: f64,
    /// Output folder (default: out/fit-TASK, out/fit-custom).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Only read and validate the file; fit nothing.
    #[arg(long)]
    pub check: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer fit`.
pub fn run(args: FitArgs) -> Result<(), CliError> {
    let config = LawerParams {
        tau: args.tau,
        ..LawerParams::default()
    };
    config.check()?;
    let file = std::fs::File::open(&args.data)
        .map_err(|e| CliError::input(format!("cannot read {}: {e}", args.data.display())))?;
    let name = args.task.map_or("custom", TaskId::name);
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| PathBuf::from(format!("out/fit-{name}")));
    let bandwidth = match (&args.bandwidth, args.task) {
        (None, Some(_)) => Bandwidth::Task,
        (None, None) => Bandwidth::Select,
        (Some(Bandwidth::Task), None) => {
            return Err(CliError::input(
                "--bandwidth paper needs --task: a custom task has no paper kernels",
            ))
        }
        (Some(b), _) => b.clone(),
    };
    let job = FitJob {
        file,
        path: args.data.clone(),
        config,
        iterations: args.iterations,
        bandwidth,
        out: out.clone(),
        check: args.check,
        json: args.json,
        state_columns: args.state.clone(),
        action_columns: args.action.clone(),
    };
    if let Some(id) = args.task {
        create_dir(&out)?;
        return builtin(id, job);
    }
    let custom = custom_fit(&args, job)?;
    create_dir(&out)?;
    let (s, a) = (args.state_dims.unwrap_or(0), args.action_bounds.len());
    dispatch_dims(s, a, custom).unwrap_or_else(|_| Err(CliError::input("unsupported dims")))
}

/// The custom problem of the command line, checked.
fn custom_fit(args: &FitArgs, job: FitJob) -> Result<CustomFit, CliError> {
    let Some(s) = args.state_dims else {
        return Err(CliError::input(
            "give --task TASK, or --state-dims N and --action-bounds LOW:HIGH,.. for your own system",
        ));
    };
    let a = args.action_bounds.len();
    if !(1..=MAX_CUSTOM_STATE_DIMS).contains(&s) || !(1..=MAX_CUSTOM_ACTION_DIMS).contains(&a) {
        return Err(CliError::input(format!(
            "{s} state and {a} action dims are not supported: state dims 1-{MAX_CUSTOM_STATE_DIMS}, action dims 1-{MAX_CUSTOM_ACTION_DIMS}"
        )));
    }
    let gamma = args.gamma.unwrap_or(0.99);
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(CliError::input(format!(
            "--gamma must be in (0, 1), got {gamma}"
        )));
    }
    Ok(CustomFit {
        job,
        angle_dims: plumbing::angle_dims(&args.angle_dims, s)?,
        action_low: args.action_bounds.iter().map(|b| b.0).collect(),
        action_high: args.action_bounds.iter().map(|b| b.1).collect(),
        gamma,
    })
}

/// Everything `fit` needs besides the problem.
struct FitJob {
    file: std::fs::File,
    path: PathBuf,
    config: LawerParams,
    iterations: Option<usize>,
    bandwidth: Bandwidth,
    out: PathBuf,
    check: bool,
    json: bool,
    state_columns: Vec<String>,
    action_columns: Vec<String>,
}

impl FitJob {
    /// Sets the kernels of `problem` as `--bandwidth` says (choosing them on `data` for
    /// `auto`); returns the bandwidth report.
    fn kernels<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &mut Problem<S, A>,
        data: &[crate::history::Transition<S, A>],
        iterations: usize,
    ) -> Result<Value, CliError> {
        let (angle_mask, gamma) = (problem.angle_mask, problem.gamma);
        self.bandwidth.apply(problem, || {
            let spinner = progress::spinner(format!(
                "{} transitions: choosing the kernels by leave-one-out error",
                data.len()
            ));
            let selected = bandwidth::select::<S, A, SA>(
                &self.config,
                data,
                angle_mask,
                gamma,
                iterations,
                bandwidth::ROUNDS,
            );
            spinner.finish_and_clear();
            selected
        })
    }

    /// The column names for `S` x `A` dims: the given ones, or the standard `s0.., a0..`.
    fn columns<const S: usize, const A: usize>(&self) -> Result<Columns, CliError> {
        let standard = Columns::standard(S, A);
        let pick = |given: &[String], n: usize, default: Vec<String>, flag: &str| match given.len()
        {
            0 => Ok(default),
            k if k == n => Ok(given.to_vec()),
            k => Err(CliError::input(format!(
                "--{flag} names {k} columns, the problem has {n}"
            ))),
        };
        Ok(Columns {
            state: pick(&self.state_columns, S, standard.state, "state")?,
            action: pick(&self.action_columns, A, standard.action, "action")?,
        })
    }
}

/// A custom problem as given on the command line; dims are checked by the dispatch.
struct CustomFit {
    job: FitJob,
    angle_dims: Vec<usize>,
    action_low: Vec<f64>,
    action_high: Vec<f64>,
    gamma: f64,
}

/// FQI iterations of a custom fit when `--iterations` is not given (about the horizon of
/// `gamma = 0.99`; the paper's tasks use 100-150).
const CUSTOM_ITERATIONS: usize = 100;

impl TaskJob for FitJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        let iterations = self.iterations.unwrap_or(settings.fqi_iterations);
        let problem = Problem::of(task, settings);
        self.fit::<S, A, SA>(problem, iterations, Some(&|p| evaluate(task, p)))
    }
}

impl DimsJob for CustomFit {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let mut angle_mask = [false; S];
        for &k in &self.angle_dims {
            // Indices were checked against the state dims before dispatch.
            if let Some(m) = angle_mask.get_mut(k) {
                *m = true;
            }
        }
        let problem = Problem {
            id: TaskId::Custom,
            angle_mask,
            // Replaced by the given or selected bandwidth before use.
            state_bandwidth: [1.0; S],
            action_bandwidth: [1.0; A],
            action_low: std::array::from_fn(|k| self.action_low[k]),
            action_high: std::array::from_fn(|k| self.action_high[k]),
            gamma: self.gamma,
        };
        let iterations = self.job.iterations.unwrap_or(CUSTOM_ITERATIONS);
        self.job.fit::<S, A, SA>(problem, iterations, None)
    }
}

impl FitJob {
    /// Reads and validates the file, sets the kernels, runs FQI by AWR and exports.
    fn fit<const S: usize, const A: usize, const SA: usize>(
        self,
        mut problem: Problem<S, A>,
        iterations: usize,
        plant: Option<&dyn Fn(&LawerPolicy<S, A>) -> f64>,
    ) -> Result<(), CliError> {
        let start = Instant::now();
        let columns = self.columns::<S, A>()?;
        let reading = progress::spinner(format!("reading {}", self.path.display()));
        let reader = std::io::BufReader::new(&self.file);
        let transitions = transitions_file::read_columns::<S, A>(
            reader,
            &columns,
            &problem.action_low,
            &problem.action_high,
        )
        .map_err(|e| CliError::input(format!("{}: {e}", self.path.display())));
        reading.finish_and_clear();
        let transitions = transitions?;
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
        let bandwidth_report = self.kernels::<S, A, SA>(&mut problem, &transitions, iterations)?;
        let bar = progress::bar(iterations, "fit", "FQI iterations");
        let mut policy =
            lawer::fit_with::<S, A, SA>(&self.config, &problem, &transitions, iterations, |_| {
                bar.inc(1)
            });
        bar.finish_and_clear();
        policy.settings = format!(
            "fit data={} transitions={n} task={} tau={} L={iterations} {} gamma={}",
            self.path
                .file_name()
                .map(|f| f.to_string_lossy())
                .unwrap_or_default(),
            problem.id.name(),
            self.config.tau,
            problem.kernels_setting(),
            problem.gamma
        );
        let seconds = start.elapsed().as_secs_f64();
        let bytes = policy.to_snapshot();
        let snapshot_path = self.out.join("policy.lawer");
        write_atomic(&snapshot_path, &bytes)?;
        let return_ = plant.map(|f| f(&policy));
        let report = json!({
            "task": problem.id.name(),
            "algorithm": "lawer-fit",
            "data": self.path.display().to_string(),
            "transitions": n,
            "state_dim": S,
            "action_dim": A,
            "iterations": iterations,
            "tau": self.config.tau,
            "gamma": problem.gamma,
            "bandwidth": bandwidth_report,
            "return": return_,
            "fit_seconds": seconds,
            "snapshot_bytes": bytes.len(),
            "support_points": policy.support.len(),
        });
        write_json(&self.out.join("report.json"), &report)?;
        if self.json {
            println!("{report}");
        } else {
            print_summary(&report, &snapshot_path);
        }
        Ok(())
    }
}

fn print_summary(report: &Value, snapshot: &std::path::Path) {
    let bw = &report["bandwidth"];
    println!(
        "{}: fitted {} transitions in {} FQI iterations ({:.1} s); D = {} {}, D_A = {}",
        report["task"].as_str().unwrap_or("?"),
        report["transitions"],
        report["iterations"],
        report["fit_seconds"].as_f64().unwrap_or(f64::NAN),
        bw["state"],
        bw["source"].as_str().unwrap_or("?"),
        bw["action"],
    );
    match report["return"].as_f64() {
        Some(r) => println!("  exploration-free return {r:.2} on the task's plant"),
        None => println!("  custom task: no built-in plant to evaluate on"),
    }
    println!(
        "  {} bytes, {} support points -> {}",
        report["snapshot_bytes"],
        report["support_points"],
        snapshot.display()
    );
}
