//! The thinning's grid: cells of side `cell` in the state kernel's scaled units, with a whole
//! number of equal cells around every angle's circle.
//!
//! Why not the online forgetting's grid ([`crate::history::cell_of`], `floor(x * scale /
//! cell)` of the wrapped angle): its cells are aligned at 0, so the circle's length is not a
//! multiple of the cell and the cell across the seam at `+-pi` is cut into two short
//! fragments, each keeping its own cap. On the pendulum these fragments are 0.037 rad against
//! 0.091 rad for the other cells, and they lie at the bottom, the swing-up's start: a
//! thinned million-transition log held twice the density there that it held anywhere else,
//! which is what made its policy swing differently from a 40k log's (docs/batch.md). Here an
//! angle's circle (`2 pi * scale` scaled units) has `n = round(2 pi * scale / cell)` cells
//! (at least 1), each `2 pi / n` rad wide, numbered from `-pi`, and the seam is a cell face.

use lawer_shared::angle::wrap;
use lawer_shared::kernel::Kernel;
use std::f64::consts::PI;

/// The cell of state `s`: per dim, the floor of the scaled coordinate over `cell`; for an
/// angle, its cell among the circle's equal cells.
pub fn cell_on_circle<const S: usize>(
    kernel: &Kernel<f64, S>,
    s: &[f64; S],
    cell: f64,
) -> [i64; S] {
    std::array::from_fn(|k| {
        if kernel.angle[k] {
            let n = cells_around(kernel.scale[k], cell);
            // wrap is in [-pi, pi): u in [0, 1), up to the rounding at the top.
            let u = (wrap(s[k]) + PI) / (2.0 * PI);
            ((u * n as f64).floor() as i64).clamp(0, n - 1)
        } else {
            // `as` saturates: a huge state lands in the outermost cell, never wraps around.
            (s[k] * kernel.scale[k] / cell).floor() as i64
        }
    })
}

/// Equal cells around an angle's circle of `2 pi * scale` scaled units: the whole number
/// nearest to its length over `cell`, at least 1 (at most `i32::MAX`, for a huge scale).
pub fn cells_around(scale: f64, cell: f64) -> i64 {
    (2.0 * PI * scale / cell)
        .round()
        .clamp(1.0, f64::from(i32::MAX)) as i64
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_circle_has_equal_cells_and_the_seam_is_a_face() {
        // The pendulum's kernel: angle width 0.18 rad or so, scale 5.5: 69 cells of 0.091 rad.
        let kernel = Kernel::from_bandwidth(&[30.0, 3.0], [true, false]);
        let n = cells_around(kernel.scale[0], 0.5);
        let width = 2.0 * PI / n as f64;
        assert!((width * kernel.scale[0] - 0.5).abs() < 0.5 / n as f64 + 1e-12);
        let c = |theta: f64| cell_on_circle(&kernel, &[theta, 0.0], 0.5)[0];
        // Both sides of the seam at +-pi are whole cells, the first and the last.
        assert_eq!(c(-PI), 0);
        assert_eq!(c(-PI + width * 0.99), 0);
        assert_eq!(c(-PI + width * 1.01), 1);
        assert_eq!(c(PI - width * 0.5), n - 1);
        assert_eq!(c(PI), 0, "pi is -pi");
        assert_eq!(c(PI + 1e-9), 0);
        assert_eq!(c(PI - 1e-9), n - 1);
        assert_eq!(c(3.0 * PI - width * 0.5), n - 1, "wrapped");
        // Every cell is as wide as the others: count hits of a fine sweep.
        let mut hits = vec![0usize; n as usize];
        let steps = 100_000;
        for i in 0..steps {
            let theta = -PI + 2.0 * PI * (i as f64 + 0.5) / steps as f64;
            hits[c(theta) as usize] += 1;
        }
        let (lo, hi) = (hits.iter().min().unwrap(), hits.iter().max().unwrap());
        assert!(hi - lo <= 1, "{lo}..{hi}");
        // A non-angle dim is the plain floor, saturating.
        assert_eq!(cell_on_circle(&kernel, &[0.0, -1e300], 0.5)[1], i64::MIN);
        // A tiny scale still has one cell.
        assert_eq!(cells_around(1e-9, 0.5), 1);
    }
}
