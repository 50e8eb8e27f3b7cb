//! Every way a snapshot can be wrong gives its own error; a good one loads and evaluates.

use lawer_runtime::{Policy, SnapshotError};
use lawer_shared::snapshot::{encode, encoded_len, F32s, Payload};

struct Arrays {
    bandwidth: Vec<u8>,
    low: Vec<u8>,
    high: Vec<u8>,
    sigma: Vec<u8>,
    states: Vec<u8>,
    actions: Vec<u8>,
    logw: Vec<u8>,
    res: Vec<u8>,
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn arrays(m: usize) -> Arrays {
    let states: Vec<f32> = (0..m).flat_map(|j| [j as f32 * 0.1 - 0.5, 0.2]).collect();
    let actions: Vec<f32> = (0..m).map(|j| (j as f32 * 0.1 - 0.5) * -2.0).collect();
    Arrays {
        bandwidth: f32s(&[30.0, 3.0]),
        low: f32s(&[-5.0]),
        high: f32s(&[5.0]),
        sigma: f32s(&[5.0]),
        states: f32s(&states),
        actions: f32s(&actions),
        logw: f32s(&vec![0.5; m]),
        res: f32s(&vec![0.01; m]),
    }
}

fn payload(a: &Arrays) -> Payload<'_> {
    Payload {
        task: 1,
        state_dim: 2,
        action_dim: 1,
        angle_mask: 1,
        ridge: 0.01,
        alpha0: 3.0,
        bandwidth: F32s(&a.bandwidth),
        action_low: F32s(&a.low),
        action_high: F32s(&a.high),
        sigma_init: F32s(&a.sigma),
        states: F32s(&a.states),
        actions: F32s(&a.actions),
        log_weights: F32s(&a.logw),
        residuals: F32s(&a.res),
    }
}

fn bytes(p: &Payload<'_>) -> Vec<u8> {
    let mut out = vec![0; encoded_len(p)];
    let n = encode(p, &mut out).unwrap();
    assert_eq!(n, out.len());
    out
}

fn err_of(q: Payload<'_>) -> SnapshotError {
    load(&bytes(&q)).unwrap_err()
}

fn load(b: &[u8]) -> Result<Policy<2, 1, 16>, SnapshotError> {
    Policy::<2, 1, 16>::load(b)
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
    // A corrupted length prefix.
    let mut bad = good.clone();
    bad[6] = bad[6].wrapping_add(3);
    assert!(matches!(load(&bad), Err(SnapshotError::Truncated { .. })));
    bad[6] = bad[6].wrapping_sub(6);
    assert!(matches!(
        load(&bad),
        Err(SnapshotError::TrailingBytes { .. })
    ));
}

/// Re-frames arbitrary payload bytes with a correct header and CRC.
fn frame(body: &[u8]) -> Vec<u8> {
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);
    let mut out = b"LAWR".to_vec();
    out.extend_from_slice(&1u16.to_le_bytes());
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
    let body = &good[10..good.len() - 4];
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
        let mut s = a.states.clone();
        s[4..8].copy_from_slice(&f32::INFINITY.to_le_bytes());
        s
    };
    assert_eq!(
        {
            let mut q = p;
            q.states = F32s(&inf_state);
            err_of(q)
        },
        SnapshotError::NonFinite { field: "states" }
    );
    let short = &a.actions[..8];
    assert!(matches!(
        {
            let mut q = p;
            q.actions = F32s(short);
            err_of(q)
        },
        SnapshotError::BadArrayLength {
            field: "actions",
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

    // Caller-dependent checks.
    let good = bytes(&p);
    assert_eq!(
        Policy::<4, 1, 16>::load(&good).unwrap_err(),
        SnapshotError::DimensionMismatch {
            expected: (4, 1),
            found: (2, 1)
        }
    );
    assert_eq!(
        Policy::<2, 1, 3>::load(&good).unwrap_err(),
        SnapshotError::CapacityExceeded {
            needed: 4,
            capacity: 3
        }
    );
    // A failed load_into leaves the policy empty.
    let mut pol = Policy::<2, 1, 16>::load(&good).unwrap();
    assert!(pol.load_into(&good[..20]).is_err());
    assert_eq!(pol.support_len(), 0);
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
