//! The catch: a linear feedback that replaces eq. 15's mean inside a box around a set point
//! (`lawer-guard-catch`, beyond the paper; docs/acrobot.md). One implementation for the
//! trainer (`f64`) and the runtime (`f32`):
//!
//! `d = s - c` (angles wrapped), and where `|d_k| <= r_k` for every `k`,
//! `mu(s) = clip(b - K d)`; elsewhere `mu(s)` is eq. 15's. An `unsaturated` law acts only
//! where `b - K d` is within the action bounds. The standard deviation and the
//! kernel weight stay eq. 15's, so a caller can still tell how far from the data it is.
//!
//! Why a switch and not more support: eq. 15's kernels are wider than the region an
//! unstable equilibrium can be held from, so any blend of a feedback into its support acts
//! over the whole kernel width, where the swing-up still needs LAWER's actions.

use crate::angle::wrap_difference;
use crate::policy::{PolicyOutput, PolicyParams};
use crate::real::Real;

/// A box around a set point and the affine feedback that acts inside it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CatchLaw<T, const S: usize, const A: usize> {
    /// The set point `c`.
    pub centre: [T; S],
    /// The box's half widths `r` (positive).
    pub radius: [T; S],
    /// The gain `K`, one row per action component.
    pub gain: [[T; S]; A],
    /// The action `b` at the set point.
    pub offset: [T; A],
    /// Which state components are angles (compared by wrapped difference).
    pub angle: [bool; S],
    /// Whether the feedback acts only where it is within the action bounds, unclipped
    /// (elsewhere in the box the mean stays eq. 15's): a state that crosses the box too fast
    /// to be held asks for more than the bounds, and a saturated kick there leaves it worse
    /// off than eq. 15 alone.
    pub unsaturated: bool,
}

impl<T: Real, const S: usize, const A: usize> CatchLaw<T, S, A> {
    /// `s - c`, angle components wrapped into `[-pi, pi)`.
    pub fn deviation(&self, s: &[T; S]) -> [T; S] {
        core::array::from_fn(|k| {
            let d = s[k] - self.centre[k];
            if self.angle[k] {
                wrap_difference(d)
            } else {
                d
            }
        })
    }

    /// Whether `s` is inside the box.
    pub fn applies(&self, s: &[T; S]) -> bool {
        self.inside(&self.deviation(s))
    }

    fn inside(&self, d: &[T; S]) -> bool {
        d.iter().zip(&self.radius).all(|(d, r)| d.abs() <= *r)
    }

    /// Whether the law replaces eq. 15's mean at `s` ([`CatchLaw::apply`]): inside the box
    /// and, for an `unsaturated` law, with the feedback within the bounds. Where it does
    /// not, the mean is eq. 15's to the bit.
    pub fn acts(&self, params: &PolicyParams<T, S, A>, s: &[T; S]) -> bool {
        let d = self.deviation(s);
        self.inside(&d) && (!self.unsaturated || within(params, &self.feedback(&d)))
    }

    /// The feedback `b - K (s - c)`, not clipped.
    pub fn action(&self, s: &[T; S]) -> [T; A] {
        self.feedback(&self.deviation(s))
    }

    /// `b - K d`.
    fn feedback(&self, d: &[T; S]) -> [T; A] {
        core::array::from_fn(|k| {
            let mut a = self.offset[k];
            for (g, dm) in self.gain[k].iter().zip(d) {
                a -= *g * *dm;
            }
            a
        })
    }

    /// `out`, eq. 15's output at `s`, with its mean replaced by the clipped feedback if `s`
    /// is inside the box (and, for an `unsaturated` law, the feedback within the bounds).
    pub fn apply(&self, params: &PolicyParams<T, S, A>, s: &[T; S], out: &mut PolicyOutput<T, A>) {
        // The deviation once: this runs on every evaluation of the runtime.
        let d = self.deviation(s);
        if !self.inside(&d) {
            return;
        }
        let a = self.feedback(&d);
        if self.unsaturated && !within(params, &a) {
            return;
        }
        for k in 0..A {
            let v = if a[k].is_finite() { a[k] } else { out.mean[k] };
            out.mean[k] = v.clamp(params.action_low[k], params.action_high[k]);
        }
    }
}

/// Whether every component of `a` lies within the bounds (`false` for NaN).
fn within<T: Real, const S: usize, const A: usize>(
    params: &PolicyParams<T, S, A>,
    a: &[T; A],
) -> bool {
    (0..A).all(|k| a[k] >= params.action_low[k] && a[k] <= params.action_high[k])
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::kernel::Kernel;
    use core::f64::consts::PI;

    fn law() -> CatchLaw<f64, 2, 1> {
        CatchLaw {
            centre: [0.0, 0.0],
            radius: [0.3, 2.0],
            gain: [[10.0, 1.0]],
            offset: [0.5],
            angle: [true, false],
            unsaturated: false,
        }
    }

    fn params() -> PolicyParams<f64, 2, 1> {
        PolicyParams {
            kernel: Kernel::from_bandwidth(&[1.0, 1.0], [true, false]),
            ridge: 1e-2,
            action_low: [-2.0],
            action_high: [2.0],
            sigma_init: [2.0],
            alpha0: 1.0,
        }
    }

    #[test]
    fn the_feedback_acts_inside_the_box_only_and_is_clipped() {
        let (law, p) = (law(), params());
        let out = PolicyOutput {
            mean: [1.25],
            std: [0.5],
            kernel_weight: 3.0,
        };
        let mut inside = out;
        law.apply(&p, &[0.1, -1.0], &mut inside);
        assert!((inside.mean[0] - (0.5 - 1.0 + 1.0)).abs() < 1e-12);
        assert_eq!(
            (inside.std, inside.kernel_weight),
            (out.std, out.kernel_weight)
        );
        let mut saturated = out;
        law.apply(&p, &[-0.29, 0.0], &mut saturated);
        assert_eq!(saturated.mean, [2.0]);
        for outside in [[0.31, 0.0], [0.0, 2.01], [PI, 0.0]] {
            let mut o = out;
            law.apply(&p, &outside, &mut o);
            assert_eq!(o, out, "{outside:?}");
        }
    }

    #[test]
    fn angle_deviations_wrap_around_the_circle() {
        let mut law = law();
        law.centre = [PI - 0.05, 0.0];
        assert!(law.applies(&[-PI + 0.05, 0.0]));
        assert!((law.deviation(&[-PI + 0.05, 0.0])[0] - 0.1).abs() < 1e-12);
        assert!(!law.applies(&[0.0, 0.0]));
    }

    #[test]
    fn f32_matches_f64() {
        let law64 = law();
        let law32 = CatchLaw::<f32, 2, 1> {
            centre: [0.0, 0.0],
            radius: [0.3, 2.0],
            gain: [[10.0, 1.0]],
            offset: [0.5],
            angle: [true, false],
            unsaturated: false,
        };
        let s = [0.07, -0.4];
        let a = law64.action(&s)[0];
        let b = law32.action(&[0.07f32, -0.4])[0];
        assert!((a - b as f64).abs() < 1e-5);
    }
}
