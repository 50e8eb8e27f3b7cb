//! The plain dense reference of LAWER: the same equations ([`crate::lawer`]'s
//! [`log_advantage_weight`], [`awr_value`], [`q_smoother_row`]) over all pairs, with no
//! cut-off and nothing reused between iterations. Used to check the fast path and to measure
//! its speed-up (`lawer bench`).

use crate::data::Transition;
use crate::fqi::{QRegressor, VEstimate, VEstimator};
use crate::lawer::{
    awr_value, join, log_advantage_weight, q_smoother_row, relative_weights, LawerConfig, Queries,
};
use lawer_shared::kernel::Kernel;
use rayon::prelude::*;

/// Dense LAWER regressors over `S` state and `A` action dims (`SA = S + A`).
pub struct DenseLawer<'a, const S: usize, const A: usize, const SA: usize> {
    config: LawerConfig,
    data: &'a [Transition<S, A>],
    queries: &'a Queries<S>,
    state_kernel: Kernel<f64, S>,
    action_kernel: Kernel<f64, A>,
}

impl<'a, const S: usize, const A: usize, const SA: usize> DenseLawer<'a, S, A, SA> {
    /// The dense regressors of `data`.
    pub fn new(
        config: LawerConfig,
        data: &'a [Transition<S, A>],
        queries: &'a Queries<S>,
        state_kernel: Kernel<f64, S>,
        action_kernel: Kernel<f64, A>,
    ) -> Self {
        DenseLawer {
            config,
            data,
            queries,
            state_kernel,
            action_kernel,
        }
    }

    fn all_state_pairs(
        &self,
        q: &[f64; S],
    ) -> impl Iterator<Item = (usize, f64, [f64; S])> + Clone + '_ {
        let k = self.state_kernel;
        let q = *q;
        self.data.iter().enumerate().map(move |(j, t)| {
            let z = k.scaled_difference(&t.s, &q);
            (j, (-k.distance2(&z)).exp(), z)
        })
    }
}

impl<const S: usize, const A: usize, const SA: usize> QRegressor for DenseLawer<'_, S, A, SA> {
    fn regress(&self, targets: &[f64]) -> Vec<f64> {
        (0..self.data.len())
            .into_par_iter()
            .map(|i| {
                let a_i = self.data[i].a;
                let ak = self.action_kernel;
                let nb = self.all_state_pairs(&self.data[i].s).map(move |(j, w, z)| {
                    let za = ak.scaled_difference(&self.data[j].a, &a_i);
                    (
                        j as u32,
                        w * (-ak.distance2(&za)).exp(),
                        join::<S, A, SA>(&z, &za),
                    )
                });
                q_smoother_row::<SA>(self.config.ridge_q, 0.0, nb)
                    .into_iter()
                    .map(|(j, h)| h * targets[j as usize])
                    .sum()
            })
            .collect()
    }
}

impl<const S: usize, const A: usize, const SA: usize> VEstimator for DenseLawer<'_, S, A, SA> {
    fn queries(&self) -> usize {
        self.queries.states.len()
    }

    fn estimate(&self, q: &[f64], v: &[f64]) -> VEstimate {
        let n = self.data.len();
        let adv: Vec<f64> = (0..n).map(|i| q[i] - v[i]).collect();
        let log_weights: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let nb = self
                    .all_state_pairs(&self.data[i].s)
                    .map(|(j, w, _)| (w, adv[j]));
                log_advantage_weight(&self.config, adv[i], nb)
            })
            .collect();
        let u = relative_weights(&log_weights);
        let v_new = self
            .queries
            .states
            .par_iter()
            .map(|s| {
                let nb = self.all_state_pairs(s).map(|(j, w, z)| (w, u[j], z, q[j]));
                awr_value::<S>(self.config.ridge_v, nb).unwrap_or(f64::NAN)
            })
            .collect();
        VEstimate {
            v: v_new,
            log_weights,
        }
    }
}
