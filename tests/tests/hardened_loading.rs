//! At least 100,000 mutated snapshots: none panics, every single-bit flip is rejected; and
//! payload mutations re-framed with a valid length and CRC, so that they reach the validators
//! (the index included), never panic, and a loaded result always evaluates in bounds. Tests
//! run with overflow checks and debug assertions on.

use lawer_runtime::{Policy, SnapshotError};
use lawer_shared::snapshot::{self, HEADER_LEN, TRAILER_LEN};

const PENDULUM: &[u8] = include_bytes!("../../fixtures/pendulum.lawer");

fn load(bytes: &[u8], _: &mut ()) -> Result<(), SnapshotError> {
    let p = Policy::<2, 1>::load(bytes)?;
    // A snapshot that loads evaluates to finite, in-bounds actions, near and far.
    for s in [[0.0f32, 0.0], [3.0, -7.0], [-1.0, 40.0], [1e30, -1e30]] {
        let out = p.evaluate(&s).expect("finite state");
        let (lo, hi) = (p.params().action_low[0], p.params().action_high[0]);
        assert!(out.mean[0] >= lo && out.mean[0] <= hi && out.std[0].is_finite());
    }
    Ok(())
}

/// `payload` framed as a snapshot with a valid header and CRC.
fn frame(payload: &[u8]) -> Vec<u8> {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut b = Vec::with_capacity(payload.len() + HEADER_LEN + TRAILER_LEN);
    b.extend_from_slice(&snapshot::MAGIC);
    b.extend_from_slice(&snapshot::VERSION.to_le_bytes());
    b.extend_from_slice(&0u16.to_le_bytes());
    b.extend_from_slice(&(payload.len() as u32).to_le_bytes());
    b.extend_from_slice(payload);
    let c = crc.checksum(&b);
    b.extend_from_slice(&c.to_le_bytes());
    b
}

#[test]
fn reframed_payload_mutations_reach_the_validators_and_never_panic() {
    let body = &PENDULUM[HEADER_LEN..PENDULUM.len() - TRAILER_LEN];
    assert_eq!(frame(body), PENDULUM, "framing reproduces the fixture");
    let mut rng = SplitMix(7);
    let (mut tried, mut loaded) = (0usize, 0usize);
    let mut rejected = std::collections::BTreeMap::<String, usize>::new();
    for k in 0..60_000 {
        let mut b = body.to_vec();
        match k % 4 {
            // A few random bytes anywhere in the payload.
            0 => {
                for _ in 0..1 + rng.next() % 4 {
                    let i = (rng.next() as usize) % b.len();
                    b[i] = rng.next() as u8;
                }
            }
            // The first 64 bytes: dims, mask, scalars, array lengths.
            1 => {
                let i = (rng.next() as usize) % 64;
                b[i] = rng.next() as u8;
            }
            // A 4-byte value replaced: an f32 or u32 of the index, grid or records.
            2 => {
                let i = (rng.next() as usize) % (b.len() - 4);
                let v: [u8; 4] = match rng.next() % 4 {
                    0 => f32::NAN.to_le_bytes(),
                    1 => (rng.next() as u32 % 600).to_le_bytes(),
                    2 => (-(rng.next() as f32 % 1e6)).to_le_bytes(),
                    _ => (rng.next() as u32).to_le_bytes(),
                };
                b[i..i + 4].copy_from_slice(&v);
            }
            // Truncated or extended payloads.
            _ => {
                let n = (rng.next() as usize) % b.len();
                if rng.next() & 1 == 0 {
                    b.truncate(n);
                } else {
                    b.extend((0..n % 64).map(|_| rng.next() as u8));
                }
            }
        }
        match load(&frame(&b), &mut ()) {
            Ok(()) => loaded += 1,
            Err(e) => {
                let name = format!("{e:?}");
                let name = name.split([' ', '(']).next().unwrap_or("").to_string();
                *rejected.entry(name).or_default() += 1;
            }
        }
        tried += 1;
    }
    eprintln!("{tried} re-framed mutations: {loaded} loaded, rejected {rejected:?}");
    // The mutations got past the CRC to the payload's own checks, the index's included.
    for e in [
        "Decode",
        "BadArrayLength",
        "PointInWrongCell",
        "CellTableBounds",
    ] {
        assert!(
            rejected.contains_key(e),
            "no mutation reached {e}: {rejected:?}"
        );
    }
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
    let mut p = ();
    load(PENDULUM, &mut p).expect("the fixture itself loads");
    let mut tried = 0usize;

    // Every single-bit flip.
    let mut buf = PENDULUM.to_vec();
    for i in 0..buf.len() {
        for bit in 0..8 {
            buf[i] ^= 1 << bit;
            let r = load(&buf, &mut p);
            assert!(r.is_err(), "flip of byte {i} bit {bit} was accepted");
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
    // Corrupted flags and length prefixes (bytes 6..12), every value of each byte.
    for i in 6..12 {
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
        if k % 2 == 0 && b.len() >= HEADER_LEN {
            b[..4].copy_from_slice(b"LAWR");
            b[4..6].copy_from_slice(&snapshot::VERSION.to_le_bytes());
            b[6..8].copy_from_slice(&0u16.to_le_bytes());
            b[8..12].copy_from_slice(&((len as u32).saturating_sub(16)).to_le_bytes());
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
}
