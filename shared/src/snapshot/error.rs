//! [`SnapshotError`]: every way snapshot bytes can be wrong, each its own variant.

use super::{MAX_DIM, MAX_IDENTITY_LEN, MAX_SNAPSHOT_LEN, VERSION};
use core::fmt;

/// Everything that can be wrong with snapshot bytes, or with encoding one.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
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
    /// Header flags this build does not understand or that do not go together (bits 0,
    /// [`super::FLAG_SIGNED`], 1, [`super::FLAG_QUANTIZED`], 2, [`super::FLAG_CATCH`], and
    /// 3, [`super::FLAG_CATCH_UNSATURATED`], are defined; 1 and 2 exclude each other, and 3
    /// needs 2).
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
    /// A verifying loader was given a snapshot without a signature trailer.
    Unsigned,
    /// The snapshot is signed, but by another key than the one the verifier trusts.
    SignedByOtherKey,
    /// The signature does not verify: the signed bytes were changed after signing (or the
    /// trailer was forged).
    BadSignature,
    /// The output buffer is too small to encode into.
    BufferTooSmall,
    /// A fixed-point snapshot ([`super::FLAG_QUANTIZED`]) given to an `f32` loader.
    Quantized,
    /// An `f32` snapshot given to the fixed-point loader.
    NotQuantized,
    /// A fixed-point snapshot's scale is out of the range its integer arithmetic allows, or
    /// disagrees with the rest of the snapshot.
    BadScale {
        /// Which scale.
        field: &'static str,
    },
    /// A support point's angle component lies outside `[-pi, pi]`.
    AngleOutOfRange {
        /// The point's position in the records.
        point: usize,
        /// The state dim.
        dim: usize,
    },
    /// A fixed-point support point's code lies outside the grid.
    CodeOutOfRange {
        /// The point's position in the records.
        point: usize,
    },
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
            Unsigned => f.write_str("snapshot is not signed, and this loader accepts signed snapshots only"),
            SignedByOtherKey => f.write_str("snapshot is signed by another key than the trusted one"),
            BadSignature => f.write_str("snapshot signature does not verify: the snapshot was changed after signing"),
            BufferTooSmall => f.write_str("output buffer too small for the snapshot"),
            Quantized => f.write_str("snapshot is fixed-point (quantized): load it with the fixed-point policy (lawer_runtime::QuantizedPolicy)"),
            NotQuantized => f.write_str("snapshot is f32, not fixed-point: load it with lawer_runtime::Policy, or make a fixed-point one with `lawer compact --quantize`"),
            BadScale { field } => write!(f, "fixed-point snapshot: scale {field} is out of range"),
            AngleOutOfRange { point, dim } => write!(f, "support point {point}: state component {dim} is an angle outside [-pi, pi]"),
            CodeOutOfRange { point } => write!(f, "fixed-point snapshot: support point {point} has a code outside the grid"),
        }
    }
}

impl core::error::Error for SnapshotError {}
