//! Structural validation of a fixed-point payload (the list is in the [module docs](super)):
//! after [`decode`] the integer evaluation cannot overflow or read out of bounds.

use super::eval::{Axis, Geometry};
use super::QuantPayload;
use crate::grid::MAX_CELLS;
use crate::kernel::Kernel;
use crate::policy::PolicyParams;
use crate::real::Real;
use crate::snapshot::{self, CatchSection, F32s, Frame, SnapshotError, U32s, MAX_IDENTITY_LEN};

/// The largest kernel cut-off `d^2` a fixed-point snapshot may have: `d^2` in Q24 and the
/// log weights minus it then fit 31 bits.
pub const MAX_CUTOFF: f32 = 32.0;
/// The most support points of a fixed-point snapshot: every weight is below 2 in Q16 and
/// every product below 2^30, so no `i64` sum of this many can overflow.
pub const MAX_POINTS: usize = 65_535;
/// The largest Q24 log weight per code: `|code * step| <= 2^30`.
pub const MAX_LOG_WEIGHT_STEP: u32 = 1 << 15;

/// Parses a framed fixed-point snapshot (the frame's checks, then [`decode_frame`]);
/// `NotQuantized` for an `f32` one.
pub fn parse(bytes: &[u8]) -> Result<QuantPayload<'_>, SnapshotError> {
    decode_frame(&snapshot::frame(bytes)?)
}

/// Decodes and validates the body of a checked fixed-point [`Frame`]: its payload, and the
/// catch that follows it where the frame's flag says so ([`decode`] alone rejects a body
/// with a catch as trailing bytes, so a catch is never silently dropped). `NotQuantized` for
/// an `f32` frame.
pub fn decode_frame<'a>(f: &Frame<'a>) -> Result<QuantPayload<'a>, SnapshotError> {
    if !f.quantized {
        return Err(SnapshotError::NotQuantized);
    }
    if !f.catch {
        return decode(f.payload);
    }
    let (mut p, rest) = postcard::take_from_bytes::<QuantPayload<'_>>(f.payload)
        .map_err(|_| SnapshotError::Decode)?;
    let (catch, rest) =
        postcard::take_from_bytes::<CatchSection<'_>>(rest).map_err(|_| SnapshotError::Decode)?;
    if !rest.is_empty() {
        return Err(SnapshotError::TrailingBytes { extra: rest.len() });
    }
    validate(&p)?;
    snapshot::validate_catch(&catch, p.state_dim as usize, p.action_dim as usize)?;
    p.catch = Some(CatchSection {
        unsaturated: f.unsaturated,
        ..catch
    });
    Ok(p)
}

/// Decodes and validates the payload bytes of a fixed-point snapshot without a catch.
pub fn decode(payload: &[u8]) -> Result<QuantPayload<'_>, SnapshotError> {
    let (p, rest) = postcard::take_from_bytes::<QuantPayload<'_>>(payload)
        .map_err(|_| SnapshotError::Decode)?;
    if !rest.is_empty() {
        return Err(SnapshotError::TrailingBytes { extra: rest.len() });
    }
    validate(&p)?;
    Ok(p)
}

fn floats(
    field: &'static str,
    a: &F32s<'_>,
    n: usize,
    positive: bool,
) -> Result<(), SnapshotError> {
    if !a.is_whole() || a.len() != n {
        return Err(SnapshotError::BadArrayLength {
            field,
            expected: n,
            found: a.0.len() / 4,
        });
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(SnapshotError::NonFinite { field });
    }
    if positive && a.iter().any(|x| x <= 0.0) {
        return Err(SnapshotError::NonPositive { field });
    }
    Ok(())
}

fn words(field: &'static str, a: &U32s<'_>, n: usize) -> Result<(), SnapshotError> {
    if !a.is_whole() || a.len() != n {
        return Err(SnapshotError::BadArrayLength {
            field,
            expected: n,
            found: a.0.len() / 4,
        });
    }
    Ok(())
}

fn validate(p: &QuantPayload<'_>) -> Result<(), SnapshotError> {
    let (s, a) = snapshot::check_shape(p.task, p.state_dim, p.action_dim, p.angle_mask)?;
    for (field, x) in [
        ("ridge", p.ridge),
        ("alpha0", p.alpha0),
        ("cutoff", p.cutoff),
    ] {
        if !x.is_finite() {
            return Err(SnapshotError::NonFinite { field });
        }
        if x <= 0.0 {
            return Err(SnapshotError::NonPositive { field });
        }
    }
    floats("bandwidth", &p.bandwidth, s, true)?;
    floats("action_low", &p.action_low, a, false)?;
    floats("action_high", &p.action_high, a, false)?;
    floats("sigma_init", &p.sigma_init, a, true)?;
    floats("state_origin", &p.state_origin, s, false)?;
    floats("state_step", &p.state_step, s, true)?;
    floats("action_offset", &p.action_offset, a, false)?;
    floats("action_step", &p.action_step, a, true)?;
    floats("residual_step", &p.residual_step, a, true)?;
    words("cell_count", &p.cell_count, s)?;
    words("codes_per_cell", &p.codes_per_cell, s)?;
    if !p.log_weight_offset.is_finite() {
        return Err(SnapshotError::NonFinite {
            field: "log_weight_offset",
        });
    }
    if p.log_weight_step == 0 || p.log_weight_step > MAX_LOG_WEIGHT_STEP {
        return Err(SnapshotError::BadScale {
            field: "log_weight_step",
        });
    }
    if p.action_low
        .iter()
        .zip(p.action_high.iter())
        .any(|(lo, hi)| lo > hi)
    {
        return Err(SnapshotError::InvalidBounds);
    }
    if p.identity.trainer.len() > MAX_IDENTITY_LEN || p.identity.settings.len() > MAX_IDENTITY_LEN {
        return Err(SnapshotError::IdentityTooLong);
    }
    let record = p.record_len();
    if !p.points.0.len().is_multiple_of(2 * record) {
        let found = p.points.len();
        return Err(SnapshotError::BadArrayLength {
            field: "points",
            expected: found - found % record,
            found,
        });
    }
    if p.support_len() > MAX_POINTS {
        return Err(SnapshotError::TooLarge {
            len: p.points.0.len(),
        });
    }
    // The integer geometry: every dim's factors in range, angles spanning the circle.
    if !(p.cutoff > 0.0 && p.cutoff <= MAX_CUTOFF) {
        return Err(SnapshotError::BadScale { field: "cutoff" });
    }
    for k in 0..s {
        Axis::derive(p, k, libm::sqrtf(p.bandwidth.get(k).unwrap_or(0.0)))?;
    }
    if p.cells() > MAX_CELLS {
        return Err(SnapshotError::BadGrid { field: "count" });
    }
    validate_cells(p)
}

/// The cell table runs from 0 to `M` without decreasing, and every point's codes lie in the
/// cell the table puts it in (an angle's below its period).
fn validate_cells(p: &QuantPayload<'_>) -> Result<(), SnapshotError> {
    let (s, record, m) = (p.state_dim as usize, p.record_len(), p.support_len());
    let cells = p.cells();
    let table = &p.cell_start;
    if !table.is_whole() || table.len() != cells + 1 {
        return Err(SnapshotError::BadArrayLength {
            field: "cell_start",
            expected: cells + 1,
            found: table.0.len() / 4,
        });
    }
    if table.get(0) != Some(0) || table.get(cells).map(|x| x as usize) != Some(m) {
        return Err(SnapshotError::CellTableBounds);
    }
    let pairs = || table.iter().zip(table.iter().skip(1)).enumerate();
    if let Some((cell, _)) = pairs().find(|(_, (start, end))| end < start) {
        return Err(SnapshotError::CellTableUnordered { cell });
    }
    for (cell, (start, end)) in pairs() {
        // The cell's indices, last dim fastest.
        // The cell's index along each dim, last dim fastest (counts and codes per cell were
        // checked by Axis::derive: both positive, their product at most 65,536).
        for j in start as usize..end as usize {
            let mut rest = cell;
            for k in (0..s).rev() {
                let n = p.cell_count.get(k).unwrap_or(1).max(1);
                let per_cell = p.codes_per_cell.get(k).unwrap_or(1).max(1);
                let index = (rest % n as usize) as u32;
                rest /= n as usize;
                let code = u32::from(p.points.get(j * record + k).unwrap_or(u16::MAX));
                if code >= n * per_cell {
                    return Err(SnapshotError::CodeOutOfRange { point: j });
                }
                if code / per_cell != index {
                    return Err(SnapshotError::PointInWrongCell { point: j });
                }
            }
        }
    }
    Ok(())
}

impl<'a> QuantPayload<'a> {
    /// The dims `(S, A)` this payload must have, checked.
    pub fn check_dims<const S: usize, const A: usize>(&self) -> Result<(), SnapshotError> {
        snapshot::expect_dims::<S, A>(self.state_dim, self.action_dim)
    }

    /// Which state components are angles.
    pub fn angles<const S: usize>(&self) -> [bool; S] {
        snapshot::angles(self.angle_mask)
    }

    /// The policy's parameters in `T`.
    pub fn params<T: Real, const S: usize, const A: usize>(
        &self,
    ) -> Result<PolicyParams<T, S, A>, SnapshotError> {
        self.check_dims::<S, A>()?;
        Ok(PolicyParams {
            kernel: Kernel::from_bandwidth(
                &snapshot::array::<T, S>(&self.bandwidth)?,
                self.angles(),
            ),
            ridge: T::from_snapshot_f32(self.ridge),
            action_low: snapshot::array(&self.action_low)?,
            action_high: snapshot::array(&self.action_high)?,
            sigma_init: snapshot::array(&self.sigma_init)?,
            alpha0: T::from_snapshot_f32(self.alpha0),
        })
    }

    /// The integer geometry for `S` dims (checked by the loader; `Err` only for dims other
    /// than the payload's).
    pub fn geometry<const S: usize>(&self) -> Result<Geometry<S>, SnapshotError> {
        if self.state_dim as usize != S {
            return Err(SnapshotError::Decode);
        }
        let mut scale = [0.0f32; S];
        for (k, x) in scale.iter_mut().enumerate() {
            *x = libm::sqrtf(self.bandwidth.get(k).ok_or(SnapshotError::Decode)?);
        }
        Geometry::derive(self, &scale)
    }
}
