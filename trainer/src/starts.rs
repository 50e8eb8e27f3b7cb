//! The start states a policy is judged from. The paper (section 5) judges a policy by the
//! exploration-free return from the task's fixed start; one start hides how a policy does from
//! the others, so reports also give the returns from a fixed set of other starts: the task's
//! own random-start map (`Task::random_start`) at the first [`OTHER_STARTS`] points of the
//! Halton sequence (bases 2, 3, 5, ..), the same for every run and every machine.

use crate::collect::episode;
use crate::history::Transition;
use crate::policy::LawerPolicy;
use lawer_shared::Task;
use serde::Serialize;

/// How many starts besides the task's fixed one.
pub const OTHER_STARTS: usize = 8;

/// The first primes: the Halton bases of up to 6 state dims.
const BASES: [u32; 6] = [2, 3, 5, 7, 11, 13];

/// The `i`-th element (`i >= 1`) of the van der Corput sequence in `base`.
fn radical_inverse(mut i: u32, base: u32) -> f64 {
    let (mut x, mut f) = (0.0, 1.0 / f64::from(base));
    while i > 0 {
        x += f * f64::from(i % base);
        i /= base;
        f /= f64::from(base);
    }
    x
}

/// The [`OTHER_STARTS`] other start states of `task`.
pub fn other_starts<T: Task<S, A>, const S: usize, const A: usize>(task: &T) -> Vec<[f64; S]> {
    (1..=OTHER_STARTS as u32)
        .map(|i| task.random_start(&std::array::from_fn(|k| radical_inverse(i, BASES[k % 6]))))
        .collect()
}

/// The `n` held-out starts of a run with `seed`: the task's random-start map at uniform draws
/// from a stream of their own, which no learner and no selection reads, so a policy's mean
/// return from them is measured on starts it was not chosen on. Every collection is judged
/// on the same ones, so a change of the mean between collections is the policy's, not the
/// sample's.
pub fn held_out_starts<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    seed: u64,
    n: usize,
) -> Vec<[f64; S]> {
    use rand::{Rng, SeedableRng};
    let stream = seed.wrapping_mul(0xD6E8_FEB8_6659_FD93) ^ 0x4E1D_0075;
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(stream);
    (0..n)
        .map(|_| task.random_start(&std::array::from_fn(|_| rng.gen::<f64>())))
        .collect()
}

/// The exploration-free returns of a policy from the fixed start and from the others.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct StartReturns {
    /// From the task's fixed start (the paper's figure).
    pub fixed: f64,
    /// From each of [`other_starts`], in order.
    pub others: Vec<f64>,
    /// The mean over the fixed start and the others.
    pub mean: f64,
    /// The worst of them.
    pub worst: f64,
}

impl StartReturns {
    /// The mean of the returns from the other starts (without the fixed one).
    pub fn others_mean(&self) -> f64 {
        self.others.iter().sum::<f64>() / self.others.len().max(1) as f64
    }
}

/// The exploration-free return of `policy` on `task` from `start`, over a whole episode.
pub fn return_from<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
    start: [f64; S],
) -> f64 {
    episode(task, policy, start, task.episode_steps(), None)
        .iter()
        .map(|t| t.r)
        .sum()
}

/// [`return_from`] the task's fixed start for `policy`, given `base`: the exploration-free
/// episode from there of a policy whose mean equals `policy`'s wherever `differs` is false.
/// The steps before the first state where `differs` holds are `base`'s, so only the rest is
/// run; the rewards are added in the same order, so the sum is [`return_from`]'s to the bit.
pub fn return_after<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    base: &[Transition<S, A>],
    policy: &LawerPolicy<S, A>,
    differs: impl Fn(&[f64; S]) -> bool,
) -> f64 {
    let Some(t) = base.iter().position(|x| differs(&x.s)) else {
        return base.iter().map(|x| x.r).sum();
    };
    let prefix: f64 = base[..t].iter().map(|x| x.r).sum();
    let rest = episode(task, policy, base[t].s, task.episode_steps() - t, None);
    std::iter::once(prefix)
        .chain(rest.iter().map(|x| x.r))
        .sum()
}

/// [`StartReturns`] of `policy` on `task`.
pub fn returns_from_starts<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
) -> StartReturns {
    let fixed = return_from(task, policy, task.fixed_start());
    let others: Vec<f64> = other_starts(task)
        .into_iter()
        .map(|s| return_from(task, policy, s))
        .collect();
    let all = || std::iter::once(fixed).chain(others.iter().copied());
    StartReturns {
        fixed,
        mean: all().sum::<f64>() / (1 + others.len()) as f64,
        worst: all().fold(f64::INFINITY, f64::min),
        others,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::pendulum::Pendulum;

    #[test]
    fn the_other_starts_are_fixed_distinct_and_in_the_task_s_start_set() {
        let task = Pendulum::STANDARD;
        let starts = other_starts::<_, 2, 1>(&task);
        assert_eq!(starts.len(), OTHER_STARTS);
        assert_eq!(starts, other_starts::<_, 2, 1>(&task));
        assert_eq!(radical_inverse(1, 2), 0.5);
        assert_eq!(radical_inverse(3, 2), 0.75);
        assert!((radical_inverse(5, 3) - 7.0 / 9.0).abs() < 1e-15);
        for (i, s) in starts.iter().enumerate() {
            assert_eq!(s[1], 0.0, "a pendulum starts at rest");
            assert!(s[0].abs() <= std::f64::consts::PI);
            assert!(starts[..i].iter().all(|o| o != s), "distinct");
        }
    }
}
