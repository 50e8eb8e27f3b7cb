//! The learning problem: what FQI by AWR needs to know about a plant, without its dynamics.
//!
//! A built-in or user [`Task`] gives one with [`Problem::of`]; `lawer fit` builds one from the
//! command line (dims, bounds, angle dims, a given or selected bandwidth) for logged data of a
//! plant lawer has no model of.

use lawer_shared::kernel::Kernel;
use lawer_shared::settings::TaskSettings;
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
    /// The problem `task` poses, with the kernels of its `settings`.
    pub fn of<T: Task<S, A>>(task: &T, settings: &TaskSettings<S, A>) -> Self {
        Problem {
            id: task.id(),
            angle_mask: task.angle_mask(),
            state_bandwidth: settings.state_bandwidth,
            action_bandwidth: settings.action_bandwidth,
            action_low: task.action_low(),
            action_high: task.action_high(),
            gamma: task.gamma(),
        }
    }

    /// The kernels as the snapshot's identity records them: `D=d1,.. D_A=a1,..`.
    pub fn kernels_setting(&self) -> String {
        let list = |v: &[f64]| {
            v.iter()
                .map(|x| format!("{x}"))
                .collect::<Vec<_>>()
                .join(",")
        };
        format!(
            "D={} D_A={}",
            list(&self.state_bandwidth),
            list(&self.action_bandwidth)
        )
    }

    /// `a` clipped to the action bounds.
    pub fn clip(&self, a: &[f64; A]) -> [f64; A] {
        std::array::from_fn(|k| a[k].clamp(self.action_low[k], self.action_high[k]))
    }

    /// The state kernel `D` of eqs. 12-15.
    pub fn state_kernel(&self) -> Kernel<f64, S> {
        Kernel::from_bandwidth(&self.state_bandwidth, self.angle_mask)
    }

    /// The action kernel `D_A` of eq. 13.
    pub fn action_kernel(&self) -> Kernel<f64, A> {
        Kernel::from_bandwidth(&self.action_bandwidth, [false; A])
    }
}
