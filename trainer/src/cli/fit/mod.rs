//! `lawer fit`: LAWER from a file of logged transitions (batch mode, no data collection),
//! for a built-in task (whose plant then evaluates the result) or for a custom one given by
//! its dims, action bounds and angle dims.

mod arrays;
mod custom;
mod estimate;
mod input;
mod summary;
mod thin;

pub use arrays::{fit_arrays, parse_args, Fitted};
use custom::{custom_fit, fit_custom};
use estimate::EstimateRule;
use input::Source;
use summary::{print_summary, print_valid};
use thin::{per_cell, PerCell, Thin};

use super::kernels::{self, Bandwidth};
use super::plumbing::{self, create_dir, snapshot_bytes, write_atomic, write_json, CliError};
use super::progress;
use crate::lawer;
use crate::params::LawerParams;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use crate::starts::{return_from, returns_from_starts, StartReturns};
use crate::tasks::{dispatch, TaskJob};
use crate::thinning::budget;
use crate::thinning::Thinning;
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// `lawer fit --data FILE`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// CSV or whitespace-separated transitions whose header names the columns, in any
    /// order: state (s0, s1, ..), action (a0, ..), r (or reward), next_<state column> and
    /// terminal (or done); or a numpy .npz with the arrays observations, actions, rewards,
    /// next_observations and terminals.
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
    /// Transitions kept per cell of the state kernel's grid (batch thinning, the paper's
    /// local forgetting applied to the file: docs/batch.md); 0 keeps every transition;
    /// `auto` keeps every transition while the FQI fits in --fqi-memory, otherwise the
    /// largest cap per cell that fits.
    #[arg(long, default_value = "4", value_parser = per_cell)]
    pub per_cell: PerCell,
    /// The budget of `--per-cell auto`: the FQI's estimated peak memory in MiB (its time
    /// grows with the same count: docs/batch.md).
    #[arg(long, default_value_t = (budget::DEFAULT_BYTES >> 20) as usize, value_parser = plumbing::at_least_one)]
    pub fqi_memory: usize,
    /// Side of the thinning grid's cells in scaled state units.
    #[arg(long, default_value_t = Thinning::default().cell, value_parser = plumbing::positive)]
    pub cell: f64,
    /// Seed of the thinning's choice within a crowded cell.
    #[arg(long, default_value_t = 0)]
    pub seed: u64,
    /// Choose a cell's transitions at random, without spreading them over action strata.
    #[arg(long)]
    pub no_strata: bool,
    /// Steps per episode of the offline estimate (default: the data's median episode length,
    /// episodes recovered from the order of the rows; at most 1000).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub horizon: Option<usize>,
    /// Bootstrap replicates of the offline estimate's interval (0: none).
    #[arg(long, default_value_t = crate::offline::estimate::REPLICATES)]
    pub replicates: usize,
    /// Skip the offline estimate of the fitted policy's return.
    #[arg(long)]
    pub no_estimate: bool,
    /// Which eq. 15 policy is exported: `fitted`, the FQI run's (the paper's), or `offline`,
    /// the one of lawer-safe's candidates (greediness and kernel multipliers of the same
    /// fit, down to cloning the logged actions) that returns most in the data's pessimistic
    /// model from 20 of the data's episode starts, if the offline estimate's model also rates
    /// it above the FQI run's policy: no plant, no refit (docs/batch.md). Default: `offline`
    /// for a custom system, `fitted` with --task (the paper's batch LAWER, which refits a
    /// `lawer train` run's saved data to its policy).
    #[arg(long, value_enum)]
    pub choose: Option<Choose>,
    /// Only read and validate the file; fit nothing.
    #[arg(long)]
    pub check: bool,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

impl FitArgs {
    /// `--choose`, or its default: the data's model chooses the export of a custom system,
    /// whose log may hold a behaviour better than the FQI run's greedy policy; a built-in
    /// task's fit is the paper's.
    pub fn export_rule(&self) -> Choose {
        self.choose.unwrap_or(match self.task {
            Some(_) => Choose::Fitted,
            None => Choose::Offline,
        })
    }
}

/// `lawer fit --choose`: which eq. 15 policy of the fit is exported.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum Choose {
    /// The FQI run's policy (the paper's).
    Fitted,
    /// The candidate with the highest return in the data's pessimistic model, confirmed by
    /// the offline estimate's model.
    Offline,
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
        source: Source::File {
            file,
            path: args.data.clone(),
        },
        config,
        iterations: args.iterations,
        bandwidth,
        check: args.check,
        json: args.json,
        state_columns: args.state.clone(),
        action_columns: args.action.clone(),
        estimate: EstimateRule::of(&args),
        choice: EstimateRule::for_choice(&args),
        thinning: Thin::of(&args),
    };
    let json = args.json;
    let fitted = if let Some(id) = args.task {
        create_dir(&out)?;
        dispatch(id, job).unwrap_or_else(|_| {
            Err(CliError::input(format!(
                "'{}' has no built-in plant",
                id.name()
            )))
        })?
    } else {
        let custom = custom_fit(&args, job)?;
        create_dir(&out)?;
        fit_custom(&args, custom)?
    };
    let Some(fitted) = fitted else {
        return Ok(());
    };
    let snapshot_path = out.join("policy.lawer");
    write_atomic(&snapshot_path, &fitted.snapshot)?;
    write_json(&out.join("report.json"), &fitted.report)?;
    if json {
        say!("{}", fitted.report);
    } else {
        print_summary(&fitted.report, &snapshot_path);
    }
    Ok(())
}

/// Everything `fit` needs besides the problem.
struct FitJob {
    source: Source,
    config: LawerParams,
    iterations: Option<usize>,
    bandwidth: Bandwidth,
    check: bool,
    json: bool,
    state_columns: Vec<String>,
    action_columns: Vec<String>,
    thinning: Thin,
    estimate: Option<EstimateRule>,
    /// `--choose offline`: the rule the export is chosen by.
    choice: Option<EstimateRule>,
}

/// What a built-in task's plant reports of a fitted policy and its written snapshot: the f64
/// policy's returns from the starts, and the runtime's flight of the bytes.
type Plant<'a, const S: usize, const A: usize> =
    dyn Fn(&LawerPolicy<S, A>, &[u8]) -> (StartReturns, Option<f64>) + 'a;

/// A built-in task's plant: the mean return of the fitted (f64) policy from given starts.
type PlantFrom<'a, const S: usize, const A: usize> =
    dyn Fn(&LawerPolicy<S, A>, &[[f64; S]]) -> f64 + 'a;

impl TaskJob for FitJob {
    type Output = Result<Option<Fitted>, CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        let iterations = self.iterations.unwrap_or(settings.fqi_iterations);
        let problem = Problem::of(task, settings);
        let plant = |p: &LawerPolicy<S, A>, bytes: &[u8]| {
            // The trainer's f64 policy from the fixed and the other starts, and the written
            // snapshot flown by the f32 runtime from the fixed start: what ships.
            let flown = crate::flight::fly(bytes, task, None, None).map(|e| e.total_return);
            (returns_from_starts(task, p), flown.ok())
        };
        let from = |p: &LawerPolicy<S, A>, starts: &[[f64; S]]| {
            let r: Vec<f64> = starts.iter().map(|s| return_from(task, p, *s)).collect();
            r.iter().sum::<f64>() / r.len().max(1) as f64
        };
        self.fit::<S, A, SA>(problem, iterations, Some((&plant, &from)))
    }
}

impl FitJob {
    /// Reads and validates the file (thinned as it streams where the kernel is known), sets
    /// the kernels, runs FQI by AWR and exports.
    fn fit<const S: usize, const A: usize, const SA: usize>(
        self,
        mut problem: Problem<S, A>,
        iterations: usize,
        plant: Option<(&Plant<'_, S, A>, &PlantFrom<'_, S, A>)>,
    ) -> Result<Option<Fitted>, CliError> {
        let start = Instant::now();
        // The task's or the given kernels are known before reading: set them now, so the
        // thinning can run while the file streams.
        let chosen_later = self.bandwidth == Bandwidth::Select;
        let known = if chosen_later {
            None
        } else {
            Some(self.kernels::<S, A, SA>(&mut problem, &[], iterations)?)
        };
        let thin_now = (self.thinning.cap())
            .filter(|_| !chosen_later && !self.check)
            .map(|rule| (problem.state_kernel(), rule));
        let batch = self.read::<S, A>(&problem, thin_now)?;
        let (n, wrapped, episodes) = (batch.read, batch.wrapped, batch.episodes);
        let digest = batch.digest;
        if self.check {
            print_valid(&self.source.name(), n, self.json);
            return Ok(None);
        }
        let (transitions, thinning_report, bandwidth_report) = match known {
            Some(report) => {
                let (kept, thinning) = self.keep(&problem, batch.transitions, batch.cells);
                (kept, thinning, report)
            }
            None => self.choose_kernels::<S, A, SA>(&mut problem, batch.transitions, iterations)?,
        };
        let fitted = self.fqi::<S, A, SA>(&problem, &transitions, iterations);
        let (mut policy, chosen) =
            self.export::<S, A, SA>(&problem, &transitions, &episodes, fitted);
        policy.settings = self.settings(n, &digest, iterations, &problem);
        let seconds = start.elapsed().as_secs_f64();
        let bytes = snapshot_bytes(&policy, "the fitted policy")?;
        let (returns, runtime_return) = plant.map(|(f, _)| f(&policy, &bytes)).unzip();
        let (estimate, withheld, estimate_seconds) =
            self.offline_estimate::<S, A, SA>(&problem, &transitions, &episodes, &policy);
        let plant_from_starts = plant
            .zip(estimate.as_ref())
            .map(|((_, from), _)| from(&policy, &estimate::estimate_starts(&episodes)));
        let report = json!({
            "task": problem.id.name(),
            "algorithm": "lawer-fit",
            "data": self.source.name(),
            "data_sha256": crate::signing::to_hex(&digest),
            "transitions": n,
            "thinning": thinning_report,
            "transitions_kept": transitions.len(),
            "angles_wrapped": wrapped,
            "state_dim": S,
            "action_dim": A,
            "iterations": iterations,
            "tau": self.config.tau,
            "offline_choice": chosen,
            "gamma": problem.gamma,
            "bandwidth": bandwidth_report,
            "return": returns.as_ref().map(|r| r.fixed),
            "runtime_return": runtime_return.flatten(),
            "returns_from_starts": returns,
            "fit_seconds": seconds,
            "episodes": episodes.count,
            "terminal_rows": episodes.terminated,
            "terminal_rows_kept": transitions.iter().filter(|t| t.terminal).count(),
            "offline_estimate": estimate,
            "offline_estimate_withheld": withheld,
            "offline_estimate_seconds": estimate_seconds,
            "return_from_data_starts": plant_from_starts,
            "snapshot_bytes": bytes.len(),
            "support_points": policy.support.len(),
        });
        Ok(Some(Fitted {
            snapshot: bytes,
            report,
        }))
    }

    /// LAWER on the kept transitions, with a progress bar.
    fn fqi<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &Problem<S, A>,
        transitions: &[crate::history::Transition<S, A>],
        iterations: usize,
    ) -> LawerPolicy<S, A> {
        let bar = progress::bar(iterations, "fit", "FQI iterations");
        let policy =
            lawer::fit_with::<S, A, SA>(&self.config, problem, transitions, iterations, |_| {
                bar.inc(1)
            });
        bar.finish_and_clear();
        policy
    }

    /// The snapshot's settings string: how this fit was made.
    /// The data are named by their digest's first 8 bytes, not by a file name: the same
    /// transitions from a CSV, an `.npz` or numpy arrays give the same snapshot bytes.
    fn settings<const S: usize, const A: usize>(
        &self,
        n: usize,
        digest: &[u8; 32],
        iterations: usize,
        problem: &Problem<S, A>,
    ) -> String {
        let thinning = self.thinning.setting();
        let choice = match self.choice {
            Some(_) => " choose=offline",
            None => "",
        };
        format!(
            "fit data=sha256:{} transitions={n} {thinning} task={} tau={}{choice} L={iterations} {} gamma={}",
            crate::signing::to_hex(&digest[..8]),
            problem.id.name(),
            self.config.tau,
            problem.kernels_setting(),
            problem.gamma
        )
    }
}
