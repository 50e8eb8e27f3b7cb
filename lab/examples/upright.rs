//! Which upright states of the swing-up tasks a bounded action can hold at all, at the
//! task's control rate: the unstable modes of the upright equilibrium, the slab each leaves
//! recoverable, and how often saturated LQR holds rest starts near upright
//! ([`lawer_lab::upright`], docs/acrobot.md).
//!
//! Given experiment trial files of the acrobot (`lawer experiment acrobot`), it also counts
//! the steps of each trial's final episode that lie in the goal box and in the slab that can
//! be held, and whether saturated LQR, switched on at any of those states, would hold it.
//!
//! ```text
//! cargo run --release -p lawer-trainer --example upright [-- TRIAL.json ...]
//! ```

use lawer_lab::upright::{action_bound, hold_fraction, holds, linearise};
use lawer_shared::acrobot::Acrobot;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;

/// LQR weightings `(q, r)` tried on the acrobot.
const ACROBOT_WEIGHTINGS: [([f64; 4], f64); 4] = [
    ([1.0, 1.0, 0.0, 0.0], 0.005),
    ([1.0, 1.0, 0.1, 0.1], 0.005),
    ([1.0, 1.0, 1.0, 1.0], 0.5),
    ([1.0, 1.0, 1.0, 1.0], 50.0),
];

/// Rest starts per radius.
const TRIALS: usize = 400;
/// Radii (rad) of the rest starts' angles.
const RADII: [f64; 6] = [0.01, 0.02, 0.05, 0.1, 0.2, 0.3];

fn analyse<T: Task<S, A>, const S: usize, const A: usize>(
    name: &str,
    task: &T,
    coordinates: [&str; S],
    weightings: &[([f64; S], f64)],
) {
    let lin = linearise(task, 1e-6);
    let bound = action_bound(task);
    println!("## {name}\n");
    println!("unstable modes of one control period at upright, action bound {bound:?}:\n");
    println!("| growth per period | z = w^T s | most |dz| per period | held only while |z| <= | limit at rest, per coordinate |");
    println!("| ---: | --- | ---: | ---: | --- |");
    for mode in lin.unstable_modes(&bound) {
        let w: Vec<String> = (0..S)
            .map(|k| format!("{:+.3} {}", mode.left[k], coordinates[k]))
            .collect();
        let limits: Vec<String> = (0..S)
            .map(|k| format!("{} {:.3}", coordinates[k], mode.limit(k)))
            .collect();
        println!(
            "| {:.3} | {} | {:.4} | {:.4} | {} |",
            mode.eigenvalue,
            w.join(" "),
            mode.authority,
            mode.bound,
            limits.join(", ")
        );
    }
    println!(
        "\nsaturated LQR a = clip(-K s), rest starts with angles uniform in [-r, r] ({TRIALS} \
         each): fraction in the goal for the last half of {} steps\n",
        2 * task.episode_steps()
    );
    let header: Vec<String> = RADII.iter().map(|r| format!("r {r}")).collect();
    println!("| LQR weights (q, r) | {} |", header.join(" | "));
    println!("| --- |{}", " ---: |".repeat(RADII.len()));
    for (q, r) in weightings {
        let Some(gain) = lin.lqr_gain(q, *r) else {
            println!("| {q:?}, {r} | Riccati iteration did not converge |");
            continue;
        };
        let fractions: Vec<String> = RADII
            .iter()
            .map(|&radius| format!("{:.2}", hold_fraction(task, &gain, radius, TRIALS, 1)))
            .collect();
        println!("| {q:?}, {r} | {} |", fractions.join(" | "));
    }
    println!();
}

fn main() {
    analyse(
        "pendulum",
        &Pendulum::STANDARD,
        ["theta", "omega"],
        &[([1.0, 0.0], 0.005), ([1.0, 0.1], 0.5)],
    );
    analyse(
        "acrobot",
        &Acrobot,
        ["phi1", "theta2", "theta1'", "theta2'"],
        &ACROBOT_WEIGHTINGS,
    );
    let trials: Vec<String> = std::env::args().skip(1).collect();
    if !trials.is_empty() {
        if let Err(e) = acrobot_trials(&trials) {
            eprintln!("error: {e:#}");
            std::process::exit(2);
        }
    }
}

/// The final episodes of acrobot trial files against the holdable slab.
fn acrobot_trials(paths: &[String]) -> anyhow::Result<()> {
    let lin = linearise(&Acrobot, 1e-6);
    let modes = lin.unstable_modes(&action_bound(&Acrobot));
    let gains: Vec<_> = ACROBOT_WEIGHTINGS
        .iter()
        .filter_map(|(q, r)| lin.lqr_gain(q, *r))
        .collect();
    println!("## acrobot trials: final episode against the slab\n");
    println!("| trial file | steps in the goal box | of them in the slab | held by saturated LQR from one of them |");
    println!("| --- | ---: | ---: | --- |");
    for path in paths {
        let text = std::fs::read_to_string(path)
            .map_err(|e| anyhow::anyhow!("cannot read {path}: {e}"))?;
        let trial: serde_json::Value = serde_json::from_str(&text)
            .map_err(|e| anyhow::anyhow!("{path} is not a trial file: {e}"))?;
        if trial["task"] != "acrobot" {
            anyhow::bail!("{path} is not an acrobot trial");
        }
        let states: Vec<[f64; 4]> =
            serde_json::from_value(trial["trajectory"]["states"].clone())
                .map_err(|e| anyhow::anyhow!("{path}: no acrobot trajectory: {e}"))?;
        let in_box: Vec<&[f64; 4]> = states.iter().filter(|s| Acrobot.at_goal(s)).collect();
        let candidates: Vec<&&[f64; 4]> = in_box
            .iter()
            .filter(|s| modes.iter().all(|m| m.admits(s)))
            .collect();
        let held = candidates.iter().any(|s| {
            gains
                .iter()
                .any(|k| holds(&Acrobot, k, ***s, 2 * Acrobot.episode_steps()))
        });
        println!(
            "| {path} | {} | {} | {} |",
            in_box.len(),
            candidates.len(),
            if held { "yes" } else { "no" }
        );
    }
    Ok(())
}
