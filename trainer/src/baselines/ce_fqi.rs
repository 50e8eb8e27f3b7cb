//! FQI with cross-entropy maximisation (eqs. 1-2 with `V_k(s') = max_a Q_k(s', a)` found by
//! [`CrossEntropy`]): the CE baselines' learner in [`crate::fqi`]'s loop.

use super::ce::CrossEntropy;
use super::q_model::QModel;
use super::stream;
use crate::fqi::{fitted_q_iteration, FittedQ, Rewards};
use crate::history::Transition;
use rayon::prelude::*;

/// The CE learner: `fit(targets, k)` regresses one iteration's targets into a [`QModel`];
/// `V(s'_i)` is the CE maximum of the last model at every next state.
struct CeLearner<'a, const S: usize, const A: usize, M, F> {
    data: &'a [Transition<S, A>],
    low: [f64; A],
    high: [f64; A],
    ce: CrossEntropy,
    seed: u64,
    fit: F,
    model: Option<M>,
}

impl<const S: usize, const A: usize, M, F> FittedQ for CeLearner<'_, S, A, M, F>
where
    M: QModel<S, A>,
    F: FnMut(&[f64], usize) -> M,
{
    fn queries(&self) -> usize {
        self.data.len()
    }

    fn fit(&mut self, iteration: usize, targets: &[f64]) {
        self.model = Some((self.fit)(targets, iteration));
    }

    /// `max_a Q_{k+1}(s'_i, a)` with the random stream of `(seed, k + 1, i)`; terminal next
    /// states are not searched (the Bellman target ignores them).
    fn values(&mut self, iteration: usize, _v: &[f64]) -> Vec<f64> {
        let Some(model) = &self.model else {
            return vec![0.0; self.data.len()];
        };
        let (low, high, ce, seed) = (&self.low, &self.high, &self.ce, self.seed);
        self.data
            .par_iter()
            .enumerate()
            .map(|(i, t)| {
                if t.terminal {
                    return 0.0;
                }
                let q = model.at_state(&t.next);
                let mut rng = stream(seed, iteration as u64 + 1, i as u64);
                ce.maximise(low, high, &mut rng, |a| q(a)).1
            })
            .collect()
    }
}

/// FQI with CE maximisation: `Q_1` fits the rewards, then `Q_{k+1}` fits
/// `r_i + gamma max_a Q_k(s'_i, a)`; `fit(targets, k)` regresses one iteration's targets.
#[allow(clippy::too_many_arguments)]
pub fn ce_fqi<const S: usize, const A: usize, M: QModel<S, A>>(
    data: &[Transition<S, A>],
    gamma: f64,
    low: &[f64; A],
    high: &[f64; A],
    ce: &CrossEntropy,
    iterations: usize,
    seed: u64,
    fit: impl FnMut(&[f64], usize) -> M,
) -> M {
    let rewards = Rewards::of(data);
    let next: Vec<usize> = (0..data.len()).collect();
    let bellman = rewards.bellman(&next, gamma);
    let mut learner = CeLearner {
        data,
        low: *low,
        high: *high,
        ce: *ce,
        seed,
        fit,
        model: None,
    };
    fitted_q_iteration(&bellman, &mut learner, iterations.max(1), false);
    match learner.model {
        Some(m) => m,
        None => unreachable!("at least one FQI iteration fits a model"),
    }
}
