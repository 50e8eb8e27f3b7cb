//! Your own plant in one file: a mass-spring-damper driven to a setpoint.
//!
//! Implement [`lawer_shared::Task`] for the plant (dynamics, reward, bounds, starts), write
//! how it is learned as data beside it (a [`TaskSettings`]: kernels, `L`, episodes per
//! collection, history cap), train LAWER on it with [`lawer_trainer::train::train`], export
//! the snapshot, and run it with the `no_std` runtime in the simulated controller loop, as
//! firmware would. docs/design.md, "Adding a task", walks through it.
//!
//! ```text
//! cargo run --release -p lawer-trainer --example mass_spring_damper -- [OUT.lawer]
//! ```
//!
//! Exits with status 1 if the runtime policy does not hold the mass at the setpoint.

use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::Policy;
use lawer_shared::settings::TaskSettings;
use lawer_shared::task::Step;
use lawer_shared::{Task, TaskId};
use lawer_trainer::params::TrainParams;
use lawer_trainer::train::train;

/// `m x'' = -k x - c x' + u`, integrated with semi-implicit Euler substeps; the reward
/// penalises the distance to `setpoint` and the force.
struct MassSpringDamper {
    mass: f64,
    stiffness: f64,
    damping: f64,
    setpoint: f64,
}

/// Control period (s) and Euler substeps per period.
const DT: f64 = 0.1;
const SUBSTEPS: usize = 10;
/// Force bound (N).
const MAX_FORCE: f64 = 3.0;

/// How LAWER learns it. Kernel widths 1/sqrt(D): 0.2 m in position, 0.5 m/s in velocity, 1 N
/// in force; 60 FQI iterations; 1 episode from the fixed start and 10 from random starts per
/// collection.
const SETTINGS: TaskSettings<2, 1> = TaskSettings {
    state_bandwidth: [25.0, 4.0],
    action_bandwidth: [1.0],
    fqi_iterations: 60,
    episodes_per_cycle: (1, 10),
    max_transitions: 12_000,
};

impl Task<2, 1> for MassSpringDamper {
    fn id(&self) -> TaskId {
        TaskId::Custom
    }
    fn angle_mask(&self) -> [bool; 2] {
        [false, false]
    }
    fn action_low(&self) -> [f64; 1] {
        [-MAX_FORCE]
    }
    fn action_high(&self) -> [f64; 1] {
        [MAX_FORCE]
    }
    fn episode_steps(&self) -> usize {
        80
    }
    fn gamma(&self) -> f64 {
        0.95
    }
    fn fixed_start(&self) -> [f64; 2] {
        [0.0, 0.0]
    }
    fn random_start(&self, u: &[f64; 2]) -> [f64; 2] {
        [-1.0 + 3.0 * u[0], -2.0 + 4.0 * u[1]]
    }
    fn step(&self, s: &[f64; 2], a: &[f64; 1]) -> Step<2> {
        let u = self.clip_action(a)[0];
        let (mut x, mut v) = (s[0], s[1]);
        let h = DT / SUBSTEPS as f64;
        for _ in 0..SUBSTEPS {
            v += h * (-self.stiffness * x - self.damping * v + u) / self.mass;
            x += h * v;
        }
        let e = s[0] - self.setpoint;
        Step {
            next: [x, v],
            reward: -(e * e) - 0.01 * u * u,
        }
    }
    fn at_goal(&self, s: &[f64; 2]) -> bool {
        (s[0] - self.setpoint).abs() < 0.05 && s[1].abs() < 0.1
    }
}

fn main() {
    let plant = MassSpringDamper {
        mass: 1.0,
        stiffness: 1.0,
        damping: 0.2,
        setpoint: 1.0,
    };
    let out = std::env::args()
        .nth(1)
        .unwrap_or_else(|| "target/mass_spring_damper.lawer".into());

    // Train: 8 collections of 11 episodes, FQI by AWR after each.
    let config = TrainParams::new(1, 8, SETTINGS.max_transitions);
    let outcome = train::<_, 2, 1, 3>(&plant, &SETTINGS, &config, |c| {
        println!(
            "collection {:2}: return {:8.2}, {} transitions, {:.1} s",
            c.cycle, c.return_, c.transitions, c.seconds
        );
    });
    let bytes = outcome.policy.to_snapshot();
    std::fs::write(&out, &bytes).expect("write the snapshot");
    println!(
        "exported collection {} (return {:.2}): {} support points, {} bytes -> {out}",
        outcome.exported_cycle,
        outcome.exported_return,
        outcome.policy.support.len(),
        bytes.len()
    );

    // Run: the no_std runtime validates the bytes and evaluates from them in place.
    let policy = Policy::<2, 1>::load(&bytes).expect("the runtime loads the snapshot");
    let ep = run_episode(
        &policy,
        &plant,
        plant.fixed_start(),
        plant.episode_steps(),
        DEFAULT_SUPPORT_THRESHOLD,
    )
    .expect("runtime evaluation");
    println!(
        "runtime: return {:.2}, final (x, v) = ({:.3}, {:.3}), last {} steps at the setpoint",
        ep.total_return, ep.final_state[0], ep.final_state[1], ep.steps_at_goal_at_end
    );
    if ep.steps_at_goal_at_end < 10 {
        eprintln!("the policy does not hold the mass at the setpoint");
        std::process::exit(1);
    }
}
