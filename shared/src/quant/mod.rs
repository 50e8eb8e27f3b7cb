//! Fixed-point policies for cores without an FPU: the snapshot payload behind
//! [`crate::snapshot::FLAG_QUANTIZED`], its validation, and eq. 15 evaluated in integer
//! arithmetic ([`eval`]).
//!
//! A quantized payload holds the same policy as an `f32` [`crate::snapshot::Payload`] with
//! every per-point value an integer code of 16 bits and one scale per dimension:
//!
//! - **states**: code `c` in `0 .. count_k * per_cell_k` of dim `k` stands for
//!   `origin_k + step_k c`. The grid of the index is made of the codes themselves: the cell
//!   of a point along dim `k` is `c / per_cell_k`, so the loader checks it exactly and the
//!   evaluation finds cells by integer division. An angle's codes go once around the circle:
//!   `origin = -pi`, `step * count * per_cell = 2 pi`, and differences wrap modulo that period.
//! - **log weights** `ln u_j = log_weight_offset + code * log_weight_step / 2^24` (`i16`
//!   code; the step is an integer, so the Q24 log weight `code * step` is exact).
//! - **actions** `a = action_offset + action_step * code` (`i16`), **squared residuals**
//!   `r = residual_step * code` (`u16`).
//!
//! The record of a support point is `S + 1 + 2 A` little-endian `u16`s: state codes, log
//! weight, actions, residuals (signed values as two's complement). Half the bytes of an `f32`
//! record.
//!
//! Validation ([`validate`]) checks what the integer arithmetic relies on, so no evaluation can
//! overflow or read out of bounds: dims and lengths, every float finite and every scale
//! positive, the cut-off at most [`MAX_CUTOFF`] (the squared distances then fit Q24 in 31
//! bits), at most [`MAX_POINTS`] support points (the `i64` sums cannot overflow), each dim's
//! codes within 16 bits, the integer scale factors the evaluation derives from the steps
//! ([`eval::Geometry`]) in range, an angle grid that spans the circle, the cell table ordered
//! from 0 to `M`, and every point's codes inside the cell the table puts it in.

pub mod eval;
pub mod exp;
mod geometry;
mod sums;
mod validate;

use crate::catch::CatchLaw;
use crate::real::Real;
use crate::snapshot::{CatchSection, F32s, Identity, SnapshotError, U32s};
use serde::{Deserialize, Serialize};

pub use validate::{decode, decode_frame, parse, MAX_CUTOFF, MAX_LOG_WEIGHT_STEP, MAX_POINTS};

/// A little-endian `u16` array borrowed from the snapshot bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct U16s<'a>(#[serde(borrow)] pub &'a [u8]);

impl<'a> U16s<'a> {
    /// Number of values (a trailing odd byte is not counted).
    pub fn len(&self) -> usize {
        self.0.len() / 2
    }
    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.0.len() < 2
    }
    /// The `i`-th value, if present.
    #[inline(always)]
    pub fn get(&self, i: usize) -> Option<u16> {
        let start = i.checked_mul(2)?;
        match self.0.get(start..start.checked_add(2)?) {
            Some(&[a, b]) => Some(u16::from_le_bytes([a, b])),
            _ => None,
        }
    }
}

/// The decoded contents of a fixed-point snapshot: a borrowing view of the payload.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct QuantPayload<'a> {
    /// The task code ([`crate::TaskId::code`]).
    pub task: u8,
    /// State dimensions `S`.
    pub state_dim: u8,
    /// Action dimensions `A`.
    pub action_dim: u8,
    /// Bit `k` set: state component `k` is an angle.
    pub angle_mask: u16,
    /// The ridge `kappa` of the mean regression.
    pub ridge: f32,
    /// `alpha_0` of eq. 15.
    pub alpha0: f32,
    /// The kernel cut-off `d^2` (at most [`MAX_CUTOFF`]).
    pub cutoff: f32,
    /// The diagonal of the state kernel matrix `D` (`S` values).
    #[serde(borrow)]
    pub bandwidth: F32s<'a>,
    /// Lower action bounds (`A` values).
    #[serde(borrow)]
    pub action_low: F32s<'a>,
    /// Upper action bounds (`A` values).
    #[serde(borrow)]
    pub action_high: F32s<'a>,
    /// `sigma_init` per action component (`A` values).
    #[serde(borrow)]
    pub sigma_init: F32s<'a>,
    /// The state value of code 0 per dim (`S` values; `-pi` for an angle).
    #[serde(borrow)]
    pub state_origin: F32s<'a>,
    /// State units per code per dim (`S` values).
    #[serde(borrow)]
    pub state_step: F32s<'a>,
    /// Cells of the index per dim (`S` values).
    #[serde(borrow)]
    pub cell_count: U32s<'a>,
    /// Codes per cell per dim (`S` values; `count * per_cell <= 65536`).
    #[serde(borrow)]
    pub codes_per_cell: U32s<'a>,
    /// `C + 1` offsets: the points of cell `c` are `cell_start[c] .. cell_start[c + 1]`.
    #[serde(borrow)]
    pub cell_start: U32s<'a>,
    /// `ln u` of log weight code 0.
    pub log_weight_offset: f32,
    /// Q24 log weight per code (an integer, at most [`MAX_LOG_WEIGHT_STEP`]).
    pub log_weight_step: u32,
    /// Action of code 0 per dim (`A` values).
    #[serde(borrow)]
    pub action_offset: F32s<'a>,
    /// Action per code per dim (`A` values).
    #[serde(borrow)]
    pub action_step: F32s<'a>,
    /// Squared residual per code per dim (`A` values).
    #[serde(borrow)]
    pub residual_step: F32s<'a>,
    /// `M` records of `S + 1 + 2 A` `u16` codes, in cell order.
    #[serde(borrow)]
    pub points: U16s<'a>,
    /// Where the snapshot comes from.
    #[serde(borrow)]
    pub identity: Identity<'a>,
    /// The catch, if the snapshot has one: not part of the postcard value but the value
    /// after it ([`crate::snapshot::FLAG_CATCH`]), `f32` as in an `f32` snapshot. The
    /// runtime applies it to the fixed-point eq. 15 output with the same code
    /// ([`crate::catch::CatchLaw::apply`]).
    #[serde(skip)]
    pub catch: Option<CatchSection<'a>>,
}

impl QuantPayload<'_> {
    /// Codes per support point record: `S + 1 + 2 A`.
    pub fn record_len(&self) -> usize {
        self.state_dim as usize + 1 + 2 * self.action_dim as usize
    }

    /// The number of support points `M`.
    pub fn support_len(&self) -> usize {
        self.points.len() / self.record_len().max(1)
    }

    /// The number of cells (the product of the counts, saturating).
    pub fn cells(&self) -> usize {
        self.cell_count
            .iter()
            .try_fold(1usize, |n, c| n.checked_mul(c as usize))
            .unwrap_or(usize::MAX)
    }

    /// The catch as a typed law, if the snapshot has one.
    pub fn catch_law<T: Real, const S: usize, const A: usize>(
        &self,
    ) -> Result<Option<CatchLaw<T, S, A>>, SnapshotError> {
        crate::snapshot::expect_dims::<S, A>(self.state_dim, self.action_dim)?;
        crate::snapshot::catch_law(
            self.catch.as_ref(),
            crate::snapshot::angles(self.angle_mask),
        )
    }

    /// The record positions of cell `cell`'s points (empty for a cell outside the table).
    #[inline]
    pub fn cell_points(&self, cell: usize) -> core::ops::Range<usize> {
        let t = &self.cell_start;
        match (t.get(cell), cell.checked_add(1).and_then(|c| t.get(c))) {
            (Some(a), Some(b)) if a <= b => a as usize..b as usize,
            _ => 0..0,
        }
    }
}

/// Encodes `payload` into `out` as a framed, unsigned fixed-point snapshot (header flag
/// [`crate::snapshot::FLAG_QUANTIZED`], and the catch's flags when it has one); returns the
/// number of bytes written.
pub fn encode(payload: &QuantPayload<'_>, out: &mut [u8]) -> Result<usize, SnapshotError> {
    use crate::snapshot::{catch_flags, encode_framed, FLAG_QUANTIZED};
    match &payload.catch {
        None => encode_framed(payload, out, FLAG_QUANTIZED),
        Some(c) => encode_framed(&(payload, c), out, FLAG_QUANTIZED | catch_flags(c)),
    }
}

/// The exact size [`encode`] needs for `payload`.
pub fn encoded_len(payload: &QuantPayload<'_>) -> usize {
    match &payload.catch {
        None => crate::snapshot::framed_len(payload),
        Some(c) => crate::snapshot::framed_len(&(payload, c)),
    }
}
