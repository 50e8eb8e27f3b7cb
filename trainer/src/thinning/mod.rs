//! Thinning of batch data: the paper's local forgetting (section 4.1) applied to logged
//! transitions as they stream in, so that `lawer fit` costs a bounded amount per kernel-sized
//! region of the state space, whatever the length of the log.
//!
//! Why: an FQI run by AWR costs, per transition, the neighbours within the kernel's cut-off
//! (eq. 13's hat-matrix row, eq. 14's regression, the neighbour lists of
//! [`crate::lawer::sparse`]). Their number grows with the density of the data, so time and
//! memory grow with the square of a log that keeps revisiting the same states. A cap per cell
//! bounds the density: the neighbours of a point are at most `per_cell` times the cells within
//! the cut-off, and the cost becomes linear in the transitions kept, which the reachable state
//! space bounds.
//!
//! What it keeps: in every cell of side [`Thinning::cell`] in the state kernel's scaled units
//! (angles wrapped, a whole number of equal cells around each circle: [`grid`]), at most
//! [`Thinning::per_cell`] transitions. A cell with no more than that keeps all of them. A
//! crowded cell keeps a spread of actions: its transitions are binned into action strata
//! ([`Thinning::stratify`]; with 4 per cell and one action dim, the quarters of the range)
//! and taken round by round, one per stratum, and within a stratum a uniform pseudo-random
//! choice: those whose content hash ([`content_hash`], salted by [`Thinning::seed`]) is
//! smallest (bottom-k sampling). A crowded cell keeps both outcomes, terminal or not: its
//! terminal rows take the file's share of the cap, rounded, but at least one where the cell
//! has any and at most `per_cell - 1` where it has other rows too (more only where the others
//! cannot fill the cap; [`Cell::terminal_quota`]). So a goal that the log reaches once in a
//! crowded cell is not thinned away, and a cell where episodes end by chance keeps about
//! that chance. The floor of one leans the kept share above the file's where the share is
//! below half a row's worth (an eighth for 4 per cell); without it the goal is lost. The choice depends on the values and the seed alone, not on
//! the order of the rows, so a shuffled file keeps the same transitions; they come out in the
//! order of the stream. Another seed is another equally likely choice: the spread of the
//! returns over seeds is the thinning's own variance (docs/batch.md).
//!
//! Data that were forgotten already: a stream in which no cell of the online forgetting's own
//! grid ([`crate::history::cell_of`]) holds more than `per_cell` transitions (the history an
//! online run saves) passes whole, so it refits to the policy the run had. The two grids
//! differ at the seam of each angle ([`grid`] says why), so without this rule such a history
//! would lose a few transitions there. Telling it apart costs a count per online cell and the
//! rows seen until the first cell overflows, at most `per_cell` per cell.
//!
//! What it gives up: the repeated visits beyond `per_cell` in a cell. They make the local
//! regressions of eqs. 13-14 less noisy, but a cell of side 0.5 (scaled) is a quarter of the
//! kernel's unit width, so a capped cell still feeds each regression `per_cell` points per
//! cell over the dozens of cells within the cut-off. docs/batch.md measures the effect on the
//! return.

pub mod budget;
pub mod grid;

use crate::history::{cell_of, Transition};
use grid::cell_on_circle;
use lawer_shared::kernel::Kernel;
use std::collections::HashMap;

/// The thinning rule: a cap per cell of the state kernel's scaled grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Thinning {
    /// Cell side in scaled state units (the online forgetting's default is 0.5).
    pub cell: f64,
    /// Transitions kept per cell (at least 1).
    pub per_cell: usize,
    /// Salt of the content hash: which of a crowded cell's transitions are kept.
    pub seed: u64,
    /// Whether a cell's transitions are chosen across action strata (`m` equal bins of each
    /// action dim, the largest `m` with `m^A <= per_cell`), so that the kept actions of a cell
    /// spread over the bounds instead of falling where chance puts them.
    pub stratify: bool,
}

impl Default for Thinning {
    /// Cells of 0.5 scaled units with 4 transitions each, as the online forgetting.
    fn default() -> Self {
        Thinning {
            cell: 0.5,
            per_cell: 4,
            seed: 0,
            stratify: true,
        }
    }
}

/// A stream of transitions thinned by a [`Thinning`] rule: [`Thinner::push`] each one, then
/// [`Thinner::finish`]. Memory is bounded by the cells times `2 per_cell` candidates per
/// stratum (`per_cell` of each outcome), not by the stream.
#[derive(Clone, Debug)]
pub struct Thinner<const S: usize, const A: usize> {
    kernel: Kernel<f64, S>,
    rule: Thinning,
    strata: Strata<A>,
    cells: HashMap<[i64; S], Cell<S, A>>,
    seen: usize,
    forgotten: Option<Forgotten<S, A>>,
}

/// While no cell of the online forgetting's grid holds more than `per_cell` of the stream:
/// the count per such cell and every row so far, which [`Thinner::finish`] then keeps whole.
#[derive(Clone, Debug, Default)]
struct Forgotten<const S: usize, const A: usize> {
    counts: HashMap<[i64; S], usize>,
    rows: Vec<Transition<S, A>>,
}

/// One cell of the grid: its strata and how many of the stream's rows, and of its terminal
/// rows, fell in it.
#[derive(Clone, Debug, Default)]
struct Cell<const S: usize, const A: usize> {
    strata: Vec<Stratum<S, A>>,
    rows: usize,
    terminal: usize,
}

impl<const S: usize, const A: usize> Cell<S, A> {
    /// How many terminal rows a crowded cell keeps of `per_cell`, given `candidates` of them
    /// and `others` non-terminal candidates: the file's share of the cap, rounded, but at
    /// least one where the cell has any, and at most `per_cell - 1` where it also has other
    /// rows (so both outcomes stay); more only where the others cannot fill the cap.
    fn terminal_quota(&self, per_cell: usize, candidates: usize, others: usize) -> usize {
        if self.terminal == 0 {
            return 0;
        }
        // round(per_cell * terminal / rows) in u128: no overflow whatever the cap.
        let (cap, ends, rows) = (per_cell as u128, self.terminal as u128, self.rows as u128);
        let share = usize::try_from((2 * cap * ends + rows) / (2 * rows)).unwrap_or(per_cell);
        let most = if self.rows > self.terminal && per_cell > 1 {
            per_cell - 1
        } else {
            per_cell
        };
        share
            .clamp(1, most)
            .max(per_cell.saturating_sub(others))
            .min(candidates)
    }
}

/// One action stratum of a cell: its first-ranked candidates (at most `per_cell` terminal
/// and `per_cell` other ones), each with its [`Rank`] and its position in the stream.
#[derive(Clone, Debug)]
struct Stratum<const S: usize, const A: usize> {
    index: u32,
    candidates: Vec<(Rank, usize, Transition<S, A>)>,
}

/// A candidate's rank in its cell, smallest first: terminal transitions before the rest, then
/// the content hash. A terminal row is not one more visit of its cell: it is the record that
/// an episode ends there (a goal), which eq. 13's smoother of the offline model and the
/// FQI's backups (no bootstrap) need. Logs without terminal flags rank by the hash alone.
type Rank = (bool, u64);

/// The rank of `t` under `seed`.
fn rank<const S: usize, const A: usize>(t: &Transition<S, A>, seed: u64) -> Rank {
    (!t.terminal, content_hash(t, seed))
}

/// The most strata per action dim.
const MAX_BINS: u32 = 64;

/// The action strata of a cell: `m` equal bins per action dim over the bounds, the largest
/// `m <= 64` with `m^A <= per_cell` (1 without stratification).
#[derive(Clone, Copy, Debug)]
struct Strata<const A: usize> {
    low: [f64; A],
    high: [f64; A],
    bins: u32,
}

impl<const A: usize> Strata<A> {
    fn new(low: [f64; A], high: [f64; A], rule: &Thinning) -> Self {
        let mut bins = 1u32;
        if rule.stratify {
            // At most MAX_BINS per dim: finer strata than that buy nothing and a huge
            // `per_cell` must not make this loop long.
            while bins < MAX_BINS
                && ((bins + 1) as usize)
                    .checked_pow(A as u32)
                    .is_some_and(|n| n <= rule.per_cell)
            {
                bins += 1;
            }
        }
        Strata { low, high, bins }
    }

    /// The stratum of action `a` (actions are within the bounds; a bound's own value goes to
    /// the outermost bin).
    fn of(&self, a: &[f64; A]) -> u32 {
        let mut index = 0u32;
        for k in 0..A {
            let width = self.high[k] - self.low[k];
            let x = if width > 0.0 {
                (a[k] - self.low[k]) / width
            } else {
                0.0
            };
            let bin = ((x * f64::from(self.bins)) as u32).min(self.bins - 1);
            index = index * self.bins + bin;
        }
        index
    }
}

impl<const S: usize, const A: usize> Thinner<S, A> {
    /// An empty stream over the grid of `kernel` (the state kernel of the fit), with the
    /// action bounds `(low, high)` for the strata.
    ///
    /// # Panics
    /// If `rule.per_cell` is 0 or `rule.cell` is not positive (the CLI checks both).
    pub fn new(kernel: Kernel<f64, S>, bounds: ([f64; A], [f64; A]), rule: Thinning) -> Self {
        assert!(
            rule.per_cell >= 1 && rule.cell > 0.0,
            "invalid thinning rule"
        );
        Thinner {
            kernel,
            rule,
            strata: Strata::new(bounds.0, bounds.1, &rule),
            cells: HashMap::new(),
            seen: 0,
            forgotten: Some(Forgotten::default()),
        }
    }

    /// Offers one transition: it becomes a candidate of its cell's stratum while the stratum
    /// has room, or in place of the stratum's largest hash when its own hash is smaller.
    pub fn push(&mut self, t: Transition<S, A>) {
        if let Some(f) = &mut self.forgotten {
            let count = f
                .counts
                .entry(cell_of(&self.kernel, &t.s, self.rule.cell))
                .or_default();
            *count += 1;
            if *count > self.rule.per_cell {
                self.forgotten = None;
            } else {
                f.rows.push(t);
            }
        }
        let (hash, position) = (rank(&t, self.rule.seed), self.seen);
        self.seen += 1;
        let index = self.strata.of(&t.a);
        let cell = self
            .cells
            .entry(cell_on_circle(&self.kernel, &t.s, self.rule.cell))
            .or_default();
        cell.rows += 1;
        cell.terminal += usize::from(t.terminal);
        let strata = &mut cell.strata;
        let stratum = match strata.iter().position(|s| s.index == index) {
            Some(i) => &mut strata[i],
            None => {
                strata.push(Stratum {
                    index,
                    candidates: Vec::with_capacity(1),
                });
                strata.last_mut().expect("just pushed")
            }
        };
        // At most `per_cell` candidates of each outcome (terminal or not), so that a crowded
        // cell can keep both.
        let c = &mut stratum.candidates;
        let alike = (0..c.len()).filter(|&i| c[i].2.terminal == t.terminal);
        if alike.clone().count() < self.rule.per_cell {
            c.push((hash, position, t));
            return;
        }
        // Full: replace the largest rank of the same outcome if this one is smaller (ties
        // keep the first-come, and equal ranks are equal transitions).
        let worst = alike.max_by_key(|&i| c[i].0);
        if let Some(w) = worst.filter(|&w| hash < c[w].0) {
            c[w] = (hash, position, t);
        }
    }

    /// Transitions offered so far.
    pub fn seen(&self) -> usize {
        self.seen
    }

    /// State cells visited so far.
    pub fn cells(&self) -> usize {
        self.cells.len()
    }

    /// Whether the stream so far obeys the online forgetting's cap on its own grid, so that
    /// [`Thinner::finish`] keeps it whole.
    pub fn forgotten_already(&self) -> bool {
        self.forgotten.is_some()
    }

    /// The kept transitions, in stream order: the whole stream if it was forgotten already
    /// (no cell of the online grid over `per_cell`); else every cell's candidates where they
    /// are at most `per_cell`, and `per_cell` of them taken round by round across its strata
    /// (each round the next-ranked candidate of every stratum, the smallest ranks first: the
    /// terminal candidates' rounds up to the cell's quota, then the others') where they are
    /// more.
    pub fn finish(self) -> Vec<Transition<S, A>> {
        if let Some(f) = self.forgotten {
            return f.rows;
        }
        let per_cell = self.rule.per_cell;
        let mut kept: Vec<(usize, Transition<S, A>)> = Vec::new();
        for (_, mut cell) in self.cells {
            let total: usize = cell.strata.iter().map(|s| s.candidates.len()).sum();
            if total <= per_cell {
                kept.extend(
                    cell.strata
                        .iter()
                        .flat_map(|s| s.candidates.iter().map(|c| (c.1, c.2))),
                );
                continue;
            }
            cell.strata
                .iter_mut()
                .for_each(|s| s.candidates.sort_by_key(|c| c.0));
            let strata = &cell.strata;
            // Each stratum's candidates: its terminal ones, then the others (their ranks).
            let split = |s: &Stratum<S, A>| s.candidates.partition_point(|c| c.2.terminal);
            let ends: usize = strata.iter().map(split).sum();
            let quota = cell.terminal_quota(per_cell, ends, total - ends);
            // The terminal candidates' rounds up to the quota, then the others' to the cap.
            for (terminal, limit) in [(true, quota), (false, per_cell - quota)] {
                let mut taken = 0;
                for round in 0.. {
                    let mut this_round: Vec<&(Rank, usize, Transition<S, A>)> = strata
                        .iter()
                        .filter_map(|s| {
                            let (ends, others) = s.candidates.split_at(split(s));
                            if terminal { ends } else { others }.get(round)
                        })
                        .collect();
                    if this_round.is_empty() || taken == limit {
                        break;
                    }
                    this_round.sort_by_key(|c| c.0);
                    for c in this_round.into_iter().take(limit - taken) {
                        kept.push((c.1, c.2));
                        taken += 1;
                    }
                }
            }
        }
        kept.sort_unstable_by_key(|k| k.0);
        kept.into_iter().map(|k| k.1).collect()
    }
}

/// A 64-bit hash of every value of a transition salted by `seed` (SplitMix64's finaliser over
/// the bits), the same on every platform: a transition's rank in its cell.
pub fn content_hash<const S: usize, const A: usize>(t: &Transition<S, A>, seed: u64) -> u64 {
    let mix = |mut z: u64| {
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        z ^ (z >> 31)
    };
    let values = t.s.iter().chain(&t.a).chain([&t.r]).chain(&t.next);
    let mut h = mix(seed ^ 0x9e37_79b9_7f4a_7c15) ^ u64::from(t.terminal);
    for v in values {
        h = mix(h
            .wrapping_add(v.to_bits())
            .wrapping_add(0x9e37_79b9_7f4a_7c15));
    }
    h
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(theta: f64, omega: f64, a: f64) -> Transition<2, 1> {
        Transition {
            s: [theta, omega],
            a: [a],
            r: -theta * theta,
            next: [theta + 0.01, omega],
            terminal: false,
        }
    }

    const BOUNDS: ([f64; 1], [f64; 1]) = ([-5.0], [5.0]);

    /// Cells of 0.5, seed 0.
    fn rule(per_cell: usize, stratify: bool) -> Thinning {
        Thinning {
            cell: 0.5,
            per_cell,
            seed: 0,
            stratify,
        }
    }

    fn kernel() -> Kernel<f64, 2> {
        Kernel::from_bandwidth(&[30.0, 3.0], [true, false])
    }

    #[test]
    fn each_cell_keeps_at_most_the_cap_and_sparse_cells_keep_all() {
        let rule = rule(3, false);
        let mut thin = Thinner::new(kernel(), BOUNDS, rule);
        // 50 transitions in one cell (theta within 0.001 rad, omega 0.1), 2 in two others.
        for i in 0..50 {
            thin.push(t(0.1 + i as f64 * 2e-5, 0.1, i as f64 / 50.0));
        }
        thin.push(t(1.0, 0.1, 0.0));
        thin.push(t(1.0, 5.0, 0.0));
        assert_eq!((thin.seen(), thin.cells()), (52, 3));
        let kept = thin.finish();
        assert_eq!(kept.len(), 5);
        assert_eq!(kept.iter().filter(|x| x.s[0] < 0.5).count(), 3);
    }

    #[test]
    fn the_kept_set_does_not_depend_on_the_order_of_the_rows() {
        let rows: Vec<_> = (0..400)
            .map(|i| {
                t(
                    (i % 37) as f64 * 0.011,
                    (i % 11) as f64 * 0.07,
                    i as f64 * 1e-3,
                )
            })
            .collect();
        let rule = rule(4, false);
        let mut forward = Thinner::new(kernel(), BOUNDS, rule);
        rows.iter().for_each(|r| forward.push(*r));
        let mut backward = Thinner::new(kernel(), BOUNDS, rule);
        rows.iter().rev().for_each(|r| backward.push(*r));
        let sorted = |mut v: Vec<Transition<2, 1>>| {
            v.sort_by(|x, y| x.a[0].total_cmp(&y.a[0]));
            v
        };
        let (f, b) = (forward.finish(), backward.finish());
        assert!(f.len() < rows.len());
        assert_eq!(
            b,
            f.iter().rev().copied().collect::<Vec<_>>(),
            "stream order"
        );
        let f = sorted(f);
        assert_eq!(f, sorted(b), "the same set");
        // Another seed: as many kept, another choice.
        let mut salted = Thinner::new(kernel(), BOUNDS, Thinning { seed: 1, ..rule });
        rows.iter().for_each(|r| salted.push(*r));
        let s = sorted(salted.finish());
        assert_eq!(s.len(), f.len());
        assert_ne!(s, f);
    }

    #[test]
    fn a_stream_forgotten_on_the_online_grid_passes_whole_until_a_cell_overflows() {
        let kernel = kernel();
        let w = 2.0 * std::f64::consts::PI / grid::cells_around(kernel.scale[0], 0.5) as f64;
        let pi = std::f64::consts::PI;
        // Two sides of the online grid's seam fragment, one cell of the circle grid.
        let (a, b) = ([-pi + 0.2 * w, 0.1], [-pi + 0.8 * w, 0.1]);
        assert_ne!(cell_of(&kernel, &a, 0.5), cell_of(&kernel, &b, 0.5));
        assert_eq!(
            cell_on_circle(&kernel, &a, 0.5),
            cell_on_circle(&kernel, &b, 0.5)
        );
        let rows: Vec<_> = (0..8)
            .map(|i| {
                let s = if i % 2 == 0 { a } else { b };
                t(s[0] + i as f64 * 1e-4, s[1], i as f64)
            })
            .collect();
        let mut thin = Thinner::new(kernel, BOUNDS, rule(4, false));
        rows.iter().for_each(|r| thin.push(*r));
        assert!(thin.forgotten_already());
        assert_eq!(thin.cells(), 1);
        assert_eq!(thin.finish(), rows, "4 per online cell: kept whole");
        // One online cell over the cap anywhere: the circle grid rules everywhere.
        let mut thin = Thinner::new(kernel, BOUNDS, rule(4, false));
        rows.iter().for_each(|r| thin.push(*r));
        (0..5).for_each(|i| thin.push(t(1.0, 2.0 + i as f64 * 1e-4, 0.0)));
        assert!(!thin.forgotten_already());
        let kept = thin.finish();
        assert_eq!(kept.len(), 8);
        assert_eq!(kept.iter().filter(|x| x.s[0] < 0.0).count(), 4);
    }

    #[test]
    fn angles_are_wrapped_before_the_cell_is_chosen() {
        let rule = rule(1, false);
        let mut thin = Thinner::new(kernel(), BOUNDS, rule);
        thin.push(t(0.001, 0.0, 0.0));
        thin.push(t(0.001 + 2.0 * std::f64::consts::PI, 0.0, 1.0));
        assert_eq!(thin.cells(), 1);
        assert_eq!(thin.finish().len(), 1);
    }

    #[test]
    fn strata_spread_a_cell_s_actions_over_the_bounds() {
        let rule = rule(4, true);
        // One cell, 200 actions crowded at -5..-3 and 20 spread over the range.
        let mut thin = Thinner::new(kernel(), BOUNDS, rule);
        for i in 0..200 {
            thin.push(t(0.1, 0.1, -5.0 + 2.0 * i as f64 / 200.0));
        }
        for i in 0..20 {
            thin.push(t(0.1, 0.1, -5.0 + 10.0 * i as f64 / 19.0));
        }
        let mut kept: Vec<f64> = thin.finish().iter().map(|x| x.a[0]).collect();
        kept.sort_by(f64::total_cmp);
        assert_eq!(kept.len(), 4);
        // One in each quarter of [-5, 5] (5.0 itself in the last).
        for (q, a) in kept.iter().enumerate() {
            let lo = -5.0 + 2.5 * q as f64;
            assert!(*a >= lo && *a <= lo + 2.5, "{kept:?}");
        }
        // Two action dims with 4 per cell: 2 x 2 strata, one each.
        let strata = Strata::new([0.0, 0.0], [1.0, 1.0], &rule);
        assert_eq!(strata.bins, 2);
        assert_eq!(strata.of(&[0.9, 0.1]), 2);
        let strata = Strata::new([0.0; 3], [1.0; 3], &rule);
        assert_eq!(strata.bins, 1, "2^3 > 4: no strata");
        let huge = Thinning {
            per_cell: usize::MAX,
            ..rule
        };
        assert_eq!(Strata::new([0.0], [1.0], &huge).bins, MAX_BINS);
        // A cell within the cap keeps everything, whatever its strata: 3 alike actions.
        let mut thin = Thinner::new(kernel(), BOUNDS, rule);
        let rows = [t(0.1, 0.1, -4.9), t(0.1, 0.1, -4.8), t(0.1, 0.1, -4.7)];
        rows.iter().for_each(|r| thin.push(*r));
        assert_eq!(thin.finish(), rows.to_vec());
    }

    #[test]
    fn a_crowded_cell_keeps_the_file_s_share_of_terminal_rows_and_at_least_one() {
        let row = |i: usize, terminal: bool| Transition {
            terminal,
            ..t(0.1, 0.1, -5.0 + 10.0 * i as f64 / 99.0)
        };
        // 100 rows in one cell, `ends` of them terminal (spread over the actions): the
        // terminal rows kept of 4, on every seed.
        for (ends, expected) in [(1, 1), (2, 1), (30, 1), (60, 2), (80, 3), (95, 3), (100, 4)] {
            for seed in 0..10 {
                let rule = Thinning {
                    seed,
                    ..rule(4, true)
                };
                let mut thin = Thinner::new(kernel(), BOUNDS, rule);
                (0..100).for_each(|i| thin.push(row(i, (i * ends) % 100 < ends)));
                let kept = thin.finish();
                assert_eq!(kept.len(), 4);
                let n = kept.iter().filter(|x| x.terminal).count();
                assert_eq!(n, expected, "{ends} of 100, seed {seed}: {kept:?}");
            }
        }
        // A cap near usize::MAX: the quota's arithmetic does not overflow.
        let huge = Thinning {
            per_cell: usize::MAX / 2,
            ..rule(4, false)
        };
        let cell = Cell::<2, 1> {
            strata: Vec::new(),
            rows: 3,
            terminal: 1,
        };
        assert_eq!(cell.terminal_quota(huge.per_cell, 1, 2), 1);
        // Without strata (one stratum holds every row), the other rows still fill the cap.
        let mut thin = Thinner::new(kernel(), BOUNDS, rule(4, false));
        (0..100).for_each(|i| thin.push(row(i, i < 10)));
        assert_eq!(thin.finish().iter().filter(|x| x.terminal).count(), 1);
    }
}
