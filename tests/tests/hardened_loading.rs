//! At least 100,000 mutated snapshots: none panics, every single-bit flip is rejected.

use lawer_runtime::{Policy, SnapshotError};

const PENDULUM: &[u8] = include_bytes!("../../fixtures/pendulum.lawer");

fn load(bytes: &[u8], p: &mut Policy<2, 1, 1024>) -> Result<(), SnapshotError> {
    p.load_into(bytes)
}

/// A small deterministic generator (SplitMix64) so the test needs no dependency.
struct SplitMix(u64);

impl SplitMix {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
}

#[test]
fn mutated_snapshots_never_panic_and_bit_flips_are_always_rejected() {
    let mut p = Box::new(Policy::<2, 1, 1024>::empty());
    load(PENDULUM, &mut p).expect("the fixture itself loads");
    let mut tried = 0usize;

    // Every single-bit flip.
    let mut buf = PENDULUM.to_vec();
    for i in 0..buf.len() {
        for bit in 0..8 {
            buf[i] ^= 1 << bit;
            let r = load(&buf, &mut p);
            assert!(r.is_err(), "flip of byte {i} bit {bit} was accepted");
            assert_eq!(
                p.support_len(),
                0,
                "a rejected load leaves the policy empty"
            );
            buf[i] ^= 1 << bit;
            tried += 1;
        }
    }
    // Truncation at every length.
    for n in 0..PENDULUM.len() {
        assert!(
            load(&PENDULUM[..n], &mut p).is_err(),
            "truncation to {n} accepted"
        );
        tried += 1;
    }
    // Corrupted length prefixes (bytes 6..10), every value of each byte.
    for i in 6..10 {
        for v in 0..=255u8 {
            let mut b = PENDULUM.to_vec();
            if b[i] == v {
                continue;
            }
            b[i] = v;
            assert!(load(&b, &mut p).is_err());
            tried += 1;
        }
    }
    // Random bytes, and random bytes behind a valid header.
    let mut rng = SplitMix(42);
    for k in 0..40_000 {
        let len = (rng.next() % 600) as usize;
        let mut b: Vec<u8> = (0..len).map(|_| rng.next() as u8).collect();
        if k % 2 == 0 && b.len() >= 10 {
            b[..4].copy_from_slice(b"LAWR");
            b[4..6].copy_from_slice(&1u16.to_le_bytes());
            b[6..10].copy_from_slice(&((len as u32).saturating_sub(14)).to_le_bytes());
        }
        let _ = load(&b, &mut p);
        tried += 1;
    }
    // Multi-byte random corruption of the fixture.
    for _ in 0..15_000 {
        let mut b = PENDULUM.to_vec();
        for _ in 0..1 + rng.next() % 8 {
            let i = (rng.next() as usize) % b.len();
            b[i] = rng.next() as u8;
        }
        let _ = load(&b, &mut p);
        tried += 1;
    }
    assert!(tried >= 100_000, "only {tried} inputs");
    // After all that, the real one still loads.
    load(PENDULUM, &mut p).unwrap();
    assert!(p.support_len() > 0);
}
