//! `lawer bench`: the sparse LAWER regressors against the dense reference on the same
//! pendulum data, with the agreement of their V estimates and the speed ratio.

use crate::cli::CliError;
use crate::data::{collect, Dataset};
use crate::dense::DenseLawer;
use crate::fqi::{fitted_q_iteration, FqiOutcome, Rewards};
use crate::lawer::{LawerConfig, Queries, SparseLawer};
use crate::policy::LawerPolicy;
use lawer_shared::kernel::Kernel;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use serde_json::json;
use std::time::Instant;

/// Pendulum data of at least `n` transitions from the exploring initial policy
/// (collections of 5 episodes from the bottom and 5 from random starts), cut to `n`.
pub fn pendulum_data(n: usize, seed: u64) -> Dataset<2, 1> {
    let task = Pendulum::STANDARD;
    let policy = LawerPolicy::initial(
        &crate::problem::Problem::of(&task),
        LawerConfig::default().ridge_policy,
    );
    let mut all = Vec::new();
    let mut cycle = 1;
    while all.len() < n {
        all.extend(collect(&task, &policy, seed, cycle));
        cycle += 1;
    }
    all.truncate(n);
    Dataset::from_transitions(all)
}

/// Runs the benchmark and prints its figures.
pub fn run(n: usize, iterations: usize, json: bool) -> Result<(), CliError> {
    if n == 0 || iterations == 0 {
        return Err(CliError::input(
            "--transitions and --iterations must be positive",
        ));
    }
    let task = Pendulum::STANDARD;
    let data = pendulum_data(n, 1);
    let transitions: Vec<_> = data.transitions().copied().collect();
    let queries = Queries::of(&transitions);
    let config = LawerConfig::default();
    let sk = Kernel::from_bandwidth(&task.state_bandwidth(), task.angle_mask());
    let ak = Kernel::from_bandwidth(&task.action_bandwidth(), [false]);
    let rewards = Rewards::of(&transitions);
    let bellman = rewards.bellman(&queries.next, task.gamma());

    let t0 = Instant::now();
    let sparse = SparseLawer::new::<1, 3>(config, task.gamma(), &transitions, &queries, &sk, &ak);
    let build = t0.elapsed().as_secs_f64();
    let fast: FqiOutcome = fitted_q_iteration(&bellman, &sparse, &sparse, iterations, |_| {});
    let sparse_s = t0.elapsed().as_secs_f64();

    let t1 = Instant::now();
    let dense = DenseLawer::<2, 1, 3>::new(config, task.gamma(), &transitions, &queries, sk, ak);
    let slow: FqiOutcome = fitted_q_iteration(&bellman, &dense, &dense, iterations, |_| {});
    let dense_s = t1.elapsed().as_secs_f64();

    let (lo, hi) = slow
        .v
        .iter()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
            (l.min(*v), h.max(*v))
        });
    let range = (hi - lo).max(1e-12);
    let diffs: Vec<f64> = fast
        .v
        .iter()
        .zip(&slow.v)
        .map(|(a, b)| (a - b).abs())
        .collect();
    let max_diff = diffs.iter().copied().fold(0.0, f64::max);
    let mut sorted = diffs.clone();
    sorted.sort_by(f64::total_cmp);
    let p99 = sorted[(sorted.len() * 99 / 100).min(sorted.len() - 1)];
    let mean_diff = diffs.iter().sum::<f64>() / diffs.len() as f64;
    let pairs = n as f64 * n as f64;
    let report = json!({
        "transitions": n,
        "queries": queries.states.len(),
        "iterations": iterations,
        "cutoff": config.cutoff,
        "state_pairs_kept": sparse.state_pairs(),
        "state_pair_fraction": sparse.state_pairs() as f64 / pairs,
        "q_smoother_nonzeros": sparse.hat_nonzeros(),
        "sparse_build_seconds": build,
        "sparse_seconds": sparse_s,
        "dense_seconds": dense_s,
        "speed_ratio": dense_s / sparse_s,
        "v_range": range,
        "v_max_abs_diff": max_diff,
        "v_mean_abs_diff": mean_diff,
        "v_max_rel_diff": max_diff / range,
        "v_p99_abs_diff": p99,
        "threads": rayon::current_num_threads(),
    });
    // Agreement criterion: 99 % of the V estimates within 1 % of V's range (the cut-off drops
    // weights below 1e-3, which moves a few estimates at the edge of the data a little more).
    let agree = p99 <= 0.01 * range;
    let mut report = report;
    report["agree"] = json!(agree);
    if json {
        println!("{report}");
    } else {
        println!(
            "pendulum, {n} transitions, {iterations} FQI iterations, {} threads",
            rayon::current_num_threads()
        );
        println!(
            "sparse (cut-off {}): {:.2} s ({:.2} s building lists and Q smoother), {} state pairs ({:.2}% of all), {} smoother non-zeros",
            config.cutoff,
            sparse_s,
            build,
            sparse.state_pairs(),
            100.0 * sparse.state_pairs() as f64 / pairs,
            sparse.hat_nonzeros()
        );
        println!("dense reference: {dense_s:.2} s");
        println!("speed ratio dense/sparse: {:.1}x", dense_s / sparse_s);
        println!(
            "V agreement: max |dV| {max_diff:.3e} ({:.3e} of the V range {range:.1}), 99th percentile {p99:.3e}, mean |dV| {mean_diff:.3e}",
            max_diff / range
        );
        println!(
            "agreement (99th percentile |dV| <= 1% of the V range): {}",
            if agree { "yes" } else { "NO" }
        );
    }
    if agree {
        Ok(())
    } else {
        Err(CliError::other("sparse and dense V estimates disagree"))
    }
}
