//! The error codes of the C API, defined once: [`CODES`] is the table `lawer.h` must match
//! (checked by `tests/header.rs`), [`snapshot_code`] maps every snapshot error to its code,
//! and `lawer_error_message` reads its messages from here.

use lawer_runtime::SnapshotError;

/// One code: its name in `lawer.h` (after `LAWER_`), value and message (NUL-terminated).
#[derive(Clone, Copy, Debug)]
pub struct Code {
    /// The name in `lawer.h` without the `LAWER_` prefix.
    pub name: &'static str,
    /// The value (0 or negative).
    pub value: i32,
    /// What it means, NUL-terminated for C.
    pub message: &'static str,
}

macro_rules! codes {
    ($($konst:ident = $value:literal, $name:literal, $msg:literal;)*) => {
        $(
            #[doc = $msg]
            pub const $konst: i32 = $value;
        )*
        /// Every code of the C API, in `lawer.h` order.
        pub const CODES: &[Code] = &[$(Code { name: $name, value: $value, message: concat!($msg, "\0") }),*];
    };
}

codes! {
    OK = 0, "OK", "ok";
    E_NULL = -1, "E_NULL", "a required pointer is NULL";
    E_NOT_LOADED = -2, "E_NOT_LOADED", "the storage holds no loaded policy";
    E_STATE = -3, "E_STATE", "the state has a NaN or infinite component";
    E_STORAGE_SIZE = -4, "E_STORAGE_SIZE", "the storage is smaller than lawer_storage_size()";
    E_MISALIGNED = -5, "E_MISALIGNED", "the storage is not aligned to lawer_storage_align(), or a float or size_t pointer for its type";
    E_WRONG_STORAGE = -6, "E_WRONG_STORAGE", "the storage's check word does not match: copied or moved from where it was loaded, or its header overwritten";
    E_SHAPE = -7, "E_SHAPE", "state or action length differs from the loaded policy's dims";
    E_UNSUPPORTED_SHAPE = -8, "E_UNSUPPORTED_SHAPE", "the snapshot's dims are not among the shapes this library was built with (the full build: 1..=6 state x 1..=3 action)";
    E_OVERLAP = -9, "E_OVERLAP", "an output overlaps another buffer of the call, or the storage overlaps the snapshot or key";
    E_TRUNCATED = -10, "E_TRUNCATED", "truncated snapshot";
    E_BAD_MAGIC = -11, "E_BAD_MAGIC", "bad magic (not a lawer snapshot)";
    E_VERSION = -12, "E_VERSION", "unknown snapshot format version (format 1: convert with lawer upgrade)";
    E_TRAILING = -13, "E_TRAILING", "trailing bytes after the snapshot";
    E_CRC = -14, "E_CRC", "checksum mismatch (corrupt snapshot)";
    E_DECODE = -15, "E_DECODE", "payload could not be decoded";
    E_TASK = -16, "E_TASK", "unknown task";
    E_DIMENSION = -17, "E_DIMENSION", "dimension out of range";
    E_ARRAY_LENGTH = -18, "E_ARRAY_LENGTH", "array length disagrees with the dims";
    E_NON_FINITE = -19, "E_NON_FINITE", "NaN or infinite number in the snapshot";
    E_NON_POSITIVE = -20, "E_NON_POSITIVE", "non-positive bandwidth, ridge, cut-off, sigma_init or alpha0";
    E_BOUNDS = -21, "E_BOUNDS", "action bounds not ordered";
    E_FLAGS = -24, "E_FLAGS", "unsupported snapshot header flags";
    E_TOO_LARGE = -25, "E_TOO_LARGE", "snapshot larger than the format's maximum (16 MiB)";
    E_GRID = -26, "E_GRID", "malformed index grid";
    E_CELL_BOUNDS = -27, "E_CELL_BOUNDS", "index cell table does not run from 0 to the number of points";
    E_CELL_ORDER = -28, "E_CELL_ORDER", "index cell table decreases";
    E_POINT_CELL = -30, "E_POINT_CELL", "a support point lies outside its index cell";
    E_IDENTITY = -31, "E_IDENTITY", "snapshot identity too long";
    E_UNSIGNED = -32, "E_UNSIGNED", "lawer_load_signed was given an unsigned snapshot";
    E_OTHER_KEY = -33, "E_OTHER_KEY", "snapshot signed by another key than the trusted one";
    E_SIGNATURE = -34, "E_SIGNATURE", "signature does not verify: the snapshot was changed after signing";
    E_SCALE = -35, "E_SCALE", "fixed-point snapshot: a scale is out of the range its integer arithmetic allows";
    E_CODE_RANGE = -36, "E_CODE_RANGE", "fixed-point snapshot: a support point's code lies outside the grid";
    E_UNSUPPORTED_KIND = -37, "E_UNSUPPORTED_KIND", "this library was built without the snapshot's kind (f32 or fixed point: cargo features f32, fixed-point)";
    E_NO_VERIFIER = -38, "E_NO_VERIFIER", "this library was built without the signature verifier (cargo feature signature)";
    E_SELFTEST_IDENTITY = -39, "E_SELFTEST_IDENTITY", "self-test: the loaded snapshot is not the one the golden vectors were made from";
    E_SELFTEST_MISMATCH = -40, "E_SELFTEST_MISMATCH", "self-test: an output at a golden state is out of tolerance";
    E_GOLDEN = -41, "E_GOLDEN", "self-test: the golden vectors are malformed (a NULL array, no states, or dims other than the policy's)";
}

/// What `lawer_error_message` says of a code no function returns.
pub const UNKNOWN_MESSAGE: &str = "unknown error code\0";

/// Returned for a snapshot error this table does not name (a newer runtime): never by
/// this build, whose every error is named (`tests/header.rs`).
pub const E_UNNAMED: i32 = -29;

/// The code of a snapshot error.
pub fn snapshot_code(e: SnapshotError) -> i32 {
    use SnapshotError as S;
    match e {
        S::Truncated { .. } => E_TRUNCATED,
        S::BadMagic => E_BAD_MAGIC,
        S::UnknownVersion(_) => E_VERSION,
        S::TrailingBytes { .. } => E_TRAILING,
        S::BadCrc { .. } => E_CRC,
        S::Decode => E_DECODE,
        S::UnknownTask(_) => E_TASK,
        S::BadDimension { .. } => E_DIMENSION,
        S::BadArrayLength { .. } => E_ARRAY_LENGTH,
        S::NonFinite { .. } => E_NON_FINITE,
        S::NonPositive { .. } => E_NON_POSITIVE,
        S::InvalidBounds => E_BOUNDS,
        // The shape comes from the snapshot, so the dims always match the storage's.
        S::DimensionMismatch { .. } => E_UNSUPPORTED_SHAPE,
        S::UnsupportedFlags(_) => E_FLAGS,
        S::TooLarge { .. } => E_TOO_LARGE,
        S::BadGrid { .. } => E_GRID,
        S::CellTableBounds => E_CELL_BOUNDS,
        S::CellTableUnordered { .. } => E_CELL_ORDER,
        S::PointInWrongCell { .. } => E_POINT_CELL,
        S::IdentityTooLong => E_IDENTITY,
        S::Unsigned => E_UNSIGNED,
        S::SignedByOtherKey => E_OTHER_KEY,
        S::BadSignature => E_SIGNATURE,
        S::BadScale { .. } => E_SCALE,
        S::CodeOutOfRange { .. } => E_CODE_RANGE,
        // lawer_load picks the loader by the header's flag, so it never meets these two.
        S::Quantized | S::NotQuantized => E_UNNAMED,
        S::BufferTooSmall => E_UNNAMED,
        _ => E_UNNAMED,
    }
}

/// The message of `code`, NUL-terminated.
pub fn message(code: i32) -> &'static str {
    CODES
        .iter()
        .find(|c| c.value == code)
        .map_or(UNKNOWN_MESSAGE, |c| c.message)
}
