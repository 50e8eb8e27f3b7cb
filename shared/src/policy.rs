//! The Gaussian policy of eq. 15, one implementation for the trainer (`f64`) and the runtime
//! (`f32`):
//!
//! `mu(s) = s~ (S^T U S)^-1 S^T U A` — the advantage-weighted local linear regression of the
//! actions on the states, with weights `w_j(s) u_j` ([`crate::ridge`] adds the ridge), and
//! `sigma^2(s) = (sigma_init^2 alpha_0 + sum_j w_j(s) u_j (a_j - mu(s_j))^2) /
//! (alpha_0 + sum_j w_j(s) u_j)`.
//!
//! Every support point stores `ln u_j` (so `u_j = exp(tau A_bar_j)` neither overflows nor
//! underflows in `f32`) and its squared residual `(a_j - mu(s_j))^2`, which the trainer
//! computes with this same function. The weights are accumulated relative to the running
//! maximum of `ln(w_j(s) u_j)`, so far from the data the mean is still a well-defined fit of
//! the nearest support, while the returned total kernel weight `sum_j w_j(s)` shows how far
//! from the data the state is.

use crate::exp::{LibmExp, WeightExp};
use crate::kernel::Kernel;
use crate::real::Real;
use crate::ridge::LocalRidge;

/// One support point of the policy.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SupportPoint<T, const S: usize, const A: usize> {
    /// The state `s_j`.
    pub state: [T; S],
    /// The action `a_j` taken there.
    pub action: [T; A],
    /// `ln u_j`, the log advantage weight `tau (A_j - m_A(s_j)) / sigma_A(s_j)`.
    pub log_weight: T,
    /// `(a_j - mu(s_j))^2` per action component.
    pub residual: [T; A],
}

/// Everything of the policy but its support.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PolicyParams<T, const S: usize, const A: usize> {
    /// The state kernel (`D`).
    pub kernel: Kernel<T, S>,
    /// The ridge `kappa` of the mean regression (relative to the local weight mass).
    pub ridge: T,
    /// Lower action bounds.
    pub action_low: [T; A],
    /// Upper action bounds.
    pub action_high: [T; A],
    /// `sigma_init` per action component (half the action range).
    pub sigma_init: [T; A],
    /// `alpha_0`, the weight of `sigma_init^2` against the data.
    pub alpha0: T,
}

/// What one policy evaluation returns.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct PolicyOutput<T, const A: usize> {
    /// The mean action `mu(s)`, clipped to the bounds.
    pub mean: [T; A],
    /// The exploration standard deviation `sigma(s)`.
    pub std: [T; A],
    /// `sum_j w_j(s)`: small means the state is outside the data.
    pub kernel_weight: T,
}

/// How an indexed evaluation went through the spatial index (the runtime's f32 and
/// fixed-point evaluations both report it).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Trace {
    /// Cells visited.
    pub cells: usize,
    /// Support points read.
    pub points: usize,
    /// Support points within the cut-off.
    pub within: usize,
    /// No point was within the cut-off: the answer comes from the nearest non-empty cells.
    pub nearest: bool,
}

/// Why a state could not be evaluated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum EvalError {
    /// A state component is NaN or infinite.
    NonFiniteState,
}

impl core::fmt::Display for EvalError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            EvalError::NonFiniteState => f.write_str("state has a NaN or infinite component"),
        }
    }
}

impl core::error::Error for EvalError {}

/// Which support points eq. 15 counts: those within squared scaled distance `distance2` of the
/// query (the kernel cut-off), and of those, for the regression, those whose weight `w_j u_j`
/// is at least `e^-relative_log` of the largest seen before them.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cutoff<T> {
    /// The largest `d_j^2 = (s_j - s)^T D (s_j - s)` counted.
    pub distance2: T,
    /// The largest `ln` of a weight's ratio to the largest weight before it that is counted.
    pub relative_log: T,
}

impl<T: Real> Cutoff<T> {
    /// Every support point counts: the exhaustive eq. 15 the trainer learns with.
    pub fn none() -> Self {
        Cutoff {
            distance2: T::one() / T::zero(),
            relative_log: T::one() / T::zero(),
        }
    }
}

/// The relative cut-off of the runtime's indexed evaluation: a weight below `e^-20 = 2e-9` of
/// the largest before it is left out of the regression, which moves the weight mass by at most
/// `M * 2e-9` of the largest weight (below `f32` resolution for `M < 30,000`).
pub const RELATIVE_LOG_CUTOFF: f32 = 20.0;

impl<T: Real, const S: usize, const A: usize> PolicyParams<T, S, A> {
    /// Evaluates eq. 15 at `state` over all of `support` with `libm`'s exponential: the
    /// reference the trainer learns with.
    pub fn evaluate(
        &self,
        support: &[SupportPoint<T, S, A>],
        state: &[T; S],
    ) -> Result<PolicyOutput<T, A>, EvalError> {
        check_state(state)?;
        let mut sums = WeightedSums::new();
        let cut = Cutoff::none();
        for p in support {
            sums.add::<LibmExp>(&self.kernel, p, state, &cut);
        }
        Ok(self.finish(&sums))
    }

    /// Eq. 15 from the weighted sums: the mean (clipped to the bounds) and the std that blends
    /// `sigma_init^2` with the data's residuals by `lambda = alpha_0 / (alpha_0 + mass)`.
    pub fn finish(&self, sums: &WeightedSums<T, S, A>) -> PolicyOutput<T, A> {
        let WeightedSums {
            reg,
            residual,
            log_ref,
            kernel_weight,
        } = sums;
        let (log_ref, kernel_weight) = (*log_ref, *kernel_weight);
        let mut out = PolicyOutput {
            mean: [T::zero(); A],
            std: self.sigma_init,
            kernel_weight,
        };
        let half = T::one() / (T::one() + T::one());
        match reg.solve(self.ridge) {
            None => {
                for k in 0..A {
                    out.mean[k] = (self.action_low[k] + self.action_high[k]) * half;
                }
            }
            Some(fit) => {
                // lambda = alpha0 / (alpha0 + exp(log_ref) * mass), computed as a logistic
                // function so that neither term overflows.
                let z = log_ref + reg.mass().ln_libm() - self.alpha0.ln_libm();
                let lambda = T::one() / (T::one() + z.exp_libm());
                let mean_y = reg.mean_y();
                for k in 0..A {
                    // Guard against overflow inside the solve: fall back to the weighted mean,
                    // then to the centre of the bounds, never NaN.
                    let centre = (self.action_low[k] + self.action_high[k]) * half;
                    let m = if fit.intercept[k].is_finite() {
                        fit.intercept[k]
                    } else if mean_y[k].is_finite() {
                        mean_y[k]
                    } else {
                        centre
                    };
                    out.mean[k] = m.clamp(self.action_low[k], self.action_high[k]);
                    let data_var = residual[k] / reg.mass();
                    let var = lambda * self.sigma_init[k] * self.sigma_init[k]
                        + (T::one() - lambda) * data_var;
                    out.std[k] = if var.is_finite() {
                        var.max(T::zero()).sqrt()
                    } else {
                        self.sigma_init[k]
                    };
                }
            }
        }
        out
    }
}

/// `Err` for a state with a NaN or infinite component.
pub fn check_state<T: Real, const S: usize>(state: &[T; S]) -> Result<(), EvalError> {
    if state.iter().any(|x| !x.is_finite()) {
        return Err(EvalError::NonFiniteState);
    }
    Ok(())
}

/// The kernel- and advantage-weighted sums of eq. 15 at one query, accumulated point by point
/// in any order: the local regression of the actions, the weighted residuals and
/// `sum_j w_j(s)`. The weights are kept relative to the largest `ln u_j - d_j^2` so far
/// (`log_ref`), so that no `exp` overflows.
#[derive(Clone, Debug, PartialEq)]
pub struct WeightedSums<T: Real, const S: usize, const A: usize> {
    reg: LocalRidge<T, S, A>,
    residual: [T; A],
    log_ref: T,
    kernel_weight: T,
}

impl<T: Real, const S: usize, const A: usize> Default for WeightedSums<T, S, A> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: Real, const S: usize, const A: usize> WeightedSums<T, S, A> {
    /// Nothing summed yet.
    pub fn new() -> Self {
        WeightedSums {
            reg: LocalRidge::new(),
            residual: [T::zero(); A],
            log_ref: T::zero(),
            kernel_weight: T::zero(),
        }
    }

    /// Sums formed elsewhere (the fixed-point evaluation, [`crate::quant::eval`]): the
    /// regression, the weighted squared residuals, the log reference the weights are relative
    /// to, and `sum_j w_j(s)`.
    pub fn from_parts(
        reg: LocalRidge<T, S, A>,
        residual: [T; A],
        log_ref: T,
        kernel_weight: T,
    ) -> Self {
        WeightedSums {
            reg,
            residual,
            log_ref,
            kernel_weight,
        }
    }

    /// Whether no support point has been counted in the regression.
    pub fn is_empty(&self) -> bool {
        self.reg.mass() <= T::zero()
    }

    /// `sum_j w_j(s)` over the points counted so far.
    pub fn kernel_weight(&self) -> T {
        self.kernel_weight
    }

    /// Counts support point `p` for the query `state` unless `cut` leaves it out; `E` takes
    /// the exponentials. Returns whether the point is within the distance cut-off.
    #[inline(always)]
    pub fn add<E: WeightExp<T>>(
        &mut self,
        kernel: &Kernel<T, S>,
        p: &SupportPoint<T, S, A>,
        state: &[T; S],
        cut: &Cutoff<T>,
    ) -> bool {
        let z = kernel.scaled_difference(&p.state, state);
        self.add_scaled::<E>(&z, p, cut)
    }

    /// [`WeightedSums::add`] with the scaled difference `z = sqrt(D) (s_j - s)` already at hand.
    #[inline(always)]
    pub fn add_scaled<E: WeightExp<T>>(
        &mut self,
        z: &[T; S],
        p: &SupportPoint<T, S, A>,
        cut: &Cutoff<T>,
    ) -> bool {
        let mut d2 = T::zero();
        for v in z {
            d2 += *v * *v;
        }
        if d2 > cut.distance2 {
            return false;
        }
        let e = p.log_weight - d2;
        // Overflowing distances (absurd but finite snapshot values) weigh nothing.
        if !e.is_finite() {
            return false;
        }
        self.kernel_weight += E::exp(-d2);
        let empty = self.is_empty();
        if !empty && e < self.log_ref - cut.relative_log {
            return true;
        }
        let w = if empty {
            self.log_ref = e;
            T::one()
        } else if e > self.log_ref {
            let f = E::exp(self.log_ref - e);
            self.reg.rescale(f);
            for r in self.residual.iter_mut() {
                *r *= f;
            }
            self.log_ref = e;
            T::one()
        } else {
            E::exp(e - self.log_ref)
        };
        self.reg.push(w, z, &p.action);
        for k in 0..A {
            self.residual[k] += w * p.residual[k];
        }
        true
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn params() -> PolicyParams<f64, 1, 1> {
        PolicyParams {
            kernel: Kernel::from_bandwidth(&[4.0], [false]),
            ridge: 1e-6,
            action_low: [-1.0],
            action_high: [1.0],
            sigma_init: [1.0],
            alpha0: 3.0,
        }
    }

    fn point(s: f64, a: f64, lw: f64, res: f64) -> SupportPoint<f64, 1, 1> {
        SupportPoint {
            state: [s],
            action: [a],
            log_weight: lw,
            residual: [res],
        }
    }

    #[test]
    fn empty_support_gives_the_prior() {
        let out = params().evaluate(&[], &[0.3]).unwrap();
        assert_eq!(out.mean, [0.0]);
        assert_eq!(out.std, [1.0]);
        assert_eq!(out.kernel_weight, 0.0);
    }

    #[test]
    fn mean_follows_a_linear_policy_and_is_clipped() {
        let support: [_; 5] = core::array::from_fn(|i| {
            let s = i as f64 * 0.25 - 0.5;
            point(s, 0.5 * s, 0.0, 0.0)
        });
        let p = params();
        let out = p.evaluate(&support, &[0.1]).unwrap();
        assert!((out.mean[0] - 0.05).abs() < 1e-6, "{:?}", out);
        // Far from the data the fit falls back to the nearest support point's action, and
        // the kernel weight shows it.
        let out = p.evaluate(&support, &[10.0]).unwrap();
        assert!((out.mean[0] - 0.25).abs() < 0.01, "{out:?}");
        assert!(out.kernel_weight < 1e-100);
        // A steep policy extrapolated just past the data is clipped to the bound.
        let steep: [_; 5] = core::array::from_fn(|i| {
            let s = i as f64 * 0.25 - 0.5;
            point(s, 2.0 * s, 0.0, 0.0)
        });
        assert_eq!(p.evaluate(&steep, &[0.6]).unwrap().mean, [1.0]);
        assert_eq!(p.evaluate(&steep, &[-0.6]).unwrap().mean, [-1.0]);
        assert!(p.evaluate(&support, &[f64::NAN]).is_err());
    }

    #[test]
    fn variance_blends_prior_and_data_by_weight_mass() {
        // Two points at the query with u = 1 each (log 0) and residual 0.25:
        // sigma^2 = (1 * 3 + 2 * 0.25) / (3 + 2) = 0.7.
        let support = [point(0.0, 0.2, 0.0, 0.25), point(0.0, 0.2, 0.0, 0.25)];
        let out = params().evaluate(&support, &[0.0]).unwrap();
        assert!((out.std[0] * out.std[0] - 0.7).abs() < 1e-12, "{out:?}");
        // Huge advantage weights make the data dominate, without overflow.
        let support = [point(0.0, 0.2, 500.0, 0.25), point(0.0, 0.2, 500.0, 0.25)];
        let out = params().evaluate(&support, &[0.0]).unwrap();
        assert!((out.std[0] - 0.5).abs() < 1e-12, "{out:?}");
        // A heavily weighted point dominates the mean.
        let support = [point(0.0, 0.9, 40.0, 0.0), point(0.0, -0.9, 0.0, 0.0)];
        let out = params().evaluate(&support, &[0.0]).unwrap();
        assert!((out.mean[0] - 0.9).abs() < 1e-9);
    }

    #[test]
    fn absurd_but_finite_values_never_give_nan() {
        let support = [point(3e38, 0.5, 1e30, 1e30), point(-3e38, -0.5, -1e30, 0.0)];
        for q in [0.0, 3e38, -3e38, 1e-30] {
            let out = params().evaluate(&support, &[q]).unwrap();
            assert!(
                out.mean[0].is_finite() && out.mean[0].abs() <= 1.0,
                "{out:?}"
            );
            assert!(
                out.std[0].is_finite() && out.kernel_weight.is_finite(),
                "{out:?}"
            );
        }
    }

    #[test]
    fn f32_matches_f64() {
        let support: [_; 7] = core::array::from_fn(|i| {
            let s = i as f64 * 0.2 - 0.6;
            point(
                s,
                (3.0 * s).sin() * 0.8,
                (i as f64) * 0.7 - 2.0,
                0.01 * i as f64,
            )
        });
        let p64 = params();
        let p32 = PolicyParams::<f32, 1, 1> {
            kernel: Kernel::from_bandwidth(&[4.0], [false]),
            ridge: 1e-6,
            action_low: [-1.0],
            action_high: [1.0],
            sigma_init: [1.0],
            alpha0: 3.0,
        };
        let s32: [SupportPoint<f32, 1, 1>; 7] = core::array::from_fn(|i| SupportPoint {
            state: [support[i].state[0] as f32],
            action: [support[i].action[0] as f32],
            log_weight: support[i].log_weight as f32,
            residual: [support[i].residual[0] as f32],
        });
        for q in [-0.5, -0.1, 0.0, 0.33, 0.7] {
            let a = p64.evaluate(&support, &[q]).unwrap();
            let b = p32.evaluate(&s32, &[q as f32]).unwrap();
            assert!((a.mean[0] - b.mean[0] as f64).abs() < 1e-4, "{a:?} {b:?}");
            assert!((a.std[0] - b.std[0] as f64).abs() < 1e-4);
        }
    }
}
