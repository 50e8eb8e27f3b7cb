//! The snapshot format: the bytes a trained policy travels in (docs/design.md, "Snapshot
//! format"). Version 2:
//!
//! ```text
//! offset  size  field
//! 0       4     magic "LAWR"
//! 4       2     format version, u16 little-endian (2)
//! 6       2     flags, u16 little-endian: bit 0 (FLAG_SIGNED) a signature trailer follows;
//!               bit 1 (FLAG_QUANTIZED) the payload is a fixed-point policy
//!               ([`crate::quant::QuantPayload`], its own layout) instead of [`Payload`];
//!               bit 2 (FLAG_CATCH) a postcard [`CatchSection`] follows the payload
//!               ([`Payload`] or, with FLAG_QUANTIZED, the fixed-point one: the catch's
//!               values stay `f32` either way); bit 3 (FLAG_CATCH_UNSATURATED,
//!               only with FLAG_CATCH) the catch acts only where its feedback is within
//!               the action bounds; every other bit 0
//! 8       4     payload length P, u32 little-endian (at most MAX_SNAPSHOT_LEN in all)
//! 12      P     postcard-encoded payload (then [`CatchSection`] with FLAG_CATCH)
//! 12+P    4     CRC-32 (ISO-HDLC) of bytes 0 .. 12+P, u32 little-endian
//! signed snapshots only (FLAG_SIGNED):
//! 16+P    32    the signer's Ed25519 public key
//! 48+P    64    Ed25519 signature (RFC 8032) of bytes 0 .. 48+P
//! ```
//!
//! The signature covers the whole framed snapshot (header with its flag, payload, CRC) and
//! the key it names; the key is there so a verifier can tell "signed by another key" from
//! "changed after signing" and is never trusted by itself: the verifier compares it with
//! the key it was built with (`lawer_runtime::Policy::load_signed`). A reader that does not
//! verify ([`parse`]) checks the trailer's length only. The [`content_digest`] (SHA-256 of the
//! content flags and the payload bytes) names a policy whether or not it is signed.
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

mod decode;
mod error;
mod frame;
mod payload;
mod validate;

pub(crate) use decode::{angles, array, catch_law, expect_dims};
pub use error::SnapshotError;
pub use frame::{content_digest, frame, seal, Frame, SignatureTrailer};
pub use payload::{CatchSection, F32s, Identity, Index, Payload, U32s};
pub use validate::MAX_IDENTITY_LEN;
pub(crate) use validate::{check_shape, validate_catch};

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
/// Header flag: a [`SignatureTrailer`] follows the CRC.
pub const FLAG_SIGNED: u16 = 1;
/// Header flag: the payload is a fixed-point policy ([`crate::quant`]).
pub const FLAG_QUANTIZED: u16 = 2;
/// Flag bit: a [`CatchSection`] follows the [`Payload`] in the body.
pub const FLAG_CATCH: u16 = 4;
/// Flag bit, only with [`FLAG_CATCH`]: the catch acts only where its feedback is within the
/// action bounds ([`CatchSection::unsaturated`], [`crate::catch::CatchLaw::unsaturated`]).
pub const FLAG_CATCH_UNSATURATED: u16 = 8;
/// Bytes of an Ed25519 public key.
pub const PUBLIC_KEY_LEN: usize = 32;
/// Bytes of an Ed25519 signature.
pub const SIGNATURE_LEN: usize = 64;
/// Bytes of the signature trailer after the CRC: public key, then signature.
pub const SIGNATURE_TRAILER_LEN: usize = PUBLIC_KEY_LEN + SIGNATURE_LEN;
/// The largest state or action dimension a snapshot may declare.
pub const MAX_DIM: usize = 16;

/// Encodes `payload` into `out` as a framed, unsigned snapshot; returns the number of bytes
/// written.
pub fn encode(payload: &Payload<'_>, out: &mut [u8]) -> Result<usize, SnapshotError> {
    match &payload.catch {
        None => encode_framed(payload, out, 0),
        Some(catch) => encode_framed(&(payload, catch), out, catch_flags(catch)),
    }
}

/// The header flags of a body with `catch`.
pub(crate) fn catch_flags(catch: &CatchSection<'_>) -> u16 {
    if catch.unsaturated {
        FLAG_CATCH | FLAG_CATCH_UNSATURATED
    } else {
        FLAG_CATCH
    }
}

/// The exact size [`encode`] needs for `payload`.
pub fn encoded_len(payload: &Payload<'_>) -> usize {
    match &payload.catch {
        None => framed_len(payload),
        Some(catch) => framed_len(&(payload, catch)),
    }
}

/// Any payload kind postcard-encoded into `out` and framed with header `flags` (what
/// [`encode`] and [`crate::quant::encode`] do).
pub(crate) fn encode_framed<T: serde::Serialize>(
    payload: &T,
    out: &mut [u8],
    flags: u16,
) -> Result<usize, SnapshotError> {
    if out.len() < HEADER_LEN + TRAILER_LEN {
        return Err(SnapshotError::BufferTooSmall);
    }
    let body_end = out.len() - TRAILER_LEN;
    let used = postcard::to_slice(payload, &mut out[HEADER_LEN..body_end])
        .map_err(|_| SnapshotError::BufferTooSmall)?
        .len();
    seal(out, used, flags)
}

/// The exact size [`encode_framed`] needs for `payload`.
pub(crate) fn framed_len<T: serde::Serialize>(payload: &T) -> usize {
    let body = postcard::serialize_with_flavor(payload, postcard::ser_flavors::Size::default())
        .unwrap_or(usize::MAX / 2);
    HEADER_LEN + body + TRAILER_LEN
}

/// Parses and structurally validates snapshot bytes, signed or not (see the module docs for
/// the order; a signature is not verified here).
pub fn parse(bytes: &[u8]) -> Result<Payload<'_>, SnapshotError> {
    decode_frame(&frame(bytes)?)
}

/// Decodes and validates the body of a checked [`Frame`]: its payload, and the catch that
/// follows it where the frame's flag says so. [`decode`] alone rejects a body with a catch
/// (as trailing bytes), so a catch is never silently dropped.
pub fn decode_frame<'a>(f: &Frame<'a>) -> Result<Payload<'a>, SnapshotError> {
    if f.quantized {
        return Err(SnapshotError::Quantized);
    }
    if !f.catch {
        return decode(f.payload);
    }
    let (mut decoded, rest) =
        postcard::take_from_bytes::<Payload<'_>>(f.payload).map_err(|_| SnapshotError::Decode)?;
    let (catch, rest) =
        postcard::take_from_bytes::<CatchSection<'_>>(rest).map_err(|_| SnapshotError::Decode)?;
    if !rest.is_empty() {
        return Err(SnapshotError::TrailingBytes { extra: rest.len() });
    }
    decoded.catch = Some(CatchSection {
        unsaturated: f.unsaturated,
        ..catch
    });
    validate::validate(&decoded)?;
    Ok(decoded)
}

/// Decodes and validates payload bytes (the part of a snapshot [`frame`] returns).
pub fn decode(payload: &[u8]) -> Result<Payload<'_>, SnapshotError> {
    let (decoded, rest) =
        postcard::take_from_bytes::<Payload<'_>>(payload).map_err(|_| SnapshotError::Decode)?;
    if !rest.is_empty() {
        return Err(SnapshotError::TrailingBytes { extra: rest.len() });
    }
    validate::validate(&decoded)?;
    Ok(decoded)
}
