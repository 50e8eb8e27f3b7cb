//! The real types the shared math runs in (`f64` on the host, `f32` on the target), with
//! `exp` and `ln` always from `libm`.
//!
//! Through `nalgebra::RealField`, `exp` resolves to `libm` or to `std` depending on which
//! features other crates in the build switch on (`num-traits/std`), so adding an unrelated
//! dependency could change every trained policy's bits. Calling `libm` directly keeps the
//! numbers the same in every build, on the host and on the microcontroller.

use nalgebra::RealField;

/// A real scalar of the shared math: `RealField` plus build-independent `exp` and `ln`.
pub trait Real: RealField + Copy {
    /// `e^self`, from `libm`.
    fn exp_libm(self) -> Self;
    /// The natural logarithm, from `libm`.
    fn ln_libm(self) -> Self;
    /// The value of a snapshot's `f32` in this type (exact: every `f32` is an `f64`).
    fn from_snapshot_f32(x: f32) -> Self;
}

impl Real for f64 {
    #[inline]
    fn exp_libm(self) -> Self {
        libm::exp(self)
    }
    #[inline]
    fn ln_libm(self) -> Self {
        libm::log(self)
    }
    #[inline]
    fn from_snapshot_f32(x: f32) -> Self {
        f64::from(x)
    }
}

impl Real for f32 {
    #[inline]
    fn exp_libm(self) -> Self {
        libm::expf(self)
    }
    #[inline]
    fn ln_libm(self) -> Self {
        libm::logf(self)
    }
    #[inline]
    fn from_snapshot_f32(x: f32) -> Self {
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn exp_and_ln_agree_with_the_definitions() {
        assert_eq!(0.0f64.exp_libm(), 1.0);
        assert!((1.0f64.exp_libm() - core::f64::consts::E).abs() < 1e-15);
        assert!((core::f32::consts::E.ln_libm() - 1.0).abs() < 1e-6);
        assert_eq!((-800.0f64).exp_libm(), 0.0);
    }
}
