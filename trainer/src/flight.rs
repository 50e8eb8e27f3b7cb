//! A snapshot flown by the `f32` runtime on the host: what `lawer train`, `lawer run` and the
//! fixtures check a policy with, exactly as firmware would run it.

use lawer_runtime::controller::{run_episode, Episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::{EvalError, Policy, QuantizedPolicy};
use lawer_shared::snapshot::{self, SnapshotError};
use lawer_shared::Task;
use std::fmt;

/// Loads snapshot bytes into the runtime's policy, which evaluates from them.
pub fn load_runtime<const S: usize, const A: usize>(
    bytes: &[u8],
) -> Result<Policy<'_, S, A>, SnapshotError> {
    Policy::load(bytes)
}

/// Why a snapshot could not be flown.
#[derive(Clone, Copy, Debug, PartialEq)]
#[non_exhaustive]
pub enum FlightError {
    /// The runtime rejected the snapshot.
    Load(SnapshotError),
    /// The runtime could not evaluate a state of the episode.
    Evaluate(EvalError),
}

impl fmt::Display for FlightError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        match self {
            FlightError::Load(e) => write!(f, "the snapshot does not load: {e}"),
            FlightError::Evaluate(e) => write!(f, "runtime evaluation failed: {e}"),
        }
    }
}

impl std::error::Error for FlightError {}

/// Flies `bytes` with the runtime over `task` for `steps` steps (default: the task's episode)
/// from `start` (default: the task's fixed start): an `f32` snapshot by [`Policy`], a
/// fixed-point one by [`QuantizedPolicy`], whichever its header says.
pub fn fly<T: Task<S, A>, const S: usize, const A: usize>(
    bytes: &[u8],
    task: &T,
    start: Option<[f64; S]>,
    steps: Option<usize>,
) -> Result<Episode<S>, FlightError> {
    let start = start.unwrap_or_else(|| task.fixed_start());
    let steps = steps.unwrap_or_else(|| task.episode_steps());
    let frame = snapshot::frame(bytes).map_err(FlightError::Load)?;
    let ep = if frame.quantized {
        let q = QuantizedPolicy::<S, A>::from_frame(frame).map_err(FlightError::Load)?;
        run_episode(&q, task, start, steps, DEFAULT_SUPPORT_THRESHOLD)
    } else {
        let rt = Policy::<S, A>::from_frame(frame).map_err(FlightError::Load)?;
        run_episode(&rt, task, start, steps, DEFAULT_SUPPORT_THRESHOLD)
    };
    ep.map_err(FlightError::Evaluate)
}
