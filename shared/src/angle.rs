//! Angle wrapping: every angle in a state lives in `[-pi, pi)`, and kernel distances on angles
//! use the wrapped difference.

use core::f64::consts::PI;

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
