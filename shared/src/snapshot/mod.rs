//! The snapshot format: the bytes a trained policy travels in (docs/design.md, snapshot contract).
//!
//! ```text
//! offset  size  field
//! 0       4     magic "LAWR"
//! 4       2     format version, u16 little-endian
//! 6       4     payload length P, u32 little-endian
//! 10      P     postcard-encoded [`Payload`]
//! 10+P    4     CRC-32 (ISO-HDLC) of bytes 0 .. 10+P, u32 little-endian
//! ```
//!
//! [`parse`] checks, in this order: length and magic, version, length prefix against the
//! actual length, CRC over the raw bytes, then decodes the payload (borrowing, no allocation)
//! and validates it structurally (array lengths consistent with the dims, every number
//! finite, bandwidths, ridge, `sigma_init` and `alpha_0` positive, bounds ordered). The
//! runtime adds the checks that depend on the caller: expected dims and capacity.

use core::fmt;
use serde::{Deserialize, Serialize};

mod decode;

/// The four magic bytes at the start of every snapshot.
pub const MAGIC: [u8; 4] = *b"LAWR";
/// The format version this crate reads and writes.
pub const VERSION: u16 = 1;
/// Bytes before the payload: magic, version, payload length.
pub const HEADER_LEN: usize = 10;
/// Bytes after the payload: the CRC.
pub const TRAILER_LEN: usize = 4;
/// The largest state or action dimension a snapshot may declare.
pub const MAX_DIM: usize = 16;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// A little-endian `f32` array borrowed from the snapshot bytes.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub struct F32s<'a>(#[serde(borrow)] pub &'a [u8]);

impl<'a> F32s<'a> {
    /// Number of `f32` values (a trailing partial value is not counted; see [`F32s::is_whole`]).
    pub fn len(&self) -> usize {
        self.0.len() / 4
    }
    /// Whether there are no values.
    pub fn is_empty(&self) -> bool {
        self.0.len() < 4
    }
    /// Whether the byte length is a whole number of `f32`s.
    pub fn is_whole(&self) -> bool {
        self.0.len().is_multiple_of(4)
    }
    /// The `i`-th value, if present.
    pub fn get(&self, i: usize) -> Option<f32> {
        let start = i.checked_mul(4)?;
        let b = self.0.get(start..start.checked_add(4)?)?;
        Some(f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
    /// All values in order.
    pub fn iter(&self) -> impl Iterator<Item = f32> + 'a {
        self.0
            .chunks_exact(4)
            .map(|b| f32::from_le_bytes([b[0], b[1], b[2], b[3]]))
    }
}

/// The decoded contents of a snapshot. Arrays are plain little-endian `f32` arrays, row-major
/// (support point by support point), never nalgebra types.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Payload<'a> {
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
    /// Support states (`M * S` values).
    #[serde(borrow)]
    pub states: F32s<'a>,
    /// Support actions (`M * A` values).
    #[serde(borrow)]
    pub actions: F32s<'a>,
    /// Log advantage weights `ln u_j` (`M` values).
    #[serde(borrow)]
    pub log_weights: F32s<'a>,
    /// Squared residuals `(a_j - mu(s_j))^2` (`M * A` values).
    #[serde(borrow)]
    pub residuals: F32s<'a>,
}

impl Payload<'_> {
    /// The number of support points `M`.
    pub fn support_len(&self) -> usize {
        self.log_weights.len()
    }
}

/// Everything that can be wrong with snapshot bytes, or with encoding one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum SnapshotError {
    /// Fewer bytes than the header or the length prefix promise.
    Truncated {
        /// Bytes needed.
        expected: usize,
        /// Bytes present.
        actual: usize,
    },
    /// The first four bytes are not `LAWR`.
    BadMagic,
    /// A format version this build does not read.
    UnknownVersion(u16),
    /// More bytes than the length prefix promises, or payload bytes left after decoding.
    TrailingBytes {
        /// Number of extra bytes.
        extra: usize,
    },
    /// The CRC does not match the bytes.
    BadCrc {
        /// The CRC stored in the snapshot.
        stored: u32,
        /// The CRC of the bytes.
        computed: u32,
    },
    /// The payload is not a valid postcard encoding of [`Payload`].
    Decode,
    /// The task code is not a known task.
    UnknownTask(u8),
    /// A declared dimension is zero or larger than [`MAX_DIM`].
    BadDimension {
        /// Which dimension.
        field: &'static str,
        /// Its value.
        value: usize,
    },
    /// An array's length disagrees with the declared dims.
    BadArrayLength {
        /// Which array.
        field: &'static str,
        /// Values expected.
        expected: usize,
        /// Values present.
        found: usize,
    },
    /// A NaN or infinite number.
    NonFinite {
        /// Which array or field.
        field: &'static str,
    },
    /// A bandwidth, ridge, `sigma_init` or `alpha_0` that is zero or negative.
    NonPositive {
        /// Which field.
        field: &'static str,
    },
    /// An action's lower bound is above its upper bound.
    InvalidBounds,
    /// The snapshot's dims are not the ones the caller expects.
    DimensionMismatch {
        /// `(state, action)` dims the caller expects.
        expected: (usize, usize),
        /// `(state, action)` dims in the snapshot.
        found: (usize, usize),
    },
    /// The snapshot has more support points than the caller's storage holds.
    CapacityExceeded {
        /// Support points in the snapshot.
        needed: usize,
        /// Capacity of the storage.
        capacity: usize,
    },
    /// The output buffer is too small to encode into.
    BufferTooSmall,
}

impl fmt::Display for SnapshotError {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        use SnapshotError::*;
        match self {
            Truncated { expected, actual } => {
                write!(f, "truncated snapshot: {actual} bytes, expected {expected}")
            }
            BadMagic => f.write_str("not a lawer snapshot (bad magic, expected \"LAWR\")"),
            UnknownVersion(v) => write!(f, "unknown snapshot format version {v} (this build reads {VERSION})"),
            TrailingBytes { extra } => write!(f, "{extra} unexpected trailing bytes in snapshot"),
            BadCrc { stored, computed } => write!(
                f,
                "snapshot checksum mismatch (stored {stored:#010x}, computed {computed:#010x}): the file is corrupt"
            ),
            Decode => f.write_str("snapshot payload could not be decoded"),
            UnknownTask(c) => write!(f, "snapshot names unknown task code {c}"),
            BadDimension { field, value } => write!(f, "snapshot {field} {value} is out of range 1..={MAX_DIM}"),
            BadArrayLength { field, expected, found } => {
                write!(f, "snapshot array {field} has {found} values, expected {expected}")
            }
            NonFinite { field } => write!(f, "snapshot field {field} holds a NaN or infinite number"),
            NonPositive { field } => write!(f, "snapshot field {field} must be positive"),
            InvalidBounds => f.write_str("snapshot action bounds are not ordered (low > high)"),
            DimensionMismatch { expected, found } => write!(
                f,
                "snapshot dims (state {}, action {}) differ from the expected (state {}, action {})",
                found.0, found.1, expected.0, expected.1
            ),
            CapacityExceeded { needed, capacity } => write!(
                f,
                "snapshot has {needed} support points, more than the capacity {capacity}"
            ),
            BufferTooSmall => f.write_str("output buffer too small for the snapshot"),
        }
    }
}

impl core::error::Error for SnapshotError {}

/// Encodes `payload` into `out` as a framed snapshot; returns the number of bytes written.
pub fn encode(payload: &Payload<'_>, out: &mut [u8]) -> Result<usize, SnapshotError> {
    if out.len() < HEADER_LEN + TRAILER_LEN {
        return Err(SnapshotError::BufferTooSmall);
    }
    let body_end = out.len() - TRAILER_LEN;
    let used = postcard::to_slice(payload, &mut out[HEADER_LEN..body_end])
        .map_err(|_| SnapshotError::BufferTooSmall)?
        .len();
    let len = u32::try_from(used).map_err(|_| SnapshotError::BufferTooSmall)?;
    out[..4].copy_from_slice(&MAGIC);
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..10].copy_from_slice(&len.to_le_bytes());
    let end = HEADER_LEN + used;
    let crc = CRC.checksum(&out[..end]);
    out[end..end + TRAILER_LEN].copy_from_slice(&crc.to_le_bytes());
    Ok(end + TRAILER_LEN)
}

/// The exact size [`encode`] needs for `payload`.
pub fn encoded_len(payload: &Payload<'_>) -> usize {
    let body = postcard::serialize_with_flavor(payload, postcard::ser_flavors::Size::default())
        .unwrap_or(usize::MAX / 2);
    HEADER_LEN + body + TRAILER_LEN
}

/// Parses and structurally validates snapshot bytes (see the module docs for the order).
pub fn parse(bytes: &[u8]) -> Result<Payload<'_>, SnapshotError> {
    if bytes.len() < MAGIC.len() {
        return Err(SnapshotError::Truncated {
            expected: HEADER_LEN + TRAILER_LEN,
            actual: bytes.len(),
        });
    }
    if bytes[..4] != MAGIC {
        return Err(SnapshotError::BadMagic);
    }
    if bytes.len() < HEADER_LEN + TRAILER_LEN {
        return Err(SnapshotError::Truncated {
            expected: HEADER_LEN + TRAILER_LEN,
            actual: bytes.len(),
        });
    }
    let version = u16::from_le_bytes([bytes[4], bytes[5]]);
    if version != VERSION {
        return Err(SnapshotError::UnknownVersion(version));
    }
    let len = u32::from_le_bytes([bytes[6], bytes[7], bytes[8], bytes[9]]) as usize;
    let expected = HEADER_LEN.saturating_add(len).saturating_add(TRAILER_LEN);
    if bytes.len() < expected {
        return Err(SnapshotError::Truncated {
            expected,
            actual: bytes.len(),
        });
    }
    if bytes.len() > expected {
        return Err(SnapshotError::TrailingBytes {
            extra: bytes.len() - expected,
        });
    }
    let body_end = HEADER_LEN + len;
    let t = &bytes[body_end..];
    let stored = u32::from_le_bytes([t[0], t[1], t[2], t[3]]);
    let computed = CRC.checksum(&bytes[..body_end]);
    if stored != computed {
        return Err(SnapshotError::BadCrc { stored, computed });
    }
    let (payload, rest) = postcard::take_from_bytes::<Payload<'_>>(&bytes[HEADER_LEN..body_end])
        .map_err(|_| SnapshotError::Decode)?;
    if !rest.is_empty() {
        return Err(SnapshotError::TrailingBytes { extra: rest.len() });
    }
    validate(&payload)?;
    Ok(payload)
}

fn check_len(field: &'static str, a: &F32s<'_>, expected: usize) -> Result<(), SnapshotError> {
    if !a.is_whole() || a.len() != expected {
        return Err(SnapshotError::BadArrayLength {
            field,
            expected,
            found: a.0.len() / 4,
        });
    }
    if a.iter().any(|x| !x.is_finite()) {
        return Err(SnapshotError::NonFinite { field });
    }
    Ok(())
}

fn validate(p: &Payload<'_>) -> Result<(), SnapshotError> {
    let task = crate::TaskId::from_code(p.task).ok_or(SnapshotError::UnknownTask(p.task))?;
    let (s, a) = (p.state_dim as usize, p.action_dim as usize);
    for (field, value) in [("state_dim", s), ("action_dim", a)] {
        if value == 0 || value > MAX_DIM {
            return Err(SnapshotError::BadDimension { field, value });
        }
    }
    // A built-in task has fixed dims; only a custom task's dims come from the snapshot.
    if let Some((ts, ta)) = task.dims() {
        for (field, value, wanted) in [("state_dim", s, ts), ("action_dim", a, ta)] {
            if value != wanted {
                return Err(SnapshotError::BadDimension { field, value });
            }
        }
    }
    if p.angle_mask >> s != 0 {
        return Err(SnapshotError::BadDimension {
            field: "angle_mask",
            value: p.angle_mask as usize,
        });
    }
    if !p.log_weights.is_whole() {
        return Err(SnapshotError::BadArrayLength {
            field: "log_weights",
            expected: p.log_weights.len(),
            found: p.log_weights.0.len() / 4,
        });
    }
    let m = p.support_len();
    check_len("bandwidth", &p.bandwidth, s)?;
    check_len("action_low", &p.action_low, a)?;
    check_len("action_high", &p.action_high, a)?;
    check_len("sigma_init", &p.sigma_init, a)?;
    check_len("states", &p.states, m.saturating_mul(s))?;
    check_len("actions", &p.actions, m.saturating_mul(a))?;
    check_len("log_weights", &p.log_weights, m)?;
    check_len("residuals", &p.residuals, m.saturating_mul(a))?;
    for (field, x) in [("ridge", p.ridge), ("alpha0", p.alpha0)] {
        if !x.is_finite() {
            return Err(SnapshotError::NonFinite { field });
        }
        if x <= 0.0 {
            return Err(SnapshotError::NonPositive { field });
        }
    }
    if p.bandwidth.iter().any(|x| x <= 0.0) {
        return Err(SnapshotError::NonPositive { field: "bandwidth" });
    }
    if p.sigma_init.iter().any(|x| x <= 0.0) {
        return Err(SnapshotError::NonPositive {
            field: "sigma_init",
        });
    }
    if p.residuals.iter().any(|x| x < 0.0) {
        return Err(SnapshotError::NonPositive { field: "residuals" });
    }
    if p.action_low
        .iter()
        .zip(p.action_high.iter())
        .any(|(lo, hi)| lo > hi)
    {
        return Err(SnapshotError::InvalidBounds);
    }
    Ok(())
}
