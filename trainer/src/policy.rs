//! The trainer's side of the Gaussian policy of eq. 15: the `f64` support built from an FQI
//! run, sampling for exploration, and export to a snapshot.
//!
//! The math is [`lawer_shared::policy::PolicyParams::evaluate`], the same function the
//! runtime runs in `f32`.

use crate::params::LawerParams;
use crate::problem::Problem;
use lawer_shared::policy::{PolicyOutput, PolicyParams, SupportPoint};
use lawer_shared::snapshot::{self, F32s, Payload, SnapshotError};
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

    /// Eq. 15 at `s`. States are finite by construction here (the plants keep them so).
    pub fn evaluate(&self, s: &[f64; S]) -> PolicyOutput<f64, A> {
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

    /// Reads a snapshot back into an `f64` policy (the values are the snapshot's `f32`s).
    pub fn from_snapshot(bytes: &[u8]) -> Result<Self, SnapshotError> {
        let p = snapshot::parse(bytes)?;
        let params = p.params::<f64, S, A>()?;
        let support = (0..p.support_len())
            .map(|j| p.support_point(j))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LawerPolicy {
            params,
            support,
            task: TaskId::from_code(p.task).ok_or(SnapshotError::UnknownTask(p.task))?,
        })
    }

    /// The snapshot bytes of this policy (values rounded to `f32`).
    pub fn to_snapshot(&self) -> Vec<u8> {
        fn bytes(values: impl IntoIterator<Item = f64>) -> Vec<u8> {
            values
                .into_iter()
                .flat_map(|v| (v as f32).to_le_bytes())
                .collect()
        }
        let bandwidth = bytes(self.params.kernel.scale.iter().map(|s| s * s));
        let low = bytes(self.params.action_low);
        let high = bytes(self.params.action_high);
        let sigma = bytes(self.params.sigma_init);
        let states = bytes(self.support.iter().flat_map(|p| p.state));
        let actions = bytes(self.support.iter().flat_map(|p| p.action));
        let logw = bytes(self.support.iter().map(|p| p.log_weight));
        let res = bytes(self.support.iter().flat_map(|p| p.residual));
        let mut mask = 0u16;
        for (k, a) in self.params.kernel.angle.iter().enumerate() {
            if *a {
                mask |= 1 << k;
            }
        }
        let payload = Payload {
            task: self.task.code(),
            state_dim: S as u8,
            action_dim: A as u8,
            angle_mask: mask,
            ridge: self.params.ridge as f32,
            alpha0: self.params.alpha0 as f32,
            bandwidth: F32s(&bandwidth),
            action_low: F32s(&low),
            action_high: F32s(&high),
            sigma_init: F32s(&sigma),
            states: F32s(&states),
            actions: F32s(&actions),
            log_weights: F32s(&logw),
            residuals: F32s(&res),
        };
        let mut out = vec![0u8; snapshot::encoded_len(&payload)];
        let n = snapshot::encode(&payload, &mut out).expect("buffer sized by encoded_len");
        out.truncate(n);
        out
    }
}
