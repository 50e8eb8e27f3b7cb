//! Every way a snapshot can be wrong gives its own error; a good one loads and evaluates.

use lawer_runtime::{Policy, SnapshotError};
use lawer_shared::snapshot::{F32s, Identity, Index, Payload, U32s};

mod common;
use common::{arrays, bytes, f32s, payload, u32s};

fn err_of(q: Payload<'_>) -> SnapshotError {
    load(&bytes(&q)).unwrap_err()
}

fn load(b: &[u8]) -> Result<Policy<'_, 2, 1>, SnapshotError> {
    Policy::<2, 1>::load(b)
}

#[test]
fn a_good_snapshot_loads_and_evaluates() {
    let a = arrays(10);
    let b = bytes(&payload(&a));
    let p = load(&b).unwrap();
    assert_eq!(p.support_len(), 10);
    assert_eq!(p.task(), lawer_shared::TaskId::Pendulum);
    let out = p.evaluate(&[0.0, 0.2]).unwrap();
    // Support actions follow a = -2 s: the local linear fit reproduces it.
    assert!(out.mean[0].abs() < 0.05, "{out:?}");
    assert!(out.kernel_weight > 1.0);
    let out = p.evaluate(&[0.2, 0.2]).unwrap();
    assert!((out.mean[0] + 0.4).abs() < 0.05, "{out:?}");
    assert!(p.evaluate(&[f32::NAN, 0.0]).is_err());
    assert!(p.evaluate(&[0.0, f32::INFINITY]).is_err());
}

#[test]
fn framing_errors_are_distinct() {
    let a = arrays(4);
    let good = bytes(&payload(&a));
    assert!(matches!(
        load(&good[..2]),
        Err(SnapshotError::Truncated { .. })
    ));
    assert!(matches!(
        load(&good[..good.len() - 1]),
        Err(SnapshotError::Truncated { .. })
    ));
    let mut bad = good.clone();
    bad[0] = b'X';
    assert_eq!(load(&bad).unwrap_err(), SnapshotError::BadMagic);
    let mut bad = good.clone();
    bad[4] = 9;
    assert_eq!(load(&bad).unwrap_err(), SnapshotError::UnknownVersion(9));
    let mut bad = good.clone();
    bad.push(0);
    assert_eq!(
        load(&bad).unwrap_err(),
        SnapshotError::TrailingBytes { extra: 1 }
    );
    let mut bad = good.clone();
    let mid = bad.len() / 2;
    bad[mid] ^= 0x10;
    assert!(matches!(load(&bad), Err(SnapshotError::BadCrc { .. })));
    // Header flags this build does not know (bits 0, signed, 1, fixed point, 2, catch, and
    // 3, the catch's gate, are defined; 3 without 2 is not).
    for flags in [16u16, 0x8000, 8, 9, 10, 11] {
        let mut bad = good.clone();
        bad[6..8].copy_from_slice(&flags.to_le_bytes());
        assert_eq!(
            load(&bad).unwrap_err(),
            SnapshotError::UnsupportedFlags(flags)
        );
    }
    // Bit 1: a fixed-point payload, which this loader refuses by name.
    let mut fixed = good.clone();
    let body =
        fixed.len() - lawer_shared::snapshot::HEADER_LEN - lawer_shared::snapshot::TRAILER_LEN;
    lawer_shared::snapshot::seal(&mut fixed, body, lawer_shared::snapshot::FLAG_QUANTIZED).unwrap();
    assert_eq!(load(&fixed).unwrap_err(), SnapshotError::Quantized);
    // The signed flag without its 96-byte trailer: the length says what is missing.
    let mut bad = good.clone();
    bad[6] = 1;
    assert_eq!(
        load(&bad).unwrap_err(),
        SnapshotError::Truncated {
            expected: good.len() + 96,
            actual: good.len()
        }
    );
    // A corrupted length prefix.
    let mut bad = good.clone();
    bad[8] = bad[8].wrapping_add(3);
    assert!(matches!(load(&bad), Err(SnapshotError::Truncated { .. })));
    bad[8] = bad[8].wrapping_sub(6);
    assert!(matches!(
        load(&bad),
        Err(SnapshotError::TrailingBytes { .. })
    ));
}

/// Re-frames arbitrary payload bytes with a correct header and CRC.
fn frame(body: &[u8]) -> Vec<u8> {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut out = b"LAWR".to_vec();
    out.extend_from_slice(&2u16.to_le_bytes());
    out.extend_from_slice(&0u16.to_le_bytes());
    out.extend_from_slice(&(body.len() as u32).to_le_bytes());
    out.extend_from_slice(body);
    let c = crc.checksum(&out);
    out.extend_from_slice(&c.to_le_bytes());
    out
}

#[test]
fn payload_errors_are_distinct() {
    let a = arrays(4);
    let good = bytes(&payload(&a));
    let body = &good[12..good.len() - 4];
    // Undecodable payload (cut short inside) and left-over payload bytes.
    assert_eq!(
        load(&frame(&body[..body.len() - 3])).unwrap_err(),
        SnapshotError::Decode
    );
    let mut longer = body.to_vec();
    longer.push(7);
    assert_eq!(
        load(&frame(&longer)).unwrap_err(),
        SnapshotError::TrailingBytes { extra: 1 }
    );

    let p = payload(&a);
    assert_eq!(
        {
            let mut q = p;
            q.task = 77;
            err_of(q)
        },
        SnapshotError::UnknownTask(77)
    );
    assert!(matches!(
        {
            let mut q = p;
            q.state_dim = 0;
            err_of(q)
        },
        SnapshotError::BadDimension {
            field: "state_dim",
            ..
        }
    ));
    assert!(matches!(
        {
            let mut q = p;
            q.action_dim = 200;
            err_of(q)
        },
        SnapshotError::BadDimension {
            field: "action_dim",
            ..
        }
    ));
    assert_eq!(
        {
            let mut q = p;
            q.ridge = f32::NAN;
            err_of(q)
        },
        SnapshotError::NonFinite { field: "ridge" }
    );
    assert_eq!(
        {
            let mut q = p;
            q.ridge = 0.0;
            err_of(q)
        },
        SnapshotError::NonPositive { field: "ridge" }
    );
    assert_eq!(
        {
            let mut q = p;
            q.alpha0 = -1.0;
            err_of(q)
        },
        SnapshotError::NonPositive { field: "alpha0" }
    );

    let neg_bw = f32s(&[30.0, -3.0]);
    assert_eq!(
        {
            let mut q = p;
            q.bandwidth = F32s(&neg_bw);
            err_of(q)
        },
        SnapshotError::NonPositive { field: "bandwidth" }
    );
    let inf_state = {
        let mut s = a.points.clone();
        s[4..8].copy_from_slice(&f32::INFINITY.to_le_bytes());
        s
    };
    assert_eq!(
        {
            let mut q = p;
            q.points = F32s(&inf_state);
            err_of(q)
        },
        SnapshotError::NonFinite { field: "points" }
    );
    let short = &a.points[..8];
    assert!(matches!(
        {
            let mut q = p;
            q.points = F32s(short);
            err_of(q)
        },
        SnapshotError::BadArrayLength {
            field: "points",
            ..
        }
    ));
    let bad_low = f32s(&[6.0]);
    assert_eq!(
        {
            let mut q = p;
            q.action_low = F32s(&bad_low);
            err_of(q)
        },
        SnapshotError::InvalidBounds
    );

    // The index.
    let two_cells = u32s(&[1, 2]);
    assert_eq!(
        {
            let mut q = p;
            q.index.count = U32s(&two_cells);
            err_of(q)
        },
        SnapshotError::BadArrayLength {
            field: "index cell_start",
            expected: 3,
            found: 2
        }
    );
    let starts = u32s(&[0, 3]);
    assert_eq!(
        {
            let mut q = p;
            q.index.cell_start = U32s(&starts);
            err_of(q)
        },
        SnapshotError::CellTableBounds
    );
    // Two cells along the second dim, the table claiming the first holds more than all.
    let (width2, starts2) = (f32s(&[2.0 * std::f32::consts::PI, 0.5]), u32s(&[0, 5, 4]));
    assert_eq!(
        {
            let mut q = p;
            q.index.count = U32s(&two_cells);
            q.index.width = F32s(&width2);
            q.index.cell_start = U32s(&starts2);
            err_of(q)
        },
        SnapshotError::CellTableUnordered { cell: 1 }
    );
    // Every point has state 0.2 along dim 1, so it lies in cell 0 of two cells 0.1 wide.
    let (width3, starts3) = (f32s(&[2.0 * std::f32::consts::PI, 0.1]), u32s(&[0, 0, 4]));
    assert_eq!(
        {
            let mut q = p;
            q.index.count = U32s(&two_cells);
            q.index.width = F32s(&width3);
            q.index.cell_start = U32s(&starts3);
            err_of(q)
        },
        SnapshotError::PointInWrongCell { point: 0 }
    );
    let half_circle = f32s(&[std::f32::consts::PI, 1.0]);
    assert_eq!(
        {
            let mut q = p;
            q.index.width = F32s(&half_circle);
            err_of(q)
        },
        SnapshotError::BadGrid {
            field: "angle cells"
        }
    );
    let zero_width = f32s(&[2.0 * std::f32::consts::PI, 0.0]);
    assert_eq!(
        {
            let mut q = p;
            q.index.width = F32s(&zero_width);
            err_of(q)
        },
        SnapshotError::BadGrid { field: "width" }
    );
    assert_eq!(
        {
            let mut q = p;
            q.cutoff = 0.0;
            err_of(q)
        },
        SnapshotError::NonPositive { field: "cutoff" }
    );

    // Caller-dependent checks.
    let good = bytes(&p);
    assert_eq!(
        Policy::<4, 1>::load(&good).unwrap_err(),
        SnapshotError::DimensionMismatch {
            expected: (4, 1),
            found: (2, 1)
        }
    );
}

/// 16 state dims, the width of the angle mask: the check shifts in 32 bits (it once
/// overflowed a `u16` shift, a panic with overflow checks on), so the top angle is accepted
/// and a bit past the dims is rejected.
#[test]
fn sixteen_state_dims_with_the_top_angle_load() {
    let s = 16;
    let point: Vec<f32> = (0..s)
        .map(|k| k as f32 * 0.01)
        .chain([0.0, 0.3, 0.01])
        .collect();
    let pi = std::f32::consts::PI;
    let origin: Vec<f32> = (0..s).map(|k| if k == 15 { -pi } else { 0.0 }).collect();
    let width: Vec<f32> = (0..s)
        .map(|k| if k == 15 { 2.0 * pi } else { 1.0 })
        .collect();
    let (points, origin, width) = (f32s(&point), f32s(&origin), f32s(&width));
    let (count, starts) = (u32s(&[1; 16]), u32s(&[0, 1]));
    let (bw, low, high, sigma) = (f32s(&[1.0; 16]), f32s(&[-1.0]), f32s(&[1.0]), f32s(&[1.0]));
    let mut p = Payload {
        task: 0,
        state_dim: 16,
        action_dim: 1,
        angle_mask: 0x8000,
        ridge: 0.01,
        alpha0: 3.0,
        cutoff: 25.0,
        bandwidth: F32s(&bw),
        action_low: F32s(&low),
        action_high: F32s(&high),
        sigma_init: F32s(&sigma),
        index: Index {
            origin: F32s(&origin),
            width: F32s(&width),
            count: U32s(&count),
            cell_start: U32s(&starts),
        },
        points: F32s(&points),
        identity: Identity {
            trainer: "test",
            settings: "",
        },
        catch: None,
    };
    let b = bytes(&p);
    let policy = Policy::<16, 1>::load(&b).expect("16 dims with the top angle load");
    let out = policy.evaluate(&[0.0; 16]).unwrap();
    assert!((out.mean[0] - 0.3).abs() < 1e-3, "{out:?}");
    p.state_dim = 15;
    assert!(matches!(
        Policy::<15, 1>::load(&bytes(&p)).unwrap_err(),
        SnapshotError::BadDimension {
            field: "angle_mask",
            ..
        }
    ));
}

#[test]
fn every_error_has_a_one_line_message() {
    let a = arrays(4);
    let good = bytes(&payload(&a));
    for b in [
        &good[..3],
        &good[..good.len() - 2],
        b"LAWQxxxxxxxxxxxxxxxx".as_slice(),
    ] {
        let msg = load(b).unwrap_err().to_string();
        assert!(!msg.is_empty() && !msg.contains('\n'), "{msg}");
    }
}

/// A catch section: box `|phi| <= 0.2, |phi'| <= 1` around upright, `a = 1 - 20 phi - 2 phi'`.
struct CatchArrays {
    centre: Vec<u8>,
    radius: Vec<u8>,
    gain: Vec<u8>,
    offset: Vec<u8>,
}

fn catch_arrays() -> CatchArrays {
    CatchArrays {
        centre: f32s(&[0.0, 0.0]),
        radius: f32s(&[0.2, 1.0]),
        gain: f32s(&[20.0, 2.0]),
        offset: f32s(&[1.0]),
    }
}

fn with_catch<'a>(p: Payload<'a>, c: &'a CatchArrays) -> Payload<'a> {
    Payload {
        catch: Some(lawer_shared::snapshot::CatchSection {
            centre: F32s(&c.centre),
            radius: F32s(&c.radius),
            gain: F32s(&c.gain),
            offset: F32s(&c.offset),
            unsaturated: false,
        }),
        ..p
    }
}

#[test]
fn a_catch_replaces_the_mean_inside_its_box_only() {
    let (a, c) = (arrays(10), catch_arrays());
    let plain_bytes = bytes(&payload(&a));
    let caught_bytes = bytes(&with_catch(payload(&a), &c));
    let (plain, caught) = (load(&plain_bytes).unwrap(), load(&caught_bytes).unwrap());
    assert!(plain.catch().is_none());
    let law = caught.catch().expect("the catch loads");
    assert_eq!(law.gain, [[20.0, 2.0]]);
    for s in [[0.05f32, 0.5], [-0.1, -0.2], [0.19, 0.0]] {
        let want = (1.0 - 20.0 * s[0] - 2.0 * s[1]).clamp(-5.0, 5.0);
        let (p, q) = (plain.evaluate(&s).unwrap(), caught.evaluate(&s).unwrap());
        assert!((q.mean[0] - want).abs() < 1e-5, "{s:?}: {q:?}");
        assert_eq!((q.std, q.kernel_weight), (p.std, p.kernel_weight));
        let e = caught.evaluate_exhaustive(&s).unwrap();
        assert!((e.mean[0] - want).abs() < 1e-5);
    }
    for s in [[0.21f32, 0.0], [0.0, 1.01], [3.0, 0.0]] {
        assert_eq!(
            plain.evaluate(&s).unwrap(),
            caught.evaluate(&s).unwrap(),
            "{s:?}"
        );
    }
}

#[test]
fn an_unsaturated_catch_acts_only_where_its_feedback_is_within_the_bounds() {
    use lawer_shared::snapshot::{self, FLAG_CATCH};
    let (a, c) = (arrays(10), catch_arrays());
    let mut gated = with_catch(payload(&a), &c);
    if let Some(section) = gated.catch.as_mut() {
        section.unsaturated = true;
    }
    let gated_bytes = bytes(&gated);
    let frame = snapshot::frame(&gated_bytes).unwrap();
    assert!(frame.catch && frame.unsaturated);
    let plain_bytes = bytes(&payload(&a));
    let plain = load(&plain_bytes).unwrap();
    let caught = load(&gated_bytes).unwrap();
    assert!(caught.catch().expect("the catch loads").unsaturated);
    // Inside the box, a = 1 - 20 phi - 2 phi' within the bounds +-5: the feedback.
    for s in [[0.19f32, 0.0], [-0.19, 1.0], [0.15, -0.5]] {
        let want = 1.0 - 20.0 * s[0] - 2.0 * s[1];
        assert!(want.abs() < 5.0);
        for q in [caught.evaluate(&s), caught.evaluate_exhaustive(&s)] {
            assert!((q.unwrap().mean[0] - want).abs() < 1e-5, "{s:?}");
        }
    }
    // Inside the box but beyond the bounds (6.8, 6): eq. 15, where the ungated law clips.
    let ungated_bytes = bytes(&with_catch(payload(&a), &c));
    let ungated = load(&ungated_bytes).unwrap();
    for s in [[-0.19f32, -1.0], [-0.2, -0.5]] {
        assert_eq!(plain.evaluate(&s).unwrap(), caught.evaluate(&s).unwrap());
        assert_eq!(ungated.evaluate(&s).unwrap().mean, [5.0]);
    }
    // The header bit is what carries the gate: cleared, the same body is the ungated law.
    let mut cleared = gated_bytes.clone();
    let body = cleared.len() - snapshot::HEADER_LEN - snapshot::TRAILER_LEN;
    snapshot::seal(&mut cleared, body, FLAG_CATCH).unwrap();
    assert_eq!(cleared, ungated_bytes);
}

#[test]
fn a_bad_catch_is_refused_and_never_dropped() {
    use lawer_shared::snapshot::{self, FLAG_CATCH, FLAG_QUANTIZED};
    let (a, c) = (arrays(4), catch_arrays());
    let good = bytes(&with_catch(payload(&a), &c));
    // Read without the catch flag's meaning, the body has trailing bytes.
    let frame = snapshot::frame(&good).unwrap();
    assert!(frame.catch);
    assert!(matches!(
        snapshot::decode(frame.payload),
        Err(SnapshotError::TrailingBytes { .. })
    ));
    // A catch with a fixed-point payload is a format (tests/tests/catch_fixed_point.rs), but
    // not this f32 body under that flag: the f32 loader refuses it by name, the fixed-point
    // one as undecodable.
    let mut both = good.clone();
    both[6..8].copy_from_slice(&(FLAG_CATCH | FLAG_QUANTIZED).to_le_bytes());
    let body = both.len() - snapshot::HEADER_LEN - snapshot::TRAILER_LEN;
    snapshot::seal(&mut both, body, FLAG_CATCH | FLAG_QUANTIZED).unwrap();
    assert_eq!(
        Policy::<2, 1>::load(&both).unwrap_err(),
        SnapshotError::Quantized
    );
    assert_eq!(
        lawer_runtime::QuantizedPolicy::<2, 1>::load(&both).unwrap_err(),
        SnapshotError::Decode
    );
    // Wrong lengths, non-positive radii and NaN gains each say which field.
    let zero = CatchArrays {
        radius: f32s(&[0.0, 1.0]),
        ..catch_arrays()
    };
    assert!(matches!(
        err_of(with_catch(payload(&a), &zero)),
        SnapshotError::NonPositive {
            field: "catch radius"
        }
    ));
    let short = CatchArrays {
        gain: f32s(&[20.0]),
        ..catch_arrays()
    };
    assert!(matches!(
        err_of(with_catch(payload(&a), &short)),
        SnapshotError::BadArrayLength {
            field: "catch gain",
            ..
        }
    ));
    let nan = CatchArrays {
        offset: f32s(&[f32::NAN]),
        ..catch_arrays()
    };
    assert!(matches!(
        err_of(with_catch(payload(&a), &nan)),
        SnapshotError::NonFinite {
            field: "catch offset"
        }
    ));
}
