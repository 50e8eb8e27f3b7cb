//! The exponential of the fixed-point evaluation: `e^-x` for `x >= 0` in Q24, as a Q30
//! integer, from a 65-entry table of `2^(-i/64)` with linear interpolation.
//!
//! `e^-x = 2^-y` with `y = x log2(e)`: the integer part of `y` is a right shift, the fraction
//! indexes the table (its top 6 bits) and interpolates between two entries (the other 18).
//! Linear interpolation of `2^-f` over steps of `1/64` errs by at most `(ln 2 / 64)^2 / 8 =
//! 1.5e-5` relative, and the Q30 entries round by `2^-30`: what docs/firmware.md ("Fixed
//! point") calls the exponential's error, below the Q16 resolution the regression weights
//! are kept in. Integer operations only: one 32x32->64 multiply for `y`, one for the
//! interpolation.

/// `round(2^30 * 2^(-i/64))` for `i = 0..=64` (checked against `libm` in the tests).
const TABLE: [u32; 65] = [
    1073741824, 1062175491, 1050733751, 1039415261, 1028218693, 1017142735, 1006186087, 995347464,
    984625594, 974019220, 963527098, 953147997, 942880699, 932724001, 922676710, 912737649,
    902905651, 893179563, 883558244, 874040567, 864625413, 855311680, 846098274, 836984114,
    827968132, 819049271, 810226483, 801498734, 792865000, 784324269, 775875538, 767517817,
    759250125, 751071493, 742980960, 734977579, 727060411, 719228525, 711481005, 703816941,
    696235434, 688735596, 681316545, 673977412, 666717336, 659535466, 652430958, 645402981,
    638450708, 631573326, 624770026, 618040012, 611382493, 604796689, 598281827, 591837143,
    585461881, 579155293, 572916640, 566745190, 560640218, 554601009, 548626854, 542717053,
    536870912,
];

/// `log2(e)` in Q30.
const LOG2E_Q30: u64 = 1_549_082_005;

/// One in Q24, the fixed-point format of every log weight and squared distance.
pub const ONE_Q24: i32 = 1 << 24;

/// `ln 2` in Q24.
pub const LN2_Q24: i32 = 11_629_080;

/// `e^-x` in Q30 (`2^30` is 1) for `x` in Q24; `2^30` for `x <= 0`, 0 once the result is
/// below `2^-30`.
#[inline(always)]
pub fn exp_neg_q30(x: i32) -> u32 {
    if x <= 0 {
        return TABLE[0];
    }
    // y = x log2(e) in Q24: below 2^32 for any x < 2^31 (one 32x32->64 multiply).
    let y = ((x as u64 * LOG2E_Q30) >> 30) as u32;
    let shift = y >> 24;
    if shift >= 31 {
        return 0;
    }
    let i = ((y >> 18) & 63) as usize;
    let rem = y & 0x3_FFFF;
    let (hi, lo) = match (TABLE.get(i), TABLE.get(i + 1)) {
        (Some(&h), Some(&l)) => (h, l),
        _ => return 0,
    };
    // hi - lo < 2^24 and rem < 2^18: the product needs 42 bits, its top part fits 32.
    let v = hi - ((u64::from(hi - lo) * u64::from(rem)) >> 18) as u32;
    v >> shift
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_table_is_two_to_the_minus_i_over_64() {
        for (i, &t) in TABLE.iter().enumerate() {
            let exact = libm::exp2(-(i as f64) / 64.0) * (1u64 << 30) as f64;
            assert!((t as f64 - exact).abs() <= 0.5, "{i}: {t} {exact}");
        }
        assert_eq!(
            LN2_Q24,
            libm::round(core::f64::consts::LN_2 * (1 << 24) as f64) as i32
        );
    }

    #[test]
    fn exp_neg_is_within_two_e_minus_five_relative_where_it_is_not_rounded_away() {
        let mut worst = 0.0f64;
        let steps = 400_000;
        for i in 0..=steps {
            let x = 20.0 * i as f64 / steps as f64;
            let q = libm::round(x * ONE_Q24 as f64) as i32;
            let exact = libm::exp(-(q as f64) / ONE_Q24 as f64);
            let got = exp_neg_q30(q) as f64 / (1u64 << 30) as f64;
            // Relative error where the Q30 result has at least 2^16 of resolution; absolute
            // (one part in 2^30 per shift) below.
            if exact > 1.0 / 16384.0 {
                worst = worst.max((got - exact).abs() / exact);
            } else {
                assert!((got - exact).abs() < 4.0 / (1u64 << 30) as f64, "{x}");
            }
        }
        assert!(worst < 2e-5, "{worst:e}");
        assert!(worst > 0.0);
        assert_eq!(exp_neg_q30(0), 1 << 30);
        assert_eq!(exp_neg_q30(-5), 1 << 30);
        assert_eq!(exp_neg_q30(i32::MAX), 0);
        assert_eq!(exp_neg_q30(22 * ONE_Q24), 0);
        assert!(exp_neg_q30(20 * ONE_Q24) > 0);
    }
}
