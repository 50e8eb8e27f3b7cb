//! The weighted sums of eq. 15 in integers, the reading of a record's codes, and the one
//! step from the sums to the local regression in `f32` ([`finish`]).

use super::exp::{exp_neg_q30, LN2_Q24, ONE_Q24};
use super::QuantPayload;
use crate::policy::{PolicyOutput, PolicyParams, WeightedSums};
use crate::ridge::LocalRidge;

/// The weighted sums of eq. 15 in integers (weights Q16 relative to `e^e_ref`).
pub(super) struct Sums<const S: usize, const A: usize> {
    pub(super) e_ref: i32,
    pub(super) started: bool,
    w: i64,
    wz: [i64; S],
    wzz: [[i64; S]; S],
    wy: [i64; A],
    wzy: [[i64; A]; S],
    wr: [i64; A],
    pub(super) kernel_q30: u64,
}

impl<const S: usize, const A: usize> Sums<S, A> {
    pub(super) fn new() -> Self {
        Sums {
            e_ref: 0,
            started: false,
            w: 0,
            wz: [0; S],
            wzz: [[0; S]; S],
            wy: [0; A],
            wzy: [[0; A]; S],
            wr: [0; A],
            kernel_q30: 0,
        }
    }

    /// Shifts every sum right by `k` bits: the reference rose by `k ln 2`.
    fn shift(&mut self, k: i32) {
        let k = k.clamp(0, 63) as u32;
        self.w >>= k;
        for a in 0..S {
            self.wz[a] >>= k;
            for b in 0..S {
                self.wzz[a][b] >>= k;
            }
            for b in 0..A {
                self.wzy[a][b] >>= k;
            }
        }
        for b in 0..A {
            self.wy[b] >>= k;
            self.wr[b] >>= k;
        }
    }

    /// Counts a point with log weight `e` (Q24), scaled differences `z` (Q12, each below
    /// 2^15), action codes `y` and residual codes `r`.
    #[inline(always)]
    pub(super) fn add(&mut self, e: i32, z: &[i32; S], y: &[i32; A], r: &[i32; A]) {
        if !self.started {
            self.started = true;
            self.e_ref = e.div_euclid(LN2_Q24) * LN2_Q24;
        } else if e.saturating_sub(self.e_ref) >= LN2_Q24 {
            // In 64 bits: the validator admits log weights spanning about 2^31 + 2^29 in
            // Q24 (ln u codes times the step, less the cut-off), past what `i32` holds.
            let k = (i64::from(e) - i64::from(self.e_ref)) / i64::from(LN2_Q24);
            self.shift(k.min(63) as i32);
            // e_ref + k ln 2 <= e: it fits.
            self.e_ref = (i64::from(self.e_ref) + k * i64::from(LN2_Q24)) as i32;
        }
        // e - e_ref < ln 2: w = 2 e^(e - e_ref - ln 2) in Q16, below 2^17.
        let x = LN2_Q24.saturating_sub(e.saturating_sub(self.e_ref));
        let w = (exp_neg_q30(x) >> 13) as i32;
        if w == 0 {
            return;
        }
        self.w += i64::from(w);
        for a in 0..S {
            self.wz[a] += mul(w, z[a]);
            for b in a..S {
                self.wzz[a][b] += mul(w, z[a] * z[b]);
            }
            for b in 0..A {
                self.wzy[a][b] += mul(w, z[a] * y[b]);
            }
        }
        for b in 0..A {
            self.wy[b] += mul(w, y[b]);
            self.wr[b] += mul(w, r[b]);
        }
    }
}

/// `a * b` widened: one 32x32->64 multiply (`smull`), not a 64-bit multiply routine.
#[inline(always)]
fn mul(a: i32, b: i32) -> i64 {
    i64::from(a) * i64::from(b)
}

/// Record `j`'s bytes (`2 (S + 1 + 2 A)`), `None` past the records.
#[inline(always)]
pub(super) fn record_bytes<'p, const S: usize, const A: usize>(
    p: &QuantPayload<'p>,
    j: usize,
) -> Option<&'p [u8]> {
    let n = 2 * (S + 1 + 2 * A);
    let start = j.checked_mul(n)?;
    p.points.0.get(start..start.checked_add(n)?)
}

/// The `i`-th `u16` of a record (0 past its end, which a record from [`record_bytes`] never is).
#[inline(always)]
fn code_at(b: &[u8], i: usize) -> u16 {
    match b.get(2 * i..2 * i + 2) {
        Some(&[x, y]) => u16::from_le_bytes([x, y]),
        _ => 0,
    }
}

/// A record's state codes.
#[inline(always)]
pub(super) fn state_codes<const S: usize>(b: &[u8]) -> [i32; S] {
    core::array::from_fn(|k| i32::from(code_at(b, k)))
}

/// A record's log weight (Q24 relative to the offset), action codes and residual codes.
#[inline(always)]
pub(super) fn values<const S: usize, const A: usize>(
    p: &QuantPayload<'_>,
    b: &[u8],
) -> (i32, [i32; A], [i32; A]) {
    (
        i32::from(code_at(b, S) as i16) * p.log_weight_step as i32,
        core::array::from_fn(|k| i32::from(code_at(b, S + 1 + k) as i16)),
        core::array::from_fn(|k| i32::from(code_at(b, S + 1 + A + k))),
    )
}

/// The integer sums as the local regression of eq. 15 in `f32`, solved by
/// [`PolicyParams::finish`].
pub(super) fn finish<const S: usize, const A: usize>(
    p: &QuantPayload<'_>,
    params: &PolicyParams<f32, S, A>,
    s: &Sums<S, A>,
) -> PolicyOutput<f32, A> {
    let step = |a: &crate::snapshot::F32s<'_>, k: usize| a.get(k).unwrap_or(0.0);
    let kernel_weight = s.kernel_q30 as f32 * (1.0 / (1u64 << 30) as f32);
    if s.w <= 0 {
        return params.finish(&WeightedSums::from_parts(
            LocalRidge::new(),
            [0.0; A],
            0.0,
            kernel_weight,
        ));
    }
    let (w, wf) = (i128::from(s.w), s.w as f32);
    let inv = 1.0 / wf;
    let centred = |x: i128, y: i128, xy: i128| (w * xy - x * y) as f32 * inv;
    let mut mean_d = [0.0f32; S];
    let mut dd = [[0.0f32; S]; S];
    let mut dy = [[0.0f32; A]; S];
    let mut mean_y = [0.0f32; A];
    for b in 0..A {
        let (off, st) = (step(&p.action_offset, b), step(&p.action_step, b));
        mean_y[b] = off + st * (s.wy[b] as f32 * inv);
    }
    for a in 0..S {
        mean_d[a] = s.wz[a] as f32 * inv * (1.0 / 4096.0);
        for b in a..S {
            let v = centred(
                i128::from(s.wz[a]),
                i128::from(s.wz[b]),
                i128::from(s.wzz[a][b]),
            );
            dd[a][b] = v * (1.0 / 1_099_511_627_776.0); // 2^-40
            dd[b][a] = dd[a][b];
        }
        for b in 0..A {
            let v = centred(
                i128::from(s.wz[a]),
                i128::from(s.wy[b]),
                i128::from(s.wzy[a][b]),
            );
            dy[a][b] = step(&p.action_step, b) * v * (1.0 / 268_435_456.0); // 2^-28
        }
    }
    let residual: [f32; A] =
        core::array::from_fn(|b| step(&p.residual_step, b) * s.wr[b] as f32 * (1.0 / 65_536.0));
    let reg = LocalRidge::from_parts(wf * (1.0 / 65_536.0), mean_d, mean_y, dd, dy);
    let log_ref = p.log_weight_offset + s.e_ref as f32 * (1.0 / ONE_Q24 as f32);
    params.finish(&WeightedSums::from_parts(
        reg,
        residual,
        log_ref,
        kernel_weight,
    ))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The validator's extremes: `ln u` codes of -32768 and 32767 at the largest step
    /// (`|ln u| <= 2^30` in Q24), the first point at the cut-off (`d^2 = 2^29`). The
    /// difference of the two log weights is past `i32`: the sums must not depend on which
    /// point comes first (they gave torques -0.81 and +1.0 before the difference was taken
    /// in 64 bits).
    #[test]
    fn log_weights_at_the_validator_extremes_do_not_overflow() {
        let step = super::super::MAX_LOG_WEIGHT_STEP as i32;
        let light = -32_768 * step - (32 << 24);
        let heavy = 32_767 * step;
        let run = |order: [(i32, i32); 2]| {
            let mut s = Sums::<1, 1>::new();
            for (e, y) in order {
                s.add(e, &[0], &[y], &[0]);
            }
            (s.e_ref, s.w, s.wy[0])
        };
        let a = run([(light, 100), (heavy, -100)]);
        let b = run([(heavy, -100), (light, 100)]);
        assert_eq!(a, b);
        // Only the heavy point counts: the weighted mean action is its -100.
        assert_eq!(a.2, -100 * a.1);
        assert!(a.0 <= heavy && heavy - a.0 < LN2_Q24);
    }
}
