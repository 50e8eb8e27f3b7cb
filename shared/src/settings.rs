//! The learning settings of a task: data that sits next to each plant, apart from its
//! dynamics ([`crate::Task`] says what the plant does; this says how the paper learns it).
//!
//! The kernels, `L` and the episodes per collection are the paper's (section 5, see
//! docs/design.md "Tasks"); the history cap is lawer's local-forgetting bound (section 4.1).

/// How LAWER and the baselines learn a task with `S` state and `A` action dims.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct TaskSettings<const S: usize, const A: usize> {
    /// The diagonal of the state kernel matrix `D`.
    pub state_bandwidth: [f64; S],
    /// The diagonal of the action kernel matrix `D_A`.
    pub action_bandwidth: [f64; A],
    /// FQI iterations `L` per data collection.
    pub fqi_iterations: usize,
    /// Episodes per data collection: `(from the fixed start, from random starts)`.
    pub episodes_per_cycle: (usize, usize),
    /// Transitions local forgetting keeps in all.
    pub max_transitions: usize,
}

/// The history cap of a task whose kernels cover its state space sparsely.
pub const DEFAULT_MAX_TRANSITIONS: usize = 12_000;
