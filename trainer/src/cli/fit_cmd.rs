//! `lawer fit`: LAWER from a file of logged transitions (batch mode, no data collection),
//! for a built-in task (whose plant then evaluates the result) or for a custom one given by
//! its dims, action bounds and angle dims.

use super::{write_atomic, CliError};
use crate::bandwidth;
use crate::data::Dataset;
use crate::lawer::LawerConfig;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use crate::tasks::{DimsJob, TaskJob};
use crate::train::{evaluate, fit_policy};
use crate::transitions_file;
use lawer_shared::{Task, TaskId};
use serde_json::{json, Value};
use std::path::PathBuf;
use std::time::Instant;

/// Where the kernel `D` comes from.
#[derive(Clone, Debug, PartialEq)]
pub(super) enum Bandwidth {
    /// The built-in task's own (the paper's).
    Task,
    /// Given on the command line: `S` state then `A` action diagonal entries.
    Given(Vec<f64>),
    /// Chosen from the data ([`crate::bandwidth::select`]).
    Select,
}

impl Bandwidth {
    /// Puts the kernels into `problem` (`select` chooses them, called only for
    /// [`Bandwidth::Select`]) and returns the report's `bandwidth` object: where they came
    /// from, the diagonals, and for a selection its error, time and candidates.
    pub(super) fn apply<const S: usize, const A: usize>(
        &self,
        problem: &mut Problem<S, A>,
        select: impl FnOnce() -> bandwidth::Selection<S, A>,
    ) -> Result<Value, CliError> {
        let mut report = match self {
            Bandwidth::Task => json!({"source": "task"}),
            Bandwidth::Given(d) => {
                if d.len() != S + A {
                    return Err(CliError::input(format!(
                        "--bandwidth needs {} values ({S} state, {A} action), got {}",
                        S + A,
                        d.len()
                    )));
                }
                problem.state_bandwidth = std::array::from_fn(|k| d[k]);
                problem.action_bandwidth = std::array::from_fn(|k| d[S + k]);
                json!({"source": "given"})
            }
            Bandwidth::Select => {
                let t0 = Instant::now();
                let sel = select();
                problem.state_bandwidth = sel.state;
                problem.action_bandwidth = sel.action;
                json!({
                    "source": "selected",
                    "loo_error": sel.loo_error,
                    "seconds": t0.elapsed().as_secs_f64(),
                    "candidates": sel.tried,
                })
            }
        };
        report["state"] = json!(problem.state_bandwidth.to_vec());
        report["action"] = json!(problem.action_bandwidth.to_vec());
        Ok(report)
    }
}

/// Everything `fit` needs besides the problem.
pub(super) struct FitJob {
    pub(super) file: std::fs::File,
    pub(super) path: PathBuf,
    pub(super) config: LawerConfig,
    pub(super) iterations: Option<usize>,
    pub(super) bandwidth: Bandwidth,
    pub(super) out: PathBuf,
    pub(super) check: bool,
    pub(super) json: bool,
}

/// A custom problem as given on the command line; dims are checked by the dispatch.
pub(super) struct CustomFit {
    pub(super) job: FitJob,
    pub(super) angle_dims: Vec<usize>,
    pub(super) action_low: Vec<f64>,
    pub(super) action_high: Vec<f64>,
    pub(super) gamma: f64,
}

/// FQI iterations of a custom fit when `--iterations` is not given (about the horizon of
/// `gamma = 0.99`; the paper's tasks use 100-150).
pub(super) const CUSTOM_ITERATIONS: usize = 100;

impl TaskJob for FitJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        let iterations = self.iterations.unwrap_or(task.fqi_iterations());
        self.fit::<S, A, SA>(Problem::of(task), iterations, Some(&|p| evaluate(task, p)))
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
        let reader = std::io::BufReader::new(self.file);
        let transitions =
            transitions_file::read::<S, A>(reader, &problem.action_low, &problem.action_high)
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
        let (angle_mask, gamma) = (problem.angle_mask, problem.gamma);
        let bandwidth_report = self.bandwidth.apply(&mut problem, || {
            bandwidth::select::<S, A, SA>(
                &self.config,
                &transitions,
                angle_mask,
                gamma,
                iterations,
                bandwidth::ROUNDS,
            )
        })?;
        let data = Dataset::from_transitions(transitions);
        let policy = fit_policy::<S, A, SA>(&problem, &data, &self.config, iterations);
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
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::other(e.to_string()))?;
        write_atomic(&self.out.join("report.json"), text.as_bytes())?;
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

/// `lawer sample`: exploring batch data of a built-in task.
pub(super) struct SampleJob {
    pub(super) episodes: usize,
    pub(super) seed: u64,
    pub(super) out: PathBuf,
}

impl TaskJob for SampleJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        let data = crate::data::explore(task, self.seed, self.episodes);
        let mut buf = Vec::new();
        transitions_file::write(&mut buf, &data).map_err(|e| CliError::other(e.to_string()))?;
        write_atomic(&self.out, &buf)?;
        println!(
            "{}: {} transitions from {} exploring episodes -> {}",
            task.id().name(),
            data.len(),
            self.episodes,
            self.out.display()
        );
        Ok(())
    }
}
