//! Eq. 15 in integer arithmetic over a validated [`QuantPayload`]: the fixed-point policy's
//! one implementation (the runtime's `QuantizedPolicy` and the trainer run this function).
//!
//! Per support point the hot loop is integers only: the code differences to the query (angles
//! wrapped modulo their period), the scaled differences `z_k` in Q12 (one 32x32->64 multiply
//! and a shift by the per-dim [`Axis`] factors), `d^2 = |z|^2` in Q24, the log weight
//! `e_j = ln u_j - d^2` in Q24, the kernel weight `e^-d^2` and the regression weight
//! `e^(e_j - e_ref)` from the table of [`super::exp`], and the weighted sums of eq. 15 in
//! `i64` (`sum w`, `sum w z`, `sum w z z^T`, `sum w a`, `sum w z a^T`, `sum w r`), weights in
//! Q16. The reference `e_ref` is a multiple of `ln 2` that follows the largest `e_j` seen:
//! when it rises by `k ln 2`, every sum is shifted right by `k` bits, the integer form of the
//! `f32` evaluation's rescaling (so the weights stay in `[0, 2)` and nothing overflows).
//!
//! Once per evaluation the sums become the local regression's means and centred co-moments
//! (the centring in `i128`, exact) and [`PolicyParams::finish`] solves it in `f32`, the same
//! code as every other evaluation: a few hundred `f32` operations per evaluation, none per
//! point.
//!
//! Where no point is within the cut-off, the nearest non-empty ring of cells answers: its
//! points weighted by `u_j e^-(d_j^2 - d_min^2)`, without slopes (the weighted mean action),
//! and the kernel weight (about 0) says the state is outside the data.

use super::exp::exp_neg_q30;
use super::geometry::{for_each_cell, on_ring};
pub use super::geometry::{Axis, Geometry};
use super::sums::{finish, record_bytes, state_codes, values, Sums};
use super::QuantPayload;
use crate::grid::{ring_box, MAX_CELLS};
use crate::policy::{check_state, EvalError, PolicyOutput, PolicyParams, Trace};

/// Evaluates eq. 15 at `state` in fixed point (see the module docs): the mean action, its
/// std and the total kernel weight, and how the index was walked.
pub fn evaluate<const S: usize, const A: usize>(
    p: &QuantPayload<'_>,
    params: &PolicyParams<f32, S, A>,
    geo: &Geometry<S>,
    state: &[f32; S],
) -> Result<(PolicyOutput<f32, A>, Trace), EvalError> {
    check_state(state)?;
    let q: [i32; S] = core::array::from_fn(|k| geo.code(k, state[k]));
    let mut sums = Sums::<S, A>::new();
    let mut trace = Trace::default();
    let mut lo = [0i32; S];
    let mut len = [0i32; S];
    for k in 0..S {
        let ax = &geo.axes[k];
        let c = q[k].div_euclid(ax.per_cell);
        let (mut a, mut b) = (c - ax.reach_cells, c + ax.reach_cells);
        if ax.period > 0 {
            if b - a + 1 >= ax.count {
                (a, b) = (0, ax.count - 1);
            }
        } else {
            a = a.max(0);
            b = b.min(ax.count - 1);
        }
        lo[k] = a;
        len[k] = b - a + 1;
    }
    for_each_cell(&lo, &len, geo, |idx, cell| {
        // Cells whose nearest face is beyond the cut-off hold no point within it.
        let mut gap = 0i32;
        for k in 0..S {
            gap = gap.saturating_add(geo.gap2(k, q[k], idx[k]));
        }
        if gap > geo.cutoff_q24 {
            return;
        }
        trace.cells += 1;
        for j in p.cell_points(cell) {
            let Some(b) = record_bytes::<S, A>(p, j) else {
                continue;
            };
            trace.points += 1;
            let c = state_codes::<S>(b);
            let mut z = [0i32; S];
            let mut d2 = 0i32;
            let mut inside = true;
            for k in 0..S {
                let d = geo.delta(k, c[k], q[k]);
                if d.abs() > geo.axes[k].reach {
                    inside = false;
                    break;
                }
                z[k] = geo.z(k, d);
                d2 += z[k] * z[k];
                if d2 > geo.cutoff_q24 {
                    inside = false;
                    break;
                }
            }
            if !inside {
                continue;
            }
            trace.within += 1;
            let (lnu, y, r) = values::<S, A>(p, b);
            sums.kernel_q30 += u64::from(exp_neg_q30(d2));
            sums.add(lnu - d2, &z, &y, &r);
        }
    });
    if !sums.started {
        trace.nearest = true;
        nearest(p, geo, &q, &mut sums, &mut trace);
    }
    Ok((finish(p, params, &sums), trace))
}

/// The nearest non-empty ring of cells around the query's (clamped) cell: its points
/// weighted by `u_j e^-(d_j^2 - d_min^2)`, with `z = 0` (no slopes).
fn nearest<const S: usize, const A: usize>(
    p: &QuantPayload<'_>,
    geo: &Geometry<S>,
    q: &[i32; S],
    sums: &mut Sums<S, A>,
    trace: &mut Trace,
) {
    let base: [i32; S] = core::array::from_fn(|k| {
        q[k].div_euclid(geo.axes[k].per_cell)
            .clamp(0, geo.axes[k].count - 1)
    });
    let far = |c: &[i32; S]| -> i64 {
        let mut d2 = 0i64;
        for k in 0..S {
            let z = geo
                .z_far(k, geo.delta(k, c[k], q[k]))
                .clamp(-(1 << 24), 1 << 24);
            d2 += z * z;
        }
        d2
    };
    let count: [i32; S] = core::array::from_fn(|k| geo.axes[k].count);
    let angle: [bool; S] = core::array::from_fn(|k| geo.axes[k].period > 0);
    if p.support_len() == 0 {
        return;
    }
    for ring in 0..=MAX_CELLS as i32 {
        let Some((lo, len)) = ring_box(&count, &angle, &base, ring) else {
            return;
        };
        // Two passes over the ring: the nearest distance, then the weights relative to it.
        let mut d_min = i64::MAX;
        on_ring(&lo, &len, &base, ring, geo, |cell| {
            trace.cells += 1;
            for j in p.cell_points(cell) {
                if let Some(b) = record_bytes::<S, A>(p, j) {
                    d_min = d_min.min(far(&state_codes::<S>(b)));
                }
            }
        });
        if d_min == i64::MAX {
            continue;
        }
        on_ring(&lo, &len, &base, ring, geo, |cell| {
            for j in p.cell_points(cell) {
                if let Some(b) = record_bytes::<S, A>(p, j) {
                    trace.points += 1;
                    let (lnu, y, r) = values::<S, A>(p, b);
                    let rel =
                        (far(&state_codes::<S>(b)) - d_min).min(i64::from(i32::MAX / 2)) as i32;
                    sums.add(lnu - rel, &[0; S], &y, &r);
                }
            }
        });
        return;
    }
}
