//! Which upright states of the swing-up tasks a bounded action can hold at all, at the
//! task's control rate: the unstable modes of the upright equilibrium, the slab each leaves
//! recoverable, and how often saturated LQR holds rest starts near upright
//! ([`lawer_trainer::upright`], docs/acrobot.md).
//!
//! ```text
//! cargo run --release -p lawer-trainer --example upright
//! ```

use lawer_shared::acrobot::Acrobot;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use lawer_trainer::upright::{hold_fraction, linearise};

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
    let bound: [f64; A] =
        std::array::from_fn(|k| task.action_low()[k].abs().max(task.action_high()[k].abs()));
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
        &[
            ([1.0, 1.0, 0.0, 0.0], 0.005),
            ([1.0, 1.0, 0.1, 0.1], 0.005),
            ([1.0, 1.0, 1.0, 1.0], 0.5),
            ([1.0, 1.0, 1.0, 1.0], 50.0),
        ],
    );
}
