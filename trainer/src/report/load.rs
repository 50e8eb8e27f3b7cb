//! Trial files gathered from one or more results folders (machines, shards, job-array
//! tasks), checked before anything is aggregated: each trial once, one set of settings per
//! task, every file where its content says it belongs, and the recorded grids
//! ([`Grid`]) compared with what is there, so a missing trial is named with the shard that
//! runs it again.

use crate::experiment::{Grid, TrialResult, TrialSettings};
use serde::Serialize;
use std::collections::BTreeMap;
use std::path::{Path, PathBuf};

/// A planned trial with no result file in any folder.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Missing {
    /// Task name.
    pub task: String,
    /// Algorithm name.
    pub algorithm: String,
    /// Trial number.
    pub trial: usize,
    /// The shard of its grid that runs it (`--shard shard/shards`; a Slurm array's task id).
    pub shard: usize,
    /// Shards of that grid.
    pub shards: usize,
    /// The `lawer` arguments that run that shard again: into the folder that holds the
    /// shard's finished trials (which it then skips), else the first folder.
    pub command: Vec<String>,
}

impl Missing {
    /// `TASK ALGORITHM trial K (shard I/N)`.
    pub fn label(&self) -> String {
        format!(
            "{} {} trial {} (shard {}/{})",
            self.task, self.algorithm, self.trial, self.shard, self.shards
        )
    }

    /// The command that runs its shard again, as a shell line (arguments quoted where a
    /// shell would split or expand them).
    pub fn command_line(&self) -> String {
        let quote = |a: &String| {
            let plain = !a.is_empty()
                && a.chars()
                    .all(|c| c.is_ascii_alphanumeric() || "_./:=,+-@%".contains(c));
            if plain {
                a.clone()
            } else {
                format!("'{}'", a.replace('\'', r"'\''"))
            }
        };
        let args: Vec<String> = self.command.iter().map(quote).collect();
        format!("lawer {}", args.join(" "))
    }
}

/// What the folders hold.
#[derive(Clone, Debug)]
pub struct Loaded {
    /// Every trial, sorted by (task, algorithm, trial).
    pub results: Vec<TrialResult>,
    /// The distinct grids recorded in the folders.
    pub grids: Vec<Grid>,
    /// Distinct trials those grids plan.
    pub planned: usize,
    /// Planned trials of those grids without a result.
    pub missing: Vec<Missing>,
}

fn sorted_entries(d: &Path) -> Result<Vec<PathBuf>, String> {
    let mut v: Vec<PathBuf> = std::fs::read_dir(d)
        .map_err(|e| format!("cannot read {}: {e}", d.display()))?
        .filter_map(|e| e.ok().map(|e| e.path()))
        .collect();
    v.sort();
    Ok(v)
}

fn name_of(p: &Path) -> &str {
    p.file_name().and_then(|n| n.to_str()).unwrap_or("")
}

/// Reads one trial file and checks that it lies where its content says.
fn read_trial(file: &Path, task: &str, algorithm: &str) -> Result<TrialResult, String> {
    let text = std::fs::read_to_string(file)
        .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
    let r: TrialResult = serde_json::from_str(&text)
        .map_err(|e| format!("{}: not a trial result: {e}", file.display()))?;
    let expected = format!("trial-{}.json", r.trial);
    if r.task != task || r.algorithm != algorithm || name_of(file) != expected {
        return Err(format!(
            "{} holds {} {} trial {}: a trial file must stay at TASK/ALGORITHM/trial-K.json",
            file.display(),
            r.task,
            r.algorithm,
            r.trial
        ));
    }
    Ok(r)
}

/// A grid must be valid and lie where `lawer experiment` writes it ([`Grid::path`]).
fn check_grid(grid: &Grid, file: &Path, task: &str) -> Result<(), String> {
    grid.check()
        .map_err(|e| format!("{}: not a valid grid: {e}", file.display()))?;
    let expected = grid.path(Path::new(""));
    if grid.task != task || name_of(&expected) != name_of(file) {
        return Err(format!(
            "{} holds a grid of {} that belongs at TASK/{}",
            file.display(),
            grid.task,
            expected.display()
        ));
    }
    Ok(())
}

/// Reads every `TASK/ALGORITHM/trial-K.json` and `TASK/grids/*.json` under `dir`.
fn read_folder(
    dir: &Path,
    trials: &mut Vec<(TrialResult, PathBuf)>,
    grids: &mut Vec<(Grid, PathBuf)>,
) -> Result<(), String> {
    for task in sorted_entries(dir)?.into_iter().filter(|p| p.is_dir()) {
        let task_name = name_of(&task).to_string();
        for sub in sorted_entries(&task)?.into_iter().filter(|p| p.is_dir()) {
            let is_grids = name_of(&sub) == "grids";
            for file in sorted_entries(&sub)? {
                let name = name_of(&file);
                if is_grids && name.ends_with(".json") && !name.starts_with('.') {
                    let text = std::fs::read_to_string(&file)
                        .map_err(|e| format!("cannot read {}: {e}", file.display()))?;
                    let grid: Grid = serde_json::from_str(&text)
                        .map_err(|e| format!("{}: not a grid file: {e}", file.display()))?;
                    check_grid(&grid, &file, &task_name)?;
                    grids.push((grid, file));
                } else if !is_grids && name.starts_with("trial-") && name.ends_with(".json") {
                    let r = read_trial(&file, &task_name, name_of(&sub))?;
                    trials.push((r, file));
                }
            }
        }
    }
    Ok(())
}

/// Reads and checks the trial files of every folder in `dirs` (the same folder named twice
/// is read once; a folder with neither trials nor grids is an error): a trial found twice, two settings within one task, or a grid recorded
/// with other settings than its trials ran with, is an error that names the files.
pub fn load(dirs: &[PathBuf]) -> Result<Loaded, String> {
    let mut seen_dirs: Vec<PathBuf> = Vec::new();
    let (mut trials, mut grids) = (Vec::new(), Vec::new());
    for dir in dirs {
        let canonical = dir
            .canonicalize()
            .map_err(|e| format!("cannot read {}: {e}", dir.display()))?;
        if seen_dirs.contains(&canonical) {
            continue;
        }
        seen_dirs.push(canonical);
        let before = trials.len() + grids.len();
        read_folder(dir, &mut trials, &mut grids)?;
        if trials.len() + grids.len() == before {
            // A mistyped or not yet synced folder would otherwise pass unseen.
            return Err(format!(
                "no trial results or grids under {} (TASK/ALGORITHM/trial-K.json)",
                dir.display()
            ));
        }
    }
    trials.sort_by(|(a, _), (b, _)| {
        (&a.task, &a.algorithm, a.trial).cmp(&(&b.task, &b.algorithm, b.trial))
    });
    for pair in trials.windows(2) {
        let ((a, pa), (b, pb)) = (&pair[0], &pair[1]);
        if (&a.task, &a.algorithm, a.trial) == (&b.task, &b.algorithm, b.trial) {
            return Err(format!(
                "{} {} trial {} is there twice: {} and {} (keep one)",
                a.task,
                a.algorithm,
                a.trial,
                pa.display(),
                pb.display()
            ));
        }
    }
    let mut settings = task_settings(&trials)?;
    let grids = distinct_grids(grids, &mut settings)?;
    let missing = missing(&trials, &grids, dirs.first().map_or(Path::new("."), |d| d));
    let planned: std::collections::BTreeSet<_> = grids
        .iter()
        .flat_map(|g| {
            let p = g.planned().unwrap_or_default();
            p.into_iter()
                .map(|p| (g.task.clone(), p.algorithm, p.trial))
        })
        .collect();
    Ok(Loaded {
        results: trials.into_iter().map(|(r, _)| r).collect(),
        grids,
        planned: planned.len(),
        missing,
    })
}

/// The one set of settings of every task; two within a task is an error.
fn task_settings(
    trials: &[(TrialResult, PathBuf)],
) -> Result<BTreeMap<String, (TrialSettings, PathBuf)>, String> {
    let mut by_task: BTreeMap<String, (TrialSettings, PathBuf)> = BTreeMap::new();
    for (r, path) in trials {
        match by_task.get(&r.task) {
            None => {
                by_task.insert(r.task.clone(), (r.settings, path.clone()));
            }
            Some((s, first)) if *s != r.settings => {
                return Err(format!(
                    "mixed settings on {}: {} ran with {:?}, {} with {:?} (report them apart)",
                    r.task,
                    first.display(),
                    s,
                    path.display(),
                    r.settings
                ));
            }
            Some(_) => {}
        }
    }
    Ok(by_task)
}

/// The grids without repeats (every shard's folder holds a copy). A task's grids and
/// trials all have one set of settings: a grid that differs from its task's trials or
/// other grids is an error.
fn distinct_grids(
    grids: Vec<(Grid, PathBuf)>,
    settings: &mut BTreeMap<String, (TrialSettings, PathBuf)>,
) -> Result<Vec<Grid>, String> {
    let mut out: Vec<Grid> = Vec::new();
    for (grid, path) in grids {
        match settings.get(&grid.task) {
            Some((s, first)) if *s != grid.settings => {
                return Err(format!(
                    "mixed settings on {}: the grid {} asks for {:?}, {} has {:?}",
                    grid.task,
                    path.display(),
                    grid.settings,
                    first.display(),
                    s
                ));
            }
            Some(_) => {}
            None => {
                settings.insert(grid.task.clone(), (grid.settings, path.clone()));
            }
        }
        if !out.contains(&grid) {
            out.push(grid);
        }
    }
    Ok(out)
}

/// The folder a trial file lies in (`FOLDER/TASK/ALGORITHM/trial-K.json`).
fn folder_of(path: &Path) -> &Path {
    path.ancestors().nth(3).unwrap_or(Path::new("."))
}

/// Where shard `shard` of `grid` ran: the folder holding most of its finished trials (so
/// that running the shard again there skips them), else `first`.
fn shard_folder<'a>(
    trials: &'a [(TrialResult, PathBuf)],
    grid: &Grid,
    planned: &[crate::experiment::Planned],
    shard: usize,
    first: &'a Path,
) -> &'a Path {
    let mut counts: Vec<(&Path, usize)> = Vec::new();
    for p in planned.iter().filter(|p| p.shard == shard) {
        let found = trials
            .iter()
            .find(|(r, _)| r.task == grid.task && r.algorithm == p.algorithm && r.trial == p.trial);
        if let Some((_, path)) = found {
            let folder = folder_of(path);
            match counts.iter_mut().find(|(f, _)| *f == folder) {
                Some(c) => c.1 += 1,
                None => counts.push((folder, 1)),
            }
        }
    }
    // The most trials; on a tie the first found.
    counts
        .iter()
        .rev()
        .max_by_key(|(_, n)| *n)
        .map_or(first, |(f, _)| *f)
}

/// The planned trials of `grids` that no folder holds, each with the shard that runs it.
fn missing(trials: &[(TrialResult, PathBuf)], grids: &[Grid], first: &Path) -> Vec<Missing> {
    let have = |task: &str, algo: &str, trial: usize| {
        trials
            .iter()
            .any(|(r, _)| r.task == task && r.algorithm == algo && r.trial == trial)
    };
    let mut out: Vec<Missing> = Vec::new();
    for grid in grids {
        let planned = grid.planned().unwrap_or_default();
        for p in planned.iter().cloned() {
            let already = out
                .iter()
                .any(|m| m.task == grid.task && m.algorithm == p.algorithm && m.trial == p.trial);
            if already || have(&grid.task, &p.algorithm, p.trial) {
                continue;
            }
            out.push(Missing {
                task: grid.task.clone(),
                algorithm: p.algorithm,
                trial: p.trial,
                shard: p.shard,
                shards: grid.shards,
                command: grid.command(
                    p.shard,
                    shard_folder(trials, grid, &planned, p.shard, first),
                ),
            });
        }
    }
    out.sort_by(|a, b| (&a.task, &a.algorithm, a.trial).cmp(&(&b.task, &b.algorithm, b.trial)));
    out
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::experiment::Algorithm;
    use lawer_shared::TaskId;

    /// A fresh folder for one test.
    fn folder(name: &str) -> PathBuf {
        let d = std::env::temp_dir().join(format!("lawer-load-{}-{name}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    fn put(dir: &Path, r: &TrialResult, file: &str) {
        let d = dir.join(&r.task).join(&r.algorithm);
        std::fs::create_dir_all(&d).unwrap();
        std::fs::write(d.join(file), serde_json::to_string(r).unwrap()).unwrap();
    }

    fn put_trial(dir: &Path, algorithm: &str, trial: usize) {
        let r = super::super::tests::trial(algorithm, trial, None);
        put(dir, &r, &format!("trial-{trial}.json"));
    }

    fn grid(trials: usize, shards: usize) -> Grid {
        let algos = [
            Algorithm::parse("lawer-auto").unwrap(),
            Algorithm::parse("ce-tree").unwrap(),
        ];
        Grid::new(TaskId::Puddle2d, &algos, trials, shards, Default::default())
    }

    fn put_grid(dir: &Path, g: &Grid) {
        let path = g.path(dir);
        std::fs::create_dir_all(path.parent().unwrap()).unwrap();
        std::fs::write(path, serde_json::to_string(g).unwrap()).unwrap();
    }

    #[test]
    fn shards_from_two_machines_merge_and_the_missing_trial_names_its_shard() {
        let (a, b) = (folder("merge-a"), folder("merge-b"));
        let g = grid(2, 4); // plan: lawer-auto 1, 2, ce-tree 1, 2 -> shards 0, 1, 2, 3
        put_grid(&a, &g);
        put_grid(&b, &g);
        put_trial(&a, "lawer-auto", 1);
        put_trial(&a, "ce-tree", 1);
        put_trial(&b, "lawer-auto", 2);
        let loaded = load(&[a.clone(), b.clone()]).unwrap();
        assert_eq!(loaded.results.len(), 3);
        assert_eq!((loaded.grids.len(), loaded.planned), (1, 4));
        assert_eq!(loaded.missing.len(), 1);
        let m = &loaded.missing[0];
        assert_eq!(
            (m.algorithm.as_str(), m.trial, m.shard, m.shards),
            ("ce-tree", 2, 3, 4)
        );
        assert!(m
            .command
            .join(" ")
            .ends_with(&format!("--shard 3/4 --out {}", a.display())));
        // The shard run again: nothing missing. The same folder named twice is read once.
        put_trial(&b, "ce-tree", 2);
        let loaded = load(&[a.clone(), b.clone(), a.clone()]).unwrap();
        assert!(loaded.missing.is_empty());
        assert_eq!(loaded.results.len(), 4);
        // A trial in both folders is refused, with both paths.
        put_trial(&a, "ce-tree", 2);
        let e = load(&[a.clone(), b.clone()]).unwrap_err();
        assert!(e.contains("ce-tree trial 2 is there twice"), "{e}");
        assert!(e.contains(&a.display().to_string()) && e.contains(&b.display().to_string()));
        for d in [a, b] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn mixed_settings_misplaced_files_and_foreign_grids_are_refused() {
        let a = folder("mixed");
        put_trial(&a, "lawer-auto", 1);
        let mut other = super::super::tests::trial("ce-tree", 1, None);
        other.settings.cycles = 7;
        put(&a, &other, "trial-1.json");
        let e = load(std::slice::from_ref(&a)).unwrap_err();
        assert!(e.starts_with("mixed settings on puddle-2d"), "{e}");
        other.settings.cycles = 0;
        put(&a, &other, "trial-1.json");
        assert!(load(std::slice::from_ref(&a)).is_ok());
        // A grid that asks for other settings than its trials ran with.
        let mut g = grid(1, 1);
        g.settings.cycles = 9;
        put_grid(&a, &g);
        let e = load(std::slice::from_ref(&a)).unwrap_err();
        assert!(
            e.contains("the grid") && e.contains("mixed settings"),
            "{e}"
        );
        let _ = std::fs::remove_dir_all(a.join("puddle-2d/grids"));
        // A file renamed away from its trial.
        put(&a, &other, "trial-2.json");
        let e = load(std::slice::from_ref(&a)).unwrap_err();
        assert!(
            e.contains("must stay at TASK/ALGORITHM/trial-K.json"),
            "{e}"
        );
        let _ = std::fs::remove_file(a.join("puddle-2d/ce-tree/trial-2.json"));
        // A grid naming an algorithm this build does not know.
        let mut g = grid(1, 1);
        g.algorithms = vec!["dqn".into()];
        put_grid(&a, &g);
        let e = load(std::slice::from_ref(&a)).unwrap_err();
        assert!(e.contains("does not know"), "{e}");
        let _ = std::fs::remove_dir_all(a);
    }

    #[test]
    fn a_shard_split_over_folders_is_run_again_where_its_trials_are() {
        let (a, b) = (folder("split-a"), folder("split-b"));
        let g = grid(2, 2); // shards: lawer-auto 1 -> 0, 2 -> 1, ce-tree 1 -> 0, 2 -> 1
        put_grid(&a, &g);
        put_grid(&b, &g);
        put_trial(&a, "lawer-auto", 1);
        put_trial(&a, "ce-tree", 1);
        put_trial(&b, "lawer-auto", 2); // shard 1 ran in b; its ce-tree 2 is missing
        let loaded = load(&[a.clone(), b.clone()]).unwrap();
        let m = &loaded.missing[0];
        assert_eq!((m.algorithm.as_str(), m.shard), ("ce-tree", 1));
        assert!(m
            .command
            .ends_with(&["--out".into(), b.display().to_string()]));
        // A shard none of whose trials exist goes to the first folder.
        let _ = std::fs::remove_file(b.join("puddle-2d/lawer-auto/trial-2.json"));
        let loaded = load(&[a.clone(), b.clone()]).unwrap();
        assert!(loaded
            .missing
            .iter()
            .all(|m| m.command.last() == Some(&a.display().to_string())));
        // A folder with nothing in it (mistyped, not synced) is refused.
        let empty = folder("split-empty");
        let e = load(&[a.clone(), empty.clone()]).unwrap_err();
        assert!(e.contains("no trial results or grids under"), "{e}");
        for d in [a, b, empty] {
            let _ = std::fs::remove_dir_all(d);
        }
    }

    #[test]
    fn grids_must_lie_where_they_belong_and_agree_on_settings() {
        let a = folder("grids");
        let g = grid(2, 2);
        // A grid of puddle-2d under another task's folder, and one under another name.
        let wrong = a.join("pendulum/grids");
        std::fs::create_dir_all(&wrong).unwrap();
        let text = serde_json::to_string(&g).unwrap();
        std::fs::write(
            wrong.join(g.path(Path::new("")).file_name().unwrap()),
            &text,
        )
        .unwrap();
        let e = load(std::slice::from_ref(&a)).unwrap_err();
        assert!(e.contains("belongs at TASK/puddle-2d/grids/"), "{e}");
        let _ = std::fs::remove_dir_all(a.join("pendulum"));
        let renamed = a.join("puddle-2d/grids/lawer.trials-9.shards-7.json");
        std::fs::create_dir_all(renamed.parent().unwrap()).unwrap();
        std::fs::write(&renamed, &text).unwrap();
        assert!(load(std::slice::from_ref(&a))
            .unwrap_err()
            .contains("belongs at"));
        std::fs::remove_file(&renamed).unwrap();
        // Two grids of one task with other settings, no trial yet: refused.
        put_grid(&a, &g);
        let mut other = grid(3, 1);
        other.settings.cycles = 3;
        put_grid(&a, &other);
        let e = load(std::slice::from_ref(&a)).unwrap_err();
        assert!(e.starts_with("mixed settings on puddle-2d"), "{e}");
        let _ = std::fs::remove_dir_all(a);
    }

    #[test]
    fn rerun_commands_quote_what_a_shell_would_split() {
        let m = Missing {
            task: "pendulum".into(),
            algorithm: "lawer".into(),
            trial: 1,
            shard: 0,
            shards: 1,
            command: vec![
                "experiment".into(),
                "--out".into(),
                "my results/it's".into(),
            ],
        };
        assert_eq!(
            m.command_line(),
            r"lawer experiment --out 'my results/it'\''s'"
        );
    }
}
