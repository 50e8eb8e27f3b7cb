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
