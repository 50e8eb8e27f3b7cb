//! `lawer inspect` of a fixed-point snapshot (`lawer compact --quantize`): its scales, index
//! and the RAM the runtime's `QuantizedPolicy` needs.

use super::plumbing::CliError;
use super::stdout::printable;
use crate::tasks::{dispatch_dims, DimsJob};
use lawer_runtime::{QuantizedPolicy, SnapshotError, WorstCase};
use lawer_shared::quant;
use lawer_shared::snapshot;
use lawer_shared::worst_case::DEFAULT_BUDGET;
use serde_json::json;

/// Summarises the fixed-point snapshot `bytes` (already framed as quantized).
pub fn run(bytes: &[u8], name: &str, as_json: bool) -> Result<(), CliError> {
    let summary = summary(bytes, name)?;
    if as_json {
        say!("{summary}");
    } else {
        let p = quant::parse(bytes).map_err(|e| CliError::input(format!("{name}: {e}")))?;
        let ram = summary["policy_ram_bytes"].as_u64().unwrap_or(0) as usize;
        print_text(&summary, &p, bytes.len(), ram);
    }
    Ok(())
}

/// The summary `lawer inspect --json` prints of the fixed-point snapshot `bytes`.
pub fn summary(bytes: &[u8], name: &str) -> Result<serde_json::Value, CliError> {
    let p = quant::parse(bytes).map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let (s, a) = (p.state_dim as usize, p.action_dim as usize);
    let (ram, worst, catch) = dispatch_dims(s, a, Loaded { bytes })
        .map_err(|_| {
            CliError::input(format!(
                "{name}: {s} state and {a} action dims are not supported by this build"
            ))
        })?
        .map_err(|e| CliError::input(format!("{name}: {e}")))?;
    let cells = p.cells();
    let sizes: Vec<usize> = (0..cells).map(|c| p.cell_points(c).len()).collect();
    let occupied = sizes.iter().filter(|&&n| n > 0).count();
    let m = p.support_len();
    let frame = snapshot::frame(bytes).map_err(|e| CliError::input(e.to_string()))?;
    let summary = json!({
        "task": lawer_shared::TaskId::from_code(p.task).map(|t| t.name()),
        "format": "fixed-point (16-bit codes, integer eq. 15)",
        "state_dim": s,
        "action_dim": a,
        "support_points": m,
        "bytes": bytes.len(),
        "format_version": snapshot::VERSION,
        "policy_ram_bytes": ram,
        "cutoff": p.cutoff,
        "index": {
            "cells": cells,
            "cells_per_dim": p.cell_count.iter().collect::<Vec<_>>(),
            "codes_per_cell": p.codes_per_cell.iter().collect::<Vec<_>>(),
            "occupied_cells": occupied,
            "points_per_cell_max": sizes.iter().copied().max().unwrap_or(0),
            "points_per_occupied_cell_mean": m as f64 / occupied.max(1) as f64,
        },
        "scales": {
            "state_origin": p.state_origin.iter().collect::<Vec<_>>(),
            "state_step": p.state_step.iter().collect::<Vec<_>>(),
            "log_weight_offset": p.log_weight_offset,
            "log_weight_step_q24": p.log_weight_step,
            "action_offset": p.action_offset.iter().collect::<Vec<_>>(),
            "action_step": p.action_step.iter().collect::<Vec<_>>(),
            "residual_step": p.residual_step.iter().collect::<Vec<_>>(),
        },
        "identity": { "trainer": p.identity.trainer, "settings": p.identity.settings },
        "content_digest": crate::signing::to_hex(&frame.content_digest()),
        "claimed_signer": frame.signature.map(|t| crate::signing::to_hex(t.public_key)),
        "signature_verified": false,
        "worst_case": super::inspect::worst_case_json(&worst),
        "catch": catch,
    });
    Ok(summary)
}

/// The summary of a fixed-point snapshot as text.
fn print_text(summary: &serde_json::Value, p: &quant::QuantPayload<'_>, len: usize, ram: usize) {
    let (s, a, m) = (p.state_dim, p.action_dim, p.support_len());
    let cells = p.cells();
    let occupied = summary["index"]["occupied_cells"].clone();
    say!(
        "{} fixed-point snapshot v{}: {} bytes, state dims {s}, action dims {a}, {m} support points, policy RAM {ram} bytes (read from the snapshot in place)",
        summary["task"].as_str().unwrap_or("custom"),
        snapshot::VERSION,
        len
    );
    say!(
        "index: {cells} cells ({} occupied), {} codes per cell, at most {} points per cell",
        occupied,
        summary["index"]["codes_per_cell"],
        summary["index"]["points_per_cell_max"]
    );
    say!("scales: {}", summary["scales"]);
    say!("{}", super::inspect::worst_case_text(summary));
    if let Some(line) = super::inspect::catch_text(summary) {
        say!("{line}");
    }
    say!(
        "identity: {} ({})",
        printable(p.identity.trainer),
        printable(p.identity.settings)
    );
    match summary["claimed_signer"].as_str() {
        Some(k) => say!(
            "signature trailer present, NOT verified: it names public key {k} (check it with `lawer verify --public-key`)"
        ),
        None => say!("unsigned"),
    }
    say!(
        "content digest: {}",
        summary["content_digest"].as_str().unwrap_or("")
    );
}

/// The RAM of a `QuantizedPolicy` of the snapshot's dims and the loaded policy's worst case.
struct Loaded<'b> {
    bytes: &'b [u8],
}

impl DimsJob for Loaded<'_> {
    type Output = Result<(usize, WorstCase, serde_json::Value), SnapshotError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let q = QuantizedPolicy::<S, A>::load(self.bytes)?;
        Ok((
            QuantizedPolicy::<S, A>::ram_bytes(),
            q.worst_case(DEFAULT_BUDGET),
            super::inspect::catch_json(q.catch()),
        ))
    }
}
