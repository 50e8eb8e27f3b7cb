//! The fast path of LAWER's Q and V steps: kernel weights below the cut-off are dropped, and
//! the neighbour lists and eq. 13's sparse hat matrix are built once per FQI run and reused for
//! all `L` iterations (docs/design.md, "Cost"). Where no state component is an angle, eq. 14
//! sums per-point products ([`super::moments`]) instead of calling [`super::awr_value`].

use super::moments::MomentFeatures;
use super::{
    awr_value, log_advantage_weight, pessimistic_value, q_smoother_row_at, relative_weights,
    FqiOutcome, Queries,
};
use crate::fqi::FittedQ;
use crate::history::Transition;
use crate::neighbours::{GridIndex, NeighbourLists};
use crate::params::LawerParams;
use lawer_shared::kernel::Kernel;
use rayon::prelude::*;

/// The fast LAWER regressors of one FQI run: neighbour lists and the Q smoother, built once;
/// the last iteration's `Q`, `V` and `ln u`.
pub struct SparseLawer<const S: usize> {
    params: LawerParams,
    n: usize,
    state_kernel: Kernel<f64, S>,
    points: Vec<[f64; S]>,
    queries: Vec<[f64; S]>,
    lists: NeighbourLists,
    hat_offsets: Vec<usize>,
    hat: Vec<(u32, f64)>,
    fallback: f64,
    moments: Option<MomentFeatures<S>>,
    q: Vec<f64>,
    v: Vec<f64>,
    log_weights: Vec<f64>,
}

impl<const S: usize> SparseLawer<S> {
    /// Builds the neighbour lists of every query and the sparse hat matrix of eq. 13.
    pub fn new<const A: usize, const SA: usize>(
        params: LawerParams,
        gamma: f64,
        data: &[Transition<S, A>],
        queries: &Queries<S>,
        state_kernel: &Kernel<f64, S>,
        action_kernel: &Kernel<f64, A>,
    ) -> Self {
        let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let radius2 = (1.0 / params.cutoff).ln();
        let index = GridIndex::new(state_kernel, &points, radius2);
        let lists = index.lists(&queries.states);
        let rows: Vec<Vec<(u32, f64)>> = (0..data.len())
            .into_par_iter()
            .map(|i| {
                let nb = lists.of(i);
                q_smoother_row_at::<S, A, SA>(&params, data, i, nb, state_kernel, action_kernel)
            })
            .collect();
        let mut hat_offsets = vec![0];
        let mut hat = Vec::with_capacity(rows.iter().map(Vec::len).sum());
        for r in rows {
            hat.extend_from_slice(&r);
            hat_offsets.push(hat.len());
        }
        let moments = MomentFeatures::new(state_kernel, &points, &queries.states);
        SparseLawer {
            params,
            n: data.len(),
            state_kernel: *state_kernel,
            points,
            queries: queries.states.clone(),
            fallback: pessimistic_value(data, gamma),
            q: vec![0.0; data.len()],
            v: vec![0.0; lists.len()],
            log_weights: vec![0.0; data.len()],
            lists,
            hat_offsets,
            hat,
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

    /// Sets `Q_{k+1}` at the data instead of regressing it (for diagnostics that replace
    /// eq. 13, e.g. the Bellman targets themselves).
    pub fn set_q(&mut self, q: Vec<f64>) {
        self.q = q;
    }

    /// The last iteration's `V`, `Q` and `ln u`.
    pub fn outcome(self) -> FqiOutcome {
        FqiOutcome {
            v: self.v,
            q: self.q,
            log_weights: self.log_weights,
        }
    }

    /// Eqs. 11-12 over the neighbour lists: `ln u_i` of every data point.
    fn advantage_weights(&self, q: &[f64], v: &[f64]) -> Vec<f64> {
        let adv: Vec<f64> = (0..self.n).map(|i| q[i] - v[i]).collect();
        (0..self.n)
            .into_par_iter()
            .map(|i| {
                let (index, weight) = self.lists.of(i);
                let nb = index
                    .iter()
                    .zip(weight)
                    .map(|(&j, &w)| (w, adv[j as usize]));
                log_advantage_weight(&self.params, adv[i], nb)
            })
            .collect()
    }

    /// Eq. 14 at every query with the relative weights `u`.
    fn awr_values(&self, u: &[f64], q: &[f64]) -> Vec<f64> {
        if let Some(moments) = &self.moments {
            let products = moments.products(u, q);
            return (0..self.lists.len())
                .into_par_iter()
                .map(|z| {
                    moments
                        .value(&self.params, &products, q, z, self.lists.of(z))
                        .unwrap_or(self.fallback)
                })
                .collect();
        }
        (0..self.lists.len())
            .into_par_iter()
            .map(|z| {
                let query = &self.queries[z];
                let (index, weight) = self.lists.of(z);
                let nb = index.iter().zip(weight).map(|(&j, &w)| {
                    let j = j as usize;
                    let dz = self.state_kernel.scaled_difference(&self.points[j], query);
                    (w, u[j], dz, q[j])
                });
                awr_value::<S>(&self.params, nb).unwrap_or(self.fallback)
            })
            .collect()
    }
}

impl<const S: usize> FittedQ for SparseLawer<S> {
    fn queries(&self) -> usize {
        self.lists.len()
    }

    /// Eq. 13: `Q_{k+1} = H Q~_{k+1}` with the sparse hat matrix.
    fn fit(&mut self, _iteration: usize, targets: &[f64]) {
        self.q = (0..self.n)
            .into_par_iter()
            .map(|i| {
                self.hat[self.hat_offsets[i]..self.hat_offsets[i + 1]]
                    .iter()
                    .map(|&(j, h)| h * targets[j as usize])
                    .sum()
            })
            .collect();
    }

    fn values(&mut self, _iteration: usize, v: &[f64]) -> Vec<f64> {
        self.log_weights = self.advantage_weights(&self.q, v);
        let u = relative_weights(&self.log_weights);
        self.v = self.awr_values(&u, &self.q);
        self.v.clone()
    }
}
