//! The plant the reference integrations (`tests/rtic-*`) control until a user wires them to
//! a real one: the pendulum of docs/design.md, simulated on the target by the same model the
//! trainer learned on ([`lawer_shared::pendulum`]), behind the two calls a real plant has, a
//! sensor read ([`SimulatedPendulum::sensor`]) and an actuator write
//! ([`SimulatedPendulum::actuate`]), with the episode's bookkeeping (return, time upright,
//! the slowest evaluation).
//!
//! On a board with a real pendulum, `sensor` becomes an encoder read and `actuate` a PWM
//! duty; nothing else in the control task changes.
#![no_std]
#![deny(unsafe_code)]
#![warn(missing_docs)]

use lawer_shared::pendulum::{Pendulum, DT};
use lawer_shared::Task;

/// Consecutive steps at the goal that count as having swung up and held the pendulum.
pub const UPRIGHT_STEPS: usize = 25;

/// The simulated pendulum and what one episode of it measured.
#[derive(Clone, Debug)]
pub struct SimulatedPendulum {
    task: Pendulum,
    state: [f64; 2],
    steps: usize,
    total: f64,
    upright: usize,
    worst_cycles: u32,
}

/// What an episode measured, and whether it is the host's.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Report {
    /// Control periods flown.
    pub steps: usize,
    /// The episode's return.
    pub total: f64,
    /// The host's return on the same snapshot (`lawer run`), NaN if it could not be read.
    pub host: f64,
    /// `|total - host| / |host|`.
    pub relative: f64,
    /// Steps at the goal at the end of the episode.
    pub upright: usize,
    /// The slowest evaluation, in the caller's cycle counter (0: none was timed).
    pub worst_cycles: u32,
    /// Whether the return is the host's within `1e-6` relative and the pendulum ended held
    /// upright for [`UPRIGHT_STEPS`].
    pub pass: bool,
}

impl Default for SimulatedPendulum {
    fn default() -> Self {
        Self::new()
    }
}

impl SimulatedPendulum {
    /// The standard pendulum at its fixed start (hanging down, at rest).
    pub fn new() -> Self {
        let task = Pendulum::STANDARD;
        SimulatedPendulum {
            state: task.fixed_start(),
            task,
            steps: 0,
            total: 0.0,
            upright: 0,
            worst_cycles: 0,
        }
    }

    /// The control period in milliseconds (the task's time step).
    pub const fn period_ms() -> u32 {
        (DT * 1000.0) as u32
    }

    /// The sensor: angle and angular velocity, as the policy takes them.
    pub fn sensor(&self) -> [f32; 2] {
        [self.state[0] as f32, self.state[1] as f32]
    }

    /// The actuator: applies `torque` for one control period (the task clips it to its
    /// bounds) and books the reward.
    pub fn actuate(&mut self, torque: f32) {
        let step = self.task.step(&self.state, &[f64::from(torque)]);
        self.total += step.reward;
        self.state = step.next;
        self.steps += 1;
        self.upright = if self.task.at_goal(&self.state) {
            self.upright + 1
        } else {
            0
        };
    }

    /// Books one evaluation's duration in the caller's cycle counter.
    pub fn timed(&mut self, cycles: u32) {
        self.worst_cycles = self.worst_cycles.max(cycles);
    }

    /// Whether the episode is over.
    pub fn finished(&self) -> bool {
        self.steps >= self.task.episode_steps()
    }

    /// The episode against the host's return, given as `lawer run` writes it (a decimal).
    pub fn report(&self, host_return: &str) -> Report {
        let host: f64 = host_return.trim().parse().unwrap_or(f64::NAN);
        let relative = ((self.total - host) / host).abs();
        Report {
            steps: self.steps,
            total: self.total,
            host,
            relative,
            upright: self.upright,
            worst_cycles: self.worst_cycles,
            pass: relative <= 1e-6 && self.upright >= UPRIGHT_STEPS,
        }
    }
}
