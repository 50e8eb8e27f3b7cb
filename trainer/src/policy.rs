//! The trainer's side of the Gaussian policy of eq. 15: the `f64` support built from an FQI
//! run and sampling for exploration; [`crate::snapshot`] writes and reads its snapshots.
//!
//! The math is [`lawer_shared::policy::PolicyParams::evaluate`], the same function the
//! runtime runs in `f32`.

use crate::params::LawerParams;
use crate::problem::Problem;
use lawer_shared::catch::CatchLaw;
use lawer_shared::policy::{PolicyOutput, PolicyParams, SupportPoint};
use lawer_shared::TaskId;
use rand::Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// A LAWER policy in `f64` with its support.
#[derive(Clone, Debug)]
pub struct LawerPolicy<const S: usize, const A: usize> {
    /// Kernel, ridge, bounds, `sigma_init`, `alpha_0`.
    pub params: PolicyParams<f64, S, A>,
    /// Support points `(s_j, a_j, ln u_j, (a_j - mu(s_j))^2)`.
    pub support: Vec<SupportPoint<f64, S, A>>,
    /// The task it controls.
    pub task: TaskId,
    /// The settings that produced it, as `key=value` pairs (the snapshot's identity).
    pub settings: String,
    /// The feedback that replaces eq. 15's mean near a set point (`lawer-guard-catch`,
    /// [`crate::catch`]), if any.
    pub catch: Option<CatchLaw<f64, S, A>>,
}

impl<const S: usize, const A: usize> LawerPolicy<S, A> {
    /// The policy without data: mean at the centre of the bounds, `sigma = sigma_init`
    /// (half the action range, as the paper's "bandwidth of the action space").
    pub fn initial(problem: &Problem<S, A>, params: &LawerParams) -> Self {
        let (lo, hi) = (problem.action_low, problem.action_high);
        LawerPolicy {
            params: PolicyParams {
                kernel: problem.state_kernel(),
                ridge: params.ridge_policy,
                action_low: lo,
                action_high: hi,
                sigma_init: std::array::from_fn(|k| 0.5 * (hi[k] - lo[k])),
                alpha0: params.alpha0,
            },
            support: Vec::new(),
            task: problem.id,
            settings: String::new(),
            catch: None,
        }
    }

    /// The policy with support `(s_j, a_j, ln u_j)`; the residuals `(a_j - mu(s_j))^2` of
    /// eq. 15 are computed here with the policy's own mean.
    pub fn with_support(mut self, points: Vec<([f64; S], [f64; A], f64)>) -> Self {
        self.support = points
            .into_iter()
            .map(|(state, action, log_weight)| SupportPoint {
                state,
                action,
                log_weight,
                residual: [0.0; A],
            })
            .collect();
        let residuals: Vec<[f64; A]> = self
            .support
            .par_iter()
            .map(|p| {
                let mu = self.mean(&p.state);
                std::array::from_fn(|k| (p.action[k] - mu[k]).powi(2))
            })
            .collect();
        for (p, r) in self.support.iter_mut().zip(residuals) {
            p.residual = r;
        }
        self
    }

    /// Eq. 15 at `s`, and the catch where it applies. States are finite by construction
    /// here (the plants keep them so).
    pub fn evaluate(&self, s: &[f64; S]) -> PolicyOutput<f64, A> {
        let mut out = self.eq15(s);
        if let Some(law) = &self.catch {
            law.apply(&self.params, s, &mut out);
        }
        out
    }

    /// Eq. 15 at `s` over the support points `cut` counts (as the runtime's indexed
    /// evaluation counts them, in `f64` with `libm`'s exponential), then the catch where it
    /// applies: the host's reference for golden vectors ([`crate::golden`]).
    pub fn evaluate_within(
        &self,
        s: &[f64; S],
        cut: &lawer_shared::policy::Cutoff<f64>,
    ) -> PolicyOutput<f64, A> {
        let mut sums = lawer_shared::policy::WeightedSums::new();
        for p in &self.support {
            sums.add::<lawer_shared::exp::LibmExp>(&self.params.kernel, p, s, cut);
        }
        let mut out = self.params.finish(&sums);
        if let Some(law) = &self.catch {
            law.apply(&self.params, s, &mut out);
        }
        out
    }

    /// Eq. 15 alone at `s`.
    fn eq15(&self, s: &[f64; S]) -> PolicyOutput<f64, A> {
        self.params
            .evaluate(&self.support, s)
            .unwrap_or(PolicyOutput {
                mean: std::array::from_fn(|k| {
                    0.5 * (self.params.action_low[k] + self.params.action_high[k])
                }),
                std: self.params.sigma_init,
                kernel_weight: 0.0,
            })
    }

    /// The exploration-free action `mu(s)`.
    pub fn mean(&self, s: &[f64; S]) -> [f64; A] {
        self.evaluate(s).mean
    }

    /// An action drawn from `N(mu(s), diag(sigma^2(s)))`, clipped to the bounds.
    pub fn sample<R: Rng>(&self, s: &[f64; S], rng: &mut R) -> [f64; A] {
        let out = self.evaluate(s);
        std::array::from_fn(|k| {
            let e: f64 = StandardNormal.sample(rng);
            (out.mean[k] + out.std[k] * e)
                .clamp(self.params.action_low[k], self.params.action_high[k])
        })
    }
}
