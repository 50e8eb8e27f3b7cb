//! The snapshot format: the bytes a trained policy travels in (docs/design.md, "Snapshot
//! format"). Version 2:
//!
//! ```text
//! offset  size  field
//! 0       4     magic "LAWR"
//! 4       2     format version, u16 little-endian (2)
//! 6       2     flags, u16 little-endian: 0 (bit 0 is reserved for a signature trailer)
//! 8       4     payload length P, u32 little-endian (at most MAX_SNAPSHOT_LEN in all)
//! 12      P     postcard-encoded [`Payload`]
//! 12+P    4     CRC-32 (ISO-HDLC) of bytes 0 .. 12+P, u32 little-endian
//! ```
//!
//! The payload holds the policy's parameters, the kernel cut-off, the spatial index (a grid
//! over the state space, cells a fraction of the cut-off radius wide, and a table of where each
//! cell's points start; [`crate::grid`]) and the support points as records sorted by cell,
//! then the snapshot's identity (trainer, settings). Version 1 (a 10-byte header without
//! flags, separate arrays, no index) is not read here: `lawer upgrade` converts it.
//!
//! [`parse`] checks, in this order: length and magic, version, flags, length prefix against
//! the actual length, CRC over the raw bytes, then decodes the payload (borrowing, no
//! allocation) and validates it ([`validate`]): dims, array lengths, every number finite,
//! bandwidths, ridge, cut-off, `sigma_init` and `alpha_0` positive, bounds ordered, and the
//! index: a grid of at most [`crate::grid::MAX_CELLS`] cells whose angle dims span the circle,
//! a cell table that starts at 0, never decreases and ends at `M`, and every point inside the
//! cell the table puts it in. After that no read of the payload can fail or be wrong. The
//! runtime adds the checks that depend on the caller: the expected dims.

use core::fmt;
mod decode;
mod payload;
mod validate;

pub use payload::{F32s, Identity, Index, Payload, U32s};
pub use validate::MAX_IDENTITY_LEN;

/// The four magic bytes at the start of every snapshot.
pub const MAGIC: [u8; 4] = *b"LAWR";
/// The format version this crate reads and writes.
pub const VERSION: u16 = 2;
/// Bytes before the payload: magic, version, flags, payload length.
pub const HEADER_LEN: usize = 12;
/// The largest snapshot this crate reads or writes, in bytes (16 MiB): a reader can stop
/// after this many bytes of a stream.
pub const MAX_SNAPSHOT_LEN: usize = 1 << 24;
/// The default kernel cut-off `d^2` the trainer writes: a point beyond it has kernel weight
/// below `e^-25 = 1.4e-11` (docs/design.md, "Spatial index", for the measured effect).
pub const DEFAULT_CUTOFF: f32 = 25.0;
/// Bytes after the payload: the CRC.
pub const TRAILER_LEN: usize = 4;
/// The largest state or action dimension a snapshot may declare.
pub const MAX_DIM: usize = 16;

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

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
    /// Header flags this build does not understand (bit 0 is reserved for signatures).
    UnsupportedFlags(u16),
    /// More bytes than [`MAX_SNAPSHOT_LEN`].
    TooLarge {
        /// Bytes present or promised.
        len: usize,
    },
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
    /// The grid of the index is malformed (no cells, too many, non-positive widths, or an
    /// angle dim that does not span the circle).
    BadGrid {
        /// Which part.
        field: &'static str,
    },
    /// The cell table does not start at 0 or does not end at the number of points.
    CellTableBounds,
    /// The cell table decreases at this cell.
    CellTableUnordered {
        /// The cell whose start lies after its end.
        cell: usize,
    },
    /// A support point lies outside the cell the table puts it in.
    PointInWrongCell {
        /// The point's position in the records.
        point: usize,
    },
    /// An identity string longer than [`MAX_IDENTITY_LEN`].
    IdentityTooLong,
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
            UnknownVersion(v) if *v < VERSION => write!(
                f,
                "snapshot format version {v} is older than this build's {VERSION}: convert it with `lawer upgrade FILE`"
            ),
            UnknownVersion(v) => write!(f, "unknown snapshot format version {v} (this build reads {VERSION})"),
            UnsupportedFlags(x) => write!(f, "snapshot header flags {x:#06x} are not supported by this build"),
            TooLarge { len } => write!(f, "snapshot of {len} bytes exceeds the format's maximum of {MAX_SNAPSHOT_LEN}"),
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
            BadGrid { field } => write!(f, "snapshot index: grid {field} is malformed"),
            CellTableBounds => f.write_str("snapshot index: the cell table does not run from 0 to the number of points"),
            CellTableUnordered { cell } => write!(f, "snapshot index: the cell table decreases at cell {cell}"),
            PointInWrongCell { point } => write!(f, "snapshot index: support point {point} lies outside its cell"),
            IdentityTooLong => write!(f, "snapshot identity is longer than {MAX_IDENTITY_LEN} bytes"),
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
    let end = HEADER_LEN + used;
    if end + TRAILER_LEN > MAX_SNAPSHOT_LEN {
        return Err(SnapshotError::TooLarge {
            len: end + TRAILER_LEN,
        });
    }
    out[..4].copy_from_slice(&MAGIC);
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..8].copy_from_slice(&0u16.to_le_bytes());
    out[8..12].copy_from_slice(&len.to_le_bytes());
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
    if bytes.len() > MAX_SNAPSHOT_LEN {
        return Err(SnapshotError::TooLarge { len: bytes.len() });
    }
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
    let flags = u16::from_le_bytes([bytes[6], bytes[7]]);
    if flags != 0 {
        return Err(SnapshotError::UnsupportedFlags(flags));
    }
    let len = u32::from_le_bytes([bytes[8], bytes[9], bytes[10], bytes[11]]) as usize;
    let expected = HEADER_LEN.saturating_add(len).saturating_add(TRAILER_LEN);
    if expected > MAX_SNAPSHOT_LEN {
        return Err(SnapshotError::TooLarge { len: expected });
    }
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
    validate::validate(&payload)?;
    Ok(payload)
}
