//! The fixed-point side of the fuzzer: byte mutations of the fixed-point fixture's payload
//! (random bytes, a 16-bit code or a 32-bit scale replaced by an edge value, truncation),
//! re-framed with the fixed-point flag and a valid CRC, loaded by `QuantizedPolicy` and
//! evaluated near, far and at huge states.

use crate::mutate::{payload_of, Rng, EDGE_F32};
use lawer_runtime::{QuantizedPolicy, SnapshotError};
use lawer_shared::quant;
use lawer_shared::snapshot::{self, FLAG_QUANTIZED, HEADER_LEN, TRAILER_LEN};

/// The fixed-point fixture.
pub(crate) const FIXED: &[u8] = include_bytes!("../../../fixtures/quantized/pendulum.lawer");

/// A mutated, re-framed copy of [`FIXED`].
pub(crate) fn mutate_fixed(rng: &mut Rng) -> Vec<u8> {
    if rng.below(3) == 0 {
        return extremes(rng);
    }
    let mut b = payload_of(FIXED).to_vec();
    match rng.below(4) {
        0 => {
            for _ in 0..1 + rng.below(4) {
                let i = rng.below(b.len());
                b[i] = rng.next() as u8;
            }
        }
        1 => {
            let i = rng.below(b.len() - 2);
            let v = [0u16, 1, 0x7FFF, 0x8000, 0xFFFF][rng.below(5)];
            b[i..i + 2].copy_from_slice(&v.to_le_bytes());
        }
        2 => {
            let i = rng.below(b.len() - 4);
            let v = EDGE_F32[rng.below(EDGE_F32.len())];
            b[i..i + 4].copy_from_slice(&v.to_le_bytes());
        }
        _ => b.truncate(rng.below(b.len())),
    }
    let mut out = vec![0u8; HEADER_LEN + b.len() + TRAILER_LEN];
    out[HEADER_LEN..HEADER_LEN + b.len()].copy_from_slice(&b);
    let n = snapshot::seal(&mut out, b.len(), FLAG_QUANTIZED).expect("fits");
    out.truncate(n);
    out
}

/// [`FIXED`] with its fixed-point sums pushed to the validator's extremes: the largest log
/// weight step, some `ln u` codes set to -32768, 32767 or random values, sometimes the
/// largest cut-off. Valid, so it loads; then evaluated like every input.
fn extremes(rng: &mut Rng) -> Vec<u8> {
    let mut p = quant::parse(FIXED).expect("the fixture loads");
    let mut points = p.points.0.to_vec();
    let record = 2 * p.record_len();
    let lnu = 2 * p.state_dim as usize;
    for _ in 0..1 + rng.below(64) {
        let j = rng.below(points.len() / record);
        let v = [0x8000u16, 0x7FFF, rng.next() as u16][rng.below(3)];
        points[j * record + lnu..j * record + lnu + 2].copy_from_slice(&v.to_le_bytes());
    }
    p.points = quant::U16s(&points);
    p.log_weight_step = quant::MAX_LOG_WEIGHT_STEP >> rng.below(3);
    if rng.below(2) == 0 {
        p.cutoff = quant::MAX_CUTOFF;
    }
    let mut out = vec![0u8; quant::encoded_len(&p)];
    let n = quant::encode(&p, &mut out).expect("fits");
    out.truncate(n);
    out
}

/// Loads a fixed-point snapshot and evaluates what loads; panics only on a real bug.
pub(crate) fn exercise_fixed(bytes: &[u8]) -> Result<(), SnapshotError> {
    let p = QuantizedPolicy::<2, 1>::load(bytes)?;
    let worst = p.worst_case(crate::WORST_CASE_BUDGET);
    for s in [
        [0.0f32, 0.0],
        [0.3, 0.3],
        [-40.0, 40.0],
        [1e30, -1e30],
        [3e38, -3e38],
    ] {
        let (out, trace) = p.evaluate_traced(&s).expect("finite state evaluates");
        assert!(
            trace.cells <= worst.cells as usize && trace.points <= worst.points as usize,
            "evaluation beyond the stated worst case: {trace:?} > {worst:?}"
        );
        let (lo, hi) = (p.params().action_low[0], p.params().action_high[0]);
        assert!(out.mean[0] >= lo && out.mean[0] <= hi, "mean out of bounds");
        assert!(
            out.std[0].is_finite() && out.std[0] >= 0.0,
            "std {}",
            out.std[0]
        );
        assert!(out.kernel_weight >= 0.0, "weight {}", out.kernel_weight);
    }
    assert!(p.evaluate(&[f32::NAN; 2]).is_err(), "NaN state accepted");
    Ok(())
}
