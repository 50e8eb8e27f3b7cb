//! Fitted Q-iteration (paper section 2, eqs. 1-2, and Algorithm 1), generic over how `Q` is
//! regressed and how `V` is estimated from it; LAWER ([`crate::lawer`]) and the CE baselines
//! ([`crate::baselines`]) run this one loop.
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
//! V lives on a fixed list of query states; `next[i]` says which query is `s'_i`.

use crate::history::Transition;

/// One FQI learner: eq. 2's regression and the V step that follows it.
pub trait FittedQ {
    /// Number of query states V lives on.
    fn queries(&self) -> usize;
    /// Eq. 2: fits `Q_{k+1}` to the targets `Q~_{k+1}(i)` of iteration `k`.
    fn fit(&mut self, iteration: usize, targets: &[f64]);
    /// `V_{k+1}` at every query state from the last fitted `Q_{k+1}` and `V_k`.
    fn values(&mut self, iteration: usize, v: &[f64]) -> Vec<f64>;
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

/// Runs `iterations` FQI iterations from `V_0 = 0` and returns `V_L` at the queries. With
/// `final_values` false the last V step is skipped (a learner that keeps its last `Q` needs
/// no `V_L`) and the returned V is `V_{L-1}`.
pub fn fitted_q_iteration(
    bellman: &Bellman<'_>,
    learner: &mut impl FittedQ,
    iterations: usize,
    final_values: bool,
) -> Vec<f64> {
    fitted_q_iteration_with(bellman, learner, iterations, final_values, |_| ())
}

/// [`fitted_q_iteration`], calling `done(k)` after iteration `k` (progress for long fits).
pub fn fitted_q_iteration_with(
    bellman: &Bellman<'_>,
    learner: &mut impl FittedQ,
    iterations: usize,
    final_values: bool,
    mut done: impl FnMut(usize),
) -> Vec<f64> {
    let mut v = vec![0.0; learner.queries()];
    for k in 0..iterations {
        learner.fit(k, &bellman.targets(&v));
        if final_values || k + 1 < iterations {
            v = learner.values(k, &v);
        }
        done(k);
    }
    v
}
