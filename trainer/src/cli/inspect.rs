//! `lawer inspect`: a snapshot loaded by the runtime, summarised.

use super::plumbing::{read_snapshot, CliError};
use crate::tasks::{dispatch_dims, DimsJob};
use lawer_runtime::Policy;
use lawer_shared::snapshot;
use lawer_shared::TaskId;
use serde_json::json;
use std::path::PathBuf;

/// `lawer inspect SNAPSHOT`.
#[derive(clap::Args, Debug)]
pub struct InspectArgs {
    /// The snapshot file.
    pub snapshot: PathBuf,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer inspect`.
pub fn run(args: InspectArgs) -> Result<(), CliError> {
    let bytes = read_snapshot(&args.snapshot)?;
    let payload = snapshot::parse(&bytes)
        .map_err(|e| CliError::input(format!("{}: {e}", args.snapshot.display())))?;
    let (s, a) = (payload.state_dim as usize, payload.action_dim as usize);
    let task = TaskId::from_code(payload.task)
        .ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
    let job = InspectJob {
        bytes,
        task,
        json: args.json,
    };
    dispatch_dims(s, a, job).unwrap_or_else(|_| {
        Err(CliError::input(format!(
            "{}: {s} state and {a} action dims are not supported by this build",
            args.snapshot.display()
        )))
    })
}

struct InspectJob {
    bytes: Vec<u8>,
    task: TaskId,
    json: bool,
}

impl DimsJob for InspectJob {
    type Output = Result<(), CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let rt = crate::flight::load_runtime::<S, A>(&self.bytes)
            .map_err(|e| CliError::input(e.to_string()))?;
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
