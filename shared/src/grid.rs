//! The spatial index of a snapshot (format version 2): a uniform grid over the state space
//! whose cells are a fraction of the kernel's cut-off radius wide, so that an evaluation of
//! eq. 15 visits only the cells the kernel can see (docs/design.md, "Spatial index").
//!
//! All index arithmetic is `f32` on the snapshot's own `f32` values, in this one module: the
//! trainer sorts the support points into cells with [`Grid::cell_of`], the loader checks every
//! point against the same function, and the runtime finds the cells near a query with
//! [`Grid::for_each_cell_near`]. Angle components are wrapped to `[-pi, pi)` and their cells
//! wrap around the circle.

use crate::angle::wrap_difference;

/// The most cells a grid may have (its cell table then holds `MAX_CELLS + 1` offsets).
pub const MAX_CELLS: usize = 65_536;

/// Slack of the cell test, relative and absolute in squared scaled distance: a cell is visited
/// when its nearest face is within `cutoff * (1 + SLACK) + SLACK`, so rounding in the cell
/// geometry can only add cells, never miss a point within the cut-off.
const SLACK: f32 = 1e-4;

/// The geometry of a grid over `S` state dims: cell `i` of dim `k` spans
/// `[origin_k + i width_k, origin_k + (i + 1) width_k)`, `0 <= i < count_k`; cells are numbered
/// row-major (the last dim varies fastest).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Grid<const S: usize> {
    /// Lower edge of the first cell per dim (`-pi` for an angle).
    pub origin: [f32; S],
    /// Cell width per dim, in state units.
    pub width: [f32; S],
    /// Cells per dim.
    pub count: [u32; S],
    /// Which dims are angles.
    pub angle: [bool; S],
}

impl<const S: usize> Grid<S> {
    /// The number of cells (the product of the counts; at most [`MAX_CELLS`] in a valid grid).
    pub fn cells(&self) -> usize {
        self.count
            .iter()
            .try_fold(1usize, |n, &c| n.checked_mul(c as usize))
            .unwrap_or(usize::MAX)
    }

    /// Where `x` lies along dim `k`, in cells from the origin (an angle wrapped first).
    #[inline]
    fn position(&self, k: usize, x: f32) -> f32 {
        let x = if self.angle[k] { wrap_difference(x) } else { x };
        (x - self.origin[k]) / self.width[k]
    }

    /// The cell of `x` along dim `k`: `None` outside the grid (an angle is always inside; one
    /// that rounds onto the upper edge belongs to the last cell).
    #[inline]
    pub fn cell_along(&self, k: usize, x: f32) -> Option<u32> {
        let u = self.position(k, x);
        let last = self.count[k].checked_sub(1)?;
        if self.angle[k] {
            return Some(floor_i32(u).clamp(0, last.min(MAX_CELLS as u32) as i32) as u32);
        }
        if u.is_nan() || u < 0.0 {
            return None;
        }
        let i = floor_i32(u);
        (i <= last.min(MAX_CELLS as u32) as i32).then_some(i as u32)
    }

    /// The cell (row-major number) holding `state`, `None` if it lies outside the grid.
    pub fn cell_of(&self, state: &[f32; S]) -> Option<usize> {
        let mut cell = 0usize;
        for k in 0..S {
            let i = self.cell_along(k, state[k])?;
            cell = cell * self.count[k] as usize + i as usize;
        }
        Some(cell)
    }

    /// Calls `visit` with every cell that may hold a point within squared scaled distance
    /// `cutoff` of `query` (`scale` is the kernel's `sqrt(D)`): the cells whose nearest face is
    /// within the cut-off, each once. Returns nothing if no cell is that near.
    pub fn for_each_cell_near(
        &self,
        scale: &[f32; S],
        query: &[f32; S],
        cutoff: f32,
        mut visit: impl FnMut(usize),
    ) {
        let radius = libm::sqrtf(cutoff);
        let mut u = [0.0f32; S];
        let mut lo = [0i32; S];
        let mut len = [0i32; S];
        let mut unit = [0.0f32; S];
        let mut laps = [false; S];
        for k in 0..S {
            u[k] = self.position(k, query[k]);
            unit[k] = self.width[k] * scale[k];
            let reach = radius / unit[k];
            let (mut a, mut b) = (floor_i32(u[k] - reach), floor_i32(u[k] + reach));
            let count = self.count[k].min(MAX_CELLS as u32) as i32;
            if self.angle[k] {
                // At most one lap: every cell of the circle once. A window that does not
                // reach half way round compares each cell with itself, not its images.
                laps[k] = b.saturating_sub(a).saturating_add(1) >= count / 2;
                b = b.min(a.saturating_add(count - 1));
            } else {
                a = a.max(0);
                b = b.min(count - 1);
                if a > b {
                    return;
                }
            }
            lo[k] = a;
            len[k] = b - a + 1;
        }
        let bound = cutoff * (1.0 + SLACK) + SLACK;
        odometer(&lo, &len, |idx| {
            let mut gap2 = 0.0f32;
            for k in 0..S {
                let g = self.gap(k, u[k], idx[k], laps[k]) * unit[k];
                gap2 += g * g;
            }
            if gap2 <= bound {
                visit(self.linear(idx));
            }
        });
    }

    /// Calls `visit` with every cell at Chebyshev distance exactly `ring` (in cells, around the
    /// circle for angles) from the cell nearest `query`; returns whether the grid has any cell
    /// that far. Rings `0, 1, 2, ...` reach every cell: the way to the nearest data when no
    /// support point is within the cut-off. One ring costs time in proportion to its cells
    /// ([`ring_cells`]), so the rings up to `r` cost what the box of radius `r` holds.
    pub fn for_each_cell_on_ring(
        &self,
        query: &[f32; S],
        ring: u32,
        mut visit: impl FnMut(usize),
    ) -> bool {
        let r = ring.min(MAX_CELLS as u32) as i32;
        let count = self.counts();
        let mut base = [0i32; S];
        for k in 0..S {
            base[k] = floor_i32(self.position(k, query[k])).clamp(0, (count[k] - 1).max(0));
        }
        let Some((lo, len)) = ring_box(&count, &self.angle, &base, r) else {
            return false;
        };
        ring_cells(&lo, &len, &base, r, |idx| visit(self.linear(idx)));
        true
    }

    /// The cells per dim, as the index arithmetic reads them (at most [`MAX_CELLS`]).
    pub fn counts(&self) -> [i32; S] {
        core::array::from_fn(|k| self.count[k].min(MAX_CELLS as u32) as i32)
    }

    /// The most cells along each dim that the window of [`Grid::for_each_cell_near`] spans
    /// for a kernel of `scale` and cut-off `cutoff`, whatever the query: the near search
    /// visits at most the product of these ([`crate::worst_case`]).
    pub fn window(&self, scale: &[f32; S], cutoff: f32) -> [i32; S] {
        let radius = libm::sqrtf(cutoff);
        let count = self.counts();
        core::array::from_fn(|k| {
            let reach = radius / (self.width[k] * scale[k]);
            // floor(u + reach) - floor(u - reach) + 1 <= 2 reach + 2; one more for rounding.
            let span = libm::ceilf(2.0 * reach) + 3.0;
            if span.is_nan() || span >= count[k] as f32 {
                count[k]
            } else {
                span as i32
            }
        })
    }

    /// The distance, in cells, from position `u` to cell `i` of dim `k` (0 inside it); with
    /// `laps`, an angle's cell is compared with its nearest image around the circle.
    #[inline]
    fn gap(&self, k: usize, u: f32, i: i32, laps: bool) -> f32 {
        let centre = i as f32 + 0.5;
        let mut d = u - centre;
        if laps {
            let count = self.count[k] as f32;
            d -= count * libm::floorf(d / count + 0.5);
        }
        (d.abs() - 0.5).max(0.0)
    }

    /// The row-major number of the cell at (unwrapped) indices `idx`.
    #[inline]
    fn linear(&self, idx: &[i32; S]) -> usize {
        let mut cell = 0usize;
        for k in 0..S {
            let count = self.count[k].min(MAX_CELLS as u32) as i32;
            cell = cell * count as usize + idx[k].rem_euclid(count.max(1)) as usize;
        }
        cell
    }
}

/// The box that rings `0 ..= ring` around cell `base` cover in a grid of `count` cells per
/// dim (`angle`: wrapping dims, whose box goes at most once around), as unwrapped lower
/// indices and lengths; `None` once no dim has a cell `ring` away (every cell was reached).
/// The one definition of the nearest-data search's extent: the `f32` and fixed-point
/// evaluations and [`crate::worst_case`] use it.
pub fn ring_box<const S: usize>(
    count: &[i32; S],
    angle: &[bool; S],
    base: &[i32; S],
    ring: i32,
) -> Option<([i32; S], [i32; S])> {
    let mut lo = [0i32; S];
    let mut len = [0i32; S];
    let mut reaches = false;
    for k in 0..S {
        let n = count[k].max(1);
        let (a, b) = if angle[k] {
            (ring.min((n - 1) / 2), ring.min(n / 2))
        } else {
            (ring.min(base[k]), ring.min(n - 1 - base[k]))
        };
        reaches |= a == ring || b == ring;
        lo[k] = base[k] - a;
        len[k] = a + b + 1;
    }
    reaches.then_some((lo, len))
}

/// Calls `f` with the index vectors of the box `lo .. lo + len` at Chebyshev distance exactly
/// `ring` from `base` (last dim fastest), in time proportional to their number: a row along
/// the last dim is walked whole only where another dim is on the ring, else only its two
/// ends are visited.
pub(crate) fn ring_cells<const S: usize>(
    lo: &[i32; S],
    len: &[i32; S],
    base: &[i32; S],
    ring: i32,
    mut f: impl FnMut(&[i32; S]),
) {
    let Some(last) = S.checked_sub(1) else {
        return;
    };
    let mut rows = *len;
    rows[last] = 1;
    let (first, end) = (lo[last], lo[last].saturating_add(len[last]));
    odometer(lo, &rows, |row| {
        let mut idx = *row;
        if (0..last).any(|k| (row[k] - base[k]).abs() == ring) {
            for i in first..end {
                idx[last] = i;
                f(&idx);
            }
        } else {
            let (a, b) = (base[last] - ring, base[last] + ring);
            for i in [Some(a), (b != a).then_some(b)].into_iter().flatten() {
                if (first..end).contains(&i) {
                    idx[last] = i;
                    f(&idx);
                }
            }
        }
    });
}

/// `floor(x)` as an integer, saturating (and `0` for NaN, which callers never pass): a
/// corrupt but valid-looking grid can put a query `1e30` cells away.
#[inline]
fn floor_i32(x: f32) -> i32 {
    let t = x as i32;
    if (t as f32) > x {
        t.saturating_sub(1)
    } else {
        t
    }
}

/// Calls `f` with every index vector in the box `lo[k] .. lo[k] + len[k]` (last dim fastest).
#[inline]
pub(crate) fn odometer<const S: usize>(
    lo: &[i32; S],
    len: &[i32; S],
    mut f: impl FnMut(&[i32; S]),
) {
    if len.iter().any(|&n| n <= 0) {
        return;
    }
    let mut idx = *lo;
    loop {
        f(&idx);
        let mut k = S;
        loop {
            if k == 0 {
                return;
            }
            k -= 1;
            idx[k] += 1;
            if idx[k] < lo[k] + len[k] {
                break;
            }
            idx[k] = lo[k];
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use core::f32::consts::PI;

    fn grid() -> Grid<2> {
        Grid {
            origin: [-PI, -2.0],
            width: [2.0 * PI / 8.0, 0.5],
            count: [8, 8],
            angle: [true, false],
        }
    }

    #[test]
    fn cells_wrap_angles_and_reject_states_outside() {
        let g = grid();
        assert_eq!(g.cells(), 64);
        assert_eq!(g.cell_of(&[-PI, -2.0]), Some(0));
        assert_eq!(g.cell_of(&[PI - 1e-3, 1.99]), Some(63));
        // An angle past pi wraps to the first cells.
        assert_eq!(g.cell_along(0, PI + 0.1), Some(0));
        assert_eq!(g.cell_along(0, 3.0 * PI + 0.1), Some(0));
        assert_eq!(g.cell_of(&[0.0, 2.0]), None);
        assert_eq!(g.cell_of(&[0.0, -2.01]), None);
        assert_eq!(g.cell_of(&[0.0, f32::NAN]), None);
    }

    /// Every cell holding a point within the cut-off is visited, each once.
    #[test]
    fn near_cells_cover_the_cut_off_ball() {
        let g = grid();
        let scale = [2.0, 3.0];
        let cutoff = 4.0;
        let mut rng = 0x1234_5678u32;
        let mut next = || {
            rng ^= rng << 13;
            rng ^= rng >> 17;
            rng ^= rng << 5;
            rng as f32 / u32::MAX as f32
        };
        for _ in 0..2000 {
            let q = [next() * 8.0 - 4.0, next() * 6.0 - 3.0];
            let mut seen = [0u8; 64];
            g.for_each_cell_near(&scale, &q, cutoff, |c| seen[c] += 1);
            assert!(seen.iter().all(|&n| n <= 1));
            for _ in 0..50 {
                let p = [next() * 2.0 * PI - PI, next() * 4.0 - 2.0];
                let Some(c) = g.cell_of(&p) else { continue };
                let d0 = wrap_difference(p[0] - q[0]) * scale[0];
                let d1 = (p[1] - q[1]) * scale[1];
                if d0 * d0 + d1 * d1 <= cutoff {
                    assert_eq!(seen[c], 1, "point {p:?} near {q:?} in unvisited cell {c}");
                }
            }
        }
    }

    #[test]
    fn rings_reach_every_cell_once() {
        let g = grid();
        for q in [[0.1f32, 0.3], [PI - 0.01, -7.0], [-3.0, 100.0]] {
            let mut seen = [0u8; 64];
            let mut ring = 0;
            while g.for_each_cell_on_ring(&q, ring, |c| seen[c] += 1) {
                ring += 1;
            }
            assert!(seen.iter().all(|&n| n == 1), "{q:?}: {seen:?}");
            assert!(ring <= 8);
        }
    }

    /// Found by the mutation test: a grid whose origin is far from the query (a corrupt but
    /// valid-looking snapshot) put `floor` below `i32::MIN`; the index arithmetic saturates.
    #[test]
    fn queries_far_outside_the_grid_neither_overflow_nor_visit() {
        let mut g = grid();
        for origin in [1e30f32, -1e30, 3e9, -3e9] {
            g.origin = [origin, origin];
            for q in [[0.0f32, 0.0], [1e20, -1e20], [-1e38, 1e38]] {
                let mut seen = 0;
                g.for_each_cell_near(&[2.0, 3.0], &q, 4.0, |_| seen += 1);
                let mut ring = 0;
                while g.for_each_cell_on_ring(&q, ring, |_| ()) && ring < 20 {
                    ring += 1;
                }
                assert_eq!(seen, 0, "origin {origin}, query {q:?}");
            }
        }
        // A huge cut-off (the reach saturates both ends of the window) visits every cell once.
        let g = grid();
        let mut seen = [0u8; 64];
        g.for_each_cell_near(&[2.0, 3.0], &[0.5, 0.5], 1e30, |c| seen[c] += 1);
        assert!(seen.iter().all(|&n| n == 1), "{seen:?}");
        assert_eq!(floor_i32(-1e30), i32::MIN);
        assert_eq!(floor_i32(1e30), i32::MAX);
        assert_eq!(floor_i32(-2.5), -3);
    }
}
