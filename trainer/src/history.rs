//! The history `H = {<s_i, a_i, r_i, s'_i>}` (paper section 2) and its local forgetting of
//! oversampled regions (section 4.1).

use crate::params::Forgetting;
use lawer_shared::kernel::Kernel;
use std::collections::HashMap;
/// One transition.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Transition<const S: usize, const A: usize> {
    /// State `s_i`.
    pub s: [f64; S],
    /// Action `a_i` (within the bounds).
    pub a: [f64; A],
    /// Reward `r_i`.
    pub r: f64,
    /// Next state `s'_i`.
    pub next: [f64; S],
    /// Whether `s'_i` is terminal (no bootstrap). The paper's tasks have none: episodes end
    /// by time limit, which is not a terminal state.
    pub terminal: bool,
}

impl<const S: usize, const A: usize> Transition<S, A> {
    /// One step of `task` from `s` under `a` (not terminal: the paper's tasks have none).
    pub fn of_step<T: lawer_shared::Task<S, A> + ?Sized>(
        task: &T,
        s: [f64; S],
        a: [f64; A],
    ) -> Self {
        let step = task.step(&s, &a);
        Transition {
            s,
            a,
            r: step.reward,
            next: step.next,
            terminal: false,
        }
    }
}

/// A transition with the order in which it entered the history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stamped<const S: usize, const A: usize> {
    /// The transition.
    pub t: Transition<S, A>,
    /// Arrival number (older is smaller).
    pub stamp: u64,
}

/// The history with its arrival counter.
#[derive(Clone, Debug, Default)]
pub struct Dataset<const S: usize, const A: usize> {
    items: Vec<Stamped<S, A>>,
    next_stamp: u64,
}

impl<const S: usize, const A: usize> Dataset<S, A> {
    /// An empty history.
    pub fn new() -> Self {
        Dataset {
            items: Vec::new(),
            next_stamp: 0,
        }
    }

    /// A history holding exactly these transitions, in order.
    pub fn from_transitions(ts: impl IntoIterator<Item = Transition<S, A>>) -> Self {
        let mut d = Self::new();
        d.extend(ts);
        d
    }

    /// Appends transitions (newest last).
    pub fn extend(&mut self, ts: impl IntoIterator<Item = Transition<S, A>>) {
        for t in ts {
            self.items.push(Stamped {
                t,
                stamp: self.next_stamp,
            });
            self.next_stamp += 1;
        }
    }

    /// The transitions, oldest first.
    pub fn transitions(&self) -> impl ExactSizeIterator<Item = &Transition<S, A>> {
        self.items.iter().map(|s| &s.t)
    }

    /// Number of transitions.
    pub fn len(&self) -> usize {
        self.items.len()
    }

    /// Whether empty.
    pub fn is_empty(&self) -> bool {
        self.items.is_empty()
    }

    /// Applies local forgetting; returns how many transitions were removed.
    pub fn forget(&mut self, kernel: &Kernel<f64, S>, rule: &Forgetting) -> usize {
        let before = self.items.len();
        let mut per_cell: HashMap<[i64; S], usize> = HashMap::new();
        let mut keep = vec![false; self.items.len()];
        let mut kept = 0usize;
        // Newest first, so the oldest in each crowded cell are the ones dropped.
        for (i, item) in self.items.iter().enumerate().rev() {
            if kept >= rule.max_total {
                break;
            }
            let n = per_cell
                .entry(cell_of(kernel, &item.t.s, rule.cell))
                .or_insert(0);
            if *n < rule.per_cell {
                *n += 1;
                keep[i] = true;
                kept += 1;
            }
        }
        let mut i = 0;
        self.items.retain(|_| {
            i += 1;
            keep[i - 1]
        });
        before - self.items.len()
    }
}

/// The cell of state `s` in a grid of side `cell` in the kernel's scaled units (angles wrapped
/// first): the unit of local forgetting, here and in batch thinning ([`crate::thinning`]).
pub fn cell_of<const S: usize>(kernel: &Kernel<f64, S>, s: &[f64; S], cell: f64) -> [i64; S] {
    std::array::from_fn(|k| {
        let mut x = s[k];
        if kernel.angle[k] {
            x = lawer_shared::angle::wrap(x);
        }
        // `as` saturates: a huge state lands in the outermost cell, never wraps around.
        (x * kernel.scale[k] / cell).floor() as i64
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    fn t(s: [f64; 2]) -> Transition<2, 1> {
        Transition {
            s,
            a: [0.0],
            r: 0.0,
            next: s,
            terminal: false,
        }
    }

    #[test]
    fn forgetting_bounds_each_cell_and_drops_the_oldest() {
        let kernel = Kernel::from_bandwidth(&[1.0, 1.0], [false, false]);
        let mut d = Dataset::from_transitions((0..10).map(|i| t([0.1, 0.1 + i as f64 * 1e-3])));
        d.extend([t([5.0, 5.0])]);
        let rule = Forgetting {
            cell: 0.5,
            per_cell: 3,
            max_total: 100,
        };
        assert_eq!(d.forget(&kernel, &rule), 7);
        let kept: Vec<f64> = d.transitions().map(|t| t.s[1]).collect();
        assert_eq!(kept.len(), 4);
        // The three newest of the crowded cell survive, plus the lone point.
        assert!((kept[0] - 0.107).abs() < 1e-12 && (kept[2] - 0.109).abs() < 1e-12);
        assert_eq!(kept[3], 5.0);
        // The total cap keeps the newest.
        let rule = Forgetting {
            max_total: 2,
            ..rule
        };
        d.forget(&kernel, &rule);
        let kept: Vec<f64> = d.transitions().map(|t| t.s[1]).collect();
        assert_eq!(kept.len(), 2);
        assert_eq!(kept[1], 5.0);
    }
}
