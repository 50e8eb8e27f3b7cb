//! `lawer fit` for callers that are not the command line (the Python face): the command's
//! argument parser and defaults, arrays in memory instead of a file, the snapshot and report
//! returned instead of written.

use super::estimate::EstimateRule;
use super::input::Source;
use super::{custom_fit, fit_custom, FitArgs, FitJob, Thin};
use crate::cli::kernels::Bandwidth;
use crate::cli::plumbing::CliError;
use crate::params::LawerParams;

/// A fitted policy as `lawer fit` writes it: the snapshot bytes and the report
/// (`report.json`).
#[derive(Clone, Debug)]
pub struct Fitted {
    /// The snapshot (`policy.lawer`).
    pub snapshot: Vec<u8>,
    /// The report (`report.json`).
    pub report: serde_json::Value,
}

/// `lawer fit` on arrays in memory, for the Python face: `args` as the command line gives
/// them (`--data` names the data in the report only; a custom task, `--check` and `--out`
/// unused), `arrays` under the `.npz` names. The same checks, defaults and snapshot bytes as
/// the command on an `.npz` of the same arrays; nothing is written or printed.
pub fn fit_arrays(args: &FitArgs, arrays: Vec<crate::npz::Array>) -> Result<Fitted, CliError> {
    let config = LawerParams {
        tau: args.tau,
        ..LawerParams::default()
    };
    config.check()?;
    let bandwidth = args.bandwidth.clone().unwrap_or(Bandwidth::Select);
    if bandwidth == Bandwidth::Task {
        return Err(CliError::input(
            "bandwidth 'paper' needs a built-in task: a custom task has no paper kernels",
        ));
    }
    let job = FitJob {
        source: Source::Arrays {
            arrays,
            name: args.data.display().to_string(),
        },
        config,
        iterations: args.iterations,
        bandwidth,
        check: false,
        json: true,
        state_columns: Vec::new(),
        action_columns: Vec::new(),
        estimate: EstimateRule::of(args),
        choice: EstimateRule::for_choice(args),
        thinning: Thin::of(args),
    };
    let custom = custom_fit(args, job)?;
    let fitted = fit_custom(args, custom)?;
    fitted.ok_or_else(|| CliError::other("the fit gave no policy"))
}

/// Parses `lawer fit`'s arguments from `argv` (without the program name): the command line's
/// defaults and checks for callers that are not the command line.
pub fn parse_args<I: IntoIterator<Item = String>>(argv: I) -> Result<FitArgs, CliError> {
    #[derive(clap::Parser)]
    #[command(name = "lawer fit", no_binary_name = true)]
    struct Command {
        #[command(flatten)]
        args: FitArgs,
    }
    <Command as clap::Parser>::try_parse_from(argv)
        .map(|c| c.args)
        .map_err(|e| CliError::input(e.to_string().trim_end().to_string()))
}
