//! The frame around a payload: header, CRC and the optional signature trailer (the layout is
//! in the [module docs](super)). No cryptography here: [`frame`] finds the signed bytes, the
//! verifier (`lawer_runtime`, feature `signature`) checks them.

use super::{
    SnapshotError, FLAG_CATCH, FLAG_CATCH_UNSATURATED, FLAG_QUANTIZED, FLAG_SIGNED, HEADER_LEN,
    MAGIC, MAX_SNAPSHOT_LEN, PUBLIC_KEY_LEN, SIGNATURE_LEN, SIGNATURE_TRAILER_LEN, TRAILER_LEN,
    VERSION,
};
use sha2::{Digest, Sha256};

const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// A snapshot whose framing checked out: the payload bytes (not yet decoded) and, if the
/// header says so, the signature trailer.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Frame<'a> {
    /// The postcard-encoded payload.
    pub payload: &'a [u8],
    /// The signature trailer of a signed snapshot.
    pub signature: Option<SignatureTrailer<'a>>,
    /// Whether the header says the payload is a fixed-point [`crate::quant::QuantPayload`]
    /// ([`FLAG_QUANTIZED`]) rather than an `f32` [`super::Payload`].
    pub quantized: bool,
    /// Whether a [`super::CatchSection`] follows the payload ([`FLAG_CATCH`]).
    pub catch: bool,
    /// Whether that catch acts only where its feedback is within the action bounds
    /// ([`FLAG_CATCH_UNSATURATED`]).
    pub unsaturated: bool,
}

/// The signature trailer of a signed snapshot.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct SignatureTrailer<'a> {
    /// The bytes the signature covers: header, payload, CRC and the public key.
    pub signed: &'a [u8],
    /// The public key the snapshot says signed it (to be compared with a trusted one).
    pub public_key: &'a [u8; PUBLIC_KEY_LEN],
    /// The Ed25519 signature.
    pub signature: &'a [u8; SIGNATURE_LEN],
}

/// Checks the frame, in this order: length and magic, version, flags, length prefix against
/// the actual length (with the signature trailer if flagged), CRC over the raw bytes.
pub fn frame(bytes: &[u8]) -> Result<Frame<'_>, SnapshotError> {
    if bytes.len() > MAX_SNAPSHOT_LEN {
        return Err(SnapshotError::TooLarge { len: bytes.len() });
    }
    let short = SnapshotError::Truncated {
        expected: HEADER_LEN + TRAILER_LEN,
        actual: bytes.len(),
    };
    let magic = bytes.get(..MAGIC.len()).ok_or(short)?;
    if magic != MAGIC {
        return Err(SnapshotError::BadMagic);
    }
    let header = bytes.get(..HEADER_LEN).ok_or(short)?;
    let version = u16::from_le_bytes([header[4], header[5]]);
    if version != VERSION {
        return Err(SnapshotError::UnknownVersion(version));
    }
    let flags = u16::from_le_bytes([header[6], header[7]]);
    let known = FLAG_SIGNED | FLAG_QUANTIZED | FLAG_CATCH | FLAG_CATCH_UNSATURATED;
    let gate_alone = flags & (FLAG_CATCH | FLAG_CATCH_UNSATURATED) == FLAG_CATCH_UNSATURATED;
    if flags & !known != 0 || gate_alone {
        return Err(SnapshotError::UnsupportedFlags(flags));
    }
    let signed = flags & FLAG_SIGNED != 0;
    let len = u32::from_le_bytes([header[8], header[9], header[10], header[11]]) as usize;
    let body_end = HEADER_LEN.saturating_add(len);
    let crc_end = body_end.saturating_add(TRAILER_LEN);
    let expected = crc_end.saturating_add(if signed { SIGNATURE_TRAILER_LEN } else { 0 });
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
    let (body, after) = bytes.split_at(body_end);
    let (crc, trailer) = after.split_at(TRAILER_LEN);
    let stored = u32::from_le_bytes([crc[0], crc[1], crc[2], crc[3]]);
    let computed = CRC.checksum(body);
    if stored != computed {
        return Err(SnapshotError::BadCrc { stored, computed });
    }
    let signature = match (trailer.split_first_chunk(), signed) {
        (Some((public_key, rest)), true) => Some(SignatureTrailer {
            signed: &bytes[..crc_end + PUBLIC_KEY_LEN],
            public_key,
            signature: rest.first_chunk().ok_or(short)?,
        }),
        _ => None,
    };
    Ok(Frame {
        payload: &body[HEADER_LEN..],
        signature,
        quantized: flags & FLAG_QUANTIZED != 0,
        catch: flags & FLAG_CATCH != 0,
        unsaturated: flags & FLAG_CATCH_UNSATURATED != 0,
    })
}

/// Writes the header and CRC around the `used` payload bytes already at `out[HEADER_LEN..]`,
/// with header `flags`; returns the length up to and including the CRC. A signer sets
/// [`FLAG_SIGNED`] and then appends the public key and the signature of everything before it.
pub fn seal(out: &mut [u8], used: usize, flags: u16) -> Result<usize, SnapshotError> {
    let len = u32::try_from(used).map_err(|_| SnapshotError::BufferTooSmall)?;
    let end = HEADER_LEN.saturating_add(used);
    let crc_end = end.saturating_add(TRAILER_LEN);
    let room = crc_end.saturating_add(if flags & FLAG_SIGNED != 0 {
        SIGNATURE_TRAILER_LEN
    } else {
        0
    });
    if room > MAX_SNAPSHOT_LEN {
        return Err(SnapshotError::TooLarge { len: room });
    }
    if out.len() < crc_end {
        return Err(SnapshotError::BufferTooSmall);
    }
    out[..4].copy_from_slice(&MAGIC);
    out[4..6].copy_from_slice(&VERSION.to_le_bytes());
    out[6..8].copy_from_slice(&flags.to_le_bytes());
    out[8..12].copy_from_slice(&len.to_le_bytes());
    let crc = CRC.checksum(&out[..end]);
    out[end..crc_end].copy_from_slice(&crc.to_le_bytes());
    Ok(crc_end)
}

/// The policy's content digest: SHA-256 of the header flags that change what the policy
/// computes ([`Frame::content_flags`]: every flag but [`FLAG_SIGNED`], two bytes little-endian)
/// followed by the payload bytes ([`Frame::payload`]). It is the same for a snapshot and its
/// signed copy, differs between a gated and an ungated catch, and `lawer inspect` and the
/// firmware print it.
pub fn content_digest(content_flags: u16, payload: &[u8]) -> [u8; 32] {
    let mut h = Sha256::new();
    h.update((content_flags & !FLAG_SIGNED).to_le_bytes());
    h.update(payload);
    h.finalize().into()
}

impl Frame<'_> {
    /// The header flags this frame was read with.
    pub fn flags(&self) -> u16 {
        let bit = |on: bool, flag: u16| if on { flag } else { 0 };
        bit(self.signature.is_some(), FLAG_SIGNED)
            | bit(self.quantized, FLAG_QUANTIZED)
            | bit(self.catch, FLAG_CATCH)
            | bit(self.unsaturated, FLAG_CATCH_UNSATURATED)
    }

    /// The flags that say what the payload means (all but [`FLAG_SIGNED`]): a signer keeps
    /// them, the [`content_digest`] covers them.
    pub fn content_flags(&self) -> u16 {
        self.flags() & !FLAG_SIGNED
    }

    /// The [`content_digest`] of this frame.
    pub fn content_digest(&self) -> [u8; 32] {
        content_digest(self.content_flags(), self.payload)
    }
}
