//! `lawer train`: train LAWER on a task, export the snapshot (optionally compacted), fly it
//! with the runtime, write the report.

use super::kernels::{self, Bandwidth};
use super::plant::PlantArgs;
use super::plumbing::{
    self, builtin, create_dir, snapshot_bytes, write_atomic, write_json, CliError,
};
use crate::bandwidth::select_for_task;
use crate::compact::compact;
use crate::flight::fly;
use crate::params::{Export, Forgetting, LawerParams, TrainParams, Variant, MAX_HISTORY_CAP};
use crate::plant::{Plant, Use};
use crate::problem::Problem;
use crate::tasks::TaskJob;
use crate::train::CycleReport;
use crate::train::{train_on, TrainOutcome};
use lawer_shared::settings::{TaskSettings, DEFAULT_MAX_TRANSITIONS};
use lawer_shared::{Task, TaskId};
use serde_json::{json, Value};
use std::path::{Path, PathBuf};

/// `lawer train TASK`.
#[derive(clap::Args, Debug)]
pub struct TrainArgs {
    /// pendulum, pendulum-c2-0.025, acrobot, puddle-2d or puddle-3d.
    #[arg(value_parser = plumbing::task)]
    pub task: TaskId,
    /// Seed of every random stream.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Data collections.
    #[arg(long, default_value_t = 20, value_parser = plumbing::at_least_one)]
    pub cycles: usize,
    /// The learner: `lawer` (the paper's, default); `lawer-safe` (a new policy replaces the
    /// held one only when offline scores on the history say, with confidence, that it does
    /// better: the paper's plant steps; recommended for a physical plant), `lawer-safe-lq`
    /// and `lawer-safe-catch` (the same with local LQR candidates, and with a catch fitted
    /// to the history near the set point); the simulator-only `lawer-guard` (candidates
    /// judged by episodes on the plant over the fixed set of starts), `lawer-guard-lq` (the
    /// guard with candidates whose actions near a goal are local LQR controllers' from
    /// models fitted to the data) or `lawer-guard-catch` (`lawer-guard-lq` whose candidates
    /// also come with a switched LQR catch at the task's set point, fitted to probes there).
    /// `lawer experiment --algo` takes the same names.
    #[arg(long, default_value = "lawer", value_parser = variant)]
    pub algo: Variant,
    /// Greediness tau of the soft-max policy.
    #[arg(long, default_value_t = LawerParams::default().tau, value_parser = plumbing::positive)]
    pub tau: f64,
    /// FQI iterations per collection (default: the task's L).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub iterations: Option<usize>,
    /// Local forgetting: transitions kept per half-kernel-width state cell.
    #[arg(long, default_value_t = Forgetting::default().per_cell, value_parser = plumbing::at_least_one)]
    pub per_cell: usize,
    /// Local forgetting: transitions kept in all (default: the task's, 12000; puddle-2d 5000,
    /// puddle-3d 3000).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub max_transitions: Option<usize>,
    /// Ridge of the V regression (eq. 14), relative to the local weight mass.
    #[arg(long, default_value_t = LawerParams::default().ridge_v, value_parser = plumbing::positive)]
    pub ridge_v: f64,
    /// Ridge of the Q smoother (eq. 13), relative to the local weight mass.
    #[arg(long, default_value_t = LawerParams::default().ridge_q, value_parser = plumbing::positive)]
    pub ridge_q: f64,
    /// Ridge of the policy mean (eq. 15), relative to the local weight mass.
    #[arg(long, default_value_t = LawerParams::default().ridge_policy, value_parser = plumbing::positive)]
    pub ridge_policy: f64,
    /// Which collection's policy to export: the best evaluated one from the task's start
    /// (default of `lawer`), the best mean over the fixed set of starts (`robust`), or the
    /// last (default of `lawer-guard`: the policy it holds, judged on every start).
    #[arg(long, value_enum)]
    pub export: Option<ExportArg>,
    /// Kernels: `paper` (the task's D and D_A, default), `auto` (chosen by leave-one-out
    /// error on exploring data of the task before training, see `lawer fit`) or the
    /// diagonals `D1,..,DA1,..` (state then action).
    #[arg(long, default_value = "paper", value_parser = kernels::parse)]
    pub bandwidth: Bandwidth,
    /// Export at most this many support points (see `lawer compact`).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub budget: Option<usize>,
    /// Also write the transitions the exported policy was fitted on (CSV, for `lawer fit`).
    #[arg(long)]
    pub save_data: Option<PathBuf>,
    /// A noisy plant, and held-out reporting starts.
    #[command(flatten)]
    pub plant: PlantArgs,
    /// For `lawer-safe`: also run every candidate on the plant (reporting only, counted as
    /// report steps) and report how well the offline scores ranked them.
    #[arg(long)]
    pub diagnose: bool,
    /// Output folder (default: out/TASK-seedN).
    #[arg(long)]
    pub out: Option<PathBuf>,
    /// Print one JSON object (the report) on stdout.
    #[arg(long)]
    pub json: bool,
}

/// `--export` values.
#[derive(clap::ValueEnum, Clone, Copy, Debug, PartialEq, Eq)]
pub enum ExportArg {
    /// The policy with the best exploration-free return over the collections.
    Best,
    /// The policy after the last collection.
    Last,
    /// The policy with the best mean return over the task's start and the fixed others.
    Robust,
}

/// Parses a `--algo` name.
fn variant(name: &str) -> Result<Variant, String> {
    Variant::parse(name).ok_or_else(|| {
        let names: Vec<_> = Variant::ALL.iter().map(|v| v.name()).collect();
        format!(
            "unknown algorithm {name:?}; expected one of {}",
            names.join(", ")
        )
    })
}

/// Runs `lawer train`.
pub fn run(args: TrainArgs) -> Result<(), CliError> {
    let id = args.task;
    if args.max_transitions.is_some_and(|n| n > MAX_HISTORY_CAP) {
        return Err(CliError::input(format!(
            "--max-transitions must be in 1..={MAX_HISTORY_CAP}"
        )));
    }
    // The history cap is the task's unless given; it is set once the task's settings are at
    // hand (TrainJob::run).
    let cap = args.max_transitions.unwrap_or(DEFAULT_MAX_TRANSITIONS);
    let mut config = TrainParams::new(args.seed, args.cycles, cap);
    config.lawer = LawerParams {
        tau: args.tau,
        ridge_v: args.ridge_v,
        ridge_q: args.ridge_q,
        ridge_policy: args.ridge_policy,
        ..LawerParams::default()
    };
    config.forgetting.per_cell = args.per_cell;
    config.iterations = args.iterations;
    config.variant = args.algo;
    config.noise = args.plant.noise(args.seed);
    config.held_out = args.plant.held_out.unwrap_or(0);
    config.diagnose = args.diagnose;
    config.export = match args.export {
        None => args.algo.default_export(),
        Some(ExportArg::Best) => Export::Best,
        Some(ExportArg::Last) => Export::Last,
        Some(ExportArg::Robust) => Export::Robust,
    };
    config.check()?;
    let out = args
        .out
        .unwrap_or_else(|| PathBuf::from(format!("out/{}-seed{}", id.name(), args.seed)));
    create_dir(&out)?;
    let job = TrainJob {
        config,
        max_transitions: args.max_transitions,
        bandwidth: args.bandwidth,
        budget: args.budget,
        save_data: args.save_data,
        out,
        json: args.json,
    };
    builtin(id, job)
}

struct TrainJob {
    config: TrainParams,
    max_transitions: Option<usize>,
    bandwidth: Bandwidth,
    budget: Option<usize>,
    save_data: Option<PathBuf>,
    out: PathBuf,
    json: bool,
}

impl TrainJob {
    /// The settings the snapshot's identity records (task, seed, collections, tau, L,
    /// kernels, forgetting, export; a variant's name and, for the guard, the exported
    /// policy's eq. 15 multipliers: refitting the saved data gives the FQI run, they give
    /// the held policy from it).
    fn identity<const S: usize, const A: usize>(
        &self,
        task: TaskId,
        task_l: usize,
        problem: &Problem<S, A>,
        outcome: &TrainOutcome<S, A>,
    ) -> String {
        let c = &self.config;
        // The paper's LAWER keeps the identity it always had (same snapshot bytes).
        let mut algo = match c.variant {
            Variant::Paper => String::new(),
            v => format!(" algo={}", v.name()),
        };
        let held = outcome.exported_cycle.checked_sub(1);
        let held = held.and_then(|i| outcome.cycles.get(i));
        if let Some((kappa, beta)) = held.and_then(|c| c.kappa.zip(c.beta)) {
            algo.push_str(&format!(" kappa={kappa} beta={beta}"));
        }
        if let Some(local) = held.and_then(|c| c.local) {
            algo.push_str(&format!(" local={local}"));
        }
        format!(
            "task={} seed={} cycles={} tau={} L={} {} per_cell={} max_transitions={} export={:?}{algo}",
            task.name(),
            c.seed,
            c.cycles,
            c.lawer.tau,
            c.iterations.unwrap_or(task_l),
            problem.kernels_setting(),
            c.forgetting.per_cell,
            c.forgetting.max_total,
            c.export
        )
    }

    /// Sets `problem`'s kernels as `--bandwidth` says; `auto` chooses them on exploring
    /// episodes of `plant` (counted as probes). What was chosen, for the report.
    fn choose_kernels<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        &self,
        plant: &Plant<'_, T>,
        settings: &TaskSettings<S, A>,
        problem: &mut Problem<S, A>,
    ) -> Result<Value, CliError> {
        self.bandwidth.apply(problem, || {
            let spinner = super::progress::spinner(format!(
                "{}: choosing the kernels on exploring data",
                plant.task().id().name()
            ));
            let sel = select_for_task::<_, S, A, SA>(
                &plant.view(Use::Probe),
                settings,
                &self.config.lawer,
                self.config.seed,
                &self.config.forgetting,
            );
            spinner.finish_and_clear();
            sel
        })
    }

    /// `--save-data`: the transitions the exported policy was fitted on.
    fn save_data<const S: usize, const A: usize>(
        &self,
        outcome: &TrainOutcome<S, A>,
    ) -> Result<(), CliError> {
        if let Some(path) = &self.save_data {
            let data: Vec<_> = outcome.exported_data.transitions().copied().collect();
            let mut buf = Vec::new();
            crate::transitions_file::write(&mut buf, &data)
                .map_err(|e| CliError::other(e.to_string()))?;
            write_atomic(path, &buf)?;
        }
        Ok(())
    }
}

impl TaskJob for TrainJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        mut self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        self.config.forgetting.max_total = self.max_transitions.unwrap_or(settings.max_transitions);
        let mut problem = Problem::of(task, settings);
        // The kernel choice's exploring episodes are plant steps that enter no history.
        let choice = Plant::new(task, self.config.noise);
        let bandwidth_report =
            self.choose_kernels::<T, S, A, SA>(&choice, settings, &mut problem)?;
        let bar = super::progress::bar(self.config.cycles, task.id().name(), "collections");
        let outcome = train_on::<T, S, A, SA>(task, settings, &problem, &self.config, |c| {
            bar.set_message(format!(
                "return {:.1}, {} transitions",
                c.return_, c.transitions
            ));
            bar.inc(1);
        });
        bar.finish_and_clear();
        let mut trained = outcome.policy.clone();
        trained.settings = self.identity(task.id(), settings.fqi_iterations, &problem, &outcome);
        let exported = match self.budget {
            Some(m) => compact(&trained, m),
            None => trained,
        };
        let from_starts = crate::starts::returns_from_starts(task, &exported);
        let bytes = snapshot_bytes(&exported, "the trained policy")?;
        self.save_data(&outcome)?;
        let policy_path = self.out.join("policy.lawer");
        write_atomic(&policy_path, &bytes)?;
        // The main job: the exported snapshot, loaded and flown by the f32 runtime.
        let ep = fly(&bytes, task, None, None).map_err(|e| CliError::other(e.to_string()))?;
        let report = json!({
            "task": task.id().name(),
            "algorithm": self.config.variant.name(),
            "seed": self.config.seed,
            "tau": self.config.lawer.tau,
            "bandwidth": bandwidth_report,
            "cycles": outcome.cycles,
            "final_return": from_starts.fixed,
            "returns_from_starts": from_starts,
            "exported_cycle": outcome.exported_cycle,
            "export": self.config.export.name(),
            "exported_full_return": outcome.exported_return,
            "last_cycle_return": outcome.cycles.last().map_or(f64::NAN, |c| c.return_),
            "budget": self.budget,
            "runtime_return": ep.total_return,
            "train_seconds": outcome.seconds,
            "plant_steps": outcome.plant.plus(&choice.steps()),
            "plant_noise": self.config.noise,
            "snapshot_bytes": bytes.len(),
            "support_points": exported.support.len(),
        });
        write_json(&self.out.join("report.json"), &report)?;
        if self.json {
            say!(
                "{}",
                serde_json::to_string(&report).map_err(|e| CliError::other(e.to_string()))?
            );
        } else {
            print_summary(&report, &outcome.cycles, &policy_path);
        }
        Ok(())
    }
}

/// The learning curve and what was exported, for a person.
fn print_summary(report: &Value, cycles: &[CycleReport], policy_path: &Path) {
    for c in cycles {
        let held = match c.accepted {
            Some(false) => "  (new policy rejected, the held one stays)",
            _ => "",
        };
        let mut local = match (c.relabelled, c.local) {
            (Some(n), Some(true)) => format!("  {n} local LQR actions, held policy uses them"),
            (Some(n), _) => format!("  {n} local LQR actions"),
            _ => String::new(),
        };
        if c.caught == Some(true) {
            local.push_str(", held policy has the catch");
        }
        if let Some(h) = c.held_out {
            local.push_str(&format!("  held-out {h:.2}"));
        }
        say!(
            "collection {:>3}: return {:>9.2}  transitions {:>6}  {:>6.1} s{held}{local}",
            c.cycle,
            c.return_,
            c.transitions,
            c.seconds
        );
    }
    let num = |k: &str| report[k].as_f64().unwrap_or(f64::NAN);
    say!(
        "{}: exported the policy of collection {} ({}): return {:.2} (trainer, f64), {:.2} (runtime, f32); {} support points, {} bytes -> {}",
        report["task"].as_str().unwrap_or("?"),
        report["exported_cycle"],
        report["export"].as_str().unwrap_or("?"),
        num("final_return"),
        num("runtime_return"),
        report["support_points"],
        report["snapshot_bytes"],
        policy_path.display()
    );
    let steps = &report["plant_steps"];
    say!(
        "plant steps: {} data, {} evaluation, {} probes, {} reporting; {} resets",
        steps["data"],
        steps["evaluation"],
        steps["probes"],
        steps["report"],
        steps["resets"]
    );
}
