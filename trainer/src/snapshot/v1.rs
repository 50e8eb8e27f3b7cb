//! Reading format 1 (lawer before the spatial index), so that `lawer upgrade` and every host
//! command that reads a policy into the trainer accept old snapshots.
//!
//! Format 1: `"LAWR"`, version `1` (u16), payload length (u32), the postcard [`PayloadV1`],
//! CRC-32 of everything before it. Its payload had the support as four separate arrays.

use crate::policy::LawerPolicy;
use lawer_shared::kernel::Kernel;
use lawer_shared::policy::{PolicyParams, SupportPoint};
use lawer_shared::snapshot::{F32s, SnapshotError, MAGIC, MAX_SNAPSHOT_LEN};
use lawer_shared::TaskId;
use serde::Deserialize;

const HEADER_LEN: usize = 10;
const CRC: crc::Crc<u32> = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC);

/// The payload of format 1.
#[derive(Deserialize)]
struct PayloadV1<'a> {
    task: u8,
    state_dim: u8,
    action_dim: u8,
    angle_mask: u16,
    ridge: f32,
    alpha0: f32,
    #[serde(borrow)]
    bandwidth: F32s<'a>,
    #[serde(borrow)]
    action_low: F32s<'a>,
    #[serde(borrow)]
    action_high: F32s<'a>,
    #[serde(borrow)]
    sigma_init: F32s<'a>,
    #[serde(borrow)]
    states: F32s<'a>,
    #[serde(borrow)]
    actions: F32s<'a>,
    #[serde(borrow)]
    log_weights: F32s<'a>,
    #[serde(borrow)]
    residuals: F32s<'a>,
}

/// Whether `bytes` claim to be a format-1 snapshot.
pub fn is_v1(bytes: &[u8]) -> bool {
    bytes.len() >= 6 && bytes[..4] == MAGIC && bytes[4..6] == 1u16.to_le_bytes()
}

fn array<const N: usize>(a: &F32s<'_>, field: &'static str) -> Result<[f64; N], SnapshotError> {
    if a.len() != N || !a.is_whole() {
        return Err(SnapshotError::BadArrayLength {
            field,
            expected: N,
            found: a.len(),
        });
    }
    let mut out = [0.0; N];
    for (o, v) in out.iter_mut().zip(a.iter()) {
        if !v.is_finite() {
            return Err(SnapshotError::NonFinite { field });
        }
        *o = f64::from(v);
    }
    Ok(out)
}

/// The framed payload of a format-1 snapshot, its framing and CRC checked.
fn payload(bytes: &[u8]) -> Result<PayloadV1<'_>, SnapshotError> {
    if bytes.len() > MAX_SNAPSHOT_LEN {
        return Err(SnapshotError::TooLarge { len: bytes.len() });
    }
    if bytes.len() < HEADER_LEN + 4 {
        return Err(SnapshotError::Truncated {
            expected: HEADER_LEN + 4,
            actual: bytes.len(),
        });
    }
    let len = u32::from_le_bytes([bytes[6], bytes[7], bytes[8], bytes[9]]) as usize;
    let expected = HEADER_LEN.saturating_add(len).saturating_add(4);
    if bytes.len() != expected {
        return Err(if bytes.len() < expected {
            SnapshotError::Truncated {
                expected,
                actual: bytes.len(),
            }
        } else {
            SnapshotError::TrailingBytes {
                extra: bytes.len() - expected,
            }
        });
    }
    let end = HEADER_LEN + len;
    let t = &bytes[end..];
    let stored = u32::from_le_bytes([t[0], t[1], t[2], t[3]]);
    let computed = CRC.checksum(&bytes[..end]);
    if stored != computed {
        return Err(SnapshotError::BadCrc { stored, computed });
    }
    postcard::from_bytes(&bytes[HEADER_LEN..end]).map_err(|_| SnapshotError::Decode)
}

/// The task code and dims of a format-1 snapshot.
pub fn shape(bytes: &[u8]) -> Result<(u8, usize, usize), SnapshotError> {
    let p = payload(bytes)?;
    Ok((p.task, p.state_dim as usize, p.action_dim as usize))
}

/// Reads a format-1 snapshot into an `f64` policy (the format 2 writer validates the rest).
pub fn read<const S: usize, const A: usize>(
    bytes: &[u8],
) -> Result<LawerPolicy<S, A>, SnapshotError> {
    let p = payload(bytes)?;
    let found = (p.state_dim as usize, p.action_dim as usize);
    if found != (S, A) {
        return Err(SnapshotError::DimensionMismatch {
            expected: (S, A),
            found,
        });
    }
    let angle = std::array::from_fn(|k| k < 16 && (p.angle_mask >> k) & 1 == 1);
    let bandwidth = array::<S>(&p.bandwidth, "bandwidth")?;
    if bandwidth.iter().any(|&d| d <= 0.0) {
        return Err(SnapshotError::NonPositive { field: "bandwidth" });
    }
    let params = PolicyParams {
        kernel: Kernel::from_bandwidth(&bandwidth, angle),
        ridge: f64::from(p.ridge),
        action_low: array(&p.action_low, "action_low")?,
        action_high: array(&p.action_high, "action_high")?,
        sigma_init: array(&p.sigma_init, "sigma_init")?,
        alpha0: f64::from(p.alpha0),
    };
    let m = p.log_weights.len();
    // Every array exactly as long as M records need: extra values are not dropped silently.
    for (a, field, per) in [
        (&p.log_weights, "log_weights", 1),
        (&p.states, "states", S),
        (&p.actions, "actions", A),
        (&p.residuals, "residuals", A),
    ] {
        if !a.is_whole() || a.len() != m * per {
            return Err(SnapshotError::BadArrayLength {
                field,
                expected: m * per,
                found: a.len(),
            });
        }
    }
    let value = |a: &F32s<'_>, i: usize, field| match a.get(i) {
        Some(v) if v.is_finite() => Ok(f64::from(v)),
        Some(_) => Err(SnapshotError::NonFinite { field }),
        None => Err(SnapshotError::BadArrayLength {
            field,
            expected: i + 1,
            found: a.len(),
        }),
    };
    let mut support = Vec::with_capacity(m);
    for j in 0..m {
        let mut point = SupportPoint {
            state: [0.0; S],
            action: [0.0; A],
            log_weight: value(&p.log_weights, j, "log_weights")?,
            residual: [0.0; A],
        };
        for k in 0..S {
            point.state[k] = value(&p.states, j * S + k, "states")?;
        }
        for k in 0..A {
            point.action[k] = value(&p.actions, j * A + k, "actions")?;
            point.residual[k] = value(&p.residuals, j * A + k, "residuals")?;
        }
        support.push(point);
    }
    let policy = LawerPolicy {
        params,
        support,
        task: TaskId::from_code(p.task).ok_or(SnapshotError::UnknownTask(p.task))?,
        settings: "upgraded from format 1".to_string(),
        catch: None,
    };
    // Format 1 had no validator of its own: the policy must pass every check of the current
    // format (finite values, positive ridge and kernels, ordered bounds, angles in range)
    // before anything reads it, as the runtime would demand of its upgraded bytes.
    policy.try_snapshot()?;
    Ok(policy)
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Serialize;

    /// Format 1's payload as old lawer wrote it.
    #[derive(Serialize)]
    struct Written<'a> {
        task: u8,
        state_dim: u8,
        action_dim: u8,
        angle_mask: u16,
        ridge: f32,
        alpha0: f32,
        arrays: [F32s<'a>; 8],
    }

    fn frame(body: &[u8]) -> Vec<u8> {
        let mut out = MAGIC.to_vec();
        out.extend(1u16.to_le_bytes());
        out.extend((body.len() as u32).to_le_bytes());
        out.extend(body);
        let crc = CRC.checksum(&out);
        out.extend(crc.to_le_bytes());
        out
    }

    /// Structure-aware fuzzing of the format-1 reader (issue 36): one field or array of a
    /// valid 2 x 1 snapshot set to an edge value, or payload bytes changed, re-framed with a
    /// valid CRC. Every input is refused with an error or read into a policy whose snapshot
    /// the runtime loads and evaluates to a finite action within its bounds; none panics.
    #[test]
    fn mutated_format_1_snapshots_are_refused_or_fly() {
        let edges = [
            0.0f32,
            -0.0,
            -1.0,
            1e-45,
            1e38,
            -1e38,
            f32::NAN,
            f32::INFINITY,
            7.0,
        ];
        let mut rng = 0x2545_f491_4f6c_dd1du64;
        let mut next = |n: usize| {
            rng ^= rng << 13;
            rng ^= rng >> 7;
            rng ^= rng << 17;
            (rng % n as u64) as usize
        };
        let (mut loaded, mut refused) = (0, 0);
        for _ in 0..3000 {
            let m = 1 + next(12);
            let mut values: Vec<Vec<f32>> = vec![
                vec![30.0, 3.0],
                vec![-2.0],
                vec![2.0],
                vec![2.0],
                (0..2 * m).map(|i| (i as f32 * 0.7).sin() * 3.0).collect(),
                vec![0.5; m],
                vec![0.1; m],
                vec![0.01; m],
            ];
            let (mut ridge, mut alpha0, mut dims) = (0.01f32, 3.0f32, (2u8, 1u8));
            match next(4) {
                0 => {
                    let a = next(8);
                    let len = values[a].len();
                    if next(3) == 0 {
                        values[a].truncate(next(len + 1));
                    } else {
                        values[a][next(len)] = edges[next(edges.len())];
                    }
                }
                1 => ridge = edges[next(edges.len())],
                2 => alpha0 = edges[next(edges.len())],
                _ => dims = (next(4) as u8, next(3) as u8),
            }
            let bytes: Vec<Vec<u8>> = values
                .iter()
                .map(|v| v.iter().flat_map(|x| x.to_le_bytes()).collect())
                .collect();
            let arrays = std::array::from_fn(|i| F32s(&bytes[i]));
            let written = Written {
                task: 1,
                state_dim: dims.0,
                action_dim: dims.1,
                angle_mask: 1,
                ridge,
                alpha0,
                arrays,
            };
            let mut body = postcard::to_allocvec(&written).unwrap();
            if next(4) == 0 {
                let i = next(body.len());
                body[i] = next(256) as u8;
            }
            let Ok(policy) = read::<2, 1>(&frame(&body)) else {
                refused += 1;
                continue;
            };
            let snap = policy.try_snapshot().expect("read validated it");
            let rt = lawer_runtime::Policy::<2, 1>::load(&snap).expect("the runtime loads it");
            for s in [[0.0f32, 0.0], [3.0, -40.0], [1e30, 3e38]] {
                let out = rt.evaluate(&s).expect("finite state");
                let (lo, hi) = (rt.params().action_low[0], rt.params().action_high[0]);
                assert!(out.mean[0] >= lo && out.mean[0] <= hi && out.std[0].is_finite());
            }
            loaded += 1;
        }
        assert!(
            loaded > 300 && refused > 300,
            "{loaded} loaded, {refused} refused"
        );
    }
}
