//! `lawer train`: train, export (optionally compacted), fly the snapshot with the runtime,
//! write the report.

use super::fit_cmd::Bandwidth;
use super::{load_runtime, write_atomic, CliError};
use crate::bandwidth::select_for_task;
use crate::compact::compact;
use crate::problem::Problem;
use crate::tasks::TaskJob;
use crate::train::{evaluate, train_on, Export, TrainConfig};
use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_shared::Task;
use serde_json::json;
use std::path::PathBuf;

pub(super) struct TrainJob {
    pub(super) config: TrainConfig,
    pub(super) bandwidth: Bandwidth,
    pub(super) budget: Option<usize>,
    pub(super) save_data: Option<PathBuf>,
    pub(super) out: PathBuf,
    pub(super) json: bool,
}

impl TaskJob for TrainJob {
    type Output = Result<(), CliError>;
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output {
        let mut problem = Problem::of(task);
        let bandwidth_report = self.bandwidth.apply(&mut problem, || {
            let spinner = indicatif::ProgressBar::new_spinner();
            spinner.set_message(format!(
                "{}: choosing the kernels on exploring data",
                task.id().name()
            ));
            spinner.enable_steady_tick(std::time::Duration::from_millis(200));
            let sel = select_for_task::<T, S, A, SA>(
                task,
                &self.config.lawer,
                self.config.seed,
                &self.config.forgetting,
            );
            spinner.finish_and_clear();
            sel
        })?;
        let bar = indicatif::ProgressBar::new(self.config.cycles as u64);
        bar.set_style(
            indicatif::ProgressStyle::with_template(
                "{spinner} {prefix} [{bar:30}] {pos}/{len} collections {msg} ({elapsed})",
            )
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        bar.set_prefix(task.id().name());
        let outcome = train_on::<T, S, A, SA>(task, &problem, &self.config, |c| {
            bar.set_message(format!(
                "return {:.1}, {} transitions",
                c.return_, c.transitions
            ));
            bar.inc(1);
        });
        bar.finish_and_clear();
        let exported = match self.budget {
            Some(m) => compact(&outcome.policy, m),
            None => outcome.policy.clone(),
        };
        let final_return = evaluate(task, &exported);
        let bytes = exported.to_snapshot();
        if let Some(path) = &self.save_data {
            let data: Vec<_> = outcome.exported_data.transitions().copied().collect();
            let mut buf = Vec::new();
            crate::transitions_file::write(&mut buf, &data)
                .map_err(|e| CliError::other(e.to_string()))?;
            write_atomic(path, &buf)?;
        }
        let policy_path = self.out.join("policy.lawer");
        write_atomic(&policy_path, &bytes)?;
        // The main job: the exported snapshot, loaded and flown by the f32 runtime.
        let rt = load_runtime::<S, A>(&bytes)
            .map_err(|e| CliError::other(format!("exported snapshot does not load: {e}")))?;
        let ep = run_episode(
            &*rt,
            task,
            task.fixed_start(),
            task.episode_steps(),
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .map_err(|e| CliError::other(format!("runtime evaluation failed: {e}")))?;
        let last_return = outcome.cycles.last().map(|c| c.return_).unwrap_or(f64::NAN);
        let report = json!({
            "task": task.id().name(),
            "algorithm": "lawer",
            "seed": self.config.seed,
            "tau": self.config.lawer.tau,
            "bandwidth": bandwidth_report,
            "cycles": outcome.cycles,
            "final_return": final_return,
            "exported_cycle": outcome.exported_cycle,
            "export": match self.config.export { Export::Best => "best", Export::Last => "last" },
            "exported_full_return": outcome.exported_return,
            "last_cycle_return": last_return,
            "budget": self.budget,
            "runtime_return": ep.total_return,
            "train_seconds": outcome.seconds,
            "snapshot_bytes": bytes.len(),
            "support_points": exported.support.len(),
        });
        let text =
            serde_json::to_string_pretty(&report).map_err(|e| CliError::other(e.to_string()))?;
        write_atomic(&self.out.join("report.json"), text.as_bytes())?;
        if self.json {
            println!(
                "{}",
                serde_json::to_string(&report).map_err(|e| CliError::other(e.to_string()))?
            );
        } else {
            for c in &outcome.cycles {
                println!(
                    "collection {:>3}: return {:>9.2}  transitions {:>6}  {:>6.1} s",
                    c.cycle, c.return_, c.transitions, c.seconds
                );
            }
            println!(
                "{}: exported the policy of collection {} ({}): return {:.2} (trainer, f64), {:.2} (runtime, f32); {} support points, {} bytes -> {}",
                task.id().name(),
                outcome.exported_cycle,
                match self.config.export { Export::Best => "best", Export::Last => "last" },
                final_return,
                ep.total_return,
                exported.support.len(),
                bytes.len(),
                policy_path.display()
            );
        }
        Ok(())
    }
}
