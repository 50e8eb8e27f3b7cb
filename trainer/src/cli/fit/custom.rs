//! `lawer fit` for your own system: the problem the command line describes (dims, action
//! bounds, angle dims, discount), checked, and the fit run at its dims.

use super::{FitArgs, FitJob, Fitted};
use crate::cli::plumbing::{self, CliError};
use crate::problem::Problem;
use crate::tasks::{dispatch_dims, DimsJob};
use crate::tasks::{MAX_CUSTOM_ACTION_DIMS, MAX_CUSTOM_STATE_DIMS};
use lawer_shared::TaskId;

/// Runs a custom fit at its dims.
pub(super) fn fit_custom(args: &FitArgs, custom: CustomFit) -> Result<Option<Fitted>, CliError> {
    let (s, a) = (args.state_dims.unwrap_or(0), args.action_bounds.len());
    dispatch_dims(s, a, custom).unwrap_or_else(|_| Err(CliError::input("unsupported dims")))
}

/// The custom problem of the command line, checked.
pub(super) fn custom_fit(args: &FitArgs, job: FitJob) -> Result<CustomFit, CliError> {
    let Some(s) = args.state_dims else {
        return Err(CliError::input(
            "give --task TASK, or --state-dims N and --action-bounds LOW:HIGH,.. for your own system",
        ));
    };
    let a = args.action_bounds.len();
    if !(1..=MAX_CUSTOM_STATE_DIMS).contains(&s) || !(1..=MAX_CUSTOM_ACTION_DIMS).contains(&a) {
        return Err(CliError::input(format!(
            "{s} state and {a} action dims are not supported: state dims 1-{MAX_CUSTOM_STATE_DIMS}, action dims 1-{MAX_CUSTOM_ACTION_DIMS}"
        )));
    }
    let gamma = args.gamma.unwrap_or(0.99);
    if !(gamma > 0.0 && gamma < 1.0) {
        return Err(CliError::input(format!(
            "--gamma must be in (0, 1), got {gamma}"
        )));
    }
    Ok(CustomFit {
        job,
        angle_dims: plumbing::angle_dims(&args.angle_dims, s)?,
        action_low: args.action_bounds.iter().map(|b| b.0).collect(),
        action_high: args.action_bounds.iter().map(|b| b.1).collect(),
        gamma,
    })
}

/// A custom problem as given on the command line; dims are checked by the dispatch.
pub(super) struct CustomFit {
    job: FitJob,
    angle_dims: Vec<usize>,
    action_low: Vec<f64>,
    action_high: Vec<f64>,
    gamma: f64,
}

/// FQI iterations of a custom fit when `--iterations` is not given (about the horizon of
/// `gamma = 0.99`; the paper's tasks use 100-150).
const CUSTOM_ITERATIONS: usize = 100;

impl DimsJob for CustomFit {
    type Output = Result<Option<Fitted>, CliError>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let mut angle_mask = [false; S];
        for &k in &self.angle_dims {
            // Indices were checked against the state dims before dispatch.
            if let Some(m) = angle_mask.get_mut(k) {
                *m = true;
            }
        }
        let problem = Problem {
            id: TaskId::Custom,
            angle_mask,
            // Replaced by the given or selected bandwidth before use.
            state_bandwidth: [1.0; S],
            action_bandwidth: [1.0; A],
            action_low: std::array::from_fn(|k| self.action_low[k]),
            action_high: std::array::from_fn(|k| self.action_high[k]),
            gamma: self.gamma,
        };
        let iterations = self.job.iterations.unwrap_or(CUSTOM_ITERATIONS);
        self.job.fit::<S, A, SA>(problem, iterations, None)
    }
}
