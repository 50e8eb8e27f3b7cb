//! LAWER: locally-advantage-weighted regression inside FQI (paper section 4, Algorithm 1).
//!
//! - eq. 12: `m_A(s_i)`, `sigma_A(s_i)` as kernel-weighted mean and std of the advantages
//!   `A(j) = Q_{k+1}(j) - V_k(s_j)` of the state neighbours; [`log_advantage_weight`] then
//!   gives `ln u_i = tau (A(i) - m_A(s_i)) / sigma_A(s_i)` (eq. 11's weighting).
//! - eq. 13: the LWR Q-function over `[1, s, a]` with weights `w_i(s) w_i^a(a)`; queried only
//!   at the data's own `(s_i, a_i)`, so with fixed data it is a fixed linear smoother, the
//!   sparse hat matrix built once per FQI run ([`q_smoother_row`]).
//! - eq. 14: `V_{k+1}(s)`, the local ridge regression of `Q_{k+1}` on `[1, s]` with weights
//!   `w_i(s) u_i`, bounded by `max Q_{k+1}(i)` over neighbours with `w_i(s) > 0.001`
//!   ([`awr_value`]).
//!
//! The fast path ([`SparseLawer`]) drops kernel weights below a cut-off and reuses the
//! neighbour lists and the Q smoother for all `L` iterations (design.md, cost note); where
//! no state component is an angle, eq. 14 sums per-point products ([`crate::moments`])
//! instead of calling [`awr_value`];
//! [`crate::dense`] runs the same functions over all pairs as a reference.

use crate::data::Transition;
use crate::fqi::{fitted_q_iteration, FqiOutcome, QRegressor, Rewards, VEstimate, VEstimator};
use crate::moments::MomentFeatures;
use crate::neighbours::{GridIndex, NeighbourLists};
use lawer_shared::kernel::Kernel;
use lawer_shared::ridge::LocalRidge;
use rayon::prelude::*;
use std::collections::HashMap;

/// The kernel weight below which a neighbour does not bound V (eq. 14's `w_i(s) > 0.001`).
pub const BOUND_WEIGHT: f64 = 0.001;

/// Settings of the LAWER regressors.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LawerConfig {
    /// Greediness `tau` of the soft-max policy (eq. 11).
    pub tau: f64,
    /// Kernel weights below this are dropped (fast path).
    pub cutoff: f64,
    /// Ridge of the Q smoother (eq. 13), relative to the local weight mass.
    pub ridge_q: f64,
    /// Ridge of the V regression (eq. 14), relative to the local weight mass.
    pub ridge_v: f64,
    /// Ridge of the policy mean (eq. 15), relative to the local weight mass.
    pub ridge_policy: f64,
    /// Normalised advantages are clamped to `[-max_abar, max_abar]` before `exp`.
    pub max_abar: f64,
}

impl Default for LawerConfig {
    fn default() -> Self {
        LawerConfig {
            tau: 4.0,
            cutoff: 1e-3,
            ridge_q: 1e-2,
            ridge_v: 1e-2,
            ridge_policy: 1e-2,
            max_abar: 10.0,
        }
    }
}

/// Eqs. 11-12: `ln u_i = tau * clamp((A(i) - m_A) / sigma_A)` where `m_A`, `sigma_A` are the
/// mean and std of the neighbours' advantages under the weights `w_ij`.
pub fn log_advantage_weight(
    config: &LawerConfig,
    own: f64,
    neighbours: impl Iterator<Item = (f64, f64)> + Clone,
) -> f64 {
    let (mut sw, mut sa) = (0.0, 0.0);
    for (w, a) in neighbours.clone() {
        sw += w;
        sa += w * a;
    }
    if sw <= 0.0 {
        return 0.0;
    }
    let mean = sa / sw;
    let var = neighbours
        .map(|(w, a)| w * (a - mean) * (a - mean))
        .sum::<f64>()
        / sw;
    let sd = var.sqrt();
    let abar = if sd > 1e-12 { (own - mean) / sd } else { 0.0 };
    config.tau * abar.clamp(-config.max_abar, config.max_abar)
}

/// Eq. 14 at one query: the ridge regression of `q_j` on the scaled differences `z_j` with
/// weights `w_j u_j`, bounded by the largest `q_j` with `w_j > 0.001`. `None` without data.
pub fn awr_value<const S: usize>(
    ridge: f64,
    neighbours: impl Iterator<Item = (f64, f64, [f64; S], f64)>,
) -> Option<f64> {
    let mut reg = LocalRidge::<f64, S, 1>::new();
    let mut bound = f64::NEG_INFINITY;
    for (w, u, z, q) in neighbours {
        reg.push(w * u, &z, &[q]);
        if w > BOUND_WEIGHT {
            bound = bound.max(q);
        }
    }
    let fit = reg.solve(ridge)?;
    Some(if bound.is_finite() {
        fit.intercept[0].min(bound)
    } else {
        fit.intercept[0]
    })
}

/// Joins a state difference and an action difference into one `[s, a]` input.
pub fn join<const S: usize, const A: usize, const SA: usize>(
    z: &[f64; S],
    za: &[f64; A],
) -> [f64; SA] {
    assert_eq!(SA, S + A, "SA must be S + A");
    std::array::from_fn(|k| if k < S { z[k] } else { za[k - S] })
}

/// Eq. 13 at one data point: the hat-matrix row `(j, h_ij)` of the LWR Q-function over
/// `[1, s, a]` with weights `w_j(s) w_j^a(a)`, keeping weights of at least `min_weight`.
pub fn q_smoother_row<const SA: usize>(
    ridge: f64,
    min_weight: f64,
    neighbours: impl Iterator<Item = (u32, f64, [f64; SA])> + Clone,
) -> Vec<(u32, f64)> {
    let mut reg = LocalRidge::<f64, SA, 0>::new();
    for (_, w, d) in neighbours.clone() {
        if w >= min_weight {
            reg.push(w, &d, &[]);
        }
    }
    match reg.smoother(ridge) {
        None => Vec::new(),
        Some(sm) => neighbours
            .filter(|(_, w, _)| *w >= min_weight)
            .map(|(j, w, d)| (j, sm.coefficient(w, &d)))
            .collect(),
    }
}

/// [`q_smoother_row`] at data point `i`, given its state neighbours (indices and weights
/// `w_j(s_i)`): the joint weight is `w_j(s_i) w_j^a(a_i)` over the scaled `[s, a]` differences.
pub fn q_smoother_row_at<const S: usize, const A: usize, const SA: usize>(
    config: &LawerConfig,
    data: &[Transition<S, A>],
    i: usize,
    (index, weight): (&[u32], &[f64]),
    state_kernel: &Kernel<f64, S>,
    action_kernel: &Kernel<f64, A>,
) -> Vec<(u32, f64)> {
    let (s_i, a_i) = (&data[i].s, &data[i].a);
    let nb = index.iter().zip(weight).map(|(&j, &ws)| {
        let t = &data[j as usize];
        let z = state_kernel.scaled_difference(&t.s, s_i);
        let za = action_kernel.scaled_difference(&t.a, a_i);
        let w = ws * (-action_kernel.distance2(&za)).exp();
        (j, w, join::<S, A, SA>(&z, &za))
    });
    q_smoother_row::<SA>(config.ridge_q, config.cutoff, nb)
}

/// The value given to a query with no neighbour within the cut-off: the discounted sum of
/// the worst reward forever, `min_i r_i / (1 - gamma)` (pessimistic, so it never attracts
/// the policy).
pub fn pessimistic_value<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    gamma: f64,
) -> f64 {
    data.iter().map(|t| t.r).fold(0.0f64, f64::min) / (1.0 - gamma)
}

/// The query states of an FQI run: the data states, then each next state that is not
/// (bit for bit) a data state; `next[i]` is the query index of `s'_i`.
#[derive(Clone, Debug, PartialEq)]
pub struct Queries<const S: usize> {
    /// Query states.
    pub states: Vec<[f64; S]>,
    /// Query index of every transition's next state.
    pub next: Vec<usize>,
}

impl<const S: usize> Queries<S> {
    /// Builds the query list of `data`.
    pub fn of<const A: usize>(data: &[Transition<S, A>]) -> Self {
        let key = |s: &[f64; S]| s.map(f64::to_bits);
        let mut states: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let mut index: HashMap<[u64; S], usize> = HashMap::with_capacity(data.len());
        for (i, s) in states.iter().enumerate() {
            index.entry(key(s)).or_insert(i);
        }
        let mut next = Vec::with_capacity(data.len());
        for t in data {
            let k = key(&t.next);
            let q = match index.get(&k) {
                Some(&q) => q,
                None => {
                    states.push(t.next);
                    index.insert(k, states.len() - 1);
                    states.len() - 1
                }
            };
            next.push(q);
        }
        Queries { states, next }
    }
}

/// The fast LAWER regressors of one FQI run: neighbour lists and the Q smoother, built once.
pub struct SparseLawer<const S: usize> {
    config: LawerConfig,
    n: usize,
    state_kernel: Kernel<f64, S>,
    points: Vec<[f64; S]>,
    queries: Vec<[f64; S]>,
    lists: NeighbourLists,
    hat_offsets: Vec<usize>,
    hat: Vec<(u32, f64)>,
    fallback: f64,
    moments: Option<MomentFeatures<S>>,
}

impl<const S: usize> SparseLawer<S> {
    /// Builds the neighbour lists of every query and the sparse hat matrix of eq. 13.
    pub fn new<const A: usize, const SA: usize>(
        config: LawerConfig,
        gamma: f64,
        data: &[Transition<S, A>],
        queries: &Queries<S>,
        state_kernel: &Kernel<f64, S>,
        action_kernel: &Kernel<f64, A>,
    ) -> Self {
        let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let radius2 = (1.0 / config.cutoff).ln();
        let index = GridIndex::new(state_kernel, &points, radius2);
        let lists = index.lists(&queries.states);
        let rows: Vec<Vec<(u32, f64)>> = (0..data.len())
            .into_par_iter()
            .map(|i| {
                q_smoother_row_at::<S, A, SA>(
                    &config,
                    data,
                    i,
                    lists.of(i),
                    state_kernel,
                    action_kernel,
                )
            })
            .collect();
        let mut hat_offsets = vec![0];
        let mut hat = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        for r in rows {
            hat.extend_from_slice(&r);
            hat_offsets.push(hat.len());
        }
        let fallback = pessimistic_value(data, gamma);
        let moments = MomentFeatures::new(state_kernel, &points, &queries.states);
        SparseLawer {
            config,
            n: data.len(),
            state_kernel: *state_kernel,
            points,
            queries: queries.states.clone(),
            lists,
            hat_offsets,
            hat,
            fallback,
            moments,
        }
    }

    /// (query, neighbour) pairs kept after the cut-off.
    pub fn state_pairs(&self) -> usize {
        self.lists.pairs()
    }

    /// Non-zeros of the Q smoother.
    pub fn hat_nonzeros(&self) -> usize {
        self.hat.len()
    }
}

impl<const S: usize> QRegressor for SparseLawer<S> {
    fn regress(&self, targets: &[f64]) -> Vec<f64> {
        (0..self.n)
            .into_par_iter()
            .map(|i| {
                self.hat[self.hat_offsets[i]..self.hat_offsets[i + 1]]
                    .iter()
                    .map(|&(j, h)| h * targets[j as usize])
                    .sum()
            })
            .collect()
    }
}

/// `u_i = exp(ln u_i - max ln u)`: the common factor cancels in eq. 14 because the ridge is
/// relative to the weight mass.
pub fn relative_weights(log_weights: &[f64]) -> Vec<f64> {
    let max = log_weights
        .iter()
        .copied()
        .fold(f64::NEG_INFINITY, f64::max);
    log_weights.iter().map(|l| (l - max).exp()).collect()
}

impl<const S: usize> VEstimator for SparseLawer<S> {
    fn queries(&self) -> usize {
        self.lists.len()
    }

    fn estimate(&self, q: &[f64], v: &[f64]) -> VEstimate {
        let adv: Vec<f64> = (0..self.n).map(|i| q[i] - v[i]).collect();
        let log_weights: Vec<f64> = (0..self.n)
            .into_par_iter()
            .map(|i| {
                let (index, weight) = self.lists.of(i);
                let nb = index
                    .iter()
                    .zip(weight)
                    .map(|(&j, &w)| (w, adv[j as usize]));
                log_advantage_weight(&self.config, adv[i], nb)
            })
            .collect();
        let u = relative_weights(&log_weights);
        if let Some(moments) = &self.moments {
            let products = moments.products(&u, q);
            let v = (0..self.lists.len())
                .into_par_iter()
                .map(|z| {
                    moments
                        .value(self.config.ridge_v, &products, q, z, self.lists.of(z))
                        .unwrap_or(self.fallback)
                })
                .collect();
            return VEstimate { v, log_weights };
        }
        let v_new = (0..self.lists.len())
            .into_par_iter()
            .map(|z| {
                let query = &self.queries[z];
                let (index, weight) = self.lists.of(z);
                let nb = index.iter().zip(weight).map(|(&j, &w)| {
                    let j = j as usize;
                    let dz = self.state_kernel.scaled_difference(&self.points[j], query);
                    (w, u[j], dz, q[j])
                });
                awr_value::<S>(self.config.ridge_v, nb).unwrap_or(self.fallback)
            })
            .collect();
        VEstimate {
            v: v_new,
            log_weights,
        }
    }
}

/// One FQI-by-AWR run (Algorithm 1) on `data` with the sparse LAWER regressors; also returns
/// the Bellman targets `r_i + gamma V_L(s'_i)` of the last value.
#[allow(clippy::too_many_arguments)]
pub fn run_fqi<const S: usize, const A: usize, const SA: usize>(
    config: &LawerConfig,
    gamma: f64,
    data: &[Transition<S, A>],
    state_kernel: &Kernel<f64, S>,
    action_kernel: &Kernel<f64, A>,
    iterations: usize,
) -> (FqiOutcome, Vec<f64>) {
    let queries = Queries::of(data);
    let lawer =
        SparseLawer::new::<A, SA>(*config, gamma, data, &queries, state_kernel, action_kernel);
    let rewards = Rewards::of(data);
    let bellman = rewards.bellman(&queries.next, gamma);
    let out = fitted_q_iteration(&bellman, &lawer, &lawer, iterations, |_| {});
    let targets = bellman.targets(&out.v);
    (out, targets)
}
