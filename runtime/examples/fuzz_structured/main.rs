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
//! snapshots of other shapes (4x1, 4x2, 6x3 and 16x1, the last with an angle in bit 15); one
//! input in eight is a mutation of the fixed-point fixture instead ([`fixed`]: bytes, or the
//! log weights and cut-off set to the validator's extremes). Every evaluation must stay
//! within the loaded policy's stated worst case (`Policy::worst_case`).

mod fixed;
mod mutate;

use lawer_runtime::{signature, Policy, SnapshotError};
use lawer_shared::snapshot::{self, Payload};
use mutate::{mutate, synthetic, Rng};
use std::collections::BTreeMap;
use std::time::Instant;

/// Row sums each input's worst case may cost (the fuzzer's inputs are small; past this the
/// trivial bound is checked instead).
pub(crate) const WORST_CASE_BUDGET: u64 = 1 << 16;

const FIXTURE: &[u8] = include_bytes!("../../../fixtures/pendulum.lawer");
const M256: &[u8] = include_bytes!("../../../fixtures/budgets/pendulum-m256.lawer");
const SIGNED: &[u8] = include_bytes!("../../../fixtures/signed/pendulum.lawer");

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
    // The stated worst case holds for every state (a small budget: past it the trivial
    // bound, which must hold too).
    let worst = p.worst_case(WORST_CASE_BUDGET);
    for s in &states {
        let (_, trace) = p.evaluate_traced(s).expect("finite state evaluates");
        assert!(
            trace.cells <= worst.cells as usize && trace.points <= worst.points as usize,
            "evaluation beyond the stated worst case: {trace:?} > {worst:?}"
        );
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
        if frame.quantized {
            return fixed::exercise_fixed(bytes);
        }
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
            d.split(|c: char| !c.is_alphanumeric())
                .next()
                .unwrap_or("")
                .to_string()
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

/// Runs inputs `t, t + threads, ..` below `inputs` (until `seconds` if given); returns how
/// many ran and their outcomes. A panic writes the input and exits 1.
fn worker(t: u64, c: &Campaign<'_>) -> (u64, BTreeMap<String, u64>) {
    let mut counts = BTreeMap::<String, u64>::new();
    let mut done = 0u64;
    let mut k = t;
    while k < c.inputs {
        if done.is_multiple_of(4096) && c.seconds.is_some_and(|s| c.start.elapsed().as_secs() >= s)
        {
            break;
        }
        if t == 0 && done.is_multiple_of(1 << 20) && done > 0 {
            eprintln!(
                "{} inputs, {:.0} s",
                done * c.threads,
                c.start.elapsed().as_secs_f64()
            );
        }
        // Input k is made from (seed, k) alone: a finding is reproducible whatever the threads.
        let mut rng = Rng(c.seed.wrapping_mul(0x1_0000_0001).wrapping_add(k));
        let input = if k % 8 == 7 {
            fixed::mutate_fixed(&mut rng)
        } else {
            let i = rng.below(c.seeds.len());
            mutate(&c.seeds[i], &c.decoded[i], &mut rng)
        };
        match std::panic::catch_unwind(|| run_one(&input)) {
            Ok(r) => *counts.entry(outcome(&r)).or_default() += 1,
            Err(_) => {
                let path = format!("fuzz-finding-{k}.lawer");
                std::fs::write(&path, &input).expect("write the finding");
                eprintln!("input {k} (seed {}) panicked; written to {path}", c.seed);
                std::process::exit(1);
            }
        }
        done += 1;
        k += c.threads;
    }
    (done, counts)
}

/// What every worker shares.
struct Campaign<'a> {
    seeds: &'a [Vec<u8>],
    decoded: &'a [Payload<'a>],
    inputs: u64,
    seconds: Option<u64>,
    seed: u64,
    threads: u64,
    start: Instant,
}

fn main() {
    let args: Vec<String> = std::env::args().collect();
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
    run_one(fixed::FIXED).expect("the fixed-point fixture loads");
    let decoded: Vec<Payload<'_>> = seeds.iter().map(|s| snapshot::parse(s).unwrap()).collect();
    let campaign = Campaign {
        seeds: &seeds,
        decoded: &decoded,
        inputs: arg(&args, "--inputs").unwrap_or(1_000_000),
        seconds: arg(&args, "--seconds"),
        seed: arg(&args, "--seed").unwrap_or(1),
        threads: arg(&args, "--threads")
            .unwrap_or_else(|| std::thread::available_parallelism().map_or(1, |n| n.get() as u64)),
        start: Instant::now(),
    };
    let mut counts = BTreeMap::<String, u64>::new();
    let mut done = 0u64;
    std::thread::scope(|scope| {
        let c = &campaign;
        let handles: Vec<_> = (0..c.threads)
            .map(|t| scope.spawn(move || worker(t, c)))
            .collect();
        for h in handles {
            let (n, found) = h.join().expect("worker");
            done += n;
            for (what, m) in found {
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
        campaign.start.elapsed().as_secs_f64(),
        cfg!(debug_assertions)
    );
    for (what, n) in &counts {
        println!("{n:>10}  {what}");
    }
}
