//! Gaussian kernels of paper section 4: `w_i(s) = exp(-(s_i - s)^T D (s_i - s))` with a
//! diagonal `D`, and the same for actions with `D_A`.
//!
//! Distances are computed in *scaled* coordinates `z = sqrt(D) (s_i - s)` (angle components by
//! their wrapped difference), so that `w = exp(-|z|^2)`. The regressions of [`crate::ridge`]
//! work in these coordinates too, which makes their ridge dimensionless.

use crate::angle::{wrap_difference, wrap_near};
use crate::real::Real;

/// A diagonal Gaussian kernel over `N`-dimensional points, some of whose components are angles.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Kernel<T, const N: usize> {
    /// `sqrt` of the diagonal of `D`.
    pub scale: [T; N],
    /// Which components are angles (compared by wrapped difference).
    pub angle: [bool; N],
}

impl<T: Real, const N: usize> Kernel<T, N> {
    /// A kernel from the diagonal of `D` (every entry must be positive).
    pub fn from_bandwidth(diag: &[T; N], angle: [bool; N]) -> Self {
        let mut scale = [T::zero(); N];
        for (s, d) in scale.iter_mut().zip(diag.iter()) {
            *s = d.sqrt();
        }
        Kernel { scale, angle }
    }

    /// Scaled difference `sqrt(D) (x - centre)`, angle components wrapped.
    #[inline]
    pub fn scaled_difference(&self, x: &[T; N], centre: &[T; N]) -> [T; N] {
        let mut z = [T::zero(); N];
        for k in 0..N {
            let mut d = x[k] - centre[k];
            if self.angle[k] {
                d = wrap_difference(d);
            }
            z[k] = d * self.scale[k];
        }
        z
    }

    /// [`Kernel::scaled_difference`] for a point and a centre whose angle components are both
    /// in `[-pi, pi]` (a snapshot's support states and a wrapped query): a comparison instead
    /// of a `floor` per angle ([`wrap_near`]).
    #[inline(always)]
    pub fn scaled_difference_near(&self, x: &[T; N], centre: &[T; N]) -> [T; N] {
        let mut z = [T::zero(); N];
        for k in 0..N {
            let mut d = x[k] - centre[k];
            if self.angle[k] {
                d = wrap_near(d);
            }
            z[k] = d * self.scale[k];
        }
        z
    }

    /// The query with its angle components wrapped into `[-pi, pi)`.
    #[inline]
    pub fn wrap_query(&self, x: &[T; N]) -> [T; N] {
        let mut q = *x;
        for k in 0..N {
            if self.angle[k] {
                q[k] = wrap_difference(q[k]);
            }
        }
        q
    }

    /// The exponent `|z|^2 = (x - c)^T D (x - c)` of the kernel.
    #[inline]
    pub fn distance2(&self, z: &[T; N]) -> T {
        let mut acc = T::zero();
        for v in z {
            acc += *v * *v;
        }
        acc
    }

    /// The kernel weight `exp(-(x - c)^T D (x - c))`.
    #[inline]
    pub fn weight(&self, x: &[T; N], centre: &[T; N]) -> T {
        (-self.distance2(&self.scaled_difference(x, centre))).exp_libm()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn weight_is_gaussian_with_wrapped_angles() {
        let k = Kernel::from_bandwidth(&[30.0f64, 3.0], [true, false]);
        assert_eq!(k.weight(&[0.3, 1.0], &[0.3, 1.0]), 1.0);
        let w = k.weight(&[0.1, 0.5], &[0.0, 0.0]);
        assert!((w - (-(30.0 * 0.01 + 3.0 * 0.25f64)).exp()).abs() < 1e-12);
        // Across the wrap: pi - 0.05 and -pi + 0.05 are 0.1 apart.
        let pi = core::f64::consts::PI;
        let w = k.weight(&[pi - 0.05, 0.0], &[-pi + 0.05, 0.0]);
        assert!((w - (-30.0 * 0.01f64).exp()).abs() < 1e-9, "{w}");
        // f32 agrees with f64.
        let k32 = Kernel::from_bandwidth(&[30.0f32, 3.0], [true, false]);
        let w32 = k32.weight(&[0.1, 0.5], &[0.0, 0.0]);
        assert!((w32 as f64 - (-1.05f64).exp()).abs() < 1e-6);
    }
}
