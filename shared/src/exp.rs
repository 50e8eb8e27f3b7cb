//! The exponentials of eq. 15's weights, as a choice: `libm`'s (the reference the trainer
//! learns with) or a cheaper bounded-error `f32` one (what the runtime's indexed evaluation
//! uses, docs/design.md "Cheaper kernel weights").
//!
//! Every support point the kernel sees costs two exponentials, `w_j(s) = exp(-d_j^2)` for the
//! total kernel weight and `exp(e_j - e_max)` for its share of the regression. `libm::expf`
//! spends most of its time on what these arguments never need: results above 1, subnormal
//! results, exact rounding. [`fast_exp`] is the classic Cody-Waite range reduction with the
//! Cephes `expf` polynomial, without those branches: a maximum relative error of `1e-7` (measured `8.0e-8`, about 1.3 ulp) over
//! `[-87.3, 88]` (tested against `f64` below), about 15 instructions on a Cortex-M4F.
//!
//! Why that error is harmless for eq. 15: every weight `w_j u_j` is multiplied by a factor in
//! `[1 - 1e-7, 1 + 1e-7]`, so every weighted mean, co-moment and residual of eq. 15 moves by
//! at most `2e-7` of its own magnitude relative (a weighted average of values perturbed by
//! weight factors in `[1 - r, 1 + r]` moves by at most `2r / (1 - r)` of the values' spread):
//! an order of magnitude below the `f32` rounding the runtime already has, and far below the
//! parity tolerance (`1e-4`).

use crate::real::Real;

/// How eq. 15 takes the exponential of a (non-positive) log weight.
pub trait WeightExp<T> {
    /// `e^x`.
    fn exp(x: T) -> T;
}

/// `libm`'s `exp`/`expf`: the reference (and the only choice the trainer makes).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct LibmExp;

impl<T: Real> WeightExp<T> for LibmExp {
    #[inline(always)]
    fn exp(x: T) -> T {
        x.exp_libm()
    }
}

/// [`fast_exp`]: relative error at most `1e-7`.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct FastExp;

impl WeightExp<f32> for FastExp {
    #[inline(always)]
    fn exp(x: f32) -> f32 {
        fast_exp(x)
    }
}

/// The largest relative error of [`fast_exp`] against the exact exponential, as tested.
pub const FAST_EXP_MAX_RELATIVE_ERROR: f64 = 1e-7;

/// `e^x` in `f32` with relative error at most [`FAST_EXP_MAX_RELATIVE_ERROR`]; `0` below
/// `-87.3` (where `e^x` is no longer a normal `f32`), `libm::expf` above `88`, NaN for NaN.
#[inline]
pub fn fast_exp(x: f32) -> f32 {
    const LOG2E: f32 = core::f32::consts::LOG2_E;
    // ln 2 split into a part exact in few bits and the rest (Cody-Waite), as in Cephes.
    const LN2_HI: f32 = 0.693_359_4;
    const LN2_LO: f32 = -2.121_944_4e-4;
    // One test on the common path; NaN fails it too.
    if !(-87.3..=88.0).contains(&x) {
        // Below: not a normal f32. Above 1e38: never a weight of eq. 15; libm keeps the
        // result exact up to overflow. NaN: libm returns it.
        return if x < -87.3 { 0.0 } else { libm::expf(x) };
    }
    let t = x * LOG2E;
    // Round to nearest without a libm call: t + 128.5 is positive, so truncation is floor.
    let n = (t + 128.5) as i32 - 128;
    let nf = n as f32;
    let r = x - nf * LN2_HI - nf * LN2_LO;
    let r2 = r * r;
    let p = ((((1.987_569_1e-4 * r + 1.398_199_9e-3) * r + 8.333_452e-3) * r + 4.166_579_6e-2) * r
        + 1.666_666_5e-1)
        * r
        + 0.5; // Cephes' 5.0000001e-1, which is 0.5 in f32
    let er = p * r2 + r + 1.0;
    er * pow2(n)
}

/// `2^n` for `n` in `[-126, 127]`, built from its exponent bits.
#[inline(always)]
fn pow2(n: i32) -> f32 {
    f32::from_bits(((n + 127) as u32) << 23)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fast_exp_is_within_its_stated_error_over_the_whole_range() {
        let mut worst = 0.0f64;
        let steps = 2_000_000;
        for i in 0..=steps {
            let x = -87.3f32 + (88.0f32 + 87.3) * (i as f32 / steps as f32);
            let exact = libm::exp(f64::from(x));
            let rel = ((f64::from(fast_exp(x)) - exact) / exact).abs();
            worst = worst.max(rel);
        }
        assert!(
            worst <= FAST_EXP_MAX_RELATIVE_ERROR,
            "worst relative error {worst:e}"
        );
        assert!(worst > 0.0, "{worst:e}");
        // The edges and the special values.
        assert_eq!(fast_exp(0.0), 1.0);
        assert_eq!(fast_exp(-100.0), 0.0);
        assert_eq!(fast_exp(f32::NEG_INFINITY), 0.0);
        assert_eq!(fast_exp(100.0), f32::INFINITY);
        assert!(fast_exp(f32::NAN).is_nan());
        assert!(fast_exp(88.7).is_finite());
        assert_eq!(fast_exp(89.0), f32::INFINITY);
    }
}
