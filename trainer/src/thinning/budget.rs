//! `lawer fit --per-cell auto`: keep every transition unless the FQI on all of them would
//! exceed a memory budget, and only then thin, with the largest cap per cell that fits.
//!
//! Why memory: an FQI run by AWR holds, for the whole run, the state-kernel neighbour lists of
//! every data state and next state and eq. 13's sparse hat matrix (one row per transition,
//! its entries among the same neighbours: [`crate::lawer::sparse`]). Each of the `L`
//! iterations reads every entry once, so the run's time is proportional to the same count:
//! one bound holds both. The count is `n` times the mean number of neighbours within the
//! kernel's cut-off, which the data's density sets, not their length: 15,000 transitions of a
//! controller that keeps to one path hold thirteen times the neighbours of 15,000 random ones
//! (docs/batch.md measures both).
//!
//! The estimate: the neighbours of up to [`PROBES`] states and next states evenly spaced
//! through the data, counted with the fit's own grid index ([`crate::neighbours::GridIndex`])
//! and cut-off, times [`BYTES_PER_NEIGHBOUR`].
//!
//! The rule: all transitions when that estimate is within the budget; otherwise the largest
//! cap per cell (a power of two, at most [`MAX_CAP`]) whose thinned data fit, or a cap of one
//! when nothing fits. The thinning itself is the module's ([`super::Thinner`]): a crowded
//! cell keeps its cap spread over the action strata, which keeps eq. 15's choice of actions
//! where the data offer several.

use super::{Thinner, Thinning};
use crate::history::Transition;
use crate::neighbours::GridIndex;
use lawer_shared::kernel::Kernel;

/// Default FQI memory budget of `lawer fit --per-cell auto`: 1 GiB (with the data, the snapshot and the
/// offline estimate, a fit then peaks well under 2 GB).
pub const DEFAULT_BYTES: u64 = 1 << 30;

/// States and next states whose neighbours are counted.
pub const PROBES: usize = 512;

/// Peak bytes per neighbour of a data state: its entries in the lists of states and of next
/// states (12 bytes each, built through a 16-byte row) and in the hat matrix (16 bytes).
/// Measured as the peak resident memory of `lawer fit --per-cell 0` (which includes the data,
/// the binary and the estimate) over the estimated neighbours, on four of docs/batch.md's
/// foreign logs: 54 (expert), 57 (mediocre), 75 (random), 81 (mixture) bytes. 64 is within
/// 25% of each: the budget is an estimate to that precision.
pub const BYTES_PER_NEIGHBOUR: f64 = 64.0;

/// The largest cap per cell tried when the whole file does not fit.
pub const MAX_CAP: usize = 1 << 12;

/// The budget and what the thinning keeps if it is exceeded (`per_cell` is then chosen).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Budget {
    /// FQI memory in bytes.
    pub bytes: u64,
    /// Cell side, seed and strata of the thinning used over the budget.
    pub thinning: Thinning,
}

/// What [`within`] chose.
#[derive(Clone, Debug, PartialEq)]
pub struct Decision<const S: usize, const A: usize> {
    /// The transitions to fit.
    pub kept: Vec<Transition<S, A>>,
    /// The thinning applied, `None` when everything fits.
    pub thinning: Option<Thinning>,
    /// Estimated FQI bytes of all the data.
    pub all_bytes: u64,
    /// Estimated FQI bytes of `kept`.
    pub kept_bytes: u64,
    /// Cells the thinning's grid visited (when it thinned).
    pub cells: Option<usize>,
}

/// Estimated peak FQI memory of `data` with `kernel` and weight cut-off `radius2` (squared
/// scaled distance): the mean neighbour count of the probes times `n` times
/// [`BYTES_PER_NEIGHBOUR`].
pub fn fqi_bytes<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    radius2: f64,
) -> u64 {
    if data.is_empty() {
        return 0;
    }
    let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
    let index = GridIndex::new(kernel, &points, radius2);
    let m = data.len().clamp(1, PROBES / 2);
    let mut buf = Vec::new();
    let mut count = 0usize;
    for k in 0..m {
        let t = &data[k * data.len() / m];
        for q in [&t.s, &t.next] {
            index.query(q, &mut buf);
            count += buf.len();
        }
    }
    let mean = count as f64 / (2 * m) as f64;
    (mean * data.len() as f64 * BYTES_PER_NEIGHBOUR) as u64
}

/// The data to fit under `budget` (the module's rule).
pub fn within<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    radius2: f64,
    bounds: ([f64; A], [f64; A]),
    budget: &Budget,
) -> Decision<S, A> {
    let all_bytes = fqi_bytes(data, kernel, radius2);
    if all_bytes <= budget.bytes {
        return Decision {
            kept: data.to_vec(),
            thinning: None,
            all_bytes,
            kept_bytes: all_bytes,
            cells: None,
        };
    }
    let thin = |per_cell: usize| {
        let rule = Thinning {
            per_cell,
            ..budget.thinning
        };
        let mut thinner = Thinner::new(*kernel, bounds, rule);
        data.iter().for_each(|t| thinner.push(*t));
        let cells = thinner.cells();
        let kept = thinner.finish();
        let bytes = fqi_bytes(&kept, kernel, radius2);
        (rule, kept, bytes, cells)
    };
    // Memory grows with the cap: bisect over the powers of two for the largest that fits.
    let mut fits = None;
    let (mut lo, mut hi) = (0u32, MAX_CAP.trailing_zeros());
    while lo <= hi {
        let mid = (lo + hi) / 2;
        let candidate = thin(1 << mid);
        if candidate.2 <= budget.bytes {
            fits = Some(candidate);
            lo = mid + 1;
        } else {
            if mid == 0 {
                break;
            }
            hi = mid - 1;
        }
    }
    let (rule, kept, kept_bytes, cells) = fits.unwrap_or_else(|| thin(1));
    Decision {
        kept,
        thinning: Some(rule),
        all_bytes,
        kept_bytes,
        cells: Some(cells),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// `n` transitions on a 1-D line, `repeats` visits of each of `n / repeats` states.
    fn line(n: usize, repeats: usize) -> Vec<Transition<1, 1>> {
        (0..n)
            .map(|i| {
                let s = (i / repeats) as f64 * 0.01;
                Transition {
                    s: [s],
                    a: [((i % 7) as f64 - 3.0) / 3.0],
                    r: -s,
                    next: [s + 0.01],
                    terminal: false,
                }
            })
            .collect()
    }

    fn budget(bytes: u64) -> Budget {
        Budget {
            bytes,
            thinning: Thinning::default(),
        }
    }

    #[test]
    fn data_within_the_budget_pass_whole() {
        let data = line(2000, 1);
        let k = Kernel::from_bandwidth(&[100.0], [false]);
        let need = fqi_bytes(&data, &k, 6.9);
        let d = within(&data, &k, 6.9, ([-1.0], [1.0]), &budget(need));
        assert_eq!(d.kept, data);
        assert_eq!(d.thinning, None);
    }

    #[test]
    fn dense_data_are_thinned_to_the_largest_cap_that_fits() {
        // The same 200 states visited 20 times: 20 times the neighbours of one visit each.
        let dense = line(4000, 20);
        let k = Kernel::from_bandwidth(&[100.0], [false]);
        let all = fqi_bytes(&dense, &k, 6.9);
        let sparse = fqi_bytes(&line(4000, 1), &k, 6.9);
        assert!(all > 10 * sparse, "{all} against {sparse}");
        let d = within(&dense, &k, 6.9, ([-1.0], [1.0]), &budget(all / 3));
        let rule = d.thinning.expect("over the budget");
        assert!(d.kept_bytes <= all / 3 && d.kept.len() < dense.len());
        // One cap more would not have fitted.
        let mut thinner = Thinner::new(
            k,
            ([-1.0], [1.0]),
            Thinning {
                per_cell: rule.per_cell * 2,
                ..rule
            },
        );
        dense.iter().for_each(|t| thinner.push(*t));
        assert!(fqi_bytes(&thinner.finish(), &k, 6.9) > all / 3);
    }
}
