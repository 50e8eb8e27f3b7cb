//! The fixed-point fixtures (fixtures/quantized/, `lawer fixtures --quantized-only`): golden
//! vectors, the closed-loop return against the f32 policy it came from, and hardened loading
//! (truncation, bit flips, payload mutations re-framed with a valid CRC, bad scales), with
//! overflow checks and debug assertions on.

use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::{Policy, QuantizedPolicy, SnapshotError};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::quant::{self, QuantPayload};
use lawer_shared::snapshot::{self, F32s, U32s, FLAG_QUANTIZED, HEADER_LEN, TRAILER_LEN};
use lawer_shared::Task;

const FIXED: &[u8] = include_bytes!("../../fixtures/quantized/pendulum.lawer");
const FIXED_1024: &[u8] = include_bytes!("../../fixtures/quantized/pendulum-m1024.lawer");
const FIXED_GOLDEN: &str = include_str!("../../fixtures/quantized/pendulum.golden.json");
const FIXED_RETURN: &str = include_str!("../../fixtures/quantized/pendulum.return.txt");
const F32: &[u8] = include_bytes!("../../fixtures/pendulum.lawer");
const F32_1024: &[u8] = include_bytes!("../../fixtures/budgets/pendulum-m1024.lawer");
const F32_GOLDEN: &str = include_str!("../../fixtures/pendulum.golden.json");

/// The fixed-point policy against the trainer's f64 evaluation of the f32 snapshot it came
/// from: the quantization's own tolerance, 0.2% of the action range for the mean and 0.2%
/// relative (plus 1e-2 absolute) for the std, at every golden state within the cut-off. The
/// measured worst cases are well inside (printed by the test).
const QUANT_TOL: f64 = 2e-3;

fn golden() -> (serde_json::Value, serde_json::Value) {
    (
        serde_json::from_str(FIXED_GOLDEN).unwrap(),
        serde_json::from_str(F32_GOLDEN).unwrap(),
    )
}

#[test]
fn fixed_point_matches_its_golden_vectors_and_the_f64_evaluation() {
    let (fixed, f64_golden) = golden();
    let q = QuantizedPolicy::<2, 1>::load(FIXED).unwrap();
    let states = fixed["states"].as_array().unwrap();
    let theirs = f64_golden["states"].as_array().unwrap();
    assert_eq!(states.len(), theirs.len());
    for (a, b) in states.iter().zip(theirs) {
        for k in 0..2 {
            assert!((a[k].as_f64().unwrap() - b[k].as_f64().unwrap()).abs() < 1e-12);
        }
    }
    let far = (-25.0f64).exp();
    let (mut worst_mean, mut worst_std, mut checked) = (0.0f64, 0.0f64, 0);
    for (i, s) in states.iter().enumerate() {
        let s = [s[0].as_f64().unwrap() as f32, s[1].as_f64().unwrap() as f32];
        let out = q.evaluate(&s).unwrap();
        // Its own golden vectors: the same integer code, so the same bits up to f32 printing.
        for (key, v) in [
            ("mean", out.mean[0]),
            ("std", out.std[0]),
            ("kernel_weight", out.kernel_weight),
        ] {
            let g = fixed[key][i].as_f64().unwrap();
            assert!(
                (f64::from(v) - g).abs() <= 1e-6 * (1.0 + g.abs()),
                "{key} at {s:?}: {v} vs {g}"
            );
        }
        if f64_golden["kernel_weight"][i].as_f64().unwrap() < far {
            continue;
        }
        checked += 1;
        let mean = f64_golden["mean"][i].as_f64().unwrap();
        let std = f64_golden["std"][i].as_f64().unwrap();
        worst_mean = worst_mean.max((f64::from(out.mean[0]) - mean).abs() / 10.0);
        worst_std = worst_std.max((f64::from(out.std[0]) - std).abs() / (std.abs() + 1e-2));
    }
    println!(
        "fixed point against f64: worst mean {worst_mean:e} of the range, worst std {worst_std:e}"
    );
    assert!(checked >= 90, "{checked}");
    assert!(worst_mean < QUANT_TOL, "{worst_mean}");
    assert!(worst_std < QUANT_TOL, "{worst_std}");
}

#[test]
fn fixed_point_returns_are_within_two_percent_of_the_f32_policy() {
    let task = Pendulum::STANDARD;
    for (fixed, f32) in [(FIXED, F32), (FIXED_1024, F32_1024)] {
        let q = QuantizedPolicy::<2, 1>::load(fixed).unwrap();
        let p = Policy::<2, 1>::load(f32).unwrap();
        let run = |e: &dyn Fn(&[f64; 2]) -> f64| e(&task.fixed_start());
        let _ = run;
        let a = run_episode(
            &q,
            &task,
            task.fixed_start(),
            task.episode_steps(),
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .unwrap();
        let b = run_episode(
            &p,
            &task,
            task.fixed_start(),
            task.episode_steps(),
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .unwrap();
        let rel = (a.total_return - b.total_return).abs() / b.total_return.abs();
        assert!(rel <= 0.02, "{} vs {}", a.total_return, b.total_return);
        assert!(task.at_goal(&a.final_state), "{:?}", a.final_state);
        assert_eq!(q.support_len(), p.support_len());
    }
    let q = QuantizedPolicy::<2, 1>::load(FIXED).unwrap();
    let a = run_episode(
        &q,
        &task,
        task.fixed_start(),
        task.episode_steps(),
        DEFAULT_SUPPORT_THRESHOLD,
    )
    .unwrap();
    let recorded: f64 = FIXED_RETURN.trim().parse().unwrap();
    assert!(
        (a.total_return - recorded).abs() <= 1e-9 * recorded.abs(),
        "{} vs {recorded}",
        a.total_return
    );
}

#[test]
fn each_loader_refuses_the_other_kind() {
    assert_eq!(
        Policy::<2, 1>::load(FIXED).unwrap_err(),
        SnapshotError::Quantized
    );
    assert_eq!(
        snapshot::parse(FIXED).unwrap_err(),
        SnapshotError::Quantized
    );
    assert_eq!(
        QuantizedPolicy::<2, 1>::load(F32).unwrap_err(),
        SnapshotError::NotQuantized
    );
    assert_eq!(quant::parse(F32).unwrap_err(), SnapshotError::NotQuantized);
    assert!(matches!(
        QuantizedPolicy::<4, 1>::load(FIXED).unwrap_err(),
        SnapshotError::DimensionMismatch { .. }
    ));
    // Far from every support point: an answer from the nearest cells, and a kernel weight
    // that says so.
    let q = QuantizedPolicy::<2, 1>::load(FIXED).unwrap();
    let (out, trace) = q.evaluate_traced(&[0.0, 400.0]).unwrap();
    assert!(trace.nearest && trace.points > 0, "{trace:?}");
    assert!(
        out.kernel_weight < 1e-6 && out.mean[0].abs() <= 5.0,
        "{out:?}"
    );
    assert!(q.evaluate(&[f32::NAN, 0.0]).is_err());
}

/// Loads `bytes` as a fixed-point policy; one that loads evaluates to finite, in-bounds
/// actions near and far.
fn load(bytes: &[u8]) -> Result<(), SnapshotError> {
    let p = QuantizedPolicy::<2, 1>::load(bytes)?;
    for s in [
        [0.0f32, 0.0],
        [3.0, -7.0],
        [-1.0, 40.0],
        [1e30, -1e30],
        [3.1, 0.5],
    ] {
        let out = p.evaluate(&s).expect("finite state");
        let (lo, hi) = (p.params().action_low[0], p.params().action_high[0]);
        assert!(out.mean[0] >= lo && out.mean[0] <= hi, "{out:?}");
        assert!(
            out.std[0].is_finite() && out.kernel_weight.is_finite(),
            "{out:?}"
        );
    }
    Ok(())
}

/// `payload` framed as a fixed-point snapshot with a valid header and CRC.
fn frame(payload: &[u8]) -> Vec<u8> {
    let mut b = vec![0u8; payload.len() + HEADER_LEN + TRAILER_LEN];
    b[HEADER_LEN..HEADER_LEN + payload.len()].copy_from_slice(payload);
    let n = snapshot::seal(&mut b, payload.len(), FLAG_QUANTIZED).unwrap();
    b.truncate(n);
    b
}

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
fn truncated_and_bit_flipped_fixed_point_snapshots_are_rejected() {
    load(FIXED).unwrap();
    for n in 0..FIXED.len() {
        assert!(load(&FIXED[..n]).is_err(), "truncation to {n}");
    }
    let mut b = FIXED.to_vec();
    for i in 0..b.len() {
        for bit in 0..8 {
            b[i] ^= 1 << bit;
            assert!(load(&b).is_err(), "flip of byte {i} bit {bit}");
            b[i] ^= 1 << bit;
        }
    }
}

#[test]
fn reframed_fixed_point_mutations_reach_the_validators_and_never_panic() {
    let body = &FIXED[HEADER_LEN..FIXED.len() - TRAILER_LEN];
    assert_eq!(frame(body), FIXED, "framing reproduces the fixture");
    let mut rng = SplitMix(11);
    let (mut loaded, mut kinds) = (0usize, std::collections::BTreeMap::<String, usize>::new());
    for k in 0..40_000 {
        let mut b = body.to_vec();
        match k % 4 {
            0 => {
                for _ in 0..1 + rng.next() % 4 {
                    let i = (rng.next() as usize) % b.len();
                    b[i] = rng.next() as u8;
                }
            }
            1 => {
                let i = (rng.next() as usize) % 96;
                b[i] = rng.next() as u8;
            }
            2 => {
                // A 2-byte code or a 4-byte value replaced.
                let i = (rng.next() as usize) % (b.len() - 4);
                let v: [u8; 4] = match rng.next() % 4 {
                    0 => f32::NAN.to_le_bytes(),
                    1 => (rng.next() as u32 % 70_000).to_le_bytes(),
                    2 => (-(rng.next() as f32 % 1e6)).to_le_bytes(),
                    _ => (rng.next() as u32).to_le_bytes(),
                };
                let n = if rng.next() & 1 == 0 { 2 } else { 4 };
                b[i..i + n].copy_from_slice(&v[..n]);
            }
            _ => {
                let n = (rng.next() as usize) % b.len();
                b.truncate(n);
            }
        }
        match load(&frame(&b)) {
            Ok(()) => loaded += 1,
            Err(e) => {
                let name = format!("{e:?}");
                *kinds
                    .entry(name.split([' ', '(']).next().unwrap().to_string())
                    .or_default() += 1;
            }
        }
    }
    println!("loaded {loaded}, rejected by kind {kinds:?}");
    // The mutations reach the validators: more than the decoder rejects them.
    for kind in ["Decode", "CodeOutOfRange", "PointInWrongCell", "NonFinite"] {
        assert!(kinds.contains_key(kind), "{kind} never hit: {kinds:?}");
    }
    assert!(loaded > 0, "some mutations are valid policies");
}

/// The fixture's payload with `edit` applied, re-encoded and framed.
fn edited(edit: impl FnOnce(&mut QuantPayload<'_>, &mut Vec<Vec<u8>>)) -> Vec<u8> {
    let body = &FIXED[HEADER_LEN..FIXED.len() - TRAILER_LEN];
    let mut p = quant::decode(body).unwrap();
    let mut store = Vec::new();
    edit(&mut p, &mut store);
    let mut out = vec![0u8; quant::encoded_len(&p)];
    let n = quant::encode(&p, &mut out).unwrap();
    out.truncate(n);
    out
}

fn err(bytes: Vec<u8>) -> SnapshotError {
    QuantizedPolicy::<2, 1>::load(&bytes).unwrap_err()
}

#[test]
fn bad_scales_are_rejected_each_with_its_own_error() {
    // A leaked array outlives the payload that borrows it.
    let f32s = |v: &[f32]| -> F32s<'static> {
        F32s(Box::leak(
            v.iter()
                .flat_map(|x| x.to_le_bytes())
                .collect::<Vec<u8>>()
                .into_boxed_slice(),
        ))
    };
    let u32s = |v: &[u32]| -> U32s<'static> {
        U32s(Box::leak(
            v.iter()
                .flat_map(|x| x.to_le_bytes())
                .collect::<Vec<u8>>()
                .into_boxed_slice(),
        ))
    };
    let base = quant::parse(FIXED).unwrap();
    let step: Vec<f32> = base.state_step.iter().collect();
    let cases: Vec<(Vec<u8>, SnapshotError)> = vec![
        (
            edited(|p, _| p.state_step = f32s(&[step[0], 0.0])),
            SnapshotError::NonPositive {
                field: "state_step",
            },
        ),
        (
            edited(|p, _| p.state_step = f32s(&[step[0], f32::NAN])),
            SnapshotError::NonFinite {
                field: "state_step",
            },
        ),
        (
            edited(|p, _| p.state_step = f32s(&[step[0], 1e6])),
            SnapshotError::BadScale {
                field: "state_step",
            },
        ),
        (
            edited(|p, _| p.state_step = f32s(&[step[0] * 1.01, step[1]])),
            SnapshotError::BadScale {
                field: "angle_step",
            },
        ),
        (
            edited(|p, _| p.log_weight_step = 0),
            SnapshotError::BadScale {
                field: "log_weight_step",
            },
        ),
        (
            edited(|p, _| p.log_weight_step = 1 << 20),
            SnapshotError::BadScale {
                field: "log_weight_step",
            },
        ),
        (
            edited(|p, _| p.cutoff = 40.0),
            SnapshotError::BadScale { field: "cutoff" },
        ),
        (
            edited(|p, _| p.log_weight_offset = f32::INFINITY),
            SnapshotError::NonFinite {
                field: "log_weight_offset",
            },
        ),
        (
            edited(|p, _| p.action_step = f32s(&[-1.0])),
            SnapshotError::NonPositive {
                field: "action_step",
            },
        ),
        (
            edited(|p, _| p.residual_step = f32s(&[0.0])),
            SnapshotError::NonPositive {
                field: "residual_step",
            },
        ),
        (
            edited(|p, _| {
                let w: Vec<u32> = p.codes_per_cell.iter().collect();
                p.codes_per_cell = u32s(&[w[0] * 2, w[1]]);
            }),
            SnapshotError::BadGrid { field: "codes" },
        ),
        (
            edited(|p, _| p.cell_count = u32s(&[0, 1])),
            SnapshotError::BadGrid { field: "codes" },
        ),
    ];
    for (bytes, expected) in cases {
        assert_eq!(err(bytes), expected);
    }
    // A point's code moved out of its cell, and past the grid.
    let body = &FIXED[HEADER_LEN..FIXED.len() - TRAILER_LEN];
    let p = quant::decode(body).unwrap();
    let at = p.points.0.as_ptr() as usize - body.as_ptr() as usize;
    let mut b = body.to_vec();
    b[at + 2..at + 4].copy_from_slice(&65_535u16.to_le_bytes());
    let e = err(frame(&b));
    assert!(
        matches!(
            e,
            SnapshotError::CodeOutOfRange { point: 0 }
                | SnapshotError::PointInWrongCell { point: 0 }
        ),
        "{e:?}"
    );
    let mut b = body.to_vec();
    b[at..at + 2].copy_from_slice(&(p.points.get(0).unwrap() ^ 0x4000).to_le_bytes());
    assert_eq!(err(frame(&b)), SnapshotError::PointInWrongCell { point: 0 });
    for e in [
        SnapshotError::Quantized,
        SnapshotError::NotQuantized,
        SnapshotError::BadScale { field: "x" },
    ] {
        let m = e.to_string();
        assert!(!m.is_empty() && !m.contains('\n'), "{m}");
    }
}
