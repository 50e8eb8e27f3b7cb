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
    if snapshot::frame(&bytes).is_ok_and(|f| f.quantized) {
        let name = args.snapshot.display().to_string();
        return super::inspect_quantized::run(&bytes, &name, args.json);
    }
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
        let ram = Policy::<S, A>::ram_bytes();
        let p = rt.params();
        let bandwidth: Vec<f32> = p.kernel.scale.iter().map(|c| c * c).collect();
        let angle_dims: Vec<usize> = (0..S).filter(|&k| p.kernel.angle[k]).collect();
        let grid = rt.grid();
        let cells = grid.cells();
        let sizes: Vec<usize> = (0..cells).map(|c| rt.cell_len(c)).collect();
        let occupied = sizes.iter().filter(|&&n| n > 0).count();
        let max_per_cell = sizes.iter().copied().max().unwrap_or(0);
        let mean_per_cell = m as f64 / occupied.max(1) as f64;
        let visits = visits_at_support(&rt);
        let identity = rt.identity();
        let digest = crate::signing::to_hex(&rt.content_digest());
        let signer = snapshot::frame(&self.bytes)
            .ok()
            .and_then(|f| f.signature)
            .map(|t| crate::signing::to_hex(t.public_key));
        let catch = rt.catch().map(|c| {
            json!({
                "centre": c.centre.to_vec(),
                "radius": c.radius.to_vec(),
                "gain": c.gain.iter().map(|row| row.to_vec()).collect::<Vec<_>>(),
                "offset": c.offset.to_vec(),
                "unsaturated": c.unsaturated,
            })
        });
        let summary = json!({
            "task": self.task.name(),
            "state_dim": S,
            "action_dim": A,
            "support_points": m,
            "bytes": self.bytes.len(),
            "format_version": snapshot::VERSION,
            "policy_ram_bytes": ram,
            "cutoff": rt.cutoff(),
            "index": {
                "cells": cells,
                "cells_per_dim": grid.count.to_vec(),
                "occupied_cells": occupied,
                "points_per_cell_max": max_per_cell,
                "points_per_occupied_cell_mean": mean_per_cell,
                "table_bytes": 4 * (cells + 1),
                "points_read_per_evaluation_mean": visits.0,
                "points_within_cutoff_mean": visits.1,
            },
            "identity": { "trainer": identity.trainer, "settings": identity.settings },
            "content_digest": digest,
            "signed_by": signer,
            "bandwidth": bandwidth,
            "angle_dims": angle_dims,
            "ridge": p.ridge,
            "alpha0": p.alpha0,
            "sigma_init": p.sigma_init.to_vec(),
            "action_low": p.action_low.to_vec(),
            "action_high": p.action_high.to_vec(),
            "catch": catch,
        });
        if self.json {
            say!("{summary}");
        } else {
            print_text(&summary);
        }
        Ok(())
    }
}

/// Mean points read and points within the cut-off per indexed evaluation, over the snapshot's
/// own support states (where a controller spends its time).
fn visits_at_support<const S: usize, const A: usize>(rt: &Policy<'_, S, A>) -> (f64, f64) {
    let m = rt.support_len();
    let (mut read, mut within) = (0usize, 0usize);
    for j in 0..m {
        let Some(point) = rt.support_point(j) else {
            continue;
        };
        if let Ok((_, t)) = rt.evaluate_traced(&point.state) {
            read += t.points;
            within += t.within;
        }
    }
    let n = m.max(1) as f64;
    (read as f64 / n, within as f64 / n)
}

/// The summary of `lawer inspect` as text.
fn print_text(v: &serde_json::Value) {
    let ix = &v["index"];
    let dims: Vec<String> = ix["cells_per_dim"]
        .as_array()
        .map(|a| a.iter().map(|c| c.to_string()).collect())
        .unwrap_or_default();
    say!(
        "{} snapshot v{}: {} bytes, state dims {}, action dims {}, {} support points, policy RAM {} bytes (read from the snapshot in place)",
        v["task"].as_str().unwrap_or(""),
        v["format_version"],
        v["bytes"],
        v["state_dim"],
        v["action_dim"],
        v["support_points"],
        v["policy_ram_bytes"]
    );
    say!(
        "index: {} cells ({}), {} occupied, points per cell max {}, mean {:.1}; cut-off d^2 <= {}: {:.1} points read, {:.1} within, per evaluation at the support states",
        ix["cells"],
        dims.join(" x "),
        ix["occupied_cells"],
        ix["points_per_cell_max"],
        ix["points_per_occupied_cell_mean"].as_f64().unwrap_or(0.0),
        v["cutoff"],
        ix["points_read_per_evaluation_mean"].as_f64().unwrap_or(0.0),
        ix["points_within_cutoff_mean"].as_f64().unwrap_or(0.0)
    );
    let (trainer, settings) = (
        v["identity"]["trainer"].as_str().unwrap_or(""),
        v["identity"]["settings"].as_str().unwrap_or(""),
    );
    let sep = if settings.is_empty() { "" } else { "; " };
    say!("identity: {trainer}{sep}{settings}");
    say!(
        "content digest (SHA-256 of the payload): {}",
        v["content_digest"].as_str().unwrap_or("")
    );
    if !v["catch"].is_null() {
        let gate = if v["catch"]["unsaturated"].as_bool() == Some(true) {
            " and the feedback is within the action bounds"
        } else {
            ""
        };
        say!(
            "catch: mean = clip(offset - gain (s - centre)) where |s - centre| <= radius{gate}; centre {}, radius {}, gain {}, offset {}",
            v["catch"]["centre"],
            v["catch"]["radius"],
            v["catch"]["gain"],
            v["catch"]["offset"]
        );
    }
    match v["signed_by"].as_str() {
        Some(k) => say!("signed: trailer names public key {k} (check it with `lawer verify`)"),
        None => say!("unsigned"),
    }
}
