//! A structure-aware fuzzer for snapshot loading: it mutates decoded payloads (one field set to
//! an edge value, an array shortened or grown, the index table or a point moved) and payload
//! bytes, re-frames each with a valid length and CRC (and sometimes a signature trailer), so
//! the mutations reach the validators instead of the checksum; then loads every input with
//! `Policy::load` for its dims, evaluates what loads (near, far, huge and NaN states), and
//! runs the signature check. A panic anywhere is a finding: the input is written to
//! `fuzz-finding-K.lawer` and the run exits 1.
//!
//! Run with overflow checks and debug assertions on (the `fuzz` profile):
//!
//! ```text
//! cargo run --profile fuzz -p lawer-runtime --features signature --example fuzz_structured -- \
//!     --inputs 10000000 [--seconds T] [--seed S]
//! ```
//!
//! Seeds: the pendulum fixture, its M = 256 compaction, its signed copy, and synthetic valid
//! snapshots of other shapes (4x1, 4x2, 6x3 and 16x1, the last with an angle in bit 15).

use lawer_runtime::{signature, Policy, SnapshotError};
use lawer_shared::snapshot::{
    self, encode, encoded_len, F32s, Identity, Index, Payload, U32s, FLAG_SIGNED, HEADER_LEN,
    TRAILER_LEN,
};
use std::collections::BTreeMap;
use std::time::Instant;

const FIXTURE: &[u8] = include_bytes!("../../fixtures/pendulum.lawer");
const M256: &[u8] = include_bytes!("../../fixtures/budgets/pendulum-m256.lawer");
const SIGNED: &[u8] = include_bytes!("../../fixtures/signed/pendulum.lawer");

/// SplitMix64: a small, seedable generator, one per input.
struct Rng(u64);

impl Rng {
    fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A valid snapshot of `s` state and `a` action dims: `m` points in a one-cell grid.
fn synthetic(s: usize, a: usize, m: usize) -> Vec<u8> {
    let record = s + 1 + 2 * a;
    let points: Vec<f32> = (0..m * record)
        .map(|i| ((i * 37 % 101) as f32 / 101.0) * 0.9)
        .collect();
    let (origin, width) = (vec![0.0f32; s], vec![1.0f32; s]);
    let mut origin = origin;
    let mut width = width;
    let mask = if s == 16 { 1u16 << 15 } else { 1 };
    for k in 0..s {
        if mask >> k & 1 == 1 {
            origin[k] = -std::f32::consts::PI;
            width[k] = 2.0 * std::f32::consts::PI;
        }
    }
    let arrays = [
        f32s(&vec![2.0; s]),
        f32s(&vec![-1.0; a]),
        f32s(&vec![1.0; a]),
        f32s(&vec![0.5; a]),
        f32s(&points),
        f32s(&origin),
        f32s(&width),
        f32s(&[]),
    ];
    let count: Vec<u8> = (0..s).flat_map(|_| 1u32.to_le_bytes()).collect();
    let starts: Vec<u8> = [0u32, m as u32]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let p = Payload {
        task: 0, // custom: any dims
        state_dim: s as u8,
        action_dim: a as u8,
        angle_mask: mask,
        ridge: 0.01,
        alpha0: 3.0,
        cutoff: 25.0,
        bandwidth: F32s(&arrays[0]),
        action_low: F32s(&arrays[1]),
        action_high: F32s(&arrays[2]),
        sigma_init: F32s(&arrays[3]),
        index: Index {
            origin: F32s(&arrays[5]),
            width: F32s(&arrays[6]),
            count: U32s(&count),
            cell_start: U32s(&starts),
        },
        points: F32s(&arrays[4]),
        identity: Identity {
            trainer: "fuzz",
            settings: "synthetic",
        },
    };
    let mut out = vec![0; encoded_len(&p)];
    let n = encode(&p, &mut out).expect("synthetic snapshot encodes");
    out.truncate(n);
    out
}

/// The payload bytes of a framed snapshot.
fn payload_of(bytes: &[u8]) -> &[u8] {
    snapshot::frame(bytes).expect("seed is valid").payload
}

/// `payload` framed with a valid length and CRC, optionally flagged signed with `trailer`.
fn reframe(payload: &[u8], trailer: Option<&[u8]>) -> Vec<u8> {
    let mut out = vec![0u8; HEADER_LEN + payload.len() + TRAILER_LEN];
    out[HEADER_LEN..HEADER_LEN + payload.len()].copy_from_slice(payload);
    let flags = if trailer.is_some() { FLAG_SIGNED } else { 0 };
    let n = snapshot::seal(&mut out, payload.len(), flags).expect("fits");
    out.truncate(n);
    if let Some(t) = trailer {
        out.extend_from_slice(t);
    }
    out
}

const EDGE_F32: [f32; 12] = [
    0.0,
    -0.0,
    -1.0,
    1e-38,
    1e-45,
    3.0e38,
    -3.0e38,
    f32::INFINITY,
    f32::NEG_INFINITY,
    f32::NAN,
    7.0,
    1e9,
];
const EDGE_U32: [u32; 9] = [0, 1, 2, 15, 16, 17, 65_535, 65_537, u32::MAX];

fn edge_f32(rng: &mut Rng) -> f32 {
    if rng.below(4) == 0 {
        f32::from_bits(rng.next() as u32)
    } else {
        EDGE_F32[rng.below(EDGE_F32.len())]
    }
}

fn edge_u32(rng: &mut Rng) -> u32 {
    if rng.below(4) == 0 {
        rng.next() as u32 % 70_000
    } else {
        EDGE_U32[rng.below(EDGE_U32.len())]
    }
}

/// One 4-byte value of `arr` replaced, or the array cut or grown by a value.
fn mutate_array(arr: &[u8], rng: &mut Rng, as_u32: bool) -> Vec<u8> {
    let mut v = arr.to_vec();
    match rng.below(6) {
        0 => {
            v.truncate(v.len().saturating_sub(4));
        }
        1 => v.extend_from_slice(&1.0f32.to_le_bytes()),
        2 => {
            v.pop();
        }
        _ if v.len() >= 4 => {
            let i = rng.below(v.len() / 4) * 4;
            let x = if as_u32 {
                edge_u32(rng).to_le_bytes()
            } else {
                edge_f32(rng).to_le_bytes()
            };
            v[i..i + 4].copy_from_slice(&x);
        }
        _ => v.extend_from_slice(&edge_u32(rng).to_le_bytes()),
    }
    v
}

/// A decoded payload with one field changed, re-encoded (postcard) and re-framed.
fn mutate_field(seed: &Payload<'_>, rng: &mut Rng) -> Vec<u8> {
    let mut p = *seed;
    let field = rng.below(19);
    let long = "x".repeat(1000 + rng.below(100));
    let buf;
    match field {
        0 => p.task = rng.next() as u8 % 8,
        1 => p.state_dim = [0, 1, 2, 3, 15, 16, 17, 255][rng.below(8)],
        2 => p.action_dim = [0, 1, 2, 3, 16, 17, 255][rng.below(7)],
        3 => p.angle_mask = [0, 1, 2, 0x8000, 0xFFFF, rng.next() as u16][rng.below(6)],
        4 => p.ridge = edge_f32(rng),
        5 => p.alpha0 = edge_f32(rng),
        6 => p.cutoff = edge_f32(rng),
        7 => {
            buf = mutate_array(p.bandwidth.0, rng, false);
            p.bandwidth = F32s(&buf);
        }
        8 => {
            buf = mutate_array(p.action_low.0, rng, false);
            p.action_low = F32s(&buf);
        }
        9 => {
            buf = mutate_array(p.action_high.0, rng, false);
            p.action_high = F32s(&buf);
        }
        10 => {
            buf = mutate_array(p.sigma_init.0, rng, false);
            p.sigma_init = F32s(&buf);
        }
        11 => {
            buf = mutate_array(p.index.origin.0, rng, false);
            p.index.origin = F32s(&buf);
        }
        12 => {
            buf = mutate_array(p.index.width.0, rng, false);
            p.index.width = F32s(&buf);
        }
        13 => {
            buf = mutate_array(p.index.count.0, rng, true);
            p.index.count = U32s(&buf);
        }
        14 | 15 => {
            buf = mutate_array(p.index.cell_start.0, rng, true);
            p.index.cell_start = U32s(&buf);
        }
        16 | 17 => {
            buf = mutate_array(p.points.0, rng, false);
            p.points = F32s(&buf);
        }
        _ => {
            if rng.below(2) == 0 {
                p.identity.trainer = &long;
            } else {
                p.identity.settings = &long;
            }
        }
    }
    let mut out = vec![0; encoded_len(&p).min(snapshot::MAX_SNAPSHOT_LEN)];
    match encode(&p, &mut out) {
        Ok(n) => {
            out.truncate(n);
            out
        }
        Err(_) => Vec::new(),
    }
}

/// One input made from `seed` (a valid framed snapshot) by one of the strategies.
fn mutate(seed: &[u8], decoded: &Payload<'_>, rng: &mut Rng) -> Vec<u8> {
    let body = payload_of(seed);
    match rng.below(10) {
        // Raw bytes of the framed snapshot (the CRC catches these).
        0 => {
            let mut b = seed.to_vec();
            let i = rng.below(b.len());
            b[i] ^= 1 << rng.below(8);
            b
        }
        // Payload bytes changed, inserted or removed, then re-framed.
        1..=3 => {
            let mut b = body.to_vec();
            for _ in 0..1 + rng.below(3) {
                let i = rng.below(b.len());
                match rng.below(4) {
                    0 => b[i] = rng.next() as u8,
                    1 => b[i] ^= 1 << rng.below(8),
                    2 => b.insert(i, rng.next() as u8),
                    _ => {
                        b.remove(i);
                    }
                }
            }
            reframe(&b, None)
        }
        // One decoded field set to an edge value.
        4..=8 => mutate_field(decoded, rng),
        // A signature trailer of random bytes, or the header's flags and version.
        _ => {
            if rng.below(2) == 0 {
                let t: Vec<u8> = (0..96).map(|_| rng.next() as u8).collect();
                reframe(body, Some(&t))
            } else {
                let mut b = reframe(body, None);
                b[4 + rng.below(4)] = rng.next() as u8;
                let end = b.len() - TRAILER_LEN;
                let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&b[..end]);
                b[end..].copy_from_slice(&crc.to_le_bytes());
                b
            }
        }
    }
}

/// Loads `bytes` for dims `S`, `A` and evaluates what loads; panics only on a real bug.
fn exercise<const S: usize, const A: usize>(bytes: &[u8]) -> Result<(), SnapshotError> {
    let p = Policy::<S, A>::load(bytes)?;
    let states: [[f32; S]; 5] = [
        [0.0; S],
        [0.3; S],
        [-40.0; S],
        [1e30; S],
        core::array::from_fn(|k| if k % 2 == 0 { 3e38 } else { -3e38 }),
    ];
    for s in &states {
        for out in [p.evaluate(s), p.evaluate_exhaustive(s)] {
            let out = out.expect("finite state evaluates");
            for k in 0..A {
                let (lo, hi) = (p.params().action_low[k], p.params().action_high[k]);
                assert!(out.mean[k] >= lo && out.mean[k] <= hi, "mean out of bounds");
                assert!(
                    out.std[k].is_finite() && out.std[k] >= 0.0,
                    "std {}",
                    out.std[k]
                );
            }
            assert!(out.kernel_weight >= 0.0, "weight {}", out.kernel_weight);
        }
    }
    assert!(p.evaluate(&[f32::NAN; S]).is_err(), "NaN state accepted");
    let _ = p.content_digest();
    for j in [
        0,
        p.support_len().saturating_sub(1),
        p.support_len(),
        usize::MAX,
    ] {
        let _ = p.support_point(j);
    }
    Ok(())
}

/// Every check an input meets: the framing, the signature, and the load at its own dims.
fn run_one(bytes: &[u8]) -> Result<(), SnapshotError> {
    if let Ok(frame) = snapshot::frame(bytes) {
        let _ = signature::verify(&frame, &[7; 32]);
    }
    let payload = snapshot::parse(bytes)?;
    match (payload.state_dim, payload.action_dim) {
        (2, 1) => exercise::<2, 1>(bytes),
        (4, 1) => exercise::<4, 1>(bytes),
        (4, 2) => exercise::<4, 2>(bytes),
        (6, 3) => exercise::<6, 3>(bytes),
        (16, 1) => exercise::<16, 1>(bytes),
        // Any other dims: the loader must refuse them for a wrong shape.
        _ => match Policy::<2, 1>::load(bytes) {
            Err(e) => Err(e),
            Ok(_) => panic!("dims mismatch accepted"),
        },
    }
}

/// Short name of an outcome.
fn outcome(r: &Result<(), SnapshotError>) -> String {
    match r {
        Ok(()) => "loaded and evaluated".into(),
        Err(e) => {
            let d = format!("{e:?}");
            d.split([' ', '(', '{']).next().unwrap_or("").to_string()
        }
    }
}

fn arg(args: &[String], name: &str) -> Option<u64> {
    let i = args.iter().position(|a| a == name)?;
    let v = args.get(i + 1)?;
    Some(
        v.replace('_', "")
            .parse()
            .unwrap_or_else(|_| panic!("{name} {v}: a number")),
    )
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let inputs = arg(&args, "--inputs").unwrap_or(1_000_000);
    let seconds = arg(&args, "--seconds");
    let seed = arg(&args, "--seed").unwrap_or(1);
    let seeds: Vec<Vec<u8>> = vec![
        FIXTURE.to_vec(),
        M256.to_vec(),
        SIGNED.to_vec(),
        synthetic(4, 1, 9),
        synthetic(4, 2, 5),
        synthetic(6, 3, 7),
        synthetic(16, 1, 4),
    ];
    for s in &seeds {
        run_one(s).expect("every seed loads");
    }
    let decoded: Vec<Payload<'_>> = seeds.iter().map(|s| snapshot::parse(s).unwrap()).collect();
    let threads = arg(&args, "--threads")
        .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get() as u64));
    let start = Instant::now();
    // Input k is made from (seed, k) alone: a finding is reproducible whatever the threads.
    let worker = |t: u64| {
        let mut counts = BTreeMap::<String, u64>::new();
        let mut done = 0u64;
        let mut k = t;
        while k < inputs {
            if done.is_multiple_of(4096) && seconds.is_some_and(|s| start.elapsed().as_secs() >= s)
            {
                break;
            }
            if t == 0 && done.is_multiple_of(1 << 20) && done > 0 {
                eprintln!(
                    "{} inputs, {:.0} s",
                    done * threads,
                    start.elapsed().as_secs_f64()
                );
            }
            let mut rng = Rng(seed.wrapping_mul(0x1_0000_0001).wrapping_add(k));
            let i = rng.below(seeds.len());
            let input = mutate(&seeds[i], &decoded[i], &mut rng);
            match std::panic::catch_unwind(|| run_one(&input)) {
                Ok(r) => *counts.entry(outcome(&r)).or_default() += 1,
                Err(_) => {
                    let path = format!("fuzz-finding-{k}.lawer");
                    std::fs::write(&path, &input).expect("write the finding");
                    eprintln!("input {k} (seed {seed}) panicked; written to {path}");
                    std::process::exit(1);
                }
            }
            done += 1;
            k += threads;
        }
        (done, counts)
    };
    let mut counts = BTreeMap::<String, u64>::new();
    let mut done = 0u64;
    std::thread::scope(|scope| {
        let handles: Vec<_> = (0..threads)
            .map(|t| scope.spawn(move || worker(t)))
            .collect();
        for h in handles {
            let (n, c) = h.join().expect("worker");
            done += n;
            for (what, m) in c {
                *counts.entry(what).or_default() += m;
            }
        }
    });
    let hook = std::panic::take_hook();
    std::panic::set_hook(Box::new(|_| {}));
    let overflow_checks =
        std::panic::catch_unwind(|| std::hint::black_box(255u8) + std::hint::black_box(1)).is_err();
    std::panic::set_hook(hook);
    println!(
        "{done} inputs in {:.1} s, no panic (overflow checks {overflow_checks}, debug assertions {}); outcomes:",
        start.elapsed().as_secs_f64(),
        cfg!(debug_assertions)
    );
    for (what, n) in &counts {
        println!("{n:>10}  {what}");
    }
}
