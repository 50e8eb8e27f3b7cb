//! The plant behind its ledger: every `reset` and `step` of [`super::train_env`] goes through
//! here, counted by use and timed.

use super::Env;
use crate::history::Transition;
use crate::plant::PlantSteps;
use crate::problem::Problem;
use std::time::Instant;

/// The plant with its ledger: steps by use and the time spent in it.
pub(super) struct Ledger<'e, E> {
    pub(super) env: &'e mut E,
    pub(super) steps: PlantSteps,
    pub(super) seconds: f64,
}

impl<E> Ledger<'_, E> {
    /// One episode of at most `steps` steps from `env.reset(seed)`, acting with `act`;
    /// `data` says whether its steps are data (else evaluation). Returns the transitions
    /// and the return.
    pub(super) fn episode<const S: usize, const A: usize>(
        &mut self,
        problem: &Problem<S, A>,
        seed: u64,
        steps: usize,
        data: bool,
        mut act: impl FnMut(&[f64; S]) -> [f64; A],
    ) -> Result<(Vec<Transition<S, A>>, f64), E::Error>
    where
        E: Env<S, A>,
    {
        let mut state = self.timed(|env| env.reset(seed))?;
        let mut out = Vec::with_capacity(steps);
        let mut total = 0.0;
        for _ in 0..steps {
            let a = problem.clip(&act(&state));
            let step = self.timed(|env| env.step(&a))?;
            match data {
                true => self.steps.data += 1,
                false => self.steps.evaluation += 1,
            }
            total += step.reward;
            let mut t = Transition {
                s: state,
                a,
                r: step.reward,
                next: step.observation,
                terminal: step.terminated,
            };
            crate::batch::wrap_angles(&mut t, &problem.angle_mask);
            out.push(t);
            if step.terminated || step.truncated {
                break;
            }
            state = t.next;
        }
        Ok((out, total))
    }

    /// A call of the plant, its time added to the ledger's.
    pub(super) fn timed<T>(&mut self, call: impl FnOnce(&mut E) -> T) -> T {
        let t0 = Instant::now();
        let out = call(self.env);
        self.seconds += t0.elapsed().as_secs_f64();
        out
    }
}
