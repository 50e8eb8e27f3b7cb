//! A fixed-point policy evaluated straight from its snapshot's bytes, for cores without an
//! FPU: validated once by [`QuantizedPolicy::load`], then eq. 15 in integer arithmetic per
//! support point ([`lawer_shared::quant::eval`]; docs/firmware.md, "Fixed point").

use crate::policy::Trace;
use lawer_shared::catch::CatchLaw;
use lawer_shared::policy::{EvalError, PolicyOutput, PolicyParams};
use lawer_shared::quant::eval::{self, Geometry};
use lawer_shared::quant::{self, QuantPayload};
use lawer_shared::snapshot::{self, Identity, SnapshotError};
use lawer_shared::worst_case::{CellTable, WorstCase};
use lawer_shared::TaskId;

/// A loaded fixed-point policy with `S` state dims and `A` action dims, borrowing its
/// snapshot bytes (made by `lawer compact --quantize`). Like [`crate::Policy`] it copies
/// nothing of the support.
#[derive(Clone, Copy, Debug)]
pub struct QuantizedPolicy<'a, const S: usize, const A: usize> {
    raw: &'a [u8],
    payload: QuantPayload<'a>,
    task: TaskId,
    params: PolicyParams<f32, S, A>,
    geometry: Geometry<S>,
    catch: Option<CatchLaw<f32, S, A>>,
    flags: u16,
}

impl<'a, const S: usize, const A: usize> QuantizedPolicy<'a, S, A> {
    /// Validates `bytes` (the frame's checks, then every check of the fixed-point format,
    /// then the dims `S` and `A`); an `f32` snapshot is refused with `NotQuantized`.
    pub fn load(bytes: &'a [u8]) -> Result<Self, SnapshotError> {
        Self::from_frame(snapshot::frame(bytes)?)
    }

    /// The rest of [`QuantizedPolicy::load`] for a frame checked by [`snapshot::frame`].
    pub fn from_frame(frame: snapshot::Frame<'a>) -> Result<Self, SnapshotError> {
        if !frame.quantized {
            return Err(SnapshotError::NotQuantized);
        }
        let raw = frame.payload;
        let flags = frame.content_flags();
        let payload = quant::decode_frame(&frame)?;
        Ok(QuantizedPolicy {
            task: TaskId::from_code(payload.task)
                .ok_or(SnapshotError::UnknownTask(payload.task))?,
            params: payload.params::<f32, S, A>()?,
            geometry: payload.geometry::<S>()?,
            catch: payload.catch_law::<f32, S, A>()?,
            raw,
            flags,
            payload,
        })
    }

    /// The bytes of RAM a `QuantizedPolicy` of these dims occupies (it does not depend on `M`).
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

    /// The catch (`lawer-guard-catch`), if the snapshot has one: the `f32` feedback that
    /// replaces the fixed-point eq. 15 mean inside its box, exactly as [`crate::Policy`]
    /// applies it.
    pub fn catch(&self) -> Option<&CatchLaw<f32, S, A>> {
        self.catch.as_ref()
    }

    /// The decoded payload (scales, codes, the cell table).
    pub fn payload(&self) -> &QuantPayload<'a> {
        &self.payload
    }

    /// The most cells one evaluation visits and the most support points it reads, for any
    /// finite state ([`lawer_shared::worst_case`], as [`crate::Policy::worst_case`]).
    pub fn worst_case(&self, budget: u64) -> WorstCase {
        let table = CellTable {
            count: core::array::from_fn(|k| self.geometry.axes[k].count),
            angle: core::array::from_fn(|k| self.geometry.axes[k].period > 0),
            start: self.payload.cell_start,
        };
        let window: [i32; S] = core::array::from_fn(|k| {
            let ax = &self.geometry.axes[k];
            ax.reach_cells.saturating_mul(2).saturating_add(1)
        });
        WorstCase::compute(&table, &window, budget)
    }

    /// Where the snapshot comes from (trainer and settings).
    pub fn identity(&self) -> Identity<'a> {
        self.payload.identity
    }

    /// The policy's content digest, SHA-256 of the content flags and the payload bytes.
    pub fn content_digest(&self) -> [u8; 32] {
        snapshot::content_digest(self.flags, self.raw)
    }

    /// Evaluates eq. 15 at `state` in fixed point over the support points within the kernel
    /// cut-off: mean action (within bounds), its std and the total kernel weight. Far from
    /// the data the nearest non-empty cells answer (their weighted mean action) and the
    /// kernel weight, about 0, says so. Inside the box of the snapshot's catch, if it has
    /// one, the mean is the catch's feedback ([`lawer_shared::catch`], in `f32`: `S A`
    /// multiply-adds). NaN or infinite state components give an error.
    pub fn evaluate(&self, state: &[f32; S]) -> Result<PolicyOutput<f32, A>, EvalError> {
        self.evaluate_traced(state).map(|(out, _)| out)
    }

    /// [`QuantizedPolicy::evaluate`], and how it went through the index.
    pub fn evaluate_traced(
        &self,
        state: &[f32; S],
    ) -> Result<(PolicyOutput<f32, A>, Trace), EvalError> {
        let (mut out, trace) = eval::evaluate(&self.payload, &self.params, &self.geometry, state)?;
        if let Some(law) = &self.catch {
            law.apply(&self.params, state, &mut out);
        }
        Ok((out, trace))
    }
}
