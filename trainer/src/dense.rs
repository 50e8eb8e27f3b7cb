//! The plain dense reference of LAWER: the same equations ([`crate::lawer`]'s
//! [`log_advantage_weight`], [`awr_value`], [`q_smoother_row`]) over all pairs, with no
//! cut-off and nothing reused between iterations. Used to check the fast path and to measure
//! its speed-up (`lawer bench`).

use crate::data::Transition;
use crate::fqi::{QRegressor, VEstimate, VEstimator};
use crate::lawer::{
    awr_value, join, log_advantage_weight, pessimistic_value, q_smoother_row, relative_weights,
    LawerConfig, Queries,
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
    fallback: f64,
}

impl<'a, const S: usize, const A: usize, const SA: usize> DenseLawer<'a, S, A, SA> {
    /// The dense regressors of `data`.
    pub fn new(
        config: LawerConfig,
        gamma: f64,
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
            fallback: pessimistic_value(data, gamma),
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
                awr_value::<S>(self.config.ridge_v, nb).unwrap_or(self.fallback)
            })
            .collect();
        VEstimate {
            v: v_new,
            log_weights,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::pendulum_data;
    use crate::fqi::{fitted_q_iteration, FqiOutcome, Rewards};
    use crate::lawer::SparseLawer;
    use lawer_shared::pendulum::Pendulum;
    use lawer_shared::Task;

    /// The default settings with a cut-off that no kernel weight of these tests falls below.
    fn negligible_cutoff() -> LawerConfig {
        LawerConfig {
            cutoff: 1e-14,
            ..LawerConfig::default()
        }
    }

    /// 8 FQI iterations on `data` under `config`, with the sparse path or the dense reference.
    fn fqi<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        task: &T,
        data: &[Transition<S, A>],
        config: LawerConfig,
        dense: bool,
    ) -> FqiOutcome {
        let queries = Queries::of(data);
        let sk = Kernel::from_bandwidth(&task.state_bandwidth(), task.angle_mask());
        let ak = Kernel::from_bandwidth(&task.action_bandwidth(), [false; A]);
        let rewards = Rewards::of(data);
        let bellman = rewards.bellman(&queries.next, task.gamma());
        if dense {
            let d = DenseLawer::<S, A, SA>::new(config, task.gamma(), data, &queries, sk, ak);
            fitted_q_iteration(&bellman, &d, &d, 8, |_| {})
        } else {
            let s = SparseLawer::new::<A, SA>(config, task.gamma(), data, &queries, &sk, &ak);
            fitted_q_iteration(&bellman, &s, &s, 8, |_| {})
        }
    }

    /// The largest |V| of the reference, which must have moved away from 0.
    fn range(reference: &FqiOutcome) -> f64 {
        let range = reference.v.iter().fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(range > 1.0, "V must have moved away from 0");
        range
    }

    /// With a negligible cut-off the sparse path computes the same V as the dense reference.
    #[test]
    fn sparse_path_equals_the_dense_reference() {
        let task = Pendulum::STANDARD;
        let data: Vec<_> = pendulum_data(900, 5).transitions().copied().collect();
        let a = fqi::<_, 2, 1, 3>(&task, &data, negligible_cutoff(), false);
        let b = fqi::<_, 2, 1, 3>(&task, &data, negligible_cutoff(), true);
        let range = range(&b);
        for (x, y) in a.v.iter().zip(&b.v) {
            assert!((x - y).abs() < 1e-6 * range, "{x} vs {y}");
        }
        for (x, y) in a.log_weights.iter().zip(&b.log_weights) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
        // The default cut-off changes V only a little.
        let c = fqi::<_, 2, 1, 3>(&task, &data, LawerConfig::default(), false);
        let mean: f64 =
            c.v.iter()
                .zip(&b.v)
                .map(|(x, y)| (x - y).abs())
                .sum::<f64>()
                / b.v.len() as f64;
        assert!(mean < 1e-2 * range, "mean |dV| {mean} of range {range}");
    }

    /// Without angles the sparse path sums per-point products for eq. 14
    /// ([`crate::moments`]); it still gives the dense reference's V.
    #[test]
    fn sparse_path_without_angles_equals_the_dense_reference() {
        use crate::data::collect;
        use crate::policy::LawerPolicy;
        use crate::problem::Problem;
        use lawer_shared::puddle::Puddle;
        let task = Puddle::<2>;
        let policy = LawerPolicy::initial(&Problem::of(&task), LawerConfig::default().ridge_policy);
        let mut data = collect(&task, &policy, 3, 1);
        data.truncate(800);
        let a = fqi::<_, 4, 2, 6>(&task, &data, negligible_cutoff(), false);
        let b = fqi::<_, 4, 2, 6>(&task, &data, negligible_cutoff(), true);
        let range = range(&b);
        for (x, y) in a.v.iter().zip(&b.v) {
            assert!((x - y).abs() < 1e-9 * range, "{x} vs {y}");
        }
    }
}
