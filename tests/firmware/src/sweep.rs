//! The worst-case sweep: the loader's [`WorstCase`] (the most cells and support points one
//! evaluation reads, for any finite state) against every evaluation of a lattice of states
//! over the grid and two cells around it, the grid's corners and the extremes of `f32`, each
//! timed on its own; and the documented instruction bound, a linear cost model evaluated at
//! the worst case ([`Cost`], docs/firmware.md "Worst case").

use crate::{hprintln, ticks, Fixed};
use lawer_runtime::{EvalError, Trace, WorstCase};
use lawer_shared::worst_case::DEFAULT_BUDGET;

/// The cost model of one evaluation: at most `base + per_cell * cells + per_point * points`
/// instructions, for the cells it visits and the support points it reads (its [`Trace`]).
#[derive(Clone, Copy)]
pub struct Cost {
    /// The firmware kind.
    pub kind: &'static str,
    /// Instructions whatever the index reads (the query, the regression solve, the catch,
    /// the cells the near search tests but does not visit, the timing itself).
    pub base: u64,
    /// Instructions per cell visited.
    pub per_cell: u64,
    /// Instructions per support point read.
    pub per_point: u64,
}

impl Cost {
    /// The model's instructions at `cells` and `points`.
    pub fn at(&self, cells: u64, points: u64) -> u64 {
        self.base + self.per_cell * cells + self.per_point * points
    }
}

/// The documented instruction bounds, one cost model per firmware kind: the one place their
/// constants are stated (docs/firmware.md, "Worst case", and ffi/include/lawer.h quote them).
/// Measured on the sweep at every M footprint.sh flies (the smallest linear envelope of each
/// state's instructions over its traced cells and points, and of the far states' alone,
/// where every point read is weighted), then rounded up generously.
pub const COSTS: [Cost; 4] = [
    Cost {
        kind: "M4F, f32 (FPU)",
        base: 6_000,
        per_cell: 250,
        per_point: 250,
    },
    Cost {
        kind: "M3, f32 (soft float)",
        base: 50_000,
        per_cell: 2_500,
        per_point: 8_000,
    },
    Cost {
        kind: "M3, fixed point",
        base: 20_000,
        per_cell: 250,
        per_point: 400,
    },
    // Not fitted like the others: the M3's constants times 2.5, for ARMv6-M's 32x32->64
    // multiplies in software (the fixture's evaluation takes 2.2x the M3's instructions).
    Cost {
        kind: "M0, fixed point",
        base: 50_000,
        per_cell: 625,
        per_point: 1_000,
    },
];
/// The f32 policy's bound on this target: hardware float on thumbv7em-none-eabihf, soft
/// float on thumbv7m-none-eabi.
pub const F32: Cost = COSTS[if cfg!(target_abi = "eabihf") { 0 } else { 1 }];
/// The fixed-point policy's bound (it flies on the M3).
/// The fixed-point policy's bound: ARMv6-M (thumbv6m, which has no atomic
/// read-modify-write, unlike ARMv7-M) or the M3.
#[cfg(feature = "quantized")]
pub const FIXED: Cost = COSTS[if cfg!(target_has_atomic = "32") { 2 } else { 3 }];

/// The swept states have at least this many lattice points (`n^S`, `n` per dim).
const LATTICE: u32 = 10_000;
/// The extreme components, each combined with every value of the other dims.
const EXTREMES: [f32; 4] = [1e30, -1e30, 3e38, -3e38];

/// One dim of the grid: its lower edge, cell width and cells.
#[derive(Clone, Copy)]
pub struct Span {
    pub origin: f32,
    pub width: f32,
    pub count: u32,
}

/// Computes the worst case, sweeps, prints both and judges: `true` if no trace exceeds the
/// worst case, no evaluation exceeds the cost model at its trace, the largest exceeds no
/// bound, and the far-from-data largest is at most twice the in-data one.
pub fn check<const S: usize>(
    worst: impl FnOnce(u64) -> WorstCase,
    spans: &[Span; S],
    cost: &Cost,
    instr_per_tick: f64,
    mut eval: impl FnMut(&[f32; S]) -> Result<Trace, EvalError>,
) -> bool {
    let t = ticks();
    let w = worst(DEFAULT_BUDGET);
    let wc_instr = (ticks() - t) as f64 * instr_per_tick;
    hprintln!(
        "lawer-firmware: worst case: cells {} (near {}, nearest {}), points {} (near {}, nearest {}), exact {}, computed in {} instructions",
        w.cells, w.near_cells, w.nearest_cells, w.points, w.near_points, w.nearest_points, w.exact,
        Fixed(wc_instr, 0)
    );
    // The values per dim: `n` lattice points from two cells below the grid to two above,
    // the grid's two edges, the extremes.
    let mut n = 2u32;
    while n.pow(S as u32) < LATTICE {
        n += 1;
    }
    let per_dim = n + 2 + EXTREMES.len() as u32;
    let value = |k: usize, j: u32| {
        let s = &spans[k];
        let edge = |cells: f32| s.origin + s.width * cells;
        match j.checked_sub(n) {
            None => edge(-2.0 + (s.count + 4) as f32 * j as f32 / (n - 1) as f32),
            Some(0) => edge(0.0),
            Some(1) => edge(s.count as f32),
            Some(e) => EXTREMES[e as usize - 2],
        }
    };
    // Largest ticks in data and far, far states, largest cells and points, traces beyond the
    // worst case, and the largest ratio of a state's instructions to the model at its trace.
    let (mut in_max, mut far_max, mut far_n, mut cells, mut points) = (0u64, 0u64, 0u32, 0, 0);
    let (mut over, mut ratio) = (0u32, 0.0f32);
    let mut idx = [0u32; S];
    let mut states = 0u32;
    loop {
        let state: [f32; S] = core::array::from_fn(|k| value(k, idx[k]));
        let t = ticks();
        let trace = match eval(&state) {
            Ok(trace) => trace,
            Err(e) => {
                hprintln!("lawer-firmware: sweep: evaluation failed: {}", e);
                return false;
            }
        };
        let dt = ticks() - t;
        states += 1;
        let (c, p) = (trace.cells as u64, trace.points as u64);
        over += u32::from(c > u64::from(w.cells) || p > u64::from(w.points));
        ratio = ratio.max(dt as f32 * instr_per_tick as f32 / cost.at(c, p) as f32);
        cells = cells.max(c);
        points = points.max(p);
        if trace.nearest {
            far_max = far_max.max(dt);
            far_n += 1;
        } else {
            in_max = in_max.max(dt);
        }
        // The next state: the first dim fastest.
        let mut k = 0;
        while k < S && idx[k] + 1 == per_dim {
            idx[k] = 0;
            k += 1;
        }
        if k == S {
            break;
        }
        idx[k] += 1;
    }
    let [in_max, far_max] = [in_max, far_max].map(|t| (t as f64 * instr_per_tick) as u64);
    let bound = cost.at(u64::from(w.cells), u64::from(w.points));
    let ok = over == 0 && ratio <= 1.0 && in_max.max(far_max) <= bound && far_max <= 2 * in_max;
    hprintln!(
        "lawer-firmware: sweep of {} states ({}^{} lattice over the grid and two cells around it, its edges, +-1e30, +-3e38): in data {}, max instructions {}; far {}, max instructions {}; max cells {}, max points {}; {} beyond the worst case",
        states, n, S, states - far_n, in_max, far_n, far_max, cells, points, over
    );
    hprintln!(
        "lawer-firmware: cost bound ({}): {} + {} cells + {} points = {} instructions at the worst case; a state's instructions at most {}% of the model at its own trace; worst-case sweep {}",
        cost.kind, cost.base, cost.per_cell, cost.per_point, bound,
        Fixed(f64::from(ratio) * 100.0, 0), if ok { "ok" } else { "FAILED" }
    );
    ok
}
