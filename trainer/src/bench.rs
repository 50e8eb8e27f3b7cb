//! The sparse LAWER path against the dense reference on pendulum data: speed and agreement
//! of `V` (`lawer bench` prints it).

use crate::collect::collect;
use crate::fqi::{fitted_q_iteration, Rewards};
use crate::history::Dataset;
use crate::lawer::dense::DenseLawer;
use crate::lawer::sparse::SparseLawer;
use crate::lawer::Queries;
use crate::params::LawerParams;
use crate::plant::{Plant, Use};
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use lawer_shared::pendulum::Pendulum;
use serde::Serialize;
use std::time::Instant;

/// Pendulum data of at least `n` transitions from the exploring initial policy
/// (collections of 5 episodes from the bottom and 5 from random starts), cut to `n`.
pub fn pendulum_data(n: usize, seed: u64) -> Dataset<2, 1> {
    let (task, settings) = (Pendulum::STANDARD, Pendulum::SETTINGS);
    let policy = LawerPolicy::initial(&Problem::of(&task, &settings), &LawerParams::default());
    let mut all = Vec::new();
    let mut cycle = 1;
    let plant = Plant::new(&task, None);
    while all.len() < n {
        all.extend(collect(
            &plant.view(Use::Data),
            &settings,
            &policy,
            seed,
            cycle,
        ));
        cycle += 1;
    }
    all.truncate(n);
    Dataset::from_transitions(all)
}

/// What one benchmark run measured.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct BenchReport {
    /// Transitions of pendulum data.
    pub transitions: usize,
    /// Query states (data states plus distinct next states).
    pub queries: usize,
    /// FQI iterations each implementation ran.
    pub iterations: usize,
    /// The fast path's kernel-weight cut-off.
    pub cutoff: f64,
    /// (query, neighbour) pairs the fast path kept.
    pub state_pairs_kept: usize,
    /// Their fraction of all pairs.
    pub state_pair_fraction: f64,
    /// Non-zeros of the sparse Q smoother.
    pub q_smoother_nonzeros: usize,
    /// Seconds building the neighbour lists and the smoother.
    pub sparse_build_seconds: f64,
    /// Seconds of the fast path in all.
    pub sparse_seconds: f64,
    /// Seconds of the dense reference.
    pub dense_seconds: f64,
    /// `dense_seconds / sparse_seconds`.
    pub speed_ratio: f64,
    /// The range of the reference's `V`.
    pub v_range: f64,
    /// Largest `|dV|`.
    pub v_max_abs_diff: f64,
    /// Mean `|dV|`.
    pub v_mean_abs_diff: f64,
    /// Largest `|dV|` relative to the range.
    pub v_max_rel_diff: f64,
    /// 99th percentile of `|dV|`.
    pub v_p99_abs_diff: f64,
    /// Threads of the pool.
    pub threads: usize,
    /// Whether the 99th percentile of `|dV|` is within 1% of the range (the cut-off drops
    /// weights below 1e-3, which moves a few estimates at the edge of the data a little more).
    pub agree: bool,
}

/// Runs both implementations for `iterations` FQI iterations on `n` pendulum transitions.
pub fn measure(n: usize, iterations: usize) -> BenchReport {
    let (task, settings) = (Pendulum::STANDARD, Pendulum::SETTINGS);
    let problem = Problem::of(&task, &settings);
    let transitions: Vec<_> = pendulum_data(n, 1).transitions().copied().collect();
    let queries = Queries::of(&transitions);
    let params = LawerParams::default();
    let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
    let rewards = Rewards::of(&transitions);
    let bellman = rewards.bellman(&queries.next, problem.gamma);

    let t0 = Instant::now();
    let mut sparse =
        SparseLawer::new::<1, 3>(params, problem.gamma, &transitions, &queries, &sk, &ak);
    let build = t0.elapsed().as_secs_f64();
    let fast = fitted_q_iteration(&bellman, &mut sparse, iterations, true);
    let sparse_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let mut dense =
        DenseLawer::<2, 1, 3>::new(params, problem.gamma, &transitions, &queries, sk, ak);
    let slow = fitted_q_iteration(&bellman, &mut dense, iterations, true);
    let dense_s = t1.elapsed().as_secs_f64();

    let (lo, hi) = slow
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let range = (hi - lo).max(1e-12);
    let diffs: Vec<f64> = fast.iter().zip(&slow).map(|(a, b)| (a - b).abs()).collect();
    let max_diff = diffs.iter().copied().fold(0.0, f64::max);
    let mut sorted = diffs.clone();
    sorted.sort_by(f64::total_cmp);
    let p99 = sorted[(sorted.len() * 99 / 100).min(sorted.len() - 1)];
    BenchReport {
        transitions: n,
        queries: queries.states.len(),
        iterations,
        cutoff: params.cutoff,
        state_pairs_kept: sparse.state_pairs(),
        state_pair_fraction: sparse.state_pairs() as f64 / (n as f64 * n as f64),
        q_smoother_nonzeros: sparse.hat_nonzeros(),
        sparse_build_seconds: build,
        sparse_seconds: sparse_s,
        dense_seconds: dense_s,
        speed_ratio: dense_s / sparse_s,
        v_range: range,
        v_max_abs_diff: max_diff,
        v_mean_abs_diff: diffs.iter().sum::<f64>() / diffs.len() as f64,
        v_max_rel_diff: max_diff / range,
        v_p99_abs_diff: p99,
        threads: rayon::current_num_threads(),
        agree: p99 <= 0.01 * range,
    }
}
