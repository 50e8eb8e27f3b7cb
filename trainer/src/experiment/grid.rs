//! The grid an `experiment` call was asked to cover (algorithms x trials, split into shards),
//! recorded beside its trial files, so that `lawer report` can say which trials are missing
//! and which shard (job-array task) runs each of them again.
//!
//! Every shard of one call writes the same file, `DIR/TASK/grids/NAME.json`, before it runs
//! anything (or `lawer experiment --plan-only` writes it alone, before a job array is
//! submitted), so a shard that never started is still known to be missing.

use super::{plan, Algorithm, TrialSettings};
use lawer_shared::TaskId;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The most trials per algorithm a grid plans (trial K uses seed K; a plan is held whole).
pub const MAX_TRIALS: usize = 100_000;

/// One `lawer experiment` call's grid.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Grid {
    /// Task name.
    pub task: String,
    /// Algorithm names in the call's order (the order fixes which shard runs a trial).
    pub algorithms: Vec<String>,
    /// Trials per algorithm (trial K uses seed K).
    pub trials: usize,
    /// Shards the trials are split into (`--shard I/N`'s `N`).
    pub shards: usize,
    /// The settings every trial of the grid runs with.
    pub settings: TrialSettings,
}

/// One planned trial of a grid.
#[derive(Clone, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub struct Planned {
    /// Algorithm name.
    pub algorithm: String,
    /// Trial number.
    pub trial: usize,
    /// The shard that runs it (`--shard shard/N`).
    pub shard: usize,
}

impl Grid {
    /// The grid of `algorithms` x `1..=trials` on `task` in `shards` shards.
    pub fn new(
        task: TaskId,
        algorithms: &[Algorithm],
        trials: usize,
        shards: usize,
        settings: TrialSettings,
    ) -> Grid {
        Grid {
            task: task.name().to_string(),
            algorithms: algorithms.iter().map(|a| a.to_string()).collect(),
            trials,
            shards: shards.max(1),
            settings,
        }
    }

    /// Where the grid is recorded under the results folder `dir`: named after its
    /// algorithms, trials and shards (calls that differ only in settings share the name,
    /// and that is refused as mixed settings).
    pub fn path(&self, dir: &Path) -> PathBuf {
        dir.join(&self.task).join("grids").join(format!(
            "{}.trials-{}.shards-{}.json",
            self.algorithms.join("+"),
            self.trials,
            self.shards
        ))
    }

    /// Why this grid cannot be one that `lawer experiment` recorded (a file edited by hand or
    /// from another version): an unknown task or algorithm, an algorithm named twice, no
    /// trials or no shards.
    pub fn check(&self) -> Result<(), String> {
        if TaskId::from_name(&self.task).is_none() {
            return Err(format!("unknown task '{}'", self.task));
        }
        if self.trials == 0 || self.shards == 0 || self.algorithms.is_empty() {
            return Err("a grid needs at least one algorithm, trial and shard".into());
        }
        if self.trials > MAX_TRIALS {
            return Err(format!("more than {MAX_TRIALS} trials per algorithm"));
        }
        let mut names = Vec::new();
        for a in &self.algorithms {
            let algo = Algorithm::parse(a)
                .ok_or_else(|| format!("an algorithm this lawer does not know ('{a}')"))?;
            let name = algo.to_string();
            if names.contains(&name) {
                return Err(format!("the algorithm {name} twice"));
            }
            names.push(name);
        }
        Ok(())
    }

    /// Every planned trial with its shard, in plan order ([`plan`]); `None` if the grid
    /// fails [`Grid::check`].
    pub fn planned(&self) -> Option<Vec<Planned>> {
        self.check().ok()?;
        let algos = self
            .algorithms
            .iter()
            .map(|a| Algorithm::parse(a))
            .collect::<Option<Vec<_>>>()?;
        let all = plan(&algos, self.trials, (0, 1));
        Some(
            all.into_iter()
                .enumerate()
                .map(|(i, (a, trial))| Planned {
                    algorithm: a.to_string(),
                    trial,
                    shard: i % self.shards,
                })
                .collect(),
        )
    }

    /// The `lawer experiment` arguments (after `lawer`) that run shard `shard` of this grid
    /// into `out`: the same trials, settings and result files.
    pub fn command(&self, shard: usize, out: &Path) -> Vec<String> {
        let mut args = vec![
            "experiment".to_string(),
            self.task.clone(),
            "--algo".into(),
            self.algorithms.join(","),
            "--trials".into(),
            self.trials.to_string(),
        ];
        args.extend(self.settings.to_args());
        // A folder named like a flag (`-x`) is written `./-x`, so the command parses.
        let mut out = out.display().to_string();
        if out.starts_with('-') {
            out.insert_str(0, "./");
        }
        args.extend([
            "--shard".into(),
            format!("{shard}/{}", self.shards),
            "--out".into(),
            out,
        ]);
        args
    }
}

impl TrialSettings {
    /// The `lawer experiment` flags that give these settings.
    pub fn to_args(&self) -> Vec<String> {
        let mut args = vec!["--cycles".to_string(), self.cycles.to_string()];
        let mut flag = |name: &str, value: Option<String>| {
            if let Some(v) = value {
                args.extend([format!("--{name}"), v]);
            }
        };
        flag("iterations", self.iterations.map(|v| v.to_string()));
        flag("net-epochs", self.net_epochs.map(|v| v.to_string()));
        flag(
            "max-transitions",
            self.max_transitions.map(|v| v.to_string()),
        );
        flag("plant-noise", self.plant_noise.map(|v| v.to_string()));
        // With plant noise the jitter defaults to 0.05: an absent jitter is an explicit 0.
        let jitter = match (self.plant_noise, self.start_jitter) {
            (_, Some(j)) => Some(j.to_string()),
            (Some(_), None) => Some("0".into()),
            (None, None) => None,
        };
        flag("start-jitter", jitter);
        flag("held-out", self.held_out.map(|v| v.to_string()));
        if self.diagnose == Some(true) {
            args.push("--diagnose".into());
        }
        args
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn planned_trials_carry_the_shard_that_runs_them() {
        let algos = [
            Algorithm::parse("lawer").unwrap(),
            Algorithm::parse("lawer-safe").unwrap(),
        ];
        let settings = TrialSettings {
            cycles: 2,
            ..TrialSettings::default()
        };
        let grid = Grid::new(TaskId::Pendulum, &algos, 3, 4, settings);
        let planned = grid.planned().unwrap();
        assert_eq!(planned.len(), 6);
        for shard in 0..4 {
            let ours: Vec<_> = planned
                .iter()
                .filter(|p| p.shard == shard)
                .map(|p| (p.algorithm.clone(), p.trial))
                .collect();
            let theirs: Vec<_> = plan(&algos, 3, (shard, 4))
                .into_iter()
                .map(|(a, t)| (a.to_string(), t))
                .collect();
            assert_eq!(ours, theirs, "shard {shard}");
        }
        assert!(grid
            .command(0, Path::new("-x"))
            .ends_with(&["--out".into(), "./-x".into()]));
        let path = grid.path(Path::new("out"));
        assert_eq!(
            path,
            Path::new("out/pendulum/grids/lawer+lawer-safe.trials-3.shards-4.json")
        );
        assert_eq!(grid.check(), Ok(()));
        let bad = [
            Grid {
                algorithms: vec!["dqn".into()],
                ..grid.clone()
            },
            Grid {
                algorithms: vec!["lawer".into(), "lawer-tau4".into()],
                ..grid.clone()
            },
            Grid {
                shards: 0,
                ..grid.clone()
            },
            Grid {
                trials: 0,
                ..grid.clone()
            },
            Grid {
                trials: MAX_TRIALS + 1,
                ..grid.clone()
            },
            Grid {
                task: "cartpole".into(),
                ..grid.clone()
            },
        ];
        for g in bad {
            assert!(g.check().is_err() && g.planned().is_none(), "{g:?}");
        }
    }
}
