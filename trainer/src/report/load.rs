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
    /// The `lawer` arguments that run that shard again into the first folder.
    pub command: Vec<String>,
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
/// is read once; folders with neither trials nor grids are an error): a trial found twice, two settings within one task, or a grid recorded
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
        read_folder(dir, &mut trials, &mut grids)?;
    }
    if trials.is_empty() && grids.is_empty() {
        let names: Vec<_> = dirs.iter().map(|d| d.display().to_string()).collect();
        return Err(format!("no trial results under {}", names.join(", ")));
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
    let settings = task_settings(&trials)?;
    let grids = distinct_grids(grids, &settings)?;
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

/// The grids without repeats (every shard's folder holds a copy); a grid whose settings
/// differ from its task's trials, or two grids of one name that differ, are errors.
fn distinct_grids(
    grids: Vec<(Grid, PathBuf)>,
    settings: &BTreeMap<String, (TrialSettings, PathBuf)>,
) -> Result<Vec<Grid>, String> {
    let mut out: Vec<(Grid, PathBuf)> = Vec::new();
    for (grid, path) in grids {
        if let Some((s, trial)) = settings.get(&grid.task) {
            if *s != grid.settings {
                return Err(format!(
                    "mixed settings on {}: the grid {} asks for {:?}, {} ran with {:?}",
                    grid.task,
                    path.display(),
                    grid.settings,
                    trial.display(),
                    s
                ));
            }
        }
        if grid.planned().is_none() {
            return Err(format!(
                "{}: the grid names an algorithm this lawer does not know ({})",
                path.display(),
                grid.algorithms.join(", ")
            ));
        }
        if out.iter().any(|(g, _)| *g == grid) {
            continue;
        }
        if let Some((_, other)) = out.iter().find(|(g, p)| {
            g.task == grid.task && name_of(p) == name_of(&path) && g.settings != grid.settings
        }) {
            return Err(format!(
                "mixed settings: {} and {} record the same grid with other settings",
                other.display(),
                path.display()
            ));
        }
        out.push((grid, path));
    }
    Ok(out.into_iter().map(|(g, _)| g).collect())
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
        for p in grid.planned().unwrap_or_default() {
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
                command: grid.command(p.shard, first),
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
}
