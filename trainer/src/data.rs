//! The history `H = {<s_i, a_i, r_i, s'_i>}` (paper section 2), its collection with the
//! stochastic policy, and local forgetting of oversampled regions (section 4.1).

use crate::policy::LawerPolicy;
use lawer_shared::kernel::Kernel;
use lawer_shared::Task;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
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

/// A transition with the order in which it entered the history.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Stamped<const S: usize, const A: usize> {
    /// The transition.
    pub t: Transition<S, A>,
    /// Arrival number (older is smaller).
    pub stamp: u64,
}

/// Local forgetting: at most `per_cell` transitions in each cell of side `cell` (in kernel-
/// scaled state coordinates, so `cell = 0.5` is half a kernel width), and at most `max_total`
/// overall; the oldest go first. Bounding the samples per kernel-sized region bounds the
/// neighbour count of every local regression, which is what the cost depends on.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Forgetting {
    /// Cell side in scaled state units.
    pub cell: f64,
    /// Transitions kept per cell.
    pub per_cell: usize,
    /// Transitions kept in all.
    pub max_total: usize,
}

impl Default for Forgetting {
    fn default() -> Self {
        Forgetting {
            cell: 0.5,
            per_cell: 4,
            max_total: 12_000,
        }
    }
}

impl Forgetting {
    /// The default for a built-in task: the 4-D and 6-D puddle-worlds are small boxes
    /// compared with their kernels (nearly every pair of states is within the cut-off), so
    /// their totals are capped lower to bound the cost.
    pub fn for_task(id: lawer_shared::TaskId) -> Self {
        use lawer_shared::TaskId;
        let max_total = match id {
            TaskId::Puddle2d => 5_000,
            TaskId::Puddle3d => 3_000,
            _ => Forgetting::default().max_total,
        };
        Forgetting {
            max_total,
            ..Forgetting::default()
        }
    }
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
        let mut per_cell: HashMap<Vec<i64>, usize> = HashMap::new();
        let mut keep = vec![false; self.items.len()];
        let mut kept = 0usize;
        // Newest first, so the oldest in each crowded cell are the ones dropped.
        for (i, item) in self.items.iter().enumerate().rev() {
            if kept >= rule.max_total {
                break;
            }
            let key: Vec<i64> = (0..S)
                .map(|k| {
                    let mut x = item.t.s[k];
                    if kernel.angle[k] {
                        x = lawer_shared::angle::wrap(x);
                    }
                    (x * kernel.scale[k] / rule.cell).floor() as i64
                })
                .collect();
            let n = per_cell.entry(key).or_insert(0);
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

/// Runs one episode of `steps` steps from `start`; with `explore` the actions are sampled from
/// the Gaussian policy, else the mean is used.
pub fn episode<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
    start: [f64; S],
    steps: usize,
    rng: Option<&mut ChaCha8Rng>,
) -> Vec<Transition<S, A>> {
    let mut rng = rng;
    rollout(task, start, steps, |s| match rng.as_deref_mut() {
        Some(r) => policy.sample(s, r),
        None => policy.mean(s),
    })
}

/// Runs one episode of `steps` steps from `start` with the controller `act`; actions are
/// clipped to the bounds before they are applied and recorded.
pub fn rollout<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    start: [f64; S],
    steps: usize,
    mut act: impl FnMut(&[f64; S]) -> [f64; A],
) -> Vec<Transition<S, A>> {
    let mut s = start;
    let mut out = Vec::with_capacity(steps);
    for _ in 0..steps {
        let a = task.clip_action(&act(&s));
        let step = task.step(&s, &a);
        out.push(Transition {
            s,
            a,
            r: step.reward,
            next: step.next,
            terminal: false,
        });
        s = step.next;
    }
    out
}

/// One data collection (paper section 5): the task's episodes from the fixed start and from
/// random starts, with the stochastic policy. Each episode has its own random stream derived
/// from `(seed, cycle, episode)`, so the result does not depend on the thread count.
pub fn collect<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
    seed: u64,
    cycle: usize,
) -> Vec<Transition<S, A>> {
    let (fixed, random) = task.episodes_per_cycle();
    let episodes: Vec<Vec<Transition<S, A>>> = (0..fixed + random)
        .into_par_iter()
        .map(|e| {
            let mut rng = ChaCha8Rng::seed_from_u64(
                seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ((cycle as u64) << 32) ^ (e as u64),
            );
            let start = if e < fixed {
                task.fixed_start()
            } else {
                let u: [f64; S] = std::array::from_fn(|_| rng.gen::<f64>());
                task.random_start(&u)
            };
            episode(task, policy, start, task.episode_steps(), Some(&mut rng))
        })
        .collect();
    episodes.into_iter().flatten().collect()
}

/// Batch data from an untrained controller: `episodes` episodes from random starts with the
/// initial policy of [`LawerPolicy::initial`] (actions drawn around the centre of the bounds,
/// std half their range). Deterministic for a seed, whatever the thread count.
pub fn explore<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    seed: u64,
    episodes: usize,
) -> Vec<Transition<S, A>> {
    let problem = crate::problem::Problem::of(task);
    let policy = LawerPolicy::initial(&problem, crate::lawer::LawerConfig::default().ridge_policy);
    let runs: Vec<Vec<Transition<S, A>>> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ ((e as u64) << 20) ^ 0x5EED);
            let u: [f64; S] = std::array::from_fn(|_| rng.gen::<f64>());
            episode(
                task,
                &policy,
                task.random_start(&u),
                task.episode_steps(),
                Some(&mut rng),
            )
        })
        .collect();
    runs.into_iter().flatten().collect()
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
