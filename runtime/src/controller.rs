//! The simulated controller loop: the policy closes the loop over a plant from
//! [`lawer_shared`], exactly as firmware would (f32 policy, f64 plant).

use crate::{EvalError, Policy, PolicyOutput, QuantizedPolicy, Trace};
use lawer_shared::{episode, Task};

/// A policy the loop can fly: the `f32` [`Policy`] or the fixed-point [`QuantizedPolicy`].
pub trait Evaluate<const S: usize, const A: usize> {
    /// Eq. 15 at `state` (mean action, std and total kernel weight), and how the evaluation
    /// went through the snapshot's index.
    fn evaluate_traced(&self, state: &[f32; S])
        -> Result<(PolicyOutput<f32, A>, Trace), EvalError>;

    /// The content digest of the snapshot it was loaded from (SHA-256, computed on each call).
    fn content_digest(&self) -> [u8; 32];

    /// Eq. 15 at `state`: mean action, std and total kernel weight.
    fn evaluate(&self, state: &[f32; S]) -> Result<PolicyOutput<f32, A>, EvalError> {
        self.evaluate_traced(state).map(|(out, _)| out)
    }
}

impl<const S: usize, const A: usize> Evaluate<S, A> for Policy<'_, S, A> {
    fn evaluate_traced(
        &self,
        state: &[f32; S],
    ) -> Result<(PolicyOutput<f32, A>, Trace), EvalError> {
        Policy::evaluate_traced(self, state)
    }

    fn content_digest(&self) -> [u8; 32] {
        Policy::content_digest(self)
    }
}

impl<const S: usize, const A: usize> Evaluate<S, A> for QuantizedPolicy<'_, S, A> {
    fn evaluate_traced(
        &self,
        state: &[f32; S],
    ) -> Result<(PolicyOutput<f32, A>, Trace), EvalError> {
        QuantizedPolicy::evaluate_traced(self, state)
    }

    fn content_digest(&self) -> [u8; 32] {
        QuantizedPolicy::content_digest(self)
    }
}

/// Default support threshold: a step whose total kernel weight `sum_j w_j(s)` is below this
/// counts as outside the data (the state is farther than about one kernel width from every
/// support point).
pub const DEFAULT_SUPPORT_THRESHOLD: f32 = 0.5;

/// The outcome of one episode.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Episode<const S: usize> {
    /// Steps run.
    pub steps: usize,
    /// Undiscounted sum of rewards.
    pub total_return: f64,
    /// Steps whose total kernel weight was below the threshold.
    pub low_support_steps: usize,
    /// The state after the last step.
    pub final_state: [f64; S],
    /// Steps, counted from the end, that the plant has spent in its goal region.
    pub steps_at_goal_at_end: usize,
}

/// Runs one exploration-free episode (mean action) of `steps` steps from `start`.
pub fn run_episode<T, P, const S: usize, const A: usize>(
    policy: &P,
    task: &T,
    start: [f64; S],
    steps: usize,
    support_threshold: f32,
) -> Result<Episode<S>, EvalError>
where
    T: Task<S, A>,
    P: Evaluate<S, A>,
{
    let mut ep = Episode {
        steps: 0,
        total_return: 0.0,
        low_support_steps: 0,
        final_state: start,
        steps_at_goal_at_end: 0,
    };
    let mut low_support = 0;
    ep.final_state = episode::run(
        task,
        start,
        steps,
        |state| {
            let out = policy.evaluate(&state.map(|x| x as f32))?;
            if out.kernel_weight < support_threshold {
                low_support += 1;
            }
            Ok(out.mean.map(f64::from))
        },
        |step| {
            ep.total_return += step.reward;
            ep.steps += 1;
            if task.at_goal(&step.next) {
                ep.steps_at_goal_at_end += 1;
            } else {
                ep.steps_at_goal_at_end = 0;
            }
        },
    )?;
    ep.low_support_steps = low_support;
    Ok(ep)
}
