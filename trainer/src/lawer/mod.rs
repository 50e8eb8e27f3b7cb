//! LAWER: fitted Q-iteration by advantage-weighted regression (paper section 4, Algorithm 1),
//! top to bottom beside the paper:
//!
//! 1. eqs. 11-12 ([`log_advantage_weight`]): `ln u_i = tau (A(i) - m_A(s_i)) / sigma_A(s_i)`,
//!    with `m_A`, `sigma_A` the kernel-weighted mean and std of the advantages
//!    `A(j) = Q_{k+1}(j) - V_k(s_j)` of the state neighbours;
//! 2. eq. 13 ([`q_smoother_row`], [`joint_input`]): the LWR Q-function over `[1, s, a]` with
//!    weights `w_i(s) w_i^a(a)`; queried only at the data's own `(s_i, a_i)`, so with fixed
//!    data it is a fixed linear smoother (the hat matrix), built once per FQI run;
//! 3. eq. 14 ([`awr_value`], [`ValueBound`]): `V_{k+1}(s)`, the local ridge regression of
//!    `Q_{k+1}` on `[1, s]` with weights `w_i(s) u_i`, bounded by `max Q_{k+1}(i)` over
//!    neighbours with `w_i(s) > 0.001`;
//! 4. eq. 15 ([`fit`]): the Gaussian policy over the data with the last iteration's `u_i`
//!    ([`crate::policy::LawerPolicy`], whose math is `lawer_shared::policy`).
//!
//! The loop around them is [`crate::fqi`]. Two implementations of the V and Q steps run these
//! functions: [`sparse::SparseLawer`], the fast path (weights below the cut-off dropped,
//! neighbour lists and hat matrix reused for all `L` iterations, eq. 14 from per-point sums
//! where no state is an angle, [`moments`]), and [`dense::DenseLawer`], the reference over
//! all pairs; tests hold them to each other.

pub mod dense;
pub mod moments;
pub mod sparse;

use crate::fqi::{fitted_q_iteration_with, Rewards};
use crate::history::Transition;
use crate::params::LawerParams;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use lawer_shared::kernel::Kernel;
use lawer_shared::ridge::LocalRidge;
use sparse::SparseLawer;
use std::collections::HashMap;

/// Eqs. 11-12: `ln u_i = tau * clamp((A(i) - m_A) / sigma_A)` where `m_A`, `sigma_A` are the
/// mean and std of the neighbours' advantages under the weights `w_ij`.
pub fn log_advantage_weight(
    params: &LawerParams,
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
    params.tau * abar.clamp(-params.max_abar, params.max_abar)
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

/// Joins a state difference and an action difference into one `[s, a]` input.
pub fn join<const S: usize, const A: usize, const SA: usize>(
    z: &[f64; S],
    za: &[f64; A],
) -> [f64; SA] {
    assert_eq!(SA, S + A, "SA must be S + A");
    std::array::from_fn(|k| if k < S { z[k] } else { za[k - S] })
}

/// Eq. 13's input for neighbour `j` of the query `(s, a)`: the joint weight
/// `w_j(s) w_j^a(a)` from the state weight `w_j(s)`, and the scaled `[s, a]` difference.
#[inline]
pub fn joint_input<const S: usize, const A: usize, const SA: usize>(
    action_kernel: &Kernel<f64, A>,
    state_weight: f64,
    z: &[f64; S],
    a_j: &[f64; A],
    a: &[f64; A],
) -> (f64, [f64; SA]) {
    let za = action_kernel.scaled_difference(a_j, a);
    let w = state_weight * (-action_kernel.distance2(&za)).exp();
    (w, join::<S, A, SA>(z, &za))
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
    params: &LawerParams,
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
        let (w, d) = joint_input::<S, A, SA>(action_kernel, ws, &z, &t.a, a_i);
        (j, w, d)
    });
    q_smoother_row::<SA>(params.ridge_q, params.cutoff, nb)
}

/// Eq. 14 at one query: the ridge regression of `q_j` on the scaled differences `z_j` with
/// weights `w_j u_j`, bounded by the largest `q_j` with `w_j > bound_weight` (the paper's
/// 0.001). `None` without data. [`moments`] computes the same from per-point sums.
pub fn awr_value<const S: usize>(
    params: &LawerParams,
    neighbours: impl Iterator<Item = (f64, f64, [f64; S], f64)>,
) -> Option<f64> {
    let mut reg = LocalRidge::<f64, S, 1>::new();
    let mut bound = ValueBound::new(params.bound_weight);
    for (w, u, z, q) in neighbours {
        reg.push(w * u, &z, &[q]);
        bound.see(w, q);
    }
    let fit = reg.solve(params.ridge_v)?;
    Some(bound.apply(fit.intercept[0]))
}

/// Eq. 14's bound: `V(s)` never exceeds the largest `Q_{k+1}(j)` among the neighbours with
/// `w_j(s) > bound_weight`.
#[derive(Clone, Copy, Debug)]
pub struct ValueBound {
    min_weight: f64,
    max_q: f64,
}

impl ValueBound {
    /// No neighbour seen yet.
    pub fn new(min_weight: f64) -> Self {
        ValueBound {
            min_weight,
            max_q: f64::NEG_INFINITY,
        }
    }

    /// Takes neighbour `(w_j, q_j)` into account.
    #[inline]
    pub fn see(&mut self, w: f64, q: f64) {
        if w > self.min_weight {
            self.max_q = self.max_q.max(q);
        }
    }

    /// The regression's value, bounded (unchanged when no neighbour was heavy enough).
    pub fn apply(&self, value: f64) -> f64 {
        if self.max_q.is_finite() {
            value.min(self.max_q)
        } else {
            value
        }
    }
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

/// One FQI-by-AWR run (Algorithm 1) on `data` with the sparse LAWER regressors; also returns
/// the Bellman targets `r_i + gamma V_L(s'_i)` of the last value.
pub fn run_fqi<const S: usize, const A: usize, const SA: usize>(
    params: &LawerParams,
    gamma: f64,
    data: &[Transition<S, A>],
    kernels: (&Kernel<f64, S>, &Kernel<f64, A>),
    iterations: usize,
) -> (FqiOutcome, Vec<f64>) {
    run_fqi_with::<S, A, SA>(params, gamma, data, kernels, iterations, |_| ())
}

/// [`run_fqi`], calling `done(k)` after FQI iteration `k`.
pub fn run_fqi_with<const S: usize, const A: usize, const SA: usize>(
    params: &LawerParams,
    gamma: f64,
    data: &[Transition<S, A>],
    (state_kernel, action_kernel): (&Kernel<f64, S>, &Kernel<f64, A>),
    iterations: usize,
    done: impl FnMut(usize),
) -> (FqiOutcome, Vec<f64>) {
    let queries = Queries::of(data);
    let (sk, ak) = (state_kernel, action_kernel);
    let mut lawer = SparseLawer::new::<A, SA>(*params, gamma, data, &queries, sk, ak);
    let rewards = Rewards::of(data);
    let bellman = rewards.bellman(&queries.next, gamma);
    fitted_q_iteration_with(&bellman, &mut lawer, iterations, true, done);
    let out = lawer.outcome();
    let targets = bellman.targets(&out.v);
    (out, targets)
}

/// Algorithm 1 then eq. 15: `iterations` FQI-by-AWR iterations on `data`, and the Gaussian
/// policy over the data's `(s_i, a_i)` with the last iteration's weights `ln u_i`.
pub fn fit<const S: usize, const A: usize, const SA: usize>(
    params: &LawerParams,
    problem: &Problem<S, A>,
    data: &[Transition<S, A>],
    iterations: usize,
) -> LawerPolicy<S, A> {
    fit_with::<S, A, SA>(params, problem, data, iterations, |_| ())
}

/// [`fit`], calling `done(k)` after FQI iteration `k`.
pub fn fit_with<const S: usize, const A: usize, const SA: usize>(
    params: &LawerParams,
    problem: &Problem<S, A>,
    data: &[Transition<S, A>],
    iterations: usize,
    done: impl FnMut(usize),
) -> LawerPolicy<S, A> {
    let kernels = (&problem.state_kernel(), &problem.action_kernel());
    let (out, _) = run_fqi_with::<S, A, SA>(params, problem.gamma, data, kernels, iterations, done);
    let support = data
        .iter()
        .zip(out.log_weights)
        .map(|(t, lw)| (t.s, t.a, lw))
        .collect();
    LawerPolicy::initial(problem, params).with_support(support)
}
