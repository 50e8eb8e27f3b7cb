//! `Policy::load_signed` on the signed fixtures (feature `signature`): the signed fixture
//! loads and evaluates like the unsigned one; each refusal is its own error.
#![cfg(feature = "signature")]

use lawer_runtime::{Policy, SnapshotError};

static PLAIN: &[u8] = include_bytes!("../../fixtures/pendulum.lawer");
static SIGNED: &[u8] = include_bytes!("../../fixtures/signed/pendulum.lawer");
static OTHER: &[u8] = include_bytes!("../../fixtures/signed/other-key.lawer");
static TAMPERED: &[u8] = include_bytes!("../../fixtures/signed/tampered.lawer");
static KEY_HEX: &str = include_str!("../../fixtures/signed/test-key.pub");

fn key() -> [u8; 32] {
    let hex = KEY_HEX.trim();
    core::array::from_fn(|i| u8::from_str_radix(&hex[2 * i..2 * i + 2], 16).unwrap())
}

#[test]
fn only_the_trusted_signature_makes_a_policy() {
    let key = key();
    let signed = Policy::<2, 1>::load_signed(SIGNED, &key).unwrap();
    let plain = Policy::<2, 1>::load(PLAIN).unwrap();
    assert_eq!(signed.content_digest(), plain.content_digest());
    for s in [[0.0f32, 0.0], [3.0, -1.0], [-1.5, 4.0]] {
        assert_eq!(signed.evaluate(&s).unwrap(), plain.evaluate(&s).unwrap());
    }
    let err = |b: &'static [u8]| Policy::<2, 1>::load_signed(b, &key).unwrap_err();
    assert_eq!(err(PLAIN), SnapshotError::Unsigned);
    assert_eq!(err(OTHER), SnapshotError::SignedByOtherKey);
    assert_eq!(err(TAMPERED), SnapshotError::BadSignature);
    let mut other_key = key;
    other_key[0] ^= 1;
    assert_eq!(
        Policy::<2, 1>::load_signed(SIGNED, &other_key).unwrap_err(),
        SnapshotError::SignedByOtherKey
    );
}

/// Issue 36, finding 10: a fixed-point snapshot signed like an `f32` one loads only through
/// `QuantizedPolicy::load_signed` with the trusted key, and evaluates like its unsigned copy.
#[test]
fn fixed_point_snapshots_load_signed() {
    use ed25519_dalek::{Signer, SigningKey};
    use lawer_runtime::QuantizedPolicy;
    use lawer_shared::snapshot::{self, FLAG_QUANTIZED, FLAG_SIGNED, HEADER_LEN, TRAILER_LEN};
    static FIXED: &[u8] = include_bytes!("../../fixtures/quantized/pendulum.lawer");
    let signer = SigningKey::from_bytes(&[9; 32]);
    let trusted = signer.verifying_key().to_bytes();
    let payload = snapshot::frame(FIXED).unwrap().payload;
    let mut signed = vec![0u8; HEADER_LEN + payload.len() + TRAILER_LEN];
    signed[HEADER_LEN..HEADER_LEN + payload.len()].copy_from_slice(payload);
    let n = snapshot::seal(&mut signed, payload.len(), FLAG_QUANTIZED | FLAG_SIGNED).unwrap();
    signed.truncate(n);
    signed.extend_from_slice(&trusted);
    let signature = signer.sign(&signed).to_bytes();
    signed.extend_from_slice(&signature);
    let q = QuantizedPolicy::<2, 1>::load_signed(&signed, &trusted).unwrap();
    let plain = QuantizedPolicy::<2, 1>::load(FIXED).unwrap();
    assert_eq!(q.content_digest(), plain.content_digest());
    assert_eq!(
        q.evaluate(&[0.3, -1.0]).unwrap(),
        plain.evaluate(&[0.3, -1.0]).unwrap()
    );
    let err = QuantizedPolicy::<2, 1>::load_signed(FIXED, &trusted).unwrap_err();
    assert_eq!(err, SnapshotError::Unsigned);
    let err = QuantizedPolicy::<2, 1>::load_signed(&signed, &key()).unwrap_err();
    assert_eq!(err, SnapshotError::SignedByOtherKey);
}
