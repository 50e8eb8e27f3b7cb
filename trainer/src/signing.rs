//! Ed25519 keys and signed snapshots on the host (the layout is in
//! [`lawer_shared::snapshot`]; the verifier is [`lawer_runtime::signature`], the same code the
//! firmware runs).
//!
//! Key files are one line of lowercase hex: the 32-byte secret seed in `KEY`, the 32-byte
//! public key in `KEY.pub`. Keys are generated from the operating system's random source.

use ed25519_dalek::{Signer, SigningKey};
use lawer_shared::snapshot::{self, SnapshotError, FLAG_SIGNED, HEADER_LEN, PUBLIC_KEY_LEN};

/// A fresh signing key from the operating system's random source.
pub fn generate() -> SigningKey {
    SigningKey::generate(&mut rand::rngs::OsRng)
}

/// The signing key with this 32-byte secret seed (RFC 8032).
pub fn from_seed(seed: &[u8; 32]) -> SigningKey {
    SigningKey::from_bytes(seed)
}

/// The public key of `key`.
pub fn public_key(key: &SigningKey) -> [u8; PUBLIC_KEY_LEN] {
    key.verifying_key().to_bytes()
}

/// `bytes` (a snapshot, signed or not, `f32` or fixed point) signed by `key`: the same payload
/// and content flags, framed with [`FLAG_SIGNED`], the public key and the signature of
/// everything before it. A previous signature is replaced.
pub fn sign(bytes: &[u8], key: &SigningKey) -> Result<Vec<u8>, SnapshotError> {
    let frame = snapshot::frame(bytes)?;
    let payload = frame.payload;
    let mut out = vec![0u8; HEADER_LEN + payload.len() + snapshot::TRAILER_LEN];
    out[HEADER_LEN..HEADER_LEN + payload.len()].copy_from_slice(payload);
    // Every flag that says what the payload is (quantized, catch, its gate) is kept.
    let n = snapshot::seal(&mut out, payload.len(), frame.content_flags() | FLAG_SIGNED)?;
    out.truncate(n);
    out.extend_from_slice(&public_key(key));
    let signature = key.sign(&out);
    out.extend_from_slice(&signature.to_bytes());
    Ok(out)
}

/// Lowercase hex of `bytes`.
pub fn to_hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The 32 bytes a key file holds (one line of 64 hex digits), or why not.
pub fn parse_key_file(text: &str) -> Result<[u8; 32], String> {
    let hex = text.trim();
    if hex.len() != 64 || !hex.bytes().all(|c| c.is_ascii_hexdigit()) {
        return Err(format!(
            "not a lawer key file: expected one line of 64 hex digits, found {} characters",
            hex.len()
        ));
    }
    let mut key = [0u8; 32];
    for (i, k) in key.iter_mut().enumerate() {
        *k = u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).map_err(|e| e.to_string())?;
    }
    Ok(key)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_runtime::signature::verify;

    fn snapshot() -> Vec<u8> {
        std::fs::read(concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../fixtures/pendulum.lawer"
        ))
        .unwrap()
    }

    #[test]
    fn signed_snapshots_verify_and_every_rejection_is_distinct() {
        let key = from_seed(&[7; 32]);
        let other = from_seed(&[8; 32]);
        let plain = snapshot();
        let signed = sign(&plain, &key).unwrap();
        assert_eq!(signed.len(), plain.len() + snapshot::SIGNATURE_TRAILER_LEN);
        let frame = snapshot::frame(&signed).unwrap();
        assert_eq!(frame.payload, snapshot::frame(&plain).unwrap().payload);
        assert_eq!(verify(&frame, &public_key(&key)), Ok(()));
        // Re-signing replaces the signature; parse reads signed and unsigned alike.
        assert_eq!(sign(&signed, &key).unwrap(), signed);
        assert!(snapshot::parse(&signed).is_ok());
        let trusted = public_key(&key);
        let check = |b: &[u8]| snapshot::frame(b).and_then(|f| verify(&f, &trusted));
        assert_eq!(check(&plain), Err(SnapshotError::Unsigned));
        assert_eq!(
            check(&sign(&plain, &other).unwrap()),
            Err(SnapshotError::SignedByOtherKey)
        );
        // One payload byte changed and the CRC recomputed: only the signature can tell.
        let mut tampered = signed.clone();
        tampered[HEADER_LEN + 40] ^= 1;
        let body = signed.len() - snapshot::SIGNATURE_TRAILER_LEN - snapshot::TRAILER_LEN;
        snapshot::seal(&mut tampered, body - HEADER_LEN, FLAG_SIGNED).unwrap();
        assert_eq!(check(&tampered), Err(SnapshotError::BadSignature));
        // Without the CRC recomputed the frame already fails.
        let mut flipped = signed.clone();
        flipped[HEADER_LEN + 40] ^= 1;
        assert!(matches!(check(&flipped), Err(SnapshotError::BadCrc { .. })));
        // Every byte of the signature matters.
        for i in [0, 31, 63] {
            let mut s = signed.clone();
            let n = s.len();
            s[n - 64 + i] ^= 0x80;
            assert_eq!(check(&s), Err(SnapshotError::BadSignature), "byte {i}");
        }
        // A key byte changed names another key.
        let mut k = signed.clone();
        let n = k.len();
        k[n - 96] ^= 1;
        assert_eq!(check(&k), Err(SnapshotError::SignedByOtherKey));
        // The flag cleared with the trailer kept: trailing bytes, not a silent unsigned read.
        let mut cleared = signed.clone();
        cleared[6] = 0;
        assert!(snapshot::frame(&cleared).is_err());
    }

    #[test]
    fn key_files_round_trip_and_reject_garbage() {
        let key = from_seed(&[3; 32]);
        let hex = to_hex(&public_key(&key));
        assert_eq!(parse_key_file(&format!("{hex}\n")), Ok(public_key(&key)));
        assert!(parse_key_file("abc").is_err());
        assert!(parse_key_file(&"zz".repeat(32)).is_err());
        assert!(parse_key_file(&hex[..62]).is_err());
    }
}
