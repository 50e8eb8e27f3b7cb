//! The spatial index a snapshot carries: the grid over the support states and the order of
//! the points by cell (format 2; [`lawer_shared::grid`] has the geometry).
//!
//! Cells are `sqrt(cutoff) / CELLS_PER_RADIUS` wide in kernel-scaled units, so that a query's
//! cut-off ball touches about `(2 CELLS_PER_RADIUS + 1)^S` of them; angle dims are cut into
//! whole cells of the circle. Where that would exceed [`cell_limit`] cells, every width grows
//! by the same factor.

use lawer_shared::grid::{Grid, MAX_CELLS};

/// Cells per cut-off radius along each dim: 2 visits about half the points 1 would (a
/// tighter cover of the ball) for a few hundred bytes of cell table (docs/runtime.md).
pub const CELLS_PER_RADIUS: f32 = 2.0;

/// The most cells the trainer writes for `m` points: the table (4 bytes a cell) stays within
/// twice the size of the points' state values and never above [`MAX_CELLS`].
pub fn cell_limit(m: usize, s: usize) -> usize {
    (2 * m * s).clamp(64, MAX_CELLS)
}

/// Most times [`grid_for`] widens the cells by 1.25 (a factor of `1.25^400 = 4e38`, past any
/// `f32` ratio of span to width).
const MAX_WIDENINGS: usize = 400;

/// The grid over `states` for a kernel of `scale` and cut-off `d^2 = cutoff`. Counts saturate
/// and the widening goes on until the cells fit [`cell_limit`] or the width would overflow, so
/// any finite kernel and states give a grid; [`sort_into_cells`] then checks every state
/// against it with the loader's own function (and the snapshot writer parses what it wrote).
pub fn grid_for<const S: usize>(
    states: &[[f32; S]],
    scale: &[f32; S],
    angle: [bool; S],
    cutoff: f32,
) -> Grid<S> {
    let pi = std::f32::consts::PI;
    let radius = cutoff.sqrt() / CELLS_PER_RADIUS;
    let mut factor = 1.0f32;
    let mut g = Grid {
        origin: [0.0; S],
        width: [1.0; S],
        count: [1; S],
        angle,
    };
    for _ in 0..MAX_WIDENINGS {
        let widths: [f32; S] = std::array::from_fn(|k| radius * factor / scale[k]);
        if widths.iter().any(|w| !w.is_finite()) {
            return g;
        }
        g = Grid {
            origin: [0.0; S],
            width: [1.0; S],
            count: [1; S],
            angle,
        };
        for k in 0..S {
            let target = widths[k];
            if angle[k] {
                let count = ((2.0 * pi / target).floor() as u32).clamp(1, MAX_CELLS as u32);
                g.origin[k] = -pi;
                g.width[k] = 2.0 * pi / count as f32;
                g.count[k] = count;
            } else {
                let lo = states.iter().map(|s| s[k]).fold(f32::INFINITY, f32::min);
                let hi = states
                    .iter()
                    .map(|s| s[k])
                    .fold(f32::NEG_INFINITY, f32::max);
                let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) };
                // Saturating: a span of 1e20 widths is MAX_CELLS cells, not an overflow.
                let cells = ((hi - lo) / target).floor().min(MAX_CELLS as f32 - 1.0);
                g.origin[k] = lo;
                g.width[k] = target;
                g.count[k] = cells.max(0.0) as u32 + 1;
                // Rounding can put the largest state one cell past the count.
                while g.count[k] < MAX_CELLS as u32 && g.cell_along(k, hi).is_none() {
                    g.count[k] += 1;
                }
            }
        }
        if g.cells() <= cell_limit(states.len(), S) {
            return g;
        }
        factor *= 1.25;
    }
    g
}

/// The order of `states` by cell (stable, so deterministic) and the cell table:
/// `(order, cell_start)` with `cell_start.len() == cells + 1`; `PointInWrongCell` if a state
/// lies outside the grid (an `f32` grid cannot resolve it).
pub fn sort_into_cells<const S: usize>(
    grid: &Grid<S>,
    states: &[[f32; S]],
) -> Result<(Vec<usize>, Vec<u32>), lawer_shared::snapshot::SnapshotError> {
    let cells = states
        .iter()
        .enumerate()
        .map(|(point, s)| {
            grid.cell_of(s)
                .ok_or(lawer_shared::snapshot::SnapshotError::PointInWrongCell { point })
        })
        .collect::<Result<Vec<usize>, _>>()?;
    let mut order: Vec<usize> = (0..states.len()).collect();
    order.sort_by_key(|&j| cells[j]);
    let mut start = vec![0u32; grid.cells() + 1];
    for &c in &cells {
        start[c + 1] += 1;
    }
    for c in 0..grid.cells() {
        start[c + 1] += start[c];
    }
    Ok((order, start))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn every_state_lands_in_a_cell_of_the_table() {
        let states: Vec<[f32; 2]> = (0..500)
            .map(|j| {
                let t = j as f32 / 500.0;
                [6.0 * t - 3.1, 10.0 * (7.0 * t).sin()]
            })
            .collect();
        let g = grid_for(&states, &[5.48, 1.73], [true, false], 25.0);
        assert!(g.cells() <= cell_limit(500, 2));
        let (order, start) = sort_into_cells(&g, &states).unwrap();
        assert_eq!(*start.last().unwrap() as usize, states.len());
        for c in 0..g.cells() {
            for &j in &order[start[c] as usize..start[c + 1] as usize] {
                assert_eq!(g.cell_of(&states[j]), Some(c));
            }
        }
        // A single state, and none, still give a valid one-cell-per-dim grid.
        let one = grid_for(&[[0.5f32, 0.5]], &[1.0, 1.0], [false, false], 25.0);
        assert_eq!(one.cell_of(&[0.5, 0.5]), Some(0));
        let none: Grid<2> = grid_for(&[], &[1.0, 1.0], [false, false], 25.0);
        assert_eq!(none.cells(), 1);
    }
}
