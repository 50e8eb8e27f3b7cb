//! The catch in a fixed-point snapshot (fixtures/pendulum-catch.lawer and its fixed-point
//! copy, `lawer fixtures --catch-only`): the fixed-point policy carries the f32 snapshot's
//! catch to the bit, applies it with the same f32 code (inside the box its mean is the f32
//! policy's, outside it the catch-free fixed-point fixture's), flies to its recorded return,
//! and a catch that does not frame or validate is refused.

use lawer_runtime::{Policy, QuantizedPolicy, SnapshotError};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::quant;
use lawer_shared::snapshot::{self, F32s, FLAG_CATCH, FLAG_QUANTIZED, HEADER_LEN, TRAILER_LEN};
use lawer_shared::Task;

const F32_CATCH: &[u8] = include_bytes!("../../fixtures/pendulum-catch.lawer");
const FIXED_CATCH: &[u8] = include_bytes!("../../fixtures/quantized/pendulum-catch.lawer");
const FIXED_CATCH_RETURN: &str = include_str!("../../fixtures/quantized/pendulum-catch.return.txt");
const F32_CATCH_RETURN: &str = include_str!("../../fixtures/pendulum-catch.return.txt");
const FIXED: &[u8] = include_bytes!("../../fixtures/quantized/pendulum.lawer");

#[test]
fn the_fixed_point_copy_carries_the_f32_catch() {
    let f = Policy::<2, 1>::load(F32_CATCH).unwrap();
    let q = QuantizedPolicy::<2, 1>::load(FIXED_CATCH).unwrap();
    assert_eq!(f.catch(), q.catch());
    assert!(q.catch().is_some());
    let frame = snapshot::frame(FIXED_CATCH).unwrap();
    assert!(frame.quantized && frame.catch);
    // The catch-free fixture has none.
    assert!(QuantizedPolicy::<2, 1>::load(FIXED)
        .unwrap()
        .catch()
        .is_none());
}

#[test]
fn inside_the_box_the_mean_is_the_f32_feedback_and_outside_the_fixture_mean() {
    let f = Policy::<2, 1>::load(F32_CATCH).unwrap();
    let q = QuantizedPolicy::<2, 1>::load(FIXED_CATCH).unwrap();
    let plain = QuantizedPolicy::<2, 1>::load(FIXED).unwrap();
    let law = *q.catch().unwrap();
    let (mut inside, mut outside) = (0, 0);
    for i in 0..41 {
        for j in 0..41 {
            let s = [-0.6 + 1.2 * i as f32 / 40.0, -2.0 + 4.0 * j as f32 / 40.0];
            let out = q.evaluate(&s).unwrap();
            let without = plain.evaluate(&s).unwrap();
            if law.acts(q.params(), &s) {
                inside += 1;
                // The same f32 code on the same f32 state: bit-identical.
                assert_eq!(out.mean, f.evaluate(&s).unwrap().mean, "{s:?}");
                let a = law.action(&s)[0].clamp(-5.0, 5.0);
                assert_eq!(out.mean[0], a, "{s:?}");
            } else {
                outside += 1;
                assert_eq!(out.mean, without.mean, "{s:?}");
            }
            // The std and kernel weight are eq. 15's either way.
            assert_eq!(
                (out.std, out.kernel_weight),
                (without.std, without.kernel_weight)
            );
        }
    }
    assert!(
        inside > 100 && outside > 100,
        "{inside} inside, {outside} outside"
    );
}

/// One episode from the bottom, as `lawer run` and the firmware fly it.
fn fly(mut act: impl FnMut(&[f32; 2]) -> f32) -> (f64, usize) {
    let task = Pendulum::STANDARD;
    let mut s = task.fixed_start();
    let (mut total, mut upright) = (0.0, 0);
    for _ in 0..task.episode_steps() {
        let a = act(&[s[0] as f32, s[1] as f32]);
        let step = task.step(&s, &[f64::from(a)]);
        total += step.reward;
        s = step.next;
        upright = if task.at_goal(&s) { upright + 1 } else { 0 };
    }
    (total, upright)
}

#[test]
fn both_catch_fixtures_fly_to_their_recorded_returns_and_the_catch_acts() {
    for (bytes, recorded, fixed) in [
        (F32_CATCH, F32_CATCH_RETURN, false),
        (FIXED_CATCH, FIXED_CATCH_RETURN, true),
    ] {
        let recorded: f64 = recorded.trim().parse().unwrap();
        let mut acted = 0;
        let (total, upright) = if fixed {
            let q = QuantizedPolicy::<2, 1>::load(bytes).unwrap();
            fly(|s| {
                acted += usize::from(q.catch().unwrap().acts(q.params(), s));
                q.evaluate(s).unwrap().mean[0]
            })
        } else {
            let p = Policy::<2, 1>::load(bytes).unwrap();
            fly(|s| {
                acted += usize::from(p.catch().unwrap().acts(p.params(), s));
                p.evaluate(s).unwrap().mean[0]
            })
        };
        assert!(
            ((total - recorded) / recorded).abs() < 1e-9,
            "{total} vs {recorded}"
        );
        assert!(
            upright >= 25 && acted >= 25,
            "upright {upright}, the catch acted {acted}"
        );
    }
}

/// The fixed-point catch fixture's body split into the payload and the catch section.
fn parts() -> (&'static [u8], &'static [u8]) {
    let body = &FIXED_CATCH[HEADER_LEN..FIXED_CATCH.len() - TRAILER_LEN];
    let payload_len = body.len() - (FIXED_CATCH.len() - FIXED.len());
    body.split_at(payload_len)
}

fn framed(body: &[u8], flags: u16) -> Vec<u8> {
    let mut b = vec![0u8; body.len() + HEADER_LEN + TRAILER_LEN];
    b[HEADER_LEN..HEADER_LEN + body.len()].copy_from_slice(body);
    let n = snapshot::seal(&mut b, body.len(), flags).unwrap();
    b.truncate(n);
    b
}

#[test]
fn a_catch_that_does_not_frame_or_validate_is_refused() {
    let (payload, section) = parts();
    let load = |b: &[u8]| QuantizedPolicy::<2, 1>::load(b).map(|_| ());
    // The split is right: payload + section under both flags is the fixture.
    assert_eq!(
        framed(&[payload, section].concat(), FLAG_QUANTIZED | FLAG_CATCH),
        FIXED_CATCH
    );
    // The flag without the section, and the section without the flag.
    assert_eq!(
        load(&framed(payload, FLAG_QUANTIZED | FLAG_CATCH)),
        Err(SnapshotError::Decode)
    );
    assert!(matches!(
        load(&framed(&[payload, section].concat(), FLAG_QUANTIZED)),
        Err(SnapshotError::TrailingBytes { .. })
    ));
    // A catch with a bad radius or a non-finite gain, re-encoded with a valid CRC.
    let mut p = quant::parse(FIXED_CATCH).unwrap();
    let base = p.catch.unwrap();
    let zero: Vec<u8> = [0.0f32, 1.0].iter().flat_map(|x| x.to_le_bytes()).collect();
    let nan: Vec<u8> = [f32::NAN, 1.0]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    let short: Vec<u8> = 1.0f32.to_le_bytes().to_vec();
    for (edit, expected) in [
        (
            0,
            SnapshotError::NonPositive {
                field: "catch radius",
            },
        ),
        (
            1,
            SnapshotError::NonFinite {
                field: "catch gain",
            },
        ),
        (
            2,
            SnapshotError::BadArrayLength {
                field: "catch centre",
                expected: 2,
                found: 1,
            },
        ),
    ] {
        let mut c = base;
        match edit {
            0 => c.radius = F32s(&zero),
            1 => c.gain = F32s(&nan),
            _ => c.centre = F32s(&short),
        }
        p.catch = Some(c);
        let mut out = vec![0u8; quant::encoded_len(&p)];
        let n = quant::encode(&p, &mut out).unwrap();
        assert_eq!(load(&out[..n]), Err(expected));
    }
    // And the f32 loader still refuses a fixed-point catch snapshot as fixed point.
    assert_eq!(
        Policy::<2, 1>::load(FIXED_CATCH).map(|_| ()),
        Err(SnapshotError::Quantized)
    );
}
