//! Dynamic puddle-world in `K = 2` or `3` dimensions (paper 5.3, docs/design.md "puddle-2d,
//! puddle-3d").
//!
//! State `(p in [0,1]^K, v in [-1,1]^K)`, force `f in [-2,2]^K`, `m = 1`, `dt = 0.1`:
//! `v' = clip(v + f dt, -1, 1)`, `p' = p + v' dt`; leaving `[0,1]^K` clips `p'`, zeroes `v'`
//! and costs an extra `-5`. The reward is
//! `-|p - g|^2 - 0.01 |f|^2 - 10 sum_puddles max(0, 0.1 - d) / 0.1`.

use crate::settings::TaskSettings;
use crate::task::{Step, Task, TaskId};

/// Control period (s).
pub const DT: f64 = 0.1;
/// Force bound per axis (N).
pub const MAX_FORCE: f64 = 2.0;
/// Velocity bound per axis.
pub const MAX_VELOCITY: f64 = 1.0;
/// Extra reward for a step that tries to leave the area.
pub const WALL_PENALTY: f64 = -5.0;
/// Capsule radius of the puddles.
pub const PUDDLE_RADIUS: f64 = 0.1;
/// The puddles' segments in the `(x, y)` plane (Boyan & Moore).
pub const PUDDLES: [[[f64; 2]; 2]; 2] =
    [[[0.10, 0.75], [0.45, 0.75]], [[0.45, 0.40], [0.45, 0.80]]];
/// The goal coordinate on every axis.
pub const GOAL: f64 = 0.9;

/// The puddle-world with `K` position dimensions.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Puddle<const K: usize>;

/// Distance from the point `(x, y)` to the segment `a`-`b`.
pub fn segment_distance(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let (dx, dy) = (b[0] - a[0], b[1] - a[1]);
    let len2 = dx * dx + dy * dy;
    let t = if len2 > 0.0 {
        (((p[0] - a[0]) * dx + (p[1] - a[1]) * dy) / len2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    let (ex, ey) = (p[0] - (a[0] + t * dx), p[1] - (a[1] + t * dy));
    libm::sqrt(ex * ex + ey * ey)
}

/// The puddle part of the reward at position `(x, y)`: `-10 sum max(0, 0.1 - d) / 0.1`.
pub fn puddle_penalty(xy: [f64; 2]) -> f64 {
    PUDDLES
        .iter()
        .map(|seg| {
            let d = segment_distance(xy, seg[0], seg[1]);
            -10.0 * (PUDDLE_RADIUS - d).max(0.0) / PUDDLE_RADIUS
        })
        .sum()
}

/// The unclipped next position and velocity of one axis under force `f` (already clipped).
fn axis_step(p: f64, v: f64, f: f64) -> (f64, f64) {
    let v_next = (v + f * DT).clamp(-MAX_VELOCITY, MAX_VELOCITY);
    (p + v_next * DT, v_next)
}

/// Whether one step from positions `p` and velocities `v` under force `f` (slices of length
/// `K`, the force already clipped) tries to leave `[0, 1]^K`: the wall event of docs/design.md
/// (`p'` clipped, `v' = 0`, an extra reward of [`WALL_PENALTY`]).
pub fn leaves_area(p: &[f64], v: &[f64], f: &[f64]) -> bool {
    p.iter()
        .zip(v)
        .zip(f)
        .any(|((&p, &v), &f)| !(0.0..=1.0).contains(&axis_step(p, v, f).0))
}

/// One step on positions `p` and velocities `v` (slices of length `K`) under force `f`
/// (already clipped); writes the next state into `p_out`, `v_out` and returns the reward.
fn step_k(p: &[f64], v: &[f64], f: &[f64], p_out: &mut [f64], v_out: &mut [f64]) -> f64 {
    let mut dist2 = 0.0;
    let mut force2 = 0.0;
    for k in 0..p.len() {
        dist2 += (p[k] - GOAL) * (p[k] - GOAL);
        force2 += f[k] * f[k];
        (p_out[k], v_out[k]) = axis_step(p[k], v[k], f[k]);
    }
    let left = leaves_area(p, v, f);
    let mut reward = -dist2 - 0.01 * force2 + puddle_penalty([p[0], p[1]]);
    if left {
        for k in 0..p.len() {
            p_out[k] = p_out[k].clamp(0.0, 1.0);
            v_out[k] = 0.0;
        }
        reward += WALL_PENALTY;
    }
    reward
}

macro_rules! puddle_task {
    ($k:literal, $s:literal, $id:expr, $bw:expr, $abw:expr, $cap:expr) => {
        impl Puddle<$k> {
            /// The paper's kernels, `L = 50` and 20 + 20 episodes per collection; the history
            /// is capped lower than elsewhere because the box is small against the kernels
            /// (nearly every pair of states is within the cut-off).
            pub const SETTINGS: TaskSettings<$s, $k> = TaskSettings {
                state_bandwidth: $bw,
                action_bandwidth: $abw,
                fqi_iterations: 50,
                episodes_per_cycle: (20, 20),
                max_transitions: $cap,
            };
        }

        impl Task<$s, $k> for Puddle<$k> {
            fn id(&self) -> TaskId {
                $id
            }
            fn angle_mask(&self) -> [bool; $s] {
                [false; $s]
            }
            fn action_low(&self) -> [f64; $k] {
                [-MAX_FORCE; $k]
            }
            fn action_high(&self) -> [f64; $k] {
                [MAX_FORCE; $k]
            }
            fn episode_steps(&self) -> usize {
                50
            }
            fn fixed_start(&self) -> [f64; $s] {
                let mut s = [0.0; $s];
                s[..$k].fill(0.2);
                s
            }
            fn random_start(&self, u: &[f64; $s]) -> [f64; $s] {
                let mut s = [0.0; $s];
                s[..$k].copy_from_slice(&u[..$k]);
                s
            }
            fn step(&self, s: &[f64; $s], a: &[f64; $k]) -> Step<$s> {
                let f = self.clip_action(a);
                let mut next = [0.0; $s];
                let (p_out, v_out) = next.split_at_mut($k);
                let reward = step_k(&s[..$k], &s[$k..], &f, p_out, v_out);
                Step { next, reward }
            }
            fn forbidden(&self, s: &[f64; $s]) -> bool {
                in_puddle([s[0], s[1]])
            }
            fn at_goal(&self, s: &[f64; $s]) -> bool {
                let d2: f64 = s[..$k].iter().map(|p| (p - GOAL) * (p - GOAL)).sum();
                libm::sqrt(d2) < 0.1
            }
        }
    };
}

puddle_task!(
    2,
    4,
    TaskId::Puddle2d,
    [10.0, 10.0, 2.5, 2.5],
    [2.5, 2.5],
    5_000
);
puddle_task!(
    3,
    6,
    TaskId::Puddle3d,
    [8.0, 8.0, 8.0, 2.0, 2.0, 2.0],
    [1.0, 1.0, 1.0],
    3_000
);

/// Whether position `(x, y)` lies inside a puddle.
pub fn in_puddle(xy: [f64; 2]) -> bool {
    PUDDLES
        .iter()
        .any(|seg| segment_distance(xy, seg[0], seg[1]) < PUDDLE_RADIUS)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn puddle_distances_at_known_points() {
        // On the horizontal segment, above its middle, beyond its end.
        assert!(segment_distance([0.3, 0.75], PUDDLES[0][0], PUDDLES[0][1]).abs() < 1e-12);
        assert!((segment_distance([0.3, 0.8], PUDDLES[0][0], PUDDLES[0][1]) - 0.05).abs() < 1e-12);
        assert!((segment_distance([0.0, 0.75], PUDDLES[0][0], PUDDLES[0][1]) - 0.1).abs() < 1e-12);
        // Beyond the end of the vertical segment: distance to the end point.
        let d = segment_distance([0.48, 0.36], PUDDLES[1][0], PUDDLES[1][1]);
        assert!((d - 0.05).abs() < 1e-12, "{d}");
        // Penalties: centre of a puddle -10, half-way to its rim -5, outside 0, and where
        // the two capsules overlap both count.
        assert!((puddle_penalty([0.3, 0.75]) + 10.0).abs() < 1e-12);
        assert!((puddle_penalty([0.3, 0.8]) + 5.0).abs() < 1e-12);
        assert_eq!(puddle_penalty([0.8, 0.2]), 0.0);
        assert!((puddle_penalty([0.45, 0.75]) + 20.0).abs() < 1e-12);
        assert!(in_puddle([0.45, 0.5]) && !in_puddle([0.7, 0.5]));
    }

    #[test]
    fn leaving_the_area_is_the_step_that_pays_the_wall_penalty() {
        // 0.95 + (0.5 + 0.2) 0.1 = 1.02 leaves; 0.95 + 0.3 0.1 = 0.98 does not; the velocity
        // bound applies first (0.95 + 1.0 0.1 = 1.05 from v 0.95, f 2).
        assert!(leaves_area(&[0.5, 0.95], &[0.0, 0.5], &[0.0, 2.0]));
        assert!(!leaves_area(&[0.5, 0.95], &[0.0, 0.3], &[0.0, 0.0]));
        assert!(leaves_area(
            &[0.02, 0.5, 0.5],
            &[-0.3, 0.0, 0.0],
            &[0.0, 0.0, 0.0]
        ));
        // Against the step itself on a grid near the walls: the penalty is paid exactly when
        // `leaves_area` says so.
        let w = Puddle::<2>;
        for i in 0..=20 {
            for j in 0..=8 {
                let (p, v, f) = (
                    0.9 + 0.005 * i as f64,
                    -1.0 + 0.25 * j as f64,
                    2.0 - 0.5 * j as f64,
                );
                let s = [0.8, p, 0.0, v];
                let a = [0.0, f];
                let plain = -((0.8f64 - GOAL).powi(2) + (p - GOAL).powi(2)) - 0.01 * f * f;
                let paid = (w.step(&s, &a).reward - plain).abs() > 1.0;
                assert_eq!(
                    paid,
                    leaves_area(&[0.8, p], &[0.0, v], &a),
                    "p {p} v {v} f {f}"
                );
            }
        }
    }

    #[test]
    fn reward_and_out_of_area_penalty() {
        let w = Puddle::<2>;
        // Inside, away from puddles: -|p-g|^2 - 0.01|f|^2.
        let s = w.step(&[0.5, 0.2, 0.0, 0.0], &[1.0, -2.0]);
        let expected = -(0.16 + 0.49) - 0.01 * 5.0;
        assert!((s.reward - expected).abs() < 1e-12, "{}", s.reward);
        assert!((s.next[2] - 0.1).abs() < 1e-12 && (s.next[3] + 0.2).abs() < 1e-12);
        assert!((s.next[0] - 0.51).abs() < 1e-12 && (s.next[1] - 0.18).abs() < 1e-12);
        // Leaving through the left wall: clipped, stopped, -5.
        let s = w.step(&[0.05, 0.5, -1.0, 0.3], &[-2.0, 0.0]);
        assert_eq!([s.next[0], s.next[2], s.next[3]], [0.0, 0.0, 0.0]);
        assert!((s.next[1] - 0.53).abs() < 1e-12);
        let expected = -(0.85f64.powi(2) + 0.16) - 0.01 * 4.0 - 5.0;
        assert!((s.reward - expected).abs() < 1e-12, "{}", s.reward);
        // Force is clipped to 2 and velocity to 1.
        let s = w.step(&[0.5, 0.5, 0.95, 0.0], &[10.0, 0.0]);
        assert_eq!(s.next[2], 1.0);
        // 3-D: same capsules for every z; z enters the goal distance.
        let w3 = Puddle::<3>;
        let s = w3.step(&[0.3, 0.75, 0.9, 0.0, 0.0, 0.0], &[0.0; 3]);
        let expected = -(0.36 + 0.0225) - 10.0;
        assert!((s.reward - expected).abs() < 1e-12, "{}", s.reward);
        assert_eq!(w3.fixed_start(), [0.2, 0.2, 0.2, 0.0, 0.0, 0.0]);
        assert!(w3.at_goal(&[0.9, 0.9, 0.85, 0.0, 0.0, 0.0]));
    }
}
