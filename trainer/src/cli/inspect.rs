//! `lawer inspect`: a snapshot loaded by the runtime, summarised.

use super::plumbing::{read_snapshot, CliError};
use super::stdout::printable;
use crate::tasks::{dispatch_dims, DimsJob};
use lawer_runtime::{Policy, WorstCase};
use lawer_shared::catch::CatchLaw;
use lawer_shared::snapshot;
use lawer_shared::worst_case::DEFAULT_BUDGET;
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
    let name = args.snapshot.display().to_string();
    if snapshot::frame(&bytes).is_ok_and(|f| f.quantized) {
        return super::inspect_quantized::run(&bytes, &name, args.json);
    }
    let summary = summary(&bytes, &name)?;
    if args.json {
        say!("{summary}");
    } else {
        print_text(&summary);
    }
    Ok(())
}

/// The summary `lawer inspect --json` prints of snapshot `bytes` (`f32` or fixed point);
/// `name` names it in errors.
pub fn summary(bytes: &[u8], name: &str) -> Result<serde_json::Value, CliError> {
    if snapshot::frame(bytes).is_ok_and(|f| f.quantized) {
        return super::inspect_quantized::summary(bytes, name);
    }
    let payload = snapshot::parse(bytes).map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let (s, a) = (payload.state_dim as usize, payload.action_dim as usize);
    let task = TaskId::from_code(payload.task)
        .ok_or_else(|| CliError::input("snapshot names an unknown task"))?;
    let job = InspectJob { bytes, task };
    dispatch_dims(s, a, job).unwrap_or_else(|_| {
        Err(CliError::input(format!(
            "{name}: {s} state and {a} action dims are not supported by this build"
        )))
    })
}

struct InspectJob<'a> {
    bytes: &'a [u8],
    task: TaskId,
}

impl DimsJob for InspectJob<'_> {
    type Output = Result<serde_json::Value, CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let rt = crate::flight::load_runtime::<S, A>(self.bytes)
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
        let signer = snapshot::frame(self.bytes)
            .ok()
            .and_then(|f| f.signature)
            .map(|t| crate::signing::to_hex(t.public_key));
        let worst = rt.worst_case(DEFAULT_BUDGET);
        let catch = catch_json(rt.catch());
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
                "sampled_support_states": visits.2,
                "points_within_cutoff_mean": visits.1,
            },
            "identity": { "trainer": identity.trainer, "settings": identity.settings },
            "content_digest": digest,
            "claimed_signer": signer,
            "signature_verified": false,
            "worst_case": worst_case_json(&worst),
            "bandwidth": bandwidth,
            "angle_dims": angle_dims,
            "ridge": p.ridge,
            "alpha0": p.alpha0,
            "sigma_init": p.sigma_init.to_vec(),
            "action_low": p.action_low.to_vec(),
            "action_high": p.action_high.to_vec(),
            "catch": catch,
        });
        Ok(summary)
    }
}

/// Support states `lawer inspect` evaluates at most: the cost of a summary stays at most
/// this many evaluations, each bounded by the snapshot's worst case, whatever `M`.
pub const SAMPLED_STATES: usize = 256;

/// Mean points read and points within the cut-off per indexed evaluation, over at most
/// [`SAMPLED_STATES`] of the snapshot's own support states, evenly spaced in its order (where
/// a controller spends its time), and how many were evaluated.
fn visits_at_support<const S: usize, const A: usize>(rt: &Policy<'_, S, A>) -> (f64, f64, usize) {
    let m = rt.support_len();
    let n = m.min(SAMPLED_STATES);
    let (mut read, mut within) = (0usize, 0usize);
    for i in 0..n {
        let Some(point) = rt.support_point(i * m / n) else {
            continue;
        };
        if let Ok((_, t)) = rt.evaluate_traced(&point.state) {
            read += t.points;
            within += t.within;
        }
    }
    let d = n.max(1) as f64;
    (read as f64 / d, within as f64 / d, n)
}

/// The worst case of one evaluation as JSON (shared with the fixed-point summary).
pub(crate) fn worst_case_json(w: &WorstCase) -> serde_json::Value {
    json!({
        "cells": w.cells,
        "points": w.points,
        "near_cells": w.near_cells,
        "near_points": w.near_points,
        "nearest_cells": w.nearest_cells,
        "nearest_points": w.nearest_points,
        "exact": w.exact,
    })
}

/// The worst case as one line of text.
/// The `catch` of `lawer inspect --json` (null without one), either payload kind.
pub(crate) fn catch_json<const S: usize, const A: usize>(
    c: Option<&CatchLaw<f32, S, A>>,
) -> serde_json::Value {
    c.map_or(serde_json::Value::Null, |c| {
        json!({
            "centre": c.centre.to_vec(),
            "radius": c.radius.to_vec(),
            "gain": c.gain.iter().map(|row| row.to_vec()).collect::<Vec<_>>(),
            "offset": c.offset.to_vec(),
            "unsaturated": c.unsaturated,
        })
    })
}

/// The catch line of the text summary, if the snapshot has one.
pub(crate) fn catch_text(v: &serde_json::Value) -> Option<String> {
    let c = &v["catch"];
    if c.is_null() {
        return None;
    }
    let gate = if c["unsaturated"].as_bool() == Some(true) {
        " and the feedback is within the action bounds"
    } else {
        ""
    };
    Some(format!(
        "catch: mean = clip(offset - gain (s - centre)) where |s - centre| <= radius{gate}; centre {}, radius {}, gain {}, offset {}",
        c["centre"], c["radius"], c["gain"], c["offset"]
    ))
}

pub(crate) fn worst_case_text(v: &serde_json::Value) -> String {
    let w = &v["worst_case"];
    format!(
        "worst case of one evaluation, any finite state: at most {} cells visited and {} support points read ({} and {} within the cut-off, {} and {} in the nearest-data fallback){}",
        w["cells"],
        w["points"],
        w["near_cells"],
        w["near_points"],
        w["nearest_cells"],
        w["nearest_points"],
        if w["exact"].as_bool() == Some(true) { "" } else { "; an upper bound: the exact figures cost more than the budget to compute" }
    )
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
        "index: {} cells ({}), {} occupied, points per cell max {}, mean {:.1}; cut-off d^2 <= {}: {:.1} points read, {:.1} within, per evaluation at {} support states",
        ix["cells"],
        dims.join(" x "),
        ix["occupied_cells"],
        ix["points_per_cell_max"],
        ix["points_per_occupied_cell_mean"].as_f64().unwrap_or(0.0),
        v["cutoff"],
        ix["points_read_per_evaluation_mean"].as_f64().unwrap_or(0.0),
        ix["points_within_cutoff_mean"].as_f64().unwrap_or(0.0),
        ix["sampled_support_states"]
    );
    let (trainer, settings) = (
        v["identity"]["trainer"].as_str().unwrap_or(""),
        v["identity"]["settings"].as_str().unwrap_or(""),
    );
    let sep = if settings.is_empty() { "" } else { "; " };
    say!("{}", worst_case_text(v));
    say!(
        "identity: {}{sep}{}",
        printable(trainer),
        printable(settings)
    );
    say!(
        "content digest (SHA-256 of the content flags and the payload): {}",
        v["content_digest"].as_str().unwrap_or("")
    );
    if let Some(line) = catch_text(v) {
        say!("{line}");
    }
    match v["claimed_signer"].as_str() {
        Some(k) => say!(
            "signature trailer present, NOT verified: it names public key {k} (check it with `lawer verify --public-key`)"
        ),
        None => say!("unsigned"),
    }
}
