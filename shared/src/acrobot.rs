//! Acrobot swing-up (paper 5.2, docs/design.md "acrobot"): Sutton & Barto's book dynamics (the
//! version with the `theta1_dot^2` term), torque at the second joint.
//!
//! The book angle `theta1 = 0` hangs down; the task's state is
//! `(phi1, theta2, theta1', theta2')` with `phi1 = wrap(theta1 - pi)`, the first link's
//! deviation from upright, so the goal is `phi1 = theta2 = 0`.

use crate::angle::wrap;
use crate::rk4::rk4;
use crate::settings::{TaskSettings, DEFAULT_MAX_TRANSITIONS};
use crate::task::{Step, Task, TaskId};
use core::f64::consts::PI;

/// Link masses (kg).
pub const MASS: [f64; 2] = [1.0, 1.0];
/// Link lengths (m).
pub const LENGTH: [f64; 2] = [0.5, 0.5];
/// Distances of the links' centres of mass from their joints (m).
pub const COM: [f64; 2] = [0.25, 0.25];
/// Moments of inertia about the centres of mass, `m l^2 / 12`.
pub const INERTIA: [f64; 2] = [
    MASS[0] * LENGTH[0] * LENGTH[0] / 12.0,
    MASS[1] * LENGTH[1] * LENGTH[1] / 12.0,
];
/// Gravity (m/s^2).
pub const GRAVITY: f64 = 9.81;
/// Control period (s).
pub const DT: f64 = 0.1;
/// RK4 sub-steps per control period.
pub const SUBSTEPS: usize = 4;
/// Torque bound (N m).
pub const MAX_TORQUE: f64 = 5.0;
/// Velocity bounds `|theta1'| <= 4 pi`, `|theta2'| <= 9 pi`.
pub const MAX_VELOCITY: [f64; 2] = [4.0 * PI, 9.0 * PI];

/// The acrobot task.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Acrobot;

impl Acrobot {
    /// The paper's settings: `D = diag(20, 23.6, 10, 10.5)`, `D_A = 2`, `L = 100`, 25 + 25
    /// episodes per collection.
    pub const SETTINGS: TaskSettings<4, 1> = TaskSettings {
        state_bandwidth: [20.0, 23.6, 10.0, 10.5],
        action_bandwidth: [2.0],
        fqi_iterations: 100,
        episodes_per_cycle: (25, 25),
        max_transitions: DEFAULT_MAX_TRANSITIONS,
    };

    /// Time derivative of the book state `(theta1, theta2, theta1', theta2')` under torque
    /// `tau` (Sutton & Barto, section 11.3).
    pub fn derivative(x: &[f64; 4], tau: f64) -> [f64; 4] {
        let [m1, m2] = MASS;
        let l1 = LENGTH[0];
        let [lc1, lc2] = COM;
        let [i1, i2] = INERTIA;
        let g = GRAVITY;
        let (t1, t2, dt1, dt2) = (x[0], x[1], x[2], x[3]);
        let cos2 = libm::cos(t2);
        let sin2 = libm::sin(t2);
        let d1 = m1 * lc1 * lc1 + m2 * (l1 * l1 + lc2 * lc2 + 2.0 * l1 * lc2 * cos2) + i1 + i2;
        let d2 = m2 * (lc2 * lc2 + l1 * lc2 * cos2) + i2;
        let phi2 = m2 * lc2 * g * libm::cos(t1 + t2 - PI / 2.0);
        let phi1 = -m2 * l1 * lc2 * dt2 * dt2 * sin2 - 2.0 * m2 * l1 * lc2 * dt2 * dt1 * sin2
            + (m1 * lc1 + m2 * l1) * g * libm::cos(t1 - PI / 2.0)
            + phi2;
        let ddt2 = (tau + d2 / d1 * phi1 - m2 * l1 * lc2 * dt1 * dt1 * sin2 - phi2)
            / (m2 * lc2 * lc2 + i2 - d2 * d2 / d1);
        let ddt1 = -(d2 * ddt2 + phi1) / d1;
        [dt1, dt2, ddt1, ddt2]
    }

    /// One RK4 sub-step of length `h` on the book state, velocities clipped afterwards.
    pub fn rk4(x: &[f64; 4], tau: f64, h: f64) -> [f64; 4] {
        let mut out = rk4(x, h, |x| Self::derivative(x, tau));
        out[2] = out[2].clamp(-MAX_VELOCITY[0], MAX_VELOCITY[0]);
        out[3] = out[3].clamp(-MAX_VELOCITY[1], MAX_VELOCITY[1]);
        out
    }
}

impl Task<4, 1> for Acrobot {
    fn id(&self) -> TaskId {
        TaskId::Acrobot
    }
    fn angle_mask(&self) -> [bool; 4] {
        [true, true, false, false]
    }
    fn action_low(&self) -> [f64; 1] {
        [-MAX_TORQUE]
    }
    fn action_high(&self) -> [f64; 1] {
        [MAX_TORQUE]
    }
    fn episode_steps(&self) -> usize {
        100
    }
    fn fixed_start(&self) -> [f64; 4] {
        // Hanging down at rest: book theta1 = 0, so phi1 = wrap(-pi) = -pi.
        [wrap(-PI), 0.0, 0.0, 0.0]
    }
    fn random_start(&self, u: &[f64; 4]) -> [f64; 4] {
        [
            wrap(-PI + 2.0 * PI * u[0]),
            wrap(-PI + 2.0 * PI * u[1]),
            0.0,
            0.0,
        ]
    }
    fn step(&self, s: &[f64; 4], a: &[f64; 1]) -> Step<4> {
        let tau = a[0].clamp(-MAX_TORQUE, MAX_TORQUE);
        let reward = -(s[0] * s[0] + s[1] * s[1]) - 0.005 * tau * tau;
        let mut x = [s[0] + PI, s[1], s[2], s[3]];
        for _ in 0..SUBSTEPS {
            x = Self::rk4(&x, tau, DT / SUBSTEPS as f64);
        }
        Step {
            next: [wrap(x[0] - PI), wrap(x[1]), x[2], x[3]],
            reward,
        }
    }
    fn at_goal(&self, s: &[f64; 4]) -> bool {
        libm::fabs(s[0]) < 0.3 && libm::fabs(s[1]) < 0.3
    }
    fn set_point(&self) -> Option<[f64; 4]> {
        Some([0.0; 4])
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-9 * (1.0 + b.abs())
    }

    #[test]
    fn derivatives_match_the_book_equations_at_hand_computed_states() {
        // theta1 = pi/2 (first link horizontal), at rest, no torque:
        // d1 = 2/3, d2 = 5/24, phi2 = 2.4525, phi1 = 9.81,
        // theta2'' = (d2/d1 phi1 - phi2) / (m2 lc2^2 + I2 - d2^2/d1) = 33.634285714...,
        // theta1'' = -(d2 theta2'' + phi1) / d1 = -25.225714285...
        let d = Acrobot::derivative(&[PI / 2.0, 0.0, 0.0, 0.0], 0.0);
        assert!(close(d[2], -25.22571428571429), "{d:?}");
        assert!(close(d[3], 33.63428571428574), "{d:?}");
        // A general state with velocities and torque (the theta1'^2 term matters here).
        let d = Acrobot::derivative(&[0.3, -0.7, 1.5, -2.0], 2.0);
        assert!(close(d[0], 1.5) && close(d[1], -2.0));
        assert!(close(d[2], -34.84259555233336), "{d:?}");
        assert!(close(d[3], 112.45104255027731), "{d:?}");
        // Hanging straight down at rest is an equilibrium.
        assert!(Acrobot::derivative(&[0.0; 4], 0.0)
            .iter()
            .all(|v| v.abs() < 1e-12));
    }

    #[test]
    fn step_uses_the_deviation_from_upright_and_clips() {
        let a = Acrobot;
        let start = a.fixed_start();
        assert!((start[0].abs() - PI).abs() < 1e-12);
        let s = a.step(&start, &[0.0]);
        assert!(s.next.iter().skip(1).all(|v| v.abs() < 1e-9), "{s:?}");
        assert!((s.reward + PI * PI).abs() < 1e-9);
        // Upright is an (unstable) equilibrium too.
        let up = a.step(&[0.0; 4], &[0.0]);
        assert!(up.next.iter().all(|v| v.abs() < 1e-9) && up.reward == 0.0);
        // Torque beyond the bound is clipped: same next state as the bound itself.
        assert_eq!(
            a.step(&[0.2, 0.1, 0.0, 0.0], &[50.0]).next,
            a.step(&[0.2, 0.1, 0.0, 0.0], &[5.0]).next
        );
        // Velocities stay within bounds under full torque.
        let mut x = start;
        for _ in 0..200 {
            x = a.step(&x, &[5.0]).next;
            assert!(x[2].abs() <= MAX_VELOCITY[0] && x[3].abs() <= MAX_VELOCITY[1]);
            assert!((-PI..PI).contains(&x[0]) && (-PI..PI).contains(&x[1]));
        }
    }
}
