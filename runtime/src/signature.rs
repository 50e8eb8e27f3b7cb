//! Signed snapshots: [`Policy::load_signed`] makes a policy usable only if its snapshot is
//! signed by the trusted key (compiled into the firmware), checked before the payload is
//! decoded. The layout is in [`lawer_shared::snapshot`]; the signature is Ed25519 (RFC 8032)
//! over the whole framed snapshot, verified with `ed25519-dalek`'s `verify_strict` (no_std,
//! no allocation; maintained by the dalek-cryptography project, the most used Rust Ed25519,
//! with a 32-bit backend for cores like the Cortex-M4; strict verification also rejects
//! small-order keys and non-canonical signatures).
//!
//! Distinct errors: [`SnapshotError::Unsigned`] (no trailer), [`SnapshotError::SignedByOtherKey`]
//! (the trailer names another key), [`SnapshotError::BadSignature`] (the trusted key did not
//! sign these bytes: changed after signing, or a forged trailer). A byte changed without
//! re-computing the CRC is [`SnapshotError::BadCrc`] before any of them.

use crate::{Policy, QuantizedPolicy};
use ed25519_dalek::{Signature, VerifyingKey};
use lawer_shared::snapshot::{self, Frame, SnapshotError, PUBLIC_KEY_LEN};

/// Checks that `frame` is signed by `trusted` (an Ed25519 public key).
pub fn verify(frame: &Frame<'_>, trusted: &[u8; PUBLIC_KEY_LEN]) -> Result<(), SnapshotError> {
    let trailer = frame.signature.ok_or(SnapshotError::Unsigned)?;
    if trailer.public_key != trusted {
        return Err(SnapshotError::SignedByOtherKey);
    }
    let key = VerifyingKey::from_bytes(trusted).map_err(|_| SnapshotError::BadSignature)?;
    key.verify_strict(trailer.signed, &Signature::from_bytes(trailer.signature))
        .map_err(|_| SnapshotError::BadSignature)
}

impl<'a, const S: usize, const A: usize> Policy<'a, S, A> {
    /// [`Policy::load`] for a snapshot that must be signed by `trusted`: the frame is checked,
    /// then the signature ([`verify`]), and only then is the payload decoded and validated.
    pub fn load_signed(
        bytes: &'a [u8],
        trusted: &[u8; PUBLIC_KEY_LEN],
    ) -> Result<Self, SnapshotError> {
        let frame = snapshot::frame(bytes)?;
        verify(&frame, trusted)?;
        Self::from_frame(frame)
    }
}

impl<'a, const S: usize, const A: usize> QuantizedPolicy<'a, S, A> {
    /// [`QuantizedPolicy::load`] for a fixed-point snapshot that must be signed by `trusted`:
    /// the frame, then the signature ([`verify`]), then the payload, as
    /// [`Policy::load_signed`].
    pub fn load_signed(
        bytes: &'a [u8],
        trusted: &[u8; PUBLIC_KEY_LEN],
    ) -> Result<Self, SnapshotError> {
        let frame = snapshot::frame(bytes)?;
        verify(&frame, trusted)?;
        Self::from_frame(frame)
    }
}
