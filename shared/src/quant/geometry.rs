//! The integer geometry of a fixed-point payload: per state dim, the factors that turn code
//! differences into scaled kernel distances (derived once at load from the steps and the
//! kernel, checked to fit 32-bit arithmetic), and the walks over the cells of the index.

use super::exp::ONE_Q24;
use super::QuantPayload;
use crate::grid::{odometer, ring_cells};
use crate::snapshot::SnapshotError;

/// One state dim's integer geometry, derived from the payload's steps and the kernel.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    /// The value of code 0.
    pub origin: f32,
    /// Units per code.
    pub step: f32,
    /// Codes around the circle for an angle (`count * per_cell`), 0 otherwise.
    pub period: i32,
    /// Cells along the dim.
    pub count: i32,
    /// Codes per cell.
    pub per_cell: i32,
    /// `z` (Q12) per code is `gain / 2^shift`.
    pub gain: i32,
    /// See `gain`.
    pub shift: u32,
    /// Code differences beyond this cannot be within the cut-off.
    pub reach: i32,
    /// Cells beyond this many cannot hold a point within the cut-off.
    pub reach_cells: i32,
}

impl Axis {
    /// Dim `k`'s geometry from the payload's step and cell counts and the kernel's `scale`
    /// along it (the cut-off checked by the caller): `BadGrid` or `BadScale` if a factor is
    /// out of the range the arithmetic allows. The loader calls it once per dim.
    pub fn derive(p: &QuantPayload<'_>, k: usize, scale: f32) -> Result<Self, SnapshotError> {
        let bad = |field| SnapshotError::BadScale { field };
        let radius = libm::sqrtf(p.cutoff) * 4096.0;
        let (origin, step) = match (p.state_origin.get(k), p.state_step.get(k)) {
            (Some(o), Some(s)) => (o, s),
            _ => return Err(SnapshotError::Decode),
        };
        let (count, per_cell) = match (p.cell_count.get(k), p.codes_per_cell.get(k)) {
            (Some(c), Some(w)) => (c, w),
            _ => return Err(SnapshotError::Decode),
        };
        if count == 0 || per_cell == 0 || u64::from(count) * u64::from(per_cell) > 65_536 {
            return Err(SnapshotError::BadGrid { field: "codes" });
        }
        let g = step * scale * 4096.0;
        if !(MIN_GAIN..=MAX_GAIN).contains(&g) {
            return Err(bad("state_step"));
        }
        let reach = (radius / g).min(65_536.0) as i32 + 1;
        // The largest shift with gain * (reach + 1) < 2^31, so that z = d gain >> shift
        // is one 32-bit multiply for every |d| <= reach (at least 15 bits of gain).
        let limit = 2_147_483_648.0 / (reach as f32 + 1.0);
        let (mut shift, mut scaled) = (0u32, g);
        while shift < 31 && scaled * 2.0 < limit {
            shift += 1;
            scaled *= 2.0;
        }
        // Checked in integers: the f32 limit may round up.
        let mut gain = scaled as i64;
        while gain * (i64::from(reach) + 1) >= 1 << 31 {
            gain -= 1;
        }
        if gain < 1 {
            return Err(bad("state_step"));
        }
        let gain = gain as i32;
        let mut ax = Axis {
            origin,
            step,
            period: 0,
            count: count as i32,
            per_cell: per_cell as i32,
            gain,
            shift,
            reach,
            reach_cells: (reach + per_cell as i32 - 1) / per_cell as i32,
        };
        if k < 16 && (p.angle_mask >> k) & 1 == 1 {
            ax.period = (count * per_cell) as i32;
            let span = step * ax.period as f32;
            let two_pi = 2.0 * core::f32::consts::PI;
            if (origin + core::f32::consts::PI).abs() > 1e-3 || (span - two_pi).abs() > 1e-3 {
                return Err(bad("angle_step"));
            }
        }
        Ok(ax)
    }
}

/// The integer geometry of a payload: one [`Axis`] per state dim and the cut-off in Q24.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Geometry<const S: usize> {
    /// Per state dim.
    pub axes: [Axis; S],
    /// The cut-off `d^2` in Q24.
    pub cutoff_q24: i32,
}

/// `z` per code (Q12) at most this: a coarser code would be more than a kernel unit.
const MAX_GAIN: f32 = 4096.0;
/// `z` per code (Q12) at least this.
const MIN_GAIN: f32 = 1.0 / 16_777_216.0;

impl<const S: usize> Geometry<S> {
    /// Derives the integer factors from a payload whose dims are `S` and whose arrays
    /// [`super::validate`] checked (lengths, finite, positive), with the kernel `scale`
    /// (`sqrt` of the bandwidths). `BadScale` if a factor is out of the range the arithmetic
    /// allows.
    pub fn derive(p: &QuantPayload<'_>, scale: &[f32; S]) -> Result<Self, SnapshotError> {
        Self::derive_prefix(p, scale, S)
    }

    /// [`Geometry::derive`] for the first `n` dims only (the loader pads to `MAX_DIM`).
    pub(super) fn derive_prefix(
        p: &QuantPayload<'_>,
        scale: &[f32; S],
        n: usize,
    ) -> Result<Self, SnapshotError> {
        if !(p.cutoff > 0.0 && p.cutoff <= super::MAX_CUTOFF) {
            return Err(SnapshotError::BadScale { field: "cutoff" });
        }
        let mut axes = [Axis {
            origin: 0.0,
            step: 1.0,
            period: 0,
            count: 1,
            per_cell: 1,
            gain: 1,
            shift: 0,
            reach: 0,
            reach_cells: 0,
        }; S];
        for (k, ax) in axes.iter_mut().enumerate().take(n) {
            *ax = Axis::derive(p, k, scale[k])?;
        }
        Ok(Geometry {
            axes,
            cutoff_q24: (p.cutoff * ONE_Q24 as f32) as i32,
        })
    }

    /// The code of `x` along dim `k` (an angle wrapped into `0 .. period`), clamped far
    /// outside the grid.
    #[inline]
    pub fn code(&self, k: usize, x: f32) -> i32 {
        let ax = &self.axes[k];
        if ax.period > 0 {
            let w = crate::angle::wrap_difference(x);
            let c = libm::roundf((w - ax.origin) / ax.step) as i32;
            c.rem_euclid(ax.period)
        } else {
            let u = libm::roundf((x - ax.origin) / ax.step);
            u.clamp(-16_777_216.0, 16_777_216.0) as i32
        }
    }

    /// The code difference of a point's code `c` to the query's `q` along dim `k`, an
    /// angle's wrapped into `[-period / 2, period / 2)`.
    #[inline(always)]
    pub(super) fn delta(&self, k: usize, c: i32, q: i32) -> i32 {
        let ax = &self.axes[k];
        let mut d = c - q;
        if ax.period > 0 {
            if 2 * d >= ax.period {
                d -= ax.period;
            } else if 2 * d < -ax.period {
                d += ax.period;
            }
        }
        d
    }

    /// `z` in Q12 of a code difference `d` with `|d| <= reach` (one 32-bit multiply).
    #[inline(always)]
    pub(super) fn z(&self, k: usize, d: i32) -> i32 {
        let ax = &self.axes[k];
        (d * ax.gain) >> ax.shift
    }

    /// `z` in Q12 of any code difference `d` (`|d| < 2^25`), in 64 bits.
    pub(super) fn z_far(&self, k: usize, d: i32) -> i64 {
        let ax = &self.axes[k];
        (i64::from(d) * i64::from(ax.gain)) >> ax.shift
    }

    /// The squared `z` (Q24) from the query's code `q` to the nearest code of cell `i`
    /// (unwrapped index; an angle's nearest image around the circle), capped past the reach.
    #[inline(always)]
    pub(super) fn gap2(&self, k: usize, q: i32, i: i32) -> i32 {
        let ax = &self.axes[k];
        let lo = i * ax.per_cell;
        let hi = lo + ax.per_cell - 1;
        let gap = |q: i32| (lo - q).max(q - hi).max(0);
        let mut g = gap(q);
        if ax.period > 0 {
            g = g.min(gap(q - ax.period)).min(gap(q + ax.period));
        }
        let z = self.z(k, g.min(ax.reach));
        z * z
    }
}

/// Calls `visit` with the cells of the box `lo .. lo + len` that lie on the ring `ring`
/// around `base` (Chebyshev distance in cells, around the circle for angles), in time
/// proportional to their number ([`crate::grid::ring_cells`]).
pub(super) fn on_ring<const S: usize>(
    lo: &[i32; S],
    len: &[i32; S],
    base: &[i32; S],
    ring: i32,
    geo: &Geometry<S>,
    mut visit: impl FnMut(usize),
) {
    ring_cells(lo, len, base, ring, |idx| visit(linear(idx, geo)));
}

/// Calls `visit` with every cell of the box `lo .. lo + len`: its unwrapped indices and its
/// number (angle indices wrapped).
#[inline(always)]
pub(super) fn for_each_cell<const S: usize>(
    lo: &[i32; S],
    len: &[i32; S],
    geo: &Geometry<S>,
    mut visit: impl FnMut(&[i32; S], usize),
) {
    odometer(lo, len, |idx| visit(idx, linear(idx, geo)));
}

/// The row-major number of the cell at (unwrapped) indices `idx`.
#[inline(always)]
fn linear<const S: usize>(idx: &[i32; S], geo: &Geometry<S>) -> usize {
    let mut cell = 0usize;
    for k in 0..S {
        let count = geo.axes[k].count.max(1);
        cell = cell * count as usize + idx[k].rem_euclid(count) as usize;
    }
    cell
}
