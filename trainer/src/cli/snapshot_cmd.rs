//! `lawer inspect`, `lawer run` and `lawer compact`: work on an existing snapshot.

use super::{load_runtime, write_atomic, CliError};
use crate::compact::compact;
use crate::policy::LawerPolicy;
use crate::tasks::TaskJob;
use crate::train::evaluate;
use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::Policy;
use lawer_shared::snapshot;
use lawer_shared::Task;
use serde_json::json;
use std::path::PathBuf;

pub(super) struct InspectJob {
    pub(super) bytes: Vec<u8>,
    pub(super) json: bool,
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
