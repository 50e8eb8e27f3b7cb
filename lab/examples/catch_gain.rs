//! How often the `lawer-guard-catch` feedback, fitted to the probes of a trial as the trainer
//! fits it ([`lawer_trainer::catch`]), holds the acrobot from rest starts near upright, for
//! each extra cost of [`catch::PENALTIES`] (docs/acrobot.md, "What a learned catch reaches").
//!
//! ```text
//! cargo run --release -p lawer-lab --example catch_gain -- TRIAL.json ...
//! ```
//!
//! Each trial file (`lawer experiment acrobot --bandwidth auto`) gives the kernel; the probes
//! are the trainer's for that seed over 8 collections. The feedback acts everywhere here (no
//! box), so the figures are its basin, not the switched law's.

use lawer_shared::acrobot::Acrobot;
use lawer_shared::kernel::Kernel;
use lawer_shared::Task;
use lawer_trainer::catch::{self, Catch};
use lawer_trainer::lq::ActionScale;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// Rest starts per radius.
const STARTS: usize = 200;
/// Radii (rad) of the rest starts' angles.
const RADII: [f64; 3] = [0.02, 0.05, 0.1];
/// Collections whose probes the model is fitted on.
const COLLECTIONS: usize = 8;

/// Whether the clipped feedback from `start` keeps the acrobot in the goal box over the last
/// half of two episodes.
fn holds(catch: &Catch<4, 1>, start: [f64; 4]) -> bool {
    let task = Acrobot;
    let steps = 2 * task.episode_steps();
    let mut s = start;
    (0..steps).all(|t| {
        s = task.step(&s, &task.clip_action(&catch.action(&s))).next;
        t < steps / 2 || task.at_goal(&s)
    })
}

/// The fraction of rest starts with both angles uniform in `[-radius, radius]` held.
fn hold_fraction(catch: &Catch<4, 1>, radius: f64) -> f64 {
    let mut rng = ChaCha8Rng::seed_from_u64(1);
    let held = (0..STARTS)
        .filter(|_| {
            let mut angle = || radius * rng.gen_range(-1.0..=1.0);
            holds(catch, [angle(), angle(), 0.0, 0.0])
        })
        .count();
    held as f64 / STARTS as f64
}

fn trial(path: &str) -> anyhow::Result<()> {
    let text =
        std::fs::read_to_string(path).map_err(|e| anyhow::anyhow!("cannot read {path}: {e}"))?;
    let t: serde_json::Value = serde_json::from_str(&text)
        .map_err(|e| anyhow::anyhow!("{path} is not a trial file: {e}"))?;
    let bandwidth: Vec<f64> = serde_json::from_value(t["bandwidth"].clone())
        .map_err(|e| anyhow::anyhow!("{path}: no kernels (train with --bandwidth auto): {e}"))?;
    let seed = t["trial"].as_u64().unwrap_or(1);
    let task = Acrobot;
    let diag: [f64; 4] = std::array::from_fn(|k| bandwidth.get(k).copied().unwrap_or(1.0));
    let kernel = Kernel::from_bandwidth(&diag, task.angle_mask());
    let scale = ActionScale::of(&task.action_low(), &task.action_high());
    let probes: Vec<_> = (1..=COLLECTIONS)
        .flat_map(|c| catch::probe(&task, &kernel, &[0.0; 4], seed, c))
        .collect();
    for penalty in catch::PENALTIES {
        let fractions: Vec<String> =
            match Catch::fit(&probes, &kernel, &scale, task.gamma(), &[0.0; 4], penalty) {
                Ok(c) => RADII
                    .iter()
                    .map(|&r| format!("{:.2}", hold_fraction(&c, r)))
                    .collect(),
                Err(e) => vec![format!("refused: {e:?}")],
            };
        println!("| {path} | {penalty} | {} |", fractions.join(" | "));
    }
    Ok(())
}

fn main() {
    let header: Vec<String> = RADII.iter().map(|r| format!("r {r}")).collect();
    println!("| trial | extra cost | {} |", header.join(" | "));
    println!("| --- | ---: |{}", " ---: |".repeat(RADII.len()));
    for path in std::env::args().skip(1) {
        if let Err(e) = trial(&path) {
            eprintln!("error: {e:#}");
            std::process::exit(2);
        }
    }
}
