//! The fuzzer's inputs: seeds (synthetic valid snapshots of any shape) and the mutations
//! that reach past the CRC (decoded fields set to edge values, payload bytes, header fields,
//! signature trailers), each re-framed with a valid length and CRC.

use lawer_shared::snapshot::{
    self, encode, encoded_len, F32s, Identity, Index, Payload, U32s, FLAG_SIGNED, HEADER_LEN,
    TRAILER_LEN,
};

/// SplitMix64: a small, seedable generator, one per input.
pub(crate) struct Rng(pub(crate) u64);

impl Rng {
    pub(crate) fn next(&mut self) -> u64 {
        self.0 = self.0.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = self.0;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        z ^ (z >> 31)
    }
    pub(crate) fn below(&mut self, n: usize) -> usize {
        (self.next() % n.max(1) as u64) as usize
    }
}

pub(crate) fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// A valid snapshot of `s` state and `a` action dims: `m` points in a one-cell grid.
pub(crate) fn synthetic(s: usize, a: usize, m: usize) -> Vec<u8> {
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
        catch: None,
    };
    let mut out = vec![0; encoded_len(&p)];
    let n = encode(&p, &mut out).expect("synthetic snapshot encodes");
    out.truncate(n);
    out
}

/// The payload bytes of a framed snapshot.
pub(crate) fn payload_of(bytes: &[u8]) -> &[u8] {
    snapshot::frame(bytes).expect("seed is valid").payload
}

/// `payload` framed with a valid length and CRC, optionally flagged signed with `trailer`.
pub(crate) fn reframe(payload: &[u8], trailer: Option<&[u8]>) -> Vec<u8> {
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

pub(crate) const EDGE_F32: [f32; 12] = [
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
pub(crate) const EDGE_U32: [u32; 9] = [0, 1, 2, 15, 16, 17, 65_535, 65_537, u32::MAX];

pub(crate) fn edge_f32(rng: &mut Rng) -> f32 {
    if rng.below(4) == 0 {
        f32::from_bits(rng.next() as u32)
    } else {
        EDGE_F32[rng.below(EDGE_F32.len())]
    }
}

pub(crate) fn edge_u32(rng: &mut Rng) -> u32 {
    if rng.below(4) == 0 {
        rng.next() as u32 % 70_000
    } else {
        EDGE_U32[rng.below(EDGE_U32.len())]
    }
}

/// One 4-byte value of `arr` replaced, or the array cut or grown by a value.
pub(crate) fn mutate_array(arr: &[u8], rng: &mut Rng, as_u32: bool) -> Vec<u8> {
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
pub(crate) fn mutate_field(seed: &Payload<'_>, rng: &mut Rng) -> Vec<u8> {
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
pub(crate) fn mutate(seed: &[u8], decoded: &Payload<'_>, rng: &mut Rng) -> Vec<u8> {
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
