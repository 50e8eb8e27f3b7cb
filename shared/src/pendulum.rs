//! Pendulum swing-up (paper 5.1, docs/design.md "pendulum").
//!
//! `0.5 m l^2 theta'' = m g sin(theta) + u` with `theta` the deviation from upright,
//! one RK4 step of `dt = 0.05` with `u` held, `r = -c1 theta^2 - c2 u^2`.

use crate::angle::wrap;
use crate::rk4::rk4;
use crate::settings::{TaskSettings, DEFAULT_MAX_TRANSITIONS};
use crate::task::{Step, Task, TaskId};
use core::f64::consts::PI;

/// Mass (kg).
pub const MASS: f64 = 1.0;
/// Length (m).
pub const LENGTH: f64 = 1.0;
/// Gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;
/// Control period (s).
pub const DT: f64 = 0.05;
/// Torque bound (N m).
pub const MAX_TORQUE: f64 = 5.0;

/// The pendulum with a given torque cost `c2`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Pendulum {
    /// Weight of the squared angle in the cost.
    pub c1: f64,
    /// Weight of the squared torque in the cost.
    pub c2: f64,
}

impl Pendulum {
    /// The `pendulum` task (`c2 = 0.005`).
    pub const STANDARD: Pendulum = Pendulum { c1: 1.0, c2: 0.005 };
    /// The `pendulum-c2-0.025` task.
    pub const COSTLY_TORQUE: Pendulum = Pendulum { c1: 1.0, c2: 0.025 };

    /// The paper's settings for both pendulum tasks: `D = diag(30, 3)`, `D_A = 2`, `L = 150`,
    /// 5 + 5 episodes per collection.
    pub const SETTINGS: TaskSettings<2, 1> = TaskSettings {
        state_bandwidth: [30.0, 3.0],
        action_bandwidth: [2.0],
        fqi_iterations: 150,
        episodes_per_cycle: (5, 5),
        max_transitions: DEFAULT_MAX_TRANSITIONS,
    };

    /// `d/dt (theta, omega)` under torque `u`.
    pub fn derivative(x: &[f64; 2], u: f64) -> [f64; 2] {
        let acc = (MASS * GRAVITY * libm::sin(x[0]) + u) / (0.5 * MASS * LENGTH * LENGTH);
        [x[1], acc]
    }

    /// One RK4 step of length `h` with `u` held; the angle is not wrapped.
    pub fn rk4(x: &[f64; 2], u: f64, h: f64) -> [f64; 2] {
        rk4(x, h, |x| Self::derivative(x, u))
    }

    /// Mechanical energy per the dynamics above (kinetic `0.25 m l^2 omega^2`, potential
    /// `m g cos(theta)` relative to the pivot); conserved when `u = 0`.
    pub fn energy(x: &[f64; 2]) -> f64 {
        0.25 * MASS * LENGTH * LENGTH * x[1] * x[1] + MASS * GRAVITY * libm::cos(x[0])
    }
}

impl Task<2, 1> for Pendulum {
    fn id(&self) -> TaskId {
        if self.c2 == Pendulum::COSTLY_TORQUE.c2 {
            TaskId::PendulumC2
        } else {
            TaskId::Pendulum
        }
    }
    fn angle_mask(&self) -> [bool; 2] {
        [true, false]
    }
    fn action_low(&self) -> [f64; 1] {
        [-MAX_TORQUE]
    }
    fn action_high(&self) -> [f64; 1] {
        [MAX_TORQUE]
    }
    fn episode_steps(&self) -> usize {
        150
    }
    fn fixed_start(&self) -> [f64; 2] {
        [wrap(PI), 0.0]
    }
    fn random_start(&self, u: &[f64; 2]) -> [f64; 2] {
        [wrap(-PI + 2.0 * PI * u[0]), 0.0]
    }
    fn step(&self, s: &[f64; 2], a: &[f64; 1]) -> Step<2> {
        let u = a[0].clamp(-MAX_TORQUE, MAX_TORQUE);
        let reward = -self.c1 * s[0] * s[0] - self.c2 * u * u;
        let x = Self::rk4(s, u, DT);
        Step {
            next: [wrap(x[0]), x[1]],
            reward,
        }
    }
    fn at_goal(&self, s: &[f64; 2]) -> bool {
        libm::fabs(s[0]) < 0.1
    }
    fn set_point(&self) -> Option<[f64; 2]> {
        Some([0.0; 2])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn free_swing_conserves_energy_to_rk4_accuracy() {
        let p = Pendulum::STANDARD;
        let mut s = [2.0, 0.0];
        let mut unwrapped = s;
        let e0 = Pendulum::energy(&s);
        for _ in 0..400 {
            s = p.step(&s, &[0.0]).next;
            unwrapped = Pendulum::rk4(&unwrapped, 0.0, DT);
        }
        let drift = (Pendulum::energy(&s) - e0).abs() / e0.abs();
        assert!(drift < 1e-3, "relative energy drift {drift}");
        // Wrapping does not change the physics.
        assert!((wrap(unwrapped[0]) - s[0]).abs() < 1e-9);
        // A step of half the size drifts about 2^4 = 16 times less per unit time.
        let mut fine = [2.0, 0.0];
        for _ in 0..800 {
            fine = Pendulum::rk4(&fine, 0.0, DT / 2.0);
        }
        let fine_drift = (Pendulum::energy(&fine) - e0).abs() / e0.abs();
        assert!(fine_drift < drift / 8.0, "{fine_drift} vs {drift}");
    }

    #[test]
    fn reward_clips_torque_and_uses_costs() {
        let s = [0.5, 1.0];
        let r = Pendulum::STANDARD.step(&s, &[10.0]).reward;
        assert!((r - (-0.25 - 0.005 * 25.0)).abs() < 1e-12);
        let r = Pendulum::COSTLY_TORQUE.step(&s, &[-2.0]).reward;
        assert!((r - (-0.25 - 0.025 * 4.0)).abs() < 1e-12);
        assert_eq!(Pendulum::COSTLY_TORQUE.id(), TaskId::PendulumC2);
    }

    #[test]
    fn upright_is_an_unstable_equilibrium_and_bottom_is_stable() {
        let p = Pendulum::STANDARD;
        assert_eq!(p.step(&[0.0, 0.0], &[0.0]).next, [0.0, 0.0]);
        let tilted = p.step(&[0.01, 0.0], &[0.0]).next;
        assert!(tilted[1] > 0.0, "gravity pulls away from upright");
        let start = p.fixed_start();
        assert!((start[0].abs() - PI).abs() < 1e-12);
        let next = p.step(&start, &[0.0]).next;
        assert!(next[1].abs() < 1e-9, "hanging at rest stays at rest");
        // theta'' = 2 (g sin theta + u) at theta = 0: torque 1 gives acceleration 2.
        assert!((Pendulum::derivative(&[0.0, 0.0], 1.0)[1] - 2.0).abs() < 1e-12);
    }
}
