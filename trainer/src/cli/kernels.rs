//! `--bandwidth`: where the kernels `D`, `D_A` of `train` and `fit` come from.

use super::plumbing::CliError;
use crate::bandwidth;
use crate::problem::Problem;
use serde_json::{json, Value};
use std::time::Instant;

/// Where the kernel `D` comes from.
#[derive(Clone, Debug, PartialEq)]
pub enum Bandwidth {
    /// The built-in task's own (the paper's): `paper`.
    Task,
    /// Given on the command line: `S` state then `A` action diagonal entries.
    Given(Vec<f64>),
    /// Chosen from the data ([`crate::bandwidth::select`]): `auto`.
    Select,
}

/// Value parser: `paper`, `auto` or the positive diagonals `D1,..,DA1,..`.
pub fn parse(text: &str) -> Result<Bandwidth, String> {
    match text.trim() {
        "paper" => Ok(Bandwidth::Task),
        "auto" => Ok(Bandwidth::Select),
        t => t
            .split(',')
            .map(|v| match v.trim().parse::<f64>() {
                Ok(x) if x.is_finite() && x > 0.0 => Ok(x),
                Ok(x) if x.is_finite() => Err(format!("values must be positive, got {x}")),
                _ => Err(format!(
                    "'{v}' is not a finite number (give paper, auto or D1,..,DA1,..)"
                )),
            })
            .collect::<Result<Vec<_>, _>>()
            .map(Bandwidth::Given),
    }
}

impl Bandwidth {
    /// Puts the kernels into `problem` (`select` chooses them, called only for
    /// [`Bandwidth::Select`]) and returns the report's `bandwidth` object: where they came
    /// from, the diagonals, and for a selection its error, time and candidates.
    pub fn apply<const S: usize, const A: usize>(
        &self,
        problem: &mut Problem<S, A>,
        select: impl FnOnce() -> bandwidth::Selection<S, A>,
    ) -> Result<Value, CliError> {
        let mut report = match self {
            Bandwidth::Task => json!({"source": "task"}),
            Bandwidth::Given(d) => {
                if d.len() != S + A {
                    return Err(CliError::input(format!(
                        "--bandwidth needs {} values ({S} state, {A} action), got {}",
                        S + A,
                        d.len()
                    )));
                }
                problem.state_bandwidth = std::array::from_fn(|k| d[k]);
                problem.action_bandwidth = std::array::from_fn(|k| d[S + k]);
                json!({"source": "given"})
            }
            Bandwidth::Select => {
                let t0 = Instant::now();
                let sel = select();
                problem.state_bandwidth = sel.state;
                problem.action_bandwidth = sel.action;
                json!({
                    "source": "selected",
                    "loo_error": sel.loo_error,
                    "seconds": t0.elapsed().as_secs_f64(),
                    "candidates": sel.tried,
                })
            }
        };
        report["state"] = json!(problem.state_bandwidth.to_vec());
        report["action"] = json!(problem.action_bandwidth.to_vec());
        Ok(report)
    }
}
