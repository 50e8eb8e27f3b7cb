//! The learning problem: what FQI by AWR needs to know about a plant, without its dynamics.
//!
//! A built-in or user [`Task`] gives one with [`Problem::of`]; `lawer fit` builds one from the
//! command line (dims, bounds, angle dims, a given or selected bandwidth) for logged data of a
//! plant lawer has no model of.

use lawer_shared::{Task, TaskId};

/// Dims, bounds, kernels and discount of a batch RL problem with `S` state and `A` action dims.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Problem<const S: usize, const A: usize> {
    /// The task the snapshot names ([`TaskId::Custom`] for a plant lawer does not know).
    pub id: TaskId,
    /// Which state components are angles.
    pub angle_mask: [bool; S],
    /// Diagonal of the state kernel matrix `D` (paper eq. 13-15).
    pub state_bandwidth: [f64; S],
    /// Diagonal of the action kernel matrix `D_A` (eq. 13).
    pub action_bandwidth: [f64; A],
    /// Lower action bounds.
    pub action_low: [f64; A],
    /// Upper action bounds.
    pub action_high: [f64; A],
    /// Discount factor.
    pub gamma: f64,
}

impl<const S: usize, const A: usize> Problem<S, A> {
    /// The problem `task` poses, with the task's own kernels.
    pub fn of<T: Task<S, A>>(task: &T) -> Self {
        Problem {
            id: task.id(),
            angle_mask: task.angle_mask(),
            state_bandwidth: task.state_bandwidth(),
            action_bandwidth: task.action_bandwidth(),
            action_low: task.action_low(),
            action_high: task.action_high(),
            gamma: task.gamma(),
        }
    }
}
