//! A snapshot flown by the `f32` runtime on the host: what `lawer train`, `lawer run` and the
//! fixtures check a policy with, exactly as firmware would run it.

use lawer_runtime::controller::{run_episode, Episode, Evaluate, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::{EvalError, Policy, PolicyOutput, QuantizedPolicy, Trace};
use lawer_shared::snapshot::{self, SnapshotError};
use lawer_shared::Task;
use std::cell::Cell;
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
    fly_traced(bytes, task, start, steps).map(|(ep, _)| ep)
}

/// What the evaluations of one flight read of the snapshot's index, summed over the
/// episode: how much of the support the controller touches along its own trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Reads {
    /// Policy evaluations (one per step).
    pub evaluations: usize,
    /// Cells visited.
    pub cells: usize,
    /// Support points read.
    pub points: usize,
    /// Support points within the cut-off.
    pub within: usize,
    /// Evaluations that found no point within the cut-off (answered from the nearest cells).
    pub nearest: usize,
}

impl Reads {
    /// Adds one evaluation's trace.
    fn add(mut self, t: &Trace) -> Self {
        self.evaluations += 1;
        self.cells += t.cells;
        self.points += t.points;
        self.within += t.within;
        self.nearest += usize::from(t.nearest);
        self
    }

    /// `total` per evaluation (0 without evaluations).
    pub fn per_evaluation(&self, total: usize) -> f64 {
        total as f64 / self.evaluations.max(1) as f64
    }
}

/// A runtime policy that sums the traces of its evaluations.
struct Tracing<'p, P> {
    policy: &'p P,
    reads: Cell<Reads>,
}

impl<P: Evaluate<S, A>, const S: usize, const A: usize> Evaluate<S, A> for Tracing<'_, P> {
    fn evaluate_traced(
        &self,
        state: &[f32; S],
    ) -> Result<(PolicyOutput<f32, A>, Trace), EvalError> {
        let (out, trace) = self.policy.evaluate_traced(state)?;
        self.reads.set(self.reads.get().add(&trace));
        Ok((out, trace))
    }

    fn content_digest(&self) -> [u8; 32] {
        self.policy.content_digest()
    }
}

fn traced_episode<T: Task<S, A>, P: Evaluate<S, A>, const S: usize, const A: usize>(
    policy: &P,
    task: &T,
    start: [f64; S],
    steps: usize,
) -> Result<(Episode<S>, Reads), EvalError> {
    let tracing = Tracing {
        policy,
        reads: Cell::new(Reads::default()),
    };
    let ep = run_episode(&tracing, task, start, steps, DEFAULT_SUPPORT_THRESHOLD)?;
    Ok((ep, tracing.reads.get()))
}

/// [`fly`], and what its evaluations read of the index ([`Reads`]).
pub fn fly_traced<T: Task<S, A>, const S: usize, const A: usize>(
    bytes: &[u8],
    task: &T,
    start: Option<[f64; S]>,
    steps: Option<usize>,
) -> Result<(Episode<S>, Reads), FlightError> {
    let start = start.unwrap_or_else(|| task.fixed_start());
    let steps = steps.unwrap_or_else(|| task.episode_steps());
    let frame = snapshot::frame(bytes).map_err(FlightError::Load)?;
    let flown = if frame.quantized {
        let q = QuantizedPolicy::<S, A>::from_frame(frame).map_err(FlightError::Load)?;
        traced_episode(&q, task, start, steps)
    } else {
        let rt = Policy::<S, A>::from_frame(frame).map_err(FlightError::Load)?;
        traced_episode(&rt, task, start, steps)
    };
    flown.map_err(FlightError::Evaluate)
}
