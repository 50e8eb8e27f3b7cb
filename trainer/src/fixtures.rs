//! `lawer fixtures`: regenerates `fixtures/`: a compact snapshot per task that learns, golden
//! vectors of the trainer's `f64` evaluation for the runtime parity test, and the return the
//! host runtime gets on the snapshot (which the firmware must reproduce).

use crate::cli::{load_runtime, write_atomic, CliError};
use crate::compact::compact;
use crate::data::Forgetting;
use crate::lawer::LawerConfig;
use crate::policy::LawerPolicy;
use crate::train::{train, Export, TrainConfig};
use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use rand::{Rng, SeedableRng};
use serde_json::json;
use std::path::Path;

/// Seed, collections and support budget of the pendulum fixture.
pub const PENDULUM_FIXTURE: (u64, usize, usize) = (5, 20, 512);

/// Golden states: the exploration-free trajectory from the bottom plus random states.
fn golden_states(policy: &LawerPolicy<2, 1>, task: &Pendulum) -> Vec<[f64; 2]> {
    let mut states = Vec::new();
    let mut s = task.fixed_start();
    for _ in 0..task.episode_steps() / 3 {
        states.push(s);
        for _ in 0..3 {
            s = task.step(&s, &policy.mean(&s)).next;
        }
    }
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(2024);
    let pi = std::f64::consts::PI;
    for _ in 0..50 {
        states.push([rng.gen_range(-pi..pi), rng.gen_range(-8.0..8.0)]);
    }
    states
}

/// Writes the pendulum fixture into `dir`.
pub fn regenerate(dir: &Path, json_out: bool) -> Result<(), CliError> {
    std::fs::create_dir_all(dir)
        .map_err(|e| CliError::input(format!("cannot create {}: {e}", dir.display())))?;
    let task = Pendulum::STANDARD;
    let (seed, cycles, budget) = PENDULUM_FIXTURE;
    let config = TrainConfig {
        seed,
        cycles,
        lawer: LawerConfig::default(),
        forgetting: Forgetting::default(),
        iterations: None,
        export: Export::Best,
    };
    let outcome = train::<_, 2, 1, 3>(&task, &config, |_| {});
    let bytes = compact(&outcome.policy, budget).to_snapshot();
    // Golden values come from the snapshot as stored (its f32 values read into f64), so the
    // parity test measures the runtime's f32 arithmetic alone.
    let stored =
        LawerPolicy::<2, 1>::from_snapshot(&bytes).map_err(|e| CliError::other(e.to_string()))?;
    let states = golden_states(&stored, &task);
    let outs: Vec<_> = states.iter().map(|s| stored.evaluate(s)).collect();
    let rt = load_runtime::<2, 1>(&bytes).map_err(|e| CliError::other(e.to_string()))?;
    let ep = run_episode(
        &*rt,
        &task,
        task.fixed_start(),
        task.episode_steps(),
        DEFAULT_SUPPORT_THRESHOLD,
    )
    .map_err(|e| CliError::other(e.to_string()))?;
    let golden = json!({
        "task": "pendulum",
        "seed": seed,
        "cycles": cycles,
        "budget": budget,
        "full_return": outcome.exported_return,
        "states": states,
        "mean": outs.iter().map(|o| o.mean[0]).collect::<Vec<_>>(),
        "std": outs.iter().map(|o| o.std[0]).collect::<Vec<_>>(),
        "kernel_weight": outs.iter().map(|o| o.kernel_weight).collect::<Vec<_>>(),
        "runtime_return": ep.total_return,
        "runtime_steps": ep.steps,
        "runtime_low_support_steps": ep.low_support_steps,
        "runtime_final_state": ep.final_state,
    });
    write_atomic(&dir.join("pendulum.lawer"), &bytes)?;
    let text = serde_json::to_string_pretty(&golden).map_err(|e| CliError::other(e.to_string()))?;
    write_atomic(&dir.join("pendulum.golden.json"), text.as_bytes())?;
    // The firmware compares against this number; a plain text file keeps it free of JSON.
    write_atomic(
        &dir.join("pendulum.return.txt"),
        format!("{:.9}\n", ep.total_return).as_bytes(),
    )?;
    let summary = json!({
        "fixture": dir.join("pendulum.lawer").display().to_string(),
        "bytes": bytes.len(),
        "support_points": rt.support_len(),
        "full_return": outcome.exported_return,
        "runtime_return": ep.total_return,
        "golden_states": states.len(),
    });
    if json_out {
        println!("{summary}");
    } else {
        println!(
            "fixtures/pendulum.lawer: {} bytes, {} support points, return {:.3} (full policy {:.3}); {} golden states",
            bytes.len(),
            rt.support_len(),
            ep.total_return,
            outcome.exported_return,
            states.len()
        );
    }
    Ok(())
}
