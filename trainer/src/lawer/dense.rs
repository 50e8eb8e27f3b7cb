//! The plain dense reference of LAWER: the same equations ([`super`]'s
//! [`log_advantage_weight`], [`awr_value`], [`q_smoother_row`]) over all pairs, with no
//! cut-off and nothing reused between iterations. Used to check the fast path
//! ([`super::sparse`]) and to measure its speed-up (`lawer bench`).

use super::{
    awr_value, joint_input, log_advantage_weight, pessimistic_value, q_smoother_row,
    relative_weights, FqiOutcome, Queries,
};
use crate::fqi::FittedQ;
use crate::history::Transition;
use crate::params::LawerParams;
use lawer_shared::kernel::Kernel;
use rayon::prelude::*;

/// Dense LAWER regressors over `S` state and `A` action dims (`SA = S + A`).
pub struct DenseLawer<'a, const S: usize, const A: usize, const SA: usize> {
    params: LawerParams,
    data: &'a [Transition<S, A>],
    queries: &'a Queries<S>,
    state_kernel: Kernel<f64, S>,
    action_kernel: Kernel<f64, A>,
    fallback: f64,
    q: Vec<f64>,
    v: Vec<f64>,
    log_weights: Vec<f64>,
}

impl<'a, const S: usize, const A: usize, const SA: usize> DenseLawer<'a, S, A, SA> {
    /// The dense regressors of `data`.
    pub fn new(
        params: LawerParams,
        gamma: f64,
        data: &'a [Transition<S, A>],
        queries: &'a Queries<S>,
        state_kernel: Kernel<f64, S>,
        action_kernel: Kernel<f64, A>,
    ) -> Self {
        DenseLawer {
            params,
            data,
            queries,
            state_kernel,
            action_kernel,
            fallback: pessimistic_value(data, gamma),
            q: vec![0.0; data.len()],
            v: vec![0.0; queries.states.len()],
            log_weights: vec![0.0; data.len()],
        }
    }

    /// The last iteration's `V`, `Q` and `ln u`.
    pub fn outcome(self) -> FqiOutcome {
        FqiOutcome {
            v: self.v,
            q: self.q,
            log_weights: self.log_weights,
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

impl<const S: usize, const A: usize, const SA: usize> FittedQ for DenseLawer<'_, S, A, SA> {
    fn queries(&self) -> usize {
        self.queries.states.len()
    }

    fn fit(&mut self, _iteration: usize, targets: &[f64]) {
        let this = &*self;
        let q = (0..this.data.len())
            .into_par_iter()
            .map(|i| {
                let a_i = this.data[i].a;
                let nb = this.all_state_pairs(&this.data[i].s).map(move |(j, w, z)| {
                    let (w, d) =
                        joint_input::<S, A, SA>(&this.action_kernel, w, &z, &this.data[j].a, &a_i);
                    (j as u32, w, d)
                });
                q_smoother_row::<SA>(this.params.ridge_q, 0.0, nb)
                    .into_iter()
                    .map(|(j, h)| h * targets[j as usize])
                    .sum()
            })
            .collect();
        self.q = q;
    }

    fn values(&mut self, _iteration: usize, v: &[f64]) -> Vec<f64> {
        let (n, q) = (self.data.len(), &self.q);
        let adv: Vec<f64> = (0..n).map(|i| q[i] - v[i]).collect();
        let log_weights: Vec<f64> = (0..n)
            .into_par_iter()
            .map(|i| {
                let nb = self
                    .all_state_pairs(&self.data[i].s)
                    .map(|(j, w, _)| (w, adv[j]));
                log_advantage_weight(&self.params, adv[i], nb)
            })
            .collect();
        let u = relative_weights(&log_weights);
        let v_new: Vec<f64> = self
            .queries
            .states
            .par_iter()
            .map(|s| {
                let nb = self.all_state_pairs(s).map(|(j, w, z)| (w, u[j], z, q[j]));
                awr_value::<S>(&self.params, nb).unwrap_or(self.fallback)
            })
            .collect();
        self.log_weights = log_weights;
        self.v = v_new.clone();
        v_new
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::bench::pendulum_data;
    use crate::fqi::{fitted_q_iteration, Rewards};
    use crate::lawer::sparse::SparseLawer;
    use crate::problem::Problem;
    use lawer_shared::pendulum::Pendulum;
    use lawer_shared::settings::TaskSettings;
    use lawer_shared::Task;

    /// The default settings with a cut-off that no kernel weight of these tests falls below.
    fn negligible_cutoff() -> LawerParams {
        LawerParams {
            cutoff: 1e-14,
            ..LawerParams::default()
        }
    }

    /// 8 FQI iterations on `data` under `config`, with the sparse path or the dense reference.
    fn fqi<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        task: &T,
        settings: &TaskSettings<S, A>,
        data: &[Transition<S, A>],
        params: LawerParams,
        dense: bool,
    ) -> FqiOutcome {
        let queries = Queries::of(data);
        let problem = Problem::of(task, settings);
        let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
        let rewards = Rewards::of(data);
        let bellman = rewards.bellman(&queries.next, task.gamma());
        if dense {
            let mut d = DenseLawer::<S, A, SA>::new(params, task.gamma(), data, &queries, sk, ak);
            fitted_q_iteration(&bellman, &mut d, 8, true);
            d.outcome()
        } else {
            let mut s = SparseLawer::new::<A, SA>(params, task.gamma(), data, &queries, &sk, &ak);
            fitted_q_iteration(&bellman, &mut s, 8, true);
            s.outcome()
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
        let settings = Pendulum::SETTINGS;
        let a = fqi::<_, 2, 1, 3>(&task, &settings, &data, negligible_cutoff(), false);
        let b = fqi::<_, 2, 1, 3>(&task, &settings, &data, negligible_cutoff(), true);
        let range = range(&b);
        for (x, y) in a.v.iter().zip(&b.v) {
            assert!((x - y).abs() < 1e-6 * range, "{x} vs {y}");
        }
        for (x, y) in a.log_weights.iter().zip(&b.log_weights) {
            assert!((x - y).abs() < 1e-6, "{x} vs {y}");
        }
        // The default cut-off changes V only a little.
        let c = fqi::<_, 2, 1, 3>(&task, &settings, &data, LawerParams::default(), false);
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
        use crate::collect::collect;
        use crate::policy::LawerPolicy;
        use lawer_shared::puddle::Puddle;
        let (task, settings) = (Puddle::<2>, Puddle::<2>::SETTINGS);
        let problem = Problem::of(&task, &settings);
        let policy = LawerPolicy::initial(&problem, &LawerParams::default());
        let plant = crate::plant::Plant::new(&task, None);
        let mut data = collect(
            &plant.view(crate::plant::Use::Data),
            &settings,
            &policy,
            3,
            1,
        );
        data.truncate(800);
        let a = fqi::<_, 4, 2, 6>(&task, &settings, &data, negligible_cutoff(), false);
        let b = fqi::<_, 4, 2, 6>(&task, &settings, &data, negligible_cutoff(), true);
        let range = range(&b);
        for (x, y) in a.v.iter().zip(&b.v) {
            assert!((x - y).abs() < 1e-9 * range, "{x} vs {y}");
        }
    }
}
