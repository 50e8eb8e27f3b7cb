//! What the runtime's test files share: the arrays of a valid 2 x 1 snapshot and its
//! encoding.
#![allow(dead_code)]

use lawer_shared::snapshot::{encode, encoded_len, F32s, Identity, Index, Payload, U32s};

/// The arrays a [`Payload`] borrows, as little-endian bytes.
pub struct Arrays {
    pub bandwidth: Vec<u8>,
    pub low: Vec<u8>,
    pub high: Vec<u8>,
    pub sigma: Vec<u8>,
    pub points: Vec<u8>,
    pub origin: Vec<u8>,
    pub width: Vec<u8>,
    pub count: Vec<u8>,
    pub starts: Vec<u8>,
}

pub fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

pub fn u32s(v: &[u32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// `m` support points on a line (state, ln u, action, residual records) in a grid of one cell.
pub fn arrays(m: usize) -> Arrays {
    let points: Vec<f32> = (0..m)
        .flat_map(|j| {
            let s = j as f32 * 0.1 - 0.5;
            [s, 0.2, 0.5, -2.0 * s, 0.01]
        })
        .collect();
    Arrays {
        bandwidth: f32s(&[30.0, 3.0]),
        low: f32s(&[-5.0]),
        high: f32s(&[5.0]),
        sigma: f32s(&[5.0]),
        points: f32s(&points),
        origin: f32s(&[-std::f32::consts::PI, 0.0]),
        width: f32s(&[2.0 * std::f32::consts::PI, 1.0]),
        count: u32s(&[1, 1]),
        starts: u32s(&[0, m as u32]),
    }
}

pub fn payload(a: &Arrays) -> Payload<'_> {
    Payload {
        task: 1,
        state_dim: 2,
        action_dim: 1,
        angle_mask: 1,
        ridge: 0.01,
        alpha0: 3.0,
        cutoff: 25.0,
        bandwidth: F32s(&a.bandwidth),
        action_low: F32s(&a.low),
        action_high: F32s(&a.high),
        sigma_init: F32s(&a.sigma),
        index: Index {
            origin: F32s(&a.origin),
            width: F32s(&a.width),
            count: U32s(&a.count),
            cell_start: U32s(&a.starts),
        },
        points: F32s(&a.points),
        identity: Identity {
            trainer: "test",
            settings: "",
        },
        catch: None,
    }
}

pub fn bytes(p: &Payload<'_>) -> Vec<u8> {
    let mut out = vec![0; encoded_len(p)];
    let n = encode(p, &mut out).unwrap();
    assert_eq!(n, out.len());
    out
}
