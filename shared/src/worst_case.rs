//! The most one evaluation of a loaded policy can cost, for any finite state: how many cells
//! of the spatial index it visits and how many support points it reads (docs/design.md,
//! "Worst case").
//!
//! An evaluation ([`crate::grid::Grid::for_each_cell_near`], then, where no point is within
//! the cut-off, the rings of [`crate::grid::ring_box`] around the query's cell until one holds
//! a point) visits
//!
//! - in its **near search** at most the box of [`Grid::window`] cells per dim (the same box
//!   anywhere: outside the grid the window is clipped, so a subset of a box inside it), and
//!   reads the points of those cells;
//! - in its **nearest-data fallback**, from the (clamped) cell `c` of the query, every cell
//!   of the rings `0 ..= r*(c)`, where ring `r*(c)` is the first that holds a point, and reads
//!   the points of that ring.
//!
//! Both are computed exactly here from the cell table, which is a prefix sum in row-major
//! order: the points of a box are a sum over its rows along the last dim, two table reads a
//! row. The near figures take the largest box count over every position of the window; the
//! fallback figures the largest over every cell `c`. The work is bounded by `budget` row
//! sums; past it the figures become the trivial bound (every cell, every point), flagged
//! `exact: false`. A query never costs more than `cells` cells and `points` points.

use crate::grid::{odometer, ring_box, Grid, MAX_CELLS};
use crate::snapshot::U32s;

/// The row sums [`WorstCase::compute`] spends at most by default (about `2^24`: a few tens of
/// milliseconds on a host; a snapshot the trainer writes needs far fewer).
pub const DEFAULT_BUDGET: u64 = 1 << 24;

/// The most one evaluation can visit and read ([module docs](self)).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct WorstCase {
    /// Most cells visited by one evaluation: `near_cells + nearest_cells`.
    pub cells: u32,
    /// Most support points read by one evaluation: `near_points + nearest_points`.
    pub points: u32,
    /// Most cells the near search (within the cut-off) visits.
    pub near_cells: u32,
    /// Most points the near search reads.
    pub near_points: u32,
    /// Most cells the nearest-data fallback visits.
    pub nearest_cells: u32,
    /// Most points the nearest-data fallback reads.
    pub nearest_points: u32,
    /// Whether the figures are the exact maxima (`false`: the work budget ran out and they
    /// are the trivial bound, every cell and every point).
    pub exact: bool,
}

/// The cell table of an index: cells per dim, which dims wrap, and the `C + 1` offsets.
#[derive(Clone, Copy, Debug)]
pub struct CellTable<'a, const S: usize> {
    /// Cells per dim.
    pub count: [i32; S],
    /// Which dims are angles (their boxes wrap around).
    pub angle: [bool; S],
    /// `C + 1` offsets, non-decreasing from 0 to `M` (validated by the loader).
    pub start: U32s<'a>,
}

impl<const S: usize> CellTable<'_, S> {
    /// The number of support points `M`.
    fn points(&self) -> u32 {
        self.start
            .get(self.start.len().saturating_sub(1))
            .unwrap_or(0)
    }

    /// The number of cells `C`.
    fn cells(&self) -> u32 {
        self.count
            .iter()
            .try_fold(1u32, |n, &c| n.checked_mul(c.max(0) as u32))
            .unwrap_or(u32::MAX)
            .min(MAX_CELLS as u32)
    }

    /// The points in the box `lo .. lo + len` (unwrapped; angle dims wrap), one row sum per
    /// row along the last dim, counted in `ops`.
    fn box_count(&self, lo: &[i32; S], len: &[i32; S], ops: &mut u64) -> u32 {
        let Some(last) = S.checked_sub(1) else {
            return 0;
        };
        let n = self.count[last].max(1);
        let at = |i: i32| self.start.get(i.max(0) as usize).unwrap_or(0);
        let mut rows = *len;
        rows[last] = 1;
        let (a, l) = (lo[last].rem_euclid(n), len[last].min(n));
        let mut total = 0u32;
        odometer(lo, &rows, |idx| {
            *ops += 1;
            let mut row = 0i32;
            for k in 0..last {
                let c = self.count[k].max(1);
                row = row * c + idx[k].rem_euclid(c);
            }
            let row = row * n;
            let sum = if a + l <= n {
                at(row + a + l).saturating_sub(at(row + a))
            } else {
                let tail = at(row + n).saturating_sub(at(row + a));
                tail.saturating_add(at(row + a + l - n).saturating_sub(at(row)))
            };
            total = total.saturating_add(sum);
        });
        total
    }
}

impl WorstCase {
    /// The exact worst case of an index whose near search spans at most `window` cells per
    /// dim, within `budget` row sums (else the trivial bound).
    pub fn compute<const S: usize>(
        table: &CellTable<'_, S>,
        window: &[i32; S],
        budget: u64,
    ) -> WorstCase {
        let window: [i32; S] = core::array::from_fn(|k| window[k].clamp(1, table.count[k].max(1)));
        let near_cells = window
            .iter()
            .try_fold(1u32, |n, &w| n.checked_mul(w as u32))
            .unwrap_or(u32::MAX);
        let trivial = WorstCase {
            near_cells,
            near_points: table.points(),
            nearest_cells: table.cells(),
            nearest_points: table.points(),
            exact: false,
            ..WorstCase::default()
        };
        let mut ops = 0u64;
        let exact = near(table, &window, budget, &mut ops)
            .zip(nearest(table, budget, &mut ops))
            .map(|(near_points, (nearest_cells, nearest_points))| WorstCase {
                near_cells,
                near_points,
                nearest_cells,
                nearest_points,
                exact: true,
                ..WorstCase::default()
            });
        let mut w = exact.unwrap_or(trivial);
        w.cells = w.near_cells.saturating_add(w.nearest_cells);
        w.points = w.near_points.saturating_add(w.nearest_points);
        w
    }

    /// The worst case of an `f32` policy's index (`scale`: the kernel's `sqrt(D)`).
    pub fn of_grid<const S: usize>(
        grid: &Grid<S>,
        start: U32s<'_>,
        scale: &[f32; S],
        cutoff: f32,
        budget: u64,
    ) -> WorstCase {
        let table = CellTable {
            count: grid.counts(),
            angle: grid.angle,
            start,
        };
        WorstCase::compute(&table, &grid.window(scale, cutoff), budget)
    }
}

/// The most points of any window position (`None` past the budget).
fn near<const S: usize>(
    t: &CellTable<'_, S>,
    window: &[i32; S],
    budget: u64,
    ops: &mut u64,
) -> Option<u32> {
    // Lower corners: every cell of an angle dim (the window wraps), the in-range positions of
    // any other (a clipped window is a subset of one of them).
    let positions: [i32; S] = core::array::from_fn(|k| {
        if t.angle[k] && window[k] < t.count[k] {
            t.count[k]
        } else {
            (t.count[k] - window[k] + 1).max(1)
        }
    });
    let mut most = 0u32;
    let mut over = false;
    odometer(&[0; S], &positions, |lo| {
        if over || *ops > budget {
            over = true;
            return;
        }
        most = most.max(t.box_count(lo, window, ops));
    });
    (!over).then_some(most)
}

/// The most cells and points of the nearest-data fallback from any cell (`None` past the
/// budget). A policy without points never searches.
fn nearest<const S: usize>(t: &CellTable<'_, S>, budget: u64, ops: &mut u64) -> Option<(u32, u32)> {
    if t.points() == 0 {
        return Some((0, 0));
    }
    let (mut cells, mut points) = (0u32, 0u32);
    let mut over = false;
    let count = |base: &[i32; S], r: i32, ops: &mut u64| {
        ring_box(&t.count, &t.angle, base, r).map(|(lo, len)| (t.box_count(&lo, &len, ops), len))
    };
    odometer(&[0; S], &t.count, |base| {
        if over || *ops > budget {
            over = true;
            return;
        }
        // The box of rings 0 ..= r grows with r, and the last ring's box is the whole grid:
        // the first non-empty ring is found by bisection.
        let last = (0..S)
            .map(|k| {
                let n = t.count[k].max(1);
                if t.angle[k] {
                    n / 2
                } else {
                    base[k].max(n - 1 - base[k])
                }
            })
            .max()
            .unwrap_or(0);
        let (mut lo, mut hi) = (0i32, last);
        while lo < hi {
            let mid = lo + (hi - lo) / 2;
            match count(base, mid, ops) {
                Some((n, _)) if n > 0 => hi = mid,
                _ => lo = mid + 1,
            }
        }
        let Some((total, len)) = count(base, lo, ops) else {
            return;
        };
        let inner = if lo == 0 {
            0
        } else {
            count(base, lo - 1, ops).map_or(0, |(n, _)| n)
        };
        let size = len.iter().fold(1u32, |n, &l| n.saturating_mul(l as u32));
        cells = cells.max(size);
        points = points.max(total.saturating_sub(inner));
    });
    (!over).then_some((cells, points))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table<'a, const S: usize>(
        count: [i32; S],
        angle: [bool; S],
        start: &'a [u8],
    ) -> CellTable<'a, S> {
        CellTable {
            count,
            angle,
            start: U32s(start),
        }
    }

    fn starts(sizes: &[u32]) -> [u8; 4 * 65] {
        let mut out = [0u8; 4 * 65];
        let mut acc = 0u32;
        out[..4].copy_from_slice(&0u32.to_le_bytes());
        for (c, &n) in sizes.iter().enumerate() {
            acc += n;
            out[4 * (c + 1)..4 * (c + 2)].copy_from_slice(&acc.to_le_bytes());
        }
        out
    }

    /// A line of 8 cells with points in cells 1 (3 points) and 6 (5 points).
    #[test]
    fn a_line_with_two_clusters() {
        let mut sizes = [0u32; 8];
        sizes[1] = 3;
        sizes[6] = 5;
        let bytes = starts(&sizes);
        let t = table([8], [false], &bytes[..4 * 9]);
        let w = WorstCase::compute(&t, &[3], DEFAULT_BUDGET);
        assert!(w.exact);
        assert_eq!((w.near_cells, w.near_points), (3, 5));
        // From cell 3 (or 4) the first non-empty ring is 2 (3: cells 1..5; 4: cells 2..6).
        assert_eq!(w.nearest_cells, 5);
        // Ring 2 around cell 3 holds cell 1 and 5: 3 points; around 4: cells 2 and 6, 5 points.
        assert_eq!(w.nearest_points, 5);
        assert_eq!((w.cells, w.points), (8, 10));
    }

    /// An angle dim wraps: 8 cells around the circle with one occupied cell; the farthest
    /// cell (4 away) searches every cell.
    #[test]
    fn rings_wrap_around_the_circle() {
        let mut sizes = [0u32; 8];
        sizes[0] = 2;
        let bytes = starts(&sizes);
        let t = table([8], [true], &bytes[..4 * 9]);
        let w = WorstCase::compute(&t, &[3], DEFAULT_BUDGET);
        assert_eq!(w.near_points, 2);
        assert_eq!((w.nearest_cells, w.nearest_points), (8, 2));
    }

    /// The exact figures agree with brute force over a 2-D grid, and the budget gives the
    /// trivial bound.
    #[test]
    fn two_dims_against_brute_force_and_the_budget() {
        let mut sizes = [0u32; 64];
        for (c, s) in sizes.iter_mut().enumerate() {
            *s = [0, 0, 3, 0, 1, 0, 0, 7][c % 8] * u32::from(c % 3 == 0);
        }
        let bytes = starts(&sizes);
        let t = table([8, 8], [true, false], &bytes);
        let w = WorstCase::compute(&t, &[3, 3], DEFAULT_BUDGET);
        let at = |i: i32, j: i32| sizes[(i.rem_euclid(8) * 8 + j) as usize];
        let mut best = 0;
        for i in 0..8 {
            for j in 0..6 {
                let s: u32 = (0..3)
                    .flat_map(|a| (0..3).map(move |b| (a, b)))
                    .map(|(a, b)| at(i + a, j + b))
                    .sum();
                best = best.max(s);
            }
        }
        assert_eq!(w.near_points, best);
        assert!(w.exact);
        let cut = WorstCase::compute(&t, &[3, 3], 10);
        assert!(!cut.exact);
        assert_eq!(
            (cut.nearest_cells, cut.points),
            (64, 2 * sizes.iter().sum::<u32>())
        );
    }
}
