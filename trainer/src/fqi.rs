//! Fitted Q-iteration (paper section 2, eqs. 1-2, and Algorithm 1), generic over the
//! Q-regressor and the V-estimate.
//!
//! ```text
//! V_0 = 0
//! for k in 0..L:
//!     Q~_{k+1}(i) = r_i + gamma V_k(s'_i)            (eq. 1, V_k replacing max_a' Q_k)
//!     Q_{k+1}     = Regress(D_k)                      (eq. 2)
//!     V_{k+1}     = Estimate(Q_{k+1}, V_k)            (greedy max for CE baselines,
//!                                                      advantage-weighted regression for LAWER)
//! ```
//!
//! V lives on a fixed list of query states: the `N` data states first, then the next states
//! that are not data states; `next[i]` says which query is `s'_i`.

use crate::data::Transition;

/// Eq. 2: fits Q to the targets and returns it at the data's own `(s_i, a_i)`.
pub trait QRegressor {
    /// `Q_{k+1}(s_i, a_i)` for every data point, from the targets `Q~_{k+1}(i)`.
    fn regress(&self, targets: &[f64]) -> Vec<f64>;
}

/// What a V-estimate returns: V at every query state, and the (log) weights of the data under
/// the improved policy.
#[derive(Clone, Debug, PartialEq)]
pub struct VEstimate {
    /// `V_{k+1}` at every query state.
    pub v: Vec<f64>,
    /// `ln u_i` per data point (LAWER's advantage weights; zero for greedy estimates).
    pub log_weights: Vec<f64>,
}

/// The policy-improvement / V step.
pub trait VEstimator {
    /// `V_{k+1}` from `Q_{k+1}` at the data and `V_k` at the queries.
    fn estimate(&self, q: &[f64], v: &[f64]) -> VEstimate;
    /// Number of query states.
    fn queries(&self) -> usize;
}

/// The owned half of [`Bellman`]: rewards and terminal flags of a history.
#[derive(Clone, Debug, PartialEq)]
pub struct Rewards {
    /// `r_i`.
    pub rewards: Vec<f64>,
    /// Whether `s'_i` is terminal.
    pub terminal: Vec<bool>,
}

impl Rewards {
    /// The rewards and terminal flags of `data`.
    pub fn of<const S: usize, const A: usize>(data: &[Transition<S, A>]) -> Self {
        Rewards {
            rewards: data.iter().map(|t| t.r).collect(),
            terminal: data.iter().map(|t| t.terminal).collect(),
        }
    }

    /// The Bellman targets over these rewards, with next-state query indices `next`.
    pub fn bellman<'a>(&'a self, next: &'a [usize], gamma: f64) -> Bellman<'a> {
        Bellman {
            rewards: &self.rewards,
            next,
            terminal: &self.terminal,
            gamma,
        }
    }
}

/// The Bellman targets' ingredients.
#[derive(Clone, Copy, Debug)]
pub struct Bellman<'a> {
    /// `r_i`.
    pub rewards: &'a [f64],
    /// Query index of `s'_i`.
    pub next: &'a [usize],
    /// Whether `s'_i` is terminal.
    pub terminal: &'a [bool],
    /// Discount factor.
    pub gamma: f64,
}

impl Bellman<'_> {
    /// Eq. 1: `r_i + gamma V(s'_i)` (just `r_i` at a terminal `s'_i`).
    pub fn targets(&self, v: &[f64]) -> Vec<f64> {
        (0..self.rewards.len())
            .map(|i| {
                if self.terminal[i] {
                    self.rewards[i]
                } else {
                    self.rewards[i] + self.gamma * v[self.next[i]]
                }
            })
            .collect()
    }
}

/// The result of an FQI run.
#[derive(Clone, Debug, PartialEq)]
pub struct FqiOutcome {
    /// `V_L` at the query states.
    pub v: Vec<f64>,
    /// `Q_L` at the data.
    pub q: Vec<f64>,
    /// `ln u_i` of the last iteration.
    pub log_weights: Vec<f64>,
}

/// Runs `iterations` FQI iterations from `V_0 = 0`; `on_iteration` is called after each.
pub fn fitted_q_iteration(
    bellman: &Bellman<'_>,
    regressor: &impl QRegressor,
    estimator: &impl VEstimator,
    iterations: usize,
    mut on_iteration: impl FnMut(usize),
) -> FqiOutcome {
    let mut v = vec![0.0; estimator.queries()];
    let mut q = vec![0.0; bellman.rewards.len()];
    let mut log_weights = vec![0.0; bellman.rewards.len()];
    for k in 0..iterations {
        q = regressor.regress(&bellman.targets(&v));
        let est = estimator.estimate(&q, &v);
        v = est.v;
        log_weights = est.log_weights;
        on_iteration(k);
    }
    FqiOutcome { v, q, log_weights }
}
