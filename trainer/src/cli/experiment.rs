//! `lawer experiment`: the planned trials not yet on disk, run in parallel.

use super::plant::PlantArgs;
use super::plumbing::{self, write_atomic, CliError};
use crate::experiment::{
    plan, result_path, Algorithm, Grid, TrialJob, TrialResult, TrialSettings, MAX_TRIALS,
};
use crate::tasks::dispatch;
use indicatif::{ProgressBar, ProgressStyle};
use lawer_shared::TaskId;
use serde_json::json;
use std::path::PathBuf;
use std::sync::atomic::{AtomicUsize, Ordering};
use std::sync::Mutex;

/// Runs `work` on every item with `jobs` workers that take the next item as soon as they are
/// free, each inside its own thread pool of `threads / jobs` threads (at least one): `--jobs 2`
/// runs two trials at once even when `RAYON_NUM_THREADS=1` leaves one thread in all. Results
/// come back in the order of `items`; a trial's result does not depend on its thread count.
fn run_queue<T: Sync, R: Send>(
    items: &[T],
    jobs: usize,
    threads: usize,
    work: impl Fn(&T) -> R + Sync,
) -> Result<Vec<R>, CliError> {
    let jobs = jobs.clamp(1, items.len().max(1));
    let per_job = (threads / jobs).max(1);
    let pools = (0..jobs)
        .map(|_| rayon::ThreadPoolBuilder::new().num_threads(per_job).build())
        .collect::<Result<Vec<_>, _>>()
        .map_err(|e| CliError::other(format!("cannot start the trial threads: {e}")))?;
    let next = AtomicUsize::new(0);
    let done: Mutex<Vec<Option<R>>> = Mutex::new((0..items.len()).map(|_| None).collect());
    std::thread::scope(|scope| {
        for pool in &pools {
            scope.spawn(|| loop {
                let i = next.fetch_add(1, Ordering::Relaxed);
                let Some(item) = items.get(i) else { break };
                let r = pool.install(|| work(item));
                if let Ok(mut done) = done.lock() {
                    done[i] = Some(r);
                }
            });
        }
    });
    let done = done
        .into_inner()
        .map_err(|_| CliError::other("a trial thread panicked"))?;
    done.into_iter()
        .map(|r| r.ok_or_else(|| CliError::other("a trial did not finish")))
        .collect()
}

/// `lawer experiment TASK`.
#[derive(clap::Args, Debug)]
pub struct ExperimentArgs {
    /// pendulum, pendulum-c2-0.025, acrobot, puddle-2d or puddle-3d.
    #[arg(value_parser = plumbing::task)]
    pub task: TaskId,
    /// Algorithms: lawer, lawer-tauX (LAWER with tau = X), lawer-auto[-tauX] (kernels
    /// chosen from exploring data), the same with lawer-guard (safe policy improvement,
    /// `lawer train --algo lawer-guard`), lawer-guard-lq (the guard with local LQR
    /// candidates) or lawer-guard-catch (and a switched LQR catch at the set point) for
    /// lawer, ce-tree, ce-net, ce-lwr.
    #[arg(long, value_delimiter = ',', default_value = "lawer,ce-tree,ce-net,ce-lwr",
          value_parser = algorithm)]
    pub algo: Vec<Algorithm>,
    /// Trials per algorithm (trial K uses seed K).
    #[arg(long, default_value_t = 10, value_parser = plumbing::at_least_one)]
    pub trials: usize,
    /// Data collections per trial.
    #[arg(long, default_value_t = 20, value_parser = plumbing::at_least_one)]
    pub cycles: usize,
    /// FQI iterations per collection (default: the task's L).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub iterations: Option<usize>,
    /// Rprop epochs of CE-Net (default: the paper's 600).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub net_epochs: Option<usize>,
    /// Local forgetting: transitions kept in all, for every algorithm (default: the task's,
    /// 12000; puddle-2d 5000, puddle-3d 3000).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub max_transitions: Option<usize>,
    /// Trials run at once, each on its share of the threads (default: one per thread of
    /// RAYON_NUM_THREADS or the cores; 1 gives each trial all of them, for timings).
    #[arg(long, value_parser = plumbing::at_least_one)]
    pub jobs: Option<usize>,
    /// Run only shard I of N (0 <= I < N) of the trial list, e.g. --shard
    /// $SLURM_ARRAY_TASK_ID/8 in a job array of 8.
    #[arg(long, default_value = "0/1", value_parser = plumbing::shard)]
    pub shard: (usize, usize),
    /// A noisy plant, and held-out reporting starts (recorded in the trial files).
    #[command(flatten)]
    pub plant: PlantArgs,
    /// For `lawer-safe`: also run every candidate on the plant (reporting only) and record
    /// how well the offline scores ranked them.
    #[arg(long)]
    pub diagnose: bool,
    /// Only record the grid (DIR/TASK/grids/*.json, which `lawer report` reads to list the
    /// missing trials) and print which shard runs each trial; run nothing. A job array's
    /// submitter runs this first, so a shard that never starts is still known.
    #[arg(long)]
    pub plan_only: bool,
    /// Results folder.
    #[arg(long, default_value = "out/experiments")]
    pub out: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Value parser: an algorithm name ([`Algorithm::parse`]).
fn algorithm(name: &str) -> Result<Algorithm, String> {
    Algorithm::parse(name).ok_or_else(|| {
        format!(
            "unknown algorithm '{name}' (known: lawer, lawer-guard, lawer-guard-lq, lawer-guard-catch, lawer-safe, lawer-safe-lq, each also with -auto and/or -tauX; ce-tree, ce-net, ce-lwr)"
        )
    })
}

/// The planned trials without a result file; a file run with other settings is an error.
fn pending(
    args: &ExperimentArgs,
    planned: &[(Algorithm, usize)],
    settings: &TrialSettings,
) -> Result<Vec<(Algorithm, usize, PathBuf)>, CliError> {
    let mut pending = Vec::new();
    for (algo, trial) in planned {
        let path = result_path(&args.out, args.task, algo, *trial);
        match std::fs::read_to_string(&path) {
            Ok(text) => {
                let done: TrialResult = serde_json::from_str(&text).map_err(|e| {
                    CliError::input(format!("{}: not a trial result: {e}", path.display()))
                })?;
                if done.settings != *settings {
                    return Err(CliError::input(format!(
                        "{} was run with other settings ({:?}); use another --out",
                        path.display(),
                        done.settings
                    )));
                }
            }
            Err(_) => pending.push((*algo, *trial, path)),
        }
    }
    Ok(pending)
}

/// Every trial file of the task already in the folder, of any algorithm, has `settings`
/// (`lawer report` refuses two settings in one task, so a call that would make them is
/// refused before it runs).
fn folder_agrees(args: &ExperimentArgs, settings: &TrialSettings) -> Result<(), CliError> {
    #[derive(serde::Deserialize)]
    struct Settings {
        settings: TrialSettings,
    }
    let task_dir = args.out.join(args.task.name());
    let Ok(algos) = std::fs::read_dir(&task_dir) else {
        return Ok(());
    };
    let mut files: Vec<PathBuf> = algos
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| p.is_dir() && !p.ends_with("grids"))
        .flat_map(|d| std::fs::read_dir(d).into_iter().flatten())
        .filter_map(|e| e.ok().map(|e| e.path()))
        .filter(|p| {
            let name = p.file_name().and_then(|n| n.to_str()).unwrap_or("");
            name.starts_with("trial-") && name.ends_with(".json")
        })
        .collect();
    files.sort();
    for path in files {
        let bad = |why: String| CliError::input(format!("{}: {why}", path.display()));
        let text = std::fs::read_to_string(&path).map_err(|e| bad(e.to_string()))?;
        let done: Settings =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a trial result: {e}")))?;
        if done.settings != *settings {
            return Err(bad(format!(
                "was run with other settings ({:?}); one folder holds one set of settings per task: use another --out",
                done.settings
            )));
        }
    }
    Ok(())
}

/// The settings every trial of `args` shares (what its result files record).
fn trial_settings(args: &ExperimentArgs) -> TrialSettings {
    TrialSettings {
        cycles: args.cycles,
        iterations: args.iterations,
        net_epochs: args.net_epochs,
        max_transitions: args.max_transitions,
        plant_noise: args.plant.plant_noise.filter(|n| *n > 0.0),
        start_jitter: args.plant.jitter().filter(|j| *j > 0.0),
        held_out: args.plant.held_out.filter(|n| *n > 0),
        diagnose: args.diagnose.then_some(true),
    }
}

/// Records `grid` under `out` unless the same grid is there. Every grid of a task in one
/// folder has the same settings (a trial file holds one result per algorithm and trial):
/// a grid of the task recorded with other settings, or a grid file that is not valid, is an
/// error, checked before anything runs.
fn record_grid(grid: &Grid, out: &std::path::Path) -> Result<PathBuf, CliError> {
    let path = grid.path(out);
    let mut same = false;
    let dir = path.parent().map(|d| d.to_path_buf()).unwrap_or_default();
    let mut others: Vec<PathBuf> = std::fs::read_dir(&dir)
        .map(|d| d.filter_map(|e| e.ok().map(|e| e.path())).collect())
        .unwrap_or_default();
    others.sort();
    for other in others {
        let name = other.file_name().and_then(|n| n.to_str()).unwrap_or("");
        if name.starts_with('.') || !name.ends_with(".json") {
            continue;
        }
        let bad = |why: String| CliError::input(format!("{}: {why}", other.display()));
        let text = std::fs::read_to_string(&other).map_err(|e| bad(e.to_string()))?;
        let there: Grid =
            serde_json::from_str(&text).map_err(|e| bad(format!("not a grid file: {e}")))?;
        there
            .check()
            .map_err(|e| bad(format!("not a valid grid: {e}")))?;
        if there.settings != grid.settings {
            return Err(bad(format!(
                "records a grid of {} with other settings ({:?}); use another --out",
                grid.task, there.settings
            )));
        }
        same |= other == path && there == *grid;
    }
    if same {
        return Ok(path);
    }
    let text = serde_json::to_string_pretty(grid).map_err(|e| CliError::other(e.to_string()))?;
    if let Some(dir) = path.parent() {
        std::fs::create_dir_all(dir)
            .map_err(|e| CliError::other(format!("cannot create {}: {e}", dir.display())))?;
    }
    write_atomic(&path, text.as_bytes())?;
    Ok(path)
}

/// `--plan-only`: the grid recorded, and every planned trial with its shard printed.
fn print_plan(grid: &Grid, path: &std::path::Path, json: bool) -> Result<(), CliError> {
    let planned = grid
        .planned()
        .ok_or_else(|| CliError::other("an algorithm of the grid has no name"))?;
    if json {
        let trials: Vec<_> = planned
            .iter()
            .map(|p| json!({"algorithm": p.algorithm, "trial": p.trial, "shard": p.shard}))
            .collect();
        say!(
            "{}",
            json!({"task": grid.task, "shards": grid.shards, "grid": path.display().to_string(),
                   "trials": trials})
        );
        return Ok(());
    }
    say!(
        "{}: {} trials in {} shards, grid -> {}",
        grid.task,
        planned.len(),
        grid.shards,
        path.display()
    );
    for p in &planned {
        say!(
            "  shard {}/{}: {} trial {}",
            p.shard,
            grid.shards,
            p.algorithm,
            p.trial
        );
    }
    Ok(())
}

/// What clap cannot check: the history cap's range, and no algorithm named twice (it would
/// plan the same trial twice).
fn check(args: &ExperimentArgs) -> Result<(), CliError> {
    if args
        .max_transitions
        .is_some_and(|n| n > crate::params::MAX_HISTORY_CAP)
    {
        return Err(CliError::input(format!(
            "--max-transitions must be in 1..={}",
            crate::params::MAX_HISTORY_CAP
        )));
    }
    if args.trials > MAX_TRIALS {
        return Err(CliError::input(format!(
            "--trials must be in 1..={MAX_TRIALS}"
        )));
    }
    for (i, a) in args.algo.iter().enumerate() {
        if args.algo[..i]
            .iter()
            .any(|b| b.to_string() == a.to_string())
        {
            return Err(CliError::input(format!("--algo names {a} twice")));
        }
    }
    Ok(())
}

/// Runs, `jobs` at a time, the trials of `algorithms` x `1..=trials` in `shard` that have no
/// result file yet.
pub fn run(args: ExperimentArgs) -> Result<(), CliError> {
    check(&args)?;
    let (task, shard, json) = (args.task, args.shard, args.json);
    let settings = trial_settings(&args);
    let planned = plan(&args.algo, args.trials, shard);
    let pending = pending(&args, &planned, &settings)?;
    folder_agrees(&args, &settings)?;
    let grid = Grid::new(task, &args.algo, args.trials, shard.1, settings);
    let grid_path = record_grid(&grid, &args.out)?;
    if args.plan_only {
        return print_plan(&grid, &grid_path, json);
    }
    let skipped = planned.len() - pending.len();
    let bar = if json {
        ProgressBar::hidden()
    } else {
        ProgressBar::new(pending.len() as u64)
    };
    bar.set_style(
        ProgressStyle::with_template("{prefix} [{bar:30}] {pos}/{len} trials {elapsed} {msg}")
            .unwrap_or_else(|_| ProgressStyle::default_bar()),
    );
    bar.set_prefix(task.name());
    let jobs = args.jobs.unwrap_or_else(rayon::current_num_threads).max(1);
    let run_one = |(algo, trial, path): &(Algorithm, usize, PathBuf)| {
        let job = TrialJob {
            algorithm: *algo,
            trial: *trial,
            settings,
        };
        let result = dispatch(task, job)
            .map_err(|_| CliError::input(format!("'{}' has no built-in plant", task.name())))?;
        let text = serde_json::to_string(&result).map_err(|e| CliError::other(e.to_string()))?;
        if let Some(dir) = path.parent() {
            std::fs::create_dir_all(dir)
                .map_err(|e| CliError::other(format!("cannot create {}: {e}", dir.display())))?;
        }
        write_atomic(path, text.as_bytes())?;
        bar.set_message(format!("{algo} trial {trial}: {:.2}", result.final_return));
        bar.inc(1);
        Ok::<(), CliError>(())
    };
    let results = run_queue(&pending, jobs, rayon::current_num_threads(), run_one)?;
    bar.finish_and_clear();
    results.into_iter().collect::<Result<Vec<()>, _>>()?;
    let out = &args.out;
    let summary = json!({
        "task": task.name(),
        "planned": planned.len(),
        "skipped": skipped,
        "ran": pending.len(),
        "shard": format!("{}/{}", shard.0, shard.1),
        "dir": out.display().to_string(),
    });
    if json {
        say!("{summary}");
    } else {
        say!(
            "{}: {} trials planned (shard {}/{}), {} already done, {} run -> {}",
            task.name(),
            planned.len(),
            shard.0,
            shard.1,
            skipped,
            pending.len(),
            out.display()
        );
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::{Duration, Instant};

    #[test]
    fn jobs_run_at_once_on_their_share_of_the_threads_and_results_keep_their_order() {
        // One thread in all, two jobs: the first two items must overlap (each waits until two
        // have started; run one at a time, the first would give up after 5 s).
        let started = AtomicUsize::new(0);
        let items: Vec<usize> = (0..6).collect();
        let out = run_queue(&items, 2, 1, |&i| {
            started.fetch_add(1, Ordering::SeqCst);
            let t0 = Instant::now();
            while started.load(Ordering::SeqCst) < 2 && t0.elapsed() < Duration::from_secs(5) {
                std::thread::sleep(Duration::from_millis(1));
            }
            (
                i * 10,
                started.load(Ordering::SeqCst) >= 2,
                rayon::current_num_threads(),
            )
        })
        .unwrap();
        assert_eq!(
            out.iter().map(|r| r.0).collect::<Vec<_>>(),
            [0, 10, 20, 30, 40, 50]
        );
        assert!(out.iter().all(|r| r.1), "the two jobs did not overlap");
        assert!(out.iter().all(|r| r.2 == 1));
        // Four threads, two jobs: two threads each.
        let out = run_queue(&items, 2, 4, |_| rayon::current_num_threads()).unwrap();
        assert!(out.iter().all(|&n| n == 2));
        // More jobs than items, and no items, are fine.
        assert_eq!(run_queue(&items[..1], 8, 4, |&i| i).unwrap(), [0]);
        assert!(run_queue(&items[..0], 2, 2, |&i| i).unwrap().is_empty());
    }

    #[test]
    fn a_grids_command_gives_back_its_settings() {
        use clap::Parser;
        let cases = [
            TrialSettings {
                cycles: 3,
                ..TrialSettings::default()
            },
            TrialSettings {
                cycles: 20,
                iterations: Some(50),
                net_epochs: Some(100),
                max_transitions: Some(4000),
                plant_noise: Some(0.02),
                start_jitter: None, // asked for as --start-jitter 0
                held_out: Some(20),
                diagnose: Some(true),
            },
            TrialSettings {
                cycles: 5,
                plant_noise: Some(0.02),
                start_jitter: Some(0.05),
                ..TrialSettings::default()
            },
            TrialSettings {
                cycles: 5,
                start_jitter: Some(0.1),
                ..TrialSettings::default()
            },
        ];
        for settings in cases {
            let algos = [Algorithm::parse("lawer-safe").unwrap()];
            let grid = Grid::new(TaskId::Pendulum, &algos, 4, 2, settings);
            let argv = std::iter::once("lawer".to_string())
                .chain(grid.command(1, std::path::Path::new("out/x")));
            let cli = super::super::Cli::try_parse_from(argv).unwrap();
            let super::super::Command::Experiment(args) = cli.command else {
                panic!("not an experiment")
            };
            assert_eq!(trial_settings(&args), settings);
            assert_eq!((args.shard, args.trials), ((1, 2), 4));
            assert_eq!(args.algo, algos);
        }
    }
}
