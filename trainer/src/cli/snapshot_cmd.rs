//! `lawer inspect`, `lawer run` and `lawer compact`: work on an existing snapshot.

use super::{load_runtime, write_atomic, CliError};
use crate::compact::compact;
use crate::policy::LawerPolicy;
use crate::tasks::{DimsJob, TaskJob};
use crate::train::evaluate;
use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::Policy;
use lawer_shared::snapshot;
use lawer_shared::{Task, TaskId};
use serde_json::json;
use std::path::PathBuf;

pub(super) struct InspectJob {
    pub(super) bytes: Vec<u8>,
    pub(super) task: TaskId,
    pub(super) json: bool,
}

impl DimsJob for InspectJob {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let rt = load_runtime::<S, A>(&self.bytes).map_err(|e| CliError::input(e.to_string()))?;
        let m = rt.support_len();
        let ram = core::mem::size_of::<Policy<S, A, 0>>()
            + m * core::mem::size_of::<lawer_shared::policy::SupportPoint<f32, S, A>>();
        let p = rt.params();
        let bandwidth: Vec<f32> = p.kernel.scale.iter().map(|c| c * c).collect();
        let angle_dims: Vec<usize> = (0..S).filter(|&k| p.kernel.angle[k]).collect();
        let summary = json!({
            "task": self.task.name(),
            "state_dim": S,
            "action_dim": A,
            "support_points": m,
            "bytes": self.bytes.len(),
            "format_version": snapshot::VERSION,
            "policy_ram_bytes": ram,
            "bandwidth": bandwidth,
            "angle_dims": angle_dims,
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
                self.task.name(),
                snapshot::VERSION,
                self.bytes.len()
            );
        }
        Ok(())
    }
}

pub(super) struct RunJob {
    pub(super) bytes: Vec<u8>,
    pub(super) path: PathBuf,
    pub(super) steps: Option<usize>,
    pub(super) json: bool,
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

pub(super) struct CompactJob {
    pub(super) bytes: Vec<u8>,
    pub(super) budget: usize,
    pub(super) out: PathBuf,
    pub(super) json: bool,
}

impl TaskJob for CompactJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        self.compact::<S, A>(Some(&|p| evaluate(task, p)))
    }
}

impl DimsJob for CompactJob {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        self.compact::<S, A>(None)
    }
}

impl CompactJob {
    fn compact<const S: usize, const A: usize>(
        self,
        plant: Option<&dyn Fn(&LawerPolicy<S, A>) -> f64>,
    ) -> Result<(), CliError> {
        let full = LawerPolicy::<S, A>::from_snapshot(&self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
        let small = compact(&full, self.budget);
        let bytes = small.to_snapshot();
        write_atomic(&self.out, &bytes)?;
        let report = json!({
            "task": full.task.name(),
            "budget": self.budget,
            "support_points": small.support.len(),
            "full_support_points": full.support.len(),
            "bytes": bytes.len(),
            "full_bytes": self.bytes.len(),
            "full_return": plant.map(|f| f(&full)),
            "return": plant.map(|f| f(&small)),
            "out": self.out.display().to_string(),
        });
        if self.json {
            println!("{report}");
        } else {
            let returns = match plant {
                Some(_) => format!(
                    "; return {:.2} -> {:.2}",
                    report["full_return"].as_f64().unwrap_or(f64::NAN),
                    report["return"].as_f64().unwrap_or(f64::NAN)
                ),
                None => String::new(),
            };
            println!(
                "{} support points -> {} ({} -> {} bytes){returns}; wrote {}",
                full.support.len(),
                small.support.len(),
                self.bytes.len(),
                bytes.len(),
                self.out.display()
            );
        }
        Ok(())
    }
}
