//! `lawer bench`: the sparse LAWER path against the dense reference ([`crate::bench`]).

use super::plumbing::{self, CliError};

/// `lawer bench`.
#[derive(clap::Args, Debug)]
pub struct BenchArgs {
    /// Transitions of pendulum data.
    #[arg(long, default_value_t = 15_000, value_parser = plumbing::at_least_one)]
    pub transitions: usize,
    /// FQI iterations each implementation runs.
    #[arg(long, default_value_t = 10, value_parser = plumbing::at_least_one)]
    pub iterations: usize,
    /// Print one JSON object on stdout.
    #[arg(long)]
    pub json: bool,
}

/// Runs `lawer bench`; fails when the two disagree.
pub fn run(args: BenchArgs) -> Result<(), CliError> {
    let (n, iterations) = (args.transitions, args.iterations);
    let r = crate::bench::measure(n, iterations);
    if args.json {
        let text = serde_json::to_string(&r).map_err(|e| CliError::other(e.to_string()))?;
        say!("{text}");
    } else {
        say!(
            "pendulum, {n} transitions, {iterations} FQI iterations, {} threads",
            r.threads
        );
        say!(
            "sparse (cut-off {}): {:.2} s ({:.2} s building lists and Q smoother), {} state pairs ({:.2}% of all), {} smoother non-zeros",
            r.cutoff,
            r.sparse_seconds,
            r.sparse_build_seconds,
            r.state_pairs_kept,
            100.0 * r.state_pair_fraction,
            r.q_smoother_nonzeros
        );
        say!("dense reference: {:.2} s", r.dense_seconds);
        say!("speed ratio dense/sparse: {:.1}x", r.speed_ratio);
        say!(
            "V agreement: max |dV| {:.3e} ({:.3e} of the V range {:.1}), 99th percentile {:.3e}, mean |dV| {:.3e}",
            r.v_max_abs_diff, r.v_max_rel_diff, r.v_range, r.v_p99_abs_diff, r.v_mean_abs_diff
        );
        say!(
            "agreement (99th percentile |dV| <= 1% of the V range): {}",
            if r.agree { "yes" } else { "NO" }
        );
    }
    if r.agree {
        Ok(())
    } else {
        Err(CliError::other("sparse and dense V estimates disagree"))
    }
}
