//! Angle wrapping, all of it: every angle in a state lives in `[-pi, pi)` ([`wrap`]), and
//! kernel distances on angles use the wrapped difference ([`wrap_difference`]).
//!
//! Two functions on purpose. [`wrap`] is part of the plants' definition (docs/design.md: the
//! angle is wrapped after each step, by `fmod`), so every recorded trajectory and result
//! depends on its rounding; [`wrap_difference`] is generic over `f32`/`f64` for the kernels and
//! leaves an in-range difference exactly as it is. Either one in both places moves results by
//! an ulp, and online learning amplifies that: measured, the pendulum's seed 1 exported
//! -188.54 (floor form in the plant) or -180.73 (fmod form in the kernels) instead of -182.43.

use core::f64::consts::PI;
use nalgebra::RealField;

/// Wraps an angle into `[-pi, pi)`.
pub fn wrap(x: f64) -> f64 {
    let two_pi = 2.0 * PI;
    let mut y = libm::fmod(x + PI, two_pi);
    if y < 0.0 {
        y += two_pi;
    }
    let w = y - PI;
    // fmod can round to exactly 2*pi - eps + pi; keep the half-open interval.
    if w >= PI {
        w - two_pi
    } else {
        w
    }
}

/// Wraps an angle difference into `[-pi, pi)` in any real type.
pub fn wrap_difference<T: RealField + Copy>(d: T) -> T {
    let pi = T::pi();
    let two_pi = T::two_pi();
    d - two_pi * ((d + pi) / two_pi).floor()
}

/// Wraps the difference of two angles that are each in `[-pi, pi]` (so `d` is in
/// `[-2 pi, 2 pi]`) into `[-pi, pi)` with one comparison each way instead of a `floor`: what
/// the runtime's inner loop uses after wrapping the query once with [`wrap_difference`]. For
/// such `d` it is [`wrap_difference`] up to the rounding of `(d + pi) / 2 pi` at the edges.
#[inline(always)]
pub fn wrap_near<T: RealField + Copy>(d: T) -> T {
    let pi = T::pi();
    if d >= pi {
        d - T::two_pi()
    } else if d < -pi {
        d + T::two_pi()
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wraps_into_half_open_interval() {
        assert_eq!(wrap(0.0), 0.0);
        assert!((wrap(PI) + PI).abs() < 1e-12, "pi maps to -pi");
        assert!((wrap(-PI) + PI).abs() < 1e-12);
        assert!((wrap(3.0 * PI / 2.0) + PI / 2.0).abs() < 1e-12);
        assert!((wrap(-7.0) - (-7.0 + 2.0 * PI)).abs() < 1e-12);
        for k in -50..50 {
            let x = k as f64 * 0.37;
            let w = wrap(x);
            assert!((-PI..PI).contains(&w), "{x} -> {w}");
            let turns = (x - w) / (2.0 * PI);
            assert!((turns - turns.round()).abs() < 1e-9);
        }
    }
}
