//! The task interface every plant implements, and the ids of the built-in tasks.
//!
//! Conventions (docs/design.md): `r_t = r(s_t, a_t)` plus any event penalty of that step; actions
//! are clipped to their bounds before use; angles are wrapped to `[-pi, pi)`; `gamma = 0.99`.

/// The tasks a snapshot can name: the built-in tasks of the paper (section 5), as named on
/// the command line, and [`TaskId::Custom`] for a plant lawer does not know (a user's own
/// [`Task`] or a policy fitted from logged data).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum TaskId {
    /// Pendulum swing-up with torque cost `c2 = 0.005` (paper 5.1).
    Pendulum,
    /// Pendulum swing-up with torque cost `c2 = 0.025` (paper 5.1).
    PendulumC2,
    /// Acrobot swing-up (paper 5.2).
    Acrobot,
    /// Dynamic puddle-world in two dimensions (paper 5.3).
    Puddle2d,
    /// Dynamic puddle-world in three dimensions (paper 5.3).
    Puddle3d,
    /// A plant defined outside lawer: a user's own [`Task`] or a policy fitted from logged
    /// transitions. Its snapshot carries the dims, bounds and kernel like any other; there is
    /// no built-in plant to run it on.
    Custom,
}

impl TaskId {
    /// Every built-in task, in the order of the paper ([`TaskId::Custom`] is not one).
    pub const ALL: [TaskId; 5] = [
        TaskId::Pendulum,
        TaskId::PendulumC2,
        TaskId::Acrobot,
        TaskId::Puddle2d,
        TaskId::Puddle3d,
    ];

    /// The command-line name of the task.
    pub fn name(self) -> &'static str {
        match self {
            TaskId::Pendulum => "pendulum",
            TaskId::PendulumC2 => "pendulum-c2-0.025",
            TaskId::Acrobot => "acrobot",
            TaskId::Puddle2d => "puddle-2d",
            TaskId::Puddle3d => "puddle-3d",
            TaskId::Custom => "custom",
        }
    }

    /// Parses a command-line name.
    pub fn from_name(name: &str) -> Option<TaskId> {
        TaskId::ALL
            .into_iter()
            .chain([TaskId::Custom])
            .find(|t| t.name() == name)
    }

    /// The byte that identifies the task in a snapshot.
    pub fn code(self) -> u8 {
        match self {
            TaskId::Pendulum => 1,
            TaskId::PendulumC2 => 2,
            TaskId::Acrobot => 3,
            TaskId::Puddle2d => 4,
            TaskId::Puddle3d => 5,
            TaskId::Custom => 0,
        }
    }

    /// The task a snapshot byte names, if any.
    pub fn from_code(code: u8) -> Option<TaskId> {
        TaskId::ALL
            .into_iter()
            .chain([TaskId::Custom])
            .find(|t| t.code() == code)
    }

    /// `(state dims, action dims)` of a built-in task; `None` for [`TaskId::Custom`], whose
    /// dims are whatever its snapshot says.
    pub fn dims(self) -> Option<(usize, usize)> {
        match self {
            TaskId::Pendulum | TaskId::PendulumC2 => Some((2, 1)),
            TaskId::Acrobot => Some((4, 1)),
            TaskId::Puddle2d => Some((4, 2)),
            TaskId::Puddle3d => Some((6, 3)),
            TaskId::Custom => None,
        }
    }
}

/// The outcome of one control step.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Step<const S: usize> {
    /// The next state `s_{t+1}` (angles wrapped).
    pub next: [f64; S],
    /// The reward `r(s_t, a_t)` plus any event penalty of the step.
    pub reward: f64,
}

/// A plant with `S` state and `A` action dimensions: its dynamics, reward, bounds, starts and
/// episode length. How it is learned (kernels, `L`, episodes per collection) is data beside
/// it, a [`crate::settings::TaskSettings`]. Implement this trait to add a task of your own.
pub trait Task<const S: usize, const A: usize>: Sync {
    /// The task's id, stored in snapshots.
    fn id(&self) -> TaskId;
    /// Which state components are angles (wrapped, compared by wrapped difference).
    fn angle_mask(&self) -> [bool; S];
    /// Lower action bounds.
    fn action_low(&self) -> [f64; A];
    /// Upper action bounds.
    fn action_high(&self) -> [f64; A];
    /// Steps per episode.
    fn episode_steps(&self) -> usize;
    /// The discount factor.
    fn gamma(&self) -> f64 {
        0.99
    }
    /// The fixed start of the evaluation episode.
    fn fixed_start(&self) -> [f64; S];
    /// A random start, given `S` independent samples of `U[0, 1)`.
    fn random_start(&self, uniform: &[f64; S]) -> [f64; S];
    /// Advances the plant by one control step with action `a` (clipped to the bounds).
    fn step(&self, s: &[f64; S], a: &[f64; A]) -> Step<S>;
    /// Whether a state counts as the task's goal region (used by tests and reports).
    fn at_goal(&self, s: &[f64; S]) -> bool;
    /// The unstable equilibrium the task asks a controller to hold, if it has one (the
    /// upright of the swing-up tasks, at rest): where a learner may place a balancing
    /// feedback. `None` by default.
    fn set_point(&self) -> Option<[f64; S]> {
        None
    }
    /// Whether a state is one the task says to avoid (a puddle): a trial that enters one is
    /// no success, and `lawer-safe`'s offline scores fail an episode there. None by default.
    fn forbidden(&self, s: &[f64; S]) -> bool {
        let _ = s;
        false
    }

    /// Clips an action to the task's bounds.
    fn clip_action(&self, a: &[f64; A]) -> [f64; A] {
        let (lo, hi) = (self.action_low(), self.action_high());
        let mut out = *a;
        for k in 0..A {
            out[k] = out[k].clamp(lo[k], hi[k]);
        }
        out
    }
}
