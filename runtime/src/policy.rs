//! A policy evaluated straight from its snapshot's bytes (in flash, a `static`, any `&[u8]`):
//! validated once by [`Policy::load`], then read in place, visiting only the cells of the
//! spatial index that the kernel cut-off can see.

use lawer_shared::catch::CatchLaw;
use lawer_shared::exp::{FastExp, LibmExp};
use lawer_shared::grid::Grid;
pub use lawer_shared::policy::Trace;
use lawer_shared::policy::{
    check_state, Cutoff, EvalError, PolicyOutput, PolicyParams, SupportPoint, WeightedSums,
    RELATIVE_LOG_CUTOFF,
};
use lawer_shared::snapshot::{self, Identity, Payload, SnapshotError};
use lawer_shared::worst_case::WorstCase;
use lawer_shared::TaskId;

/// A loaded policy with `S` state dims and `A` action dims, borrowing its snapshot bytes.
///
/// It copies nothing of the support: its size is [`Policy::ram_bytes`] (a few hundred bytes,
/// whatever `M`), and an evaluation needs a few hundred bytes of stack more.
#[derive(Clone, Copy, Debug)]
pub struct Policy<'a, const S: usize, const A: usize> {
    raw: &'a [u8],
    payload: Payload<'a>,
    task: TaskId,
    params: PolicyParams<f32, S, A>,
    grid: Grid<S>,
    cutoff: Cutoff<f32>,
    catch: Option<CatchLaw<f32, S, A>>,
    flags: u16,
}

impl<'a, const S: usize, const A: usize> Policy<'a, S, A> {
    /// Validates `bytes` (every check of [`snapshot::parse`], then the dims `S` and `A`) and
    /// returns the policy that evaluates from them.
    pub fn load(bytes: &'a [u8]) -> Result<Self, SnapshotError> {
        Self::from_frame(snapshot::frame(bytes)?)
    }

    /// Decodes and validates a frame checked by [`snapshot::frame`] (the rest of
    /// [`Policy::load`]), for a caller that already framed the bytes (to verify them, or to
    /// read their dims).
    pub fn from_frame(frame: snapshot::Frame<'a>) -> Result<Self, SnapshotError> {
        if frame.quantized {
            return Err(SnapshotError::Quantized);
        }
        let raw = frame.payload;
        let flags = frame.content_flags();
        let payload = snapshot::decode_frame(&frame)?;
        let params = payload.params::<f32, S, A>()?;
        let catch = payload.catch_law::<f32, S, A>()?;
        Ok(Policy {
            task: TaskId::from_code(payload.task)
                .ok_or(SnapshotError::UnknownTask(payload.task))?,
            grid: payload.grid::<S>()?,
            cutoff: Cutoff {
                distance2: payload.cutoff,
                relative_log: RELATIVE_LOG_CUTOFF,
            },
            params,
            raw,
            flags,
            payload,
            catch,
        })
    }

    /// The bytes of RAM a `Policy` of these dims occupies (it does not depend on `M`).
    pub const fn ram_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    /// The task the snapshot was trained on.
    pub fn task(&self) -> TaskId {
        self.task
    }

    /// The number of support points `M`.
    pub fn support_len(&self) -> usize {
        self.payload.support_len()
    }

    /// The policy's parameters (kernel, ridge, bounds, `sigma_init`, `alpha_0`).
    pub fn params(&self) -> &PolicyParams<f32, S, A> {
        &self.params
    }

    /// The catch (`lawer-guard-catch`): the feedback that replaces eq. 15's mean inside a
    /// box around a set point, if the snapshot has one.
    pub fn catch(&self) -> Option<&CatchLaw<f32, S, A>> {
        self.catch.as_ref()
    }

    /// The grid of the spatial index.
    pub fn grid(&self) -> &Grid<S> {
        &self.grid
    }

    /// The kernel cut-off `d^2` beyond which a support point does not count.
    pub fn cutoff(&self) -> f32 {
        self.cutoff.distance2
    }

    /// The most cells one evaluation visits and the most support points it reads, for any
    /// finite state, far from the data included ([`lawer_shared::worst_case`]): computed from
    /// the cell table on each call, in at most `budget` row sums
    /// ([`lawer_shared::worst_case::DEFAULT_BUDGET`] is a good default; past it the figures
    /// are the trivial bound and `exact` is false). It reads no support point.
    pub fn worst_case(&self, budget: u64) -> WorstCase {
        WorstCase::of_grid(
            &self.grid,
            self.payload.index.cell_start,
            &self.params.kernel.scale,
            self.cutoff.distance2,
            budget,
        )
    }

    /// Where the snapshot comes from (trainer and settings).
    pub fn identity(&self) -> Identity<'a> {
        self.payload.identity
    }

    /// The policy's content digest, SHA-256 of the content flags and the payload bytes
    /// ([`snapshot::content_digest`]; computed on each call, about one pass over the snapshot).
    pub fn content_digest(&self) -> [u8; 32] {
        snapshot::content_digest(self.flags, self.raw)
    }

    /// Support point `j` (in the snapshot's cell order), `None` past the end.
    pub fn support_point(&self, j: usize) -> Option<SupportPoint<f32, S, A>> {
        self.payload.support_point(j).ok()
    }

    /// The number of support points in cell `cell` (0 outside the grid).
    pub fn cell_len(&self, cell: usize) -> usize {
        self.payload.cell_points(cell).len()
    }

    /// Evaluates eq. 15 at `state` over the support points within the kernel cut-off, found
    /// through the index: mean action (within bounds), its std and the total kernel weight.
    ///
    /// Where no support point is within the cut-off, the mean and std come from the points of
    /// the nearest non-empty cells, and the kernel weight (below `e^-cutoff`) says so; so far
    /// out that every weight underflows (for the pendulum fixture, state components beyond
    /// about `1e6`),
    /// from the prior: the centre of the bounds and `sigma_init`. Inside
    /// the box of the snapshot's catch, if it has one, the mean is the catch's feedback
    /// ([`lawer_shared::catch`]). NaN or infinite state components give an error.
    pub fn evaluate(&self, state: &[f32; S]) -> Result<PolicyOutput<f32, A>, EvalError> {
        self.evaluate_traced(state).map(|(out, _)| out)
    }

    /// [`Policy::evaluate`], and how it went through the index.
    pub fn evaluate_traced(
        &self,
        state: &[f32; S],
    ) -> Result<(PolicyOutput<f32, A>, Trace), EvalError> {
        check_state(state)?;
        let kernel = &self.params.kernel;
        let state = &kernel.wrap_query(state);
        let mut sums = WeightedSums::new();
        let mut trace = Trace::default();
        self.grid
            .for_each_cell_near(&kernel.scale, state, self.cutoff.distance2, |cell| {
                trace.cells += 1;
                for p in self.payload.support_points(self.payload.cell_points(cell)) {
                    trace.points += 1;
                    let z = kernel.scaled_difference_near(&p.state, state);
                    trace.within += usize::from(sums.add_scaled::<FastExp>(&z, &p, &self.cutoff));
                }
            });
        trace.nearest = sums.is_empty();
        if trace.nearest && self.support_len() > 0 {
            sums = WeightedSums::new();
            let all = Cutoff::none();
            let mut ring = 0;
            let mut found = false;
            while !found
                && self.grid.for_each_cell_on_ring(state, ring, |cell| {
                    trace.cells += 1;
                    for p in self.payload.support_points(self.payload.cell_points(cell)) {
                        trace.points += 1;
                        found = true;
                        let z = kernel.scaled_difference_near(&p.state, state);
                        sums.add_scaled::<FastExp>(&z, &p, &all);
                    }
                })
            {
                ring += 1;
            }
        }
        Ok((self.finish(&sums, state), trace))
    }

    /// Eq. 15 from the sums, then the catch where it applies.
    fn finish(&self, sums: &WeightedSums<f32, S, A>, state: &[f32; S]) -> PolicyOutput<f32, A> {
        let mut out = self.params.finish(sums);
        if let Some(law) = &self.catch {
            law.apply(&self.params, state, &mut out);
        }
        out
    }

    /// Eq. 15 over every support point with `libm`'s exponential and no cut-off: what the
    /// format-1 runtime computed, kept as the reference the indexed [`Policy::evaluate`] is
    /// measured against (benchmarks, firmware, tests). Linear in `M`.
    pub fn evaluate_exhaustive(&self, state: &[f32; S]) -> Result<PolicyOutput<f32, A>, EvalError> {
        check_state(state)?;
        let mut sums = WeightedSums::new();
        let all = Cutoff::none();
        for p in self.payload.support_points(0..self.support_len()) {
            sums.add::<LibmExp>(&self.params.kernel, &p, state, &all);
        }
        Ok(self.finish(&sums, state))
    }
}
