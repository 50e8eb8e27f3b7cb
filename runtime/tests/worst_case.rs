//! The stated worst case holds: crafted snapshots that are valid to the last CRC, with an
//! index that puts a query tens of thousands of cells from the data, cost what
//! `Policy::worst_case` says and no more, and an evaluation stays linear in the cells it
//! visits (the ring walk was quadratic: 1.4 s for one evaluation of the 1 x 65,536 grid).

use lawer_runtime::{Policy, WorstCase};
use lawer_shared::snapshot::F32s;
use lawer_shared::worst_case::DEFAULT_BUDGET;
use std::time::Instant;

mod common;
use common::{arrays, bytes, f32s, payload, u32s, Arrays};

/// A pendulum-shaped (2 x 1) snapshot: one angle cell by `cells` velocity cells of width
/// 0.01, with `m` points in velocity cell `occupied`.
fn snapshot(cells: u32, occupied: u32, m: usize) -> Vec<u8> {
    let v = 0.01 * occupied as f32 + 0.005;
    let points: Vec<f32> = (0..m).flat_map(|_| [0.0, v, 0.0, 1.0, 0.01]).collect();
    let mut starts = vec![0u32; cells as usize + 1];
    for s in starts.iter_mut().skip(occupied as usize + 1) {
        *s = m as u32;
    }
    let a = Arrays {
        points: f32s(&points),
        width: f32s(&[2.0 * std::f32::consts::PI, 0.01]),
        count: u32s(&[1, cells]),
        starts: u32s(&starts),
        ..arrays(0)
    };
    bytes(&payload(&a))
}

/// States along the grid, two cells and far beyond it, and the extremes of `f32`.
fn sweep() -> Vec<[f32; 2]> {
    let mut states = Vec::new();
    for v in [
        -3e38f32, -1e30, -1.0, -0.02, 0.0, 0.3, 1.7, 655.0, 655.4, 700.0, 1e30, 3e38,
    ] {
        for th in [-3.0f32, 0.0, 2.0, 1e30] {
            states.push([th, v]);
        }
    }
    states
}

fn check_sweep(p: &Policy<'_, 2, 1>, w: &WorstCase) -> (usize, usize) {
    let (mut cells, mut points) = (0, 0);
    for s in sweep() {
        let (out, trace) = p.evaluate_traced(&s).unwrap();
        assert!(out.mean[0].is_finite() && out.std[0].is_finite());
        assert!(
            trace.cells <= w.cells as usize,
            "{s:?}: {trace:?} beyond {w:?}"
        );
        assert!(
            trace.points <= w.points as usize,
            "{s:?}: {trace:?} beyond {w:?}"
        );
        cells = cells.max(trace.cells);
        points = points.max(trace.points);
    }
    (cells, points)
}

#[test]
fn one_occupied_cell_at_the_end_of_a_long_line_costs_what_the_bound_says() {
    let bytes = snapshot(65_536, 0, 3);
    let p = Policy::<2, 1>::load(&bytes).unwrap();
    let w = p.worst_case(DEFAULT_BUDGET);
    assert!(w.exact, "{w:?}");
    // From the far end every one of the 65,536 cells is on a ring before the data.
    assert_eq!(w.nearest_cells, 65_536);
    assert_eq!(w.nearest_points, 3);
    let (cells, points) = check_sweep(&p, &w);
    // The sweep reaches the far end: the bound is attained.
    assert!(cells > 65_000 && points >= 3, "{cells} {points}");
    // 200 evaluations from the far end: an episode. Linear in the cells it takes
    // milliseconds; the quadratic walk took 1.4 s each.
    let t = Instant::now();
    for _ in 0..200 {
        p.evaluate(&[0.0, 655.0]).unwrap();
    }
    assert!(t.elapsed().as_secs() < 30, "{:?}", t.elapsed());
}

#[test]
fn a_snapshot_without_points_never_searches() {
    let bytes = snapshot(65_536, 0, 0);
    let p = Policy::<2, 1>::load(&bytes).unwrap();
    let w = p.worst_case(DEFAULT_BUDGET);
    assert_eq!((w.nearest_cells, w.nearest_points, w.points), (0, 0, 0));
    let (cells, points) = check_sweep(&p, &w);
    assert_eq!(points, 0);
    assert!(cells <= w.near_cells as usize);
    let (out, trace) = p.evaluate_traced(&[0.0, 100.0]).unwrap();
    assert!(trace.nearest);
    assert_eq!((out.mean[0], out.kernel_weight), (0.0, 0.0));
}

#[test]
fn data_in_the_middle_halves_the_far_search() {
    let bytes = snapshot(1_000, 500, 4);
    let p = Policy::<2, 1>::load(&bytes).unwrap();
    let w = p.worst_case(DEFAULT_BUDGET);
    // From either end the box of rings reaches cell 500: 501 cells from cell 0.
    assert_eq!(w.nearest_cells, 501);
    let (cells, _) = check_sweep(&p, &w);
    assert!(cells <= w.cells as usize);
}

/// Found by the re-review: the loader took an angle grid up to 1e-3 off `-pi`, and the near
/// search, which wraps positions by the count of cells, then missed points within the
/// cut-off. An angle grid must be exactly the writer's.
#[test]
fn an_angle_grid_off_the_circle_is_refused() {
    let good_bytes = snapshot(100, 50, 2);
    let good = lawer_shared::snapshot::parse(&good_bytes).unwrap();
    let pi = std::f32::consts::PI;
    for (origin, width) in [
        (-pi - 9e-4, 2.0 * pi),
        (-pi + 9e-4, 2.0 * pi),
        (-pi, 2.0 * pi + 1e-5),
    ] {
        let (o, w) = (f32s(&[origin, 0.0]), f32s(&[width, 0.01]));
        let mut p = good;
        p.index.origin = F32s(&o);
        p.index.width = F32s(&w);
        let err = Policy::<2, 1>::load(&bytes(&p)).unwrap_err();
        assert!(
            matches!(
                err,
                lawer_runtime::SnapshotError::BadGrid {
                    field: "angle cells"
                }
            ),
            "{origin} {width}: {err:?}"
        );
    }
}
