//! Fixed-point snapshots ([`lawer_shared::quant`]): a [`LawerPolicy`] quantized to 16-bit
//! codes with one scale per dimension, what `lawer compact --quantize` writes.
//!
//! The quantization starts from the values the `f32` snapshot holds (so the fixed-point policy
//! is measured against the `f32` policy it came from), and every choice is the widest the
//! format allows: state codes span each dim's grid with `floor(65536 / cells)` codes per cell
//! (the pendulum's angle: a code is 0.0027 degrees), log weights are `i16` codes of an
//! integer Q24 step over their range, actions `i16` codes over the bounds, squared residuals
//! `u16` codes over their range. The codes are computed by the loader's own
//! [`Geometry`](lawer_shared::quant::eval::Geometry), so every point lands in the cell the
//! loader checks.

use super::{angle_mask, clip, index, le_f32, le_u32, TRAINER};
use crate::policy::LawerPolicy;
use lawer_shared::quant::{self, QuantPayload, U16s, MAX_LOG_WEIGHT_STEP, MAX_POINTS};
use lawer_shared::snapshot::{self, F32s, Identity, U32s, DEFAULT_CUTOFF};

/// Largest magnitude of a signed code.
const CODE_MAX: f64 = 32_767.0;

impl<const S: usize, const A: usize> LawerPolicy<S, A> {
    /// The fixed-point snapshot of this policy, or why it cannot be one (too many support
    /// points, log weights spread too far, a scale out of the format's range). A catch
    /// travels as it is (`f32` values after the payload): the runtime applies it to the
    /// fixed-point mean with the `f32` code.
    pub fn to_quantized_snapshot(&self) -> Result<Vec<u8>, String> {
        let kernel = &self.params.kernel;
        let scale: [f32; S] = std::array::from_fn(|k| kernel.scale[k] as f32);
        let states: Vec<[f32; S]> = self
            .support
            .iter()
            .map(|p| p.state.map(|x| x as f32))
            .collect();
        let grid = index::grid_for(&states, &scale, kernel.angle, DEFAULT_CUTOFF);
        let (per_cell, origin, step) = state_scales(&grid, &kernel.angle);
        let sc = self.value_scales()?;
        let (low, high) = (self.params.action_low, self.params.action_high);
        let mask = angle_mask(&kernel.angle);
        let bandwidth = le_f32(kernel.scale.iter().map(|s| s * s));
        let (lo_b, hi_b, sigma) = (le_f32(low), le_f32(high), le_f32(self.params.sigma_init));
        let (origin_b, step_b) = (le_f32(origin), le_f32(step));
        let (count_b, per_cell_b) = (le_u32(grid.count), le_u32(per_cell));
        let (a_off_b, a_step_b, r_step_b) =
            (le_f32(sc.a_offset), le_f32(sc.a_step), le_f32(sc.r_step));
        let catch = self.catch_bytes();
        let mut payload = QuantPayload {
            task: self.task.code(),
            state_dim: S as u8,
            action_dim: A as u8,
            angle_mask: mask,
            ridge: self.params.ridge as f32,
            alpha0: self.params.alpha0 as f32,
            cutoff: DEFAULT_CUTOFF,
            bandwidth: F32s(&bandwidth),
            action_low: F32s(&lo_b),
            action_high: F32s(&hi_b),
            sigma_init: F32s(&sigma),
            state_origin: F32s(&origin_b),
            state_step: F32s(&step_b),
            cell_count: U32s(&count_b),
            codes_per_cell: U32s(&per_cell_b),
            cell_start: U32s(&[]),
            log_weight_offset: sc.lnu_offset as f32,
            log_weight_step: sc.lnu_step,
            action_offset: F32s(&a_off_b),
            action_step: F32s(&a_step_b),
            residual_step: F32s(&r_step_b),
            points: U16s(&[]),
            identity: Identity {
                trainer: TRAINER,
                settings: clip(&self.settings, snapshot::MAX_IDENTITY_LEN),
            },
            catch: catch.as_ref().map(|c| c.section()),
        };
        let geo = payload.geometry::<S>().map_err(|e| e.to_string())?;
        // Codes by the loader's function; the cell of a point is its codes over per_cell.
        let codes: Vec<[u16; S]> = states
            .iter()
            .map(|s| {
                std::array::from_fn(|k| {
                    let top = (grid.count[k] * per_cell[k] - 1) as i32;
                    geo.code(k, s[k]).clamp(0, top) as u16
                })
            })
            .collect();
        let (start, points) = self.records(&codes, &grid.count, &per_cell, &sc);
        let starts = le_u32(start);
        let point_bytes: Vec<u8> = points.iter().flat_map(|c| c.to_le_bytes()).collect();
        payload.cell_start = U32s(&starts);
        payload.points = U16s(&point_bytes);
        let mut out = vec![0u8; quant::encoded_len(&payload)];
        let n = quant::encode(&payload, &mut out).map_err(|e| e.to_string())?;
        out.truncate(n);
        // What the loader will say, said now.
        quant::parse(&out)
            .map_err(|e| format!("the fixed-point snapshot does not validate: {e}"))?;
        Ok(out)
    }
}

/// The scales of the values other than the states.
struct Scales<const A: usize> {
    /// Every support point's `ln u` as the f32 snapshot holds it.
    lnu: Vec<f64>,
    lnu_offset: f64,
    lnu_step: u32,
    a_offset: [f64; A],
    a_step: [f64; A],
    r_step: [f64; A],
}

impl<const S: usize, const A: usize> LawerPolicy<S, A> {
    /// Log weights: an integer Q24 step over their range, centred; actions: `i16` codes over
    /// the bounds; squared residuals: `u16` codes over their range.
    fn value_scales(&self) -> Result<Scales<A>, String> {
        let m = self.support.len();
        if m > MAX_POINTS {
            return Err(format!(
                "{m} support points: a fixed-point snapshot holds at most {MAX_POINTS} (compact it first, --budget)"
            ));
        }
        let f = |x: f64| f64::from(x as f32);
        // Log weights: an integer Q24 step over the range, centred.
        let lnu: Vec<f64> = self.support.iter().map(|p| f(p.log_weight)).collect();
        let (lo, hi) = lnu
            .iter()
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
                (a.min(x), b.max(x))
            });
        let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) };
        let lnu_offset = f(0.5 * (lo + hi));
        let lnu_step = ((0.5 * (hi - lo) * f64::from(1u32 << 24) / CODE_MAX).ceil() as u32).max(1);
        if lnu_step > MAX_LOG_WEIGHT_STEP {
            return Err(format!(
                "log weights span {:.1}: a fixed-point snapshot holds a span of at most 128",
                hi - lo
            ));
        }
        let (low, high) = (self.params.action_low, self.params.action_high);
        let a_offset: [f64; A] = std::array::from_fn(|k| f(0.5 * (low[k] + high[k])));
        let a_step: [f64; A] =
            std::array::from_fn(|k| f(((high[k] - low[k]) / (2.0 * CODE_MAX)).max(1e-30)));
        let r_step: [f64; A] = std::array::from_fn(|k| {
            let max = self
                .support
                .iter()
                .map(|p| f(p.residual[k]))
                .fold(0.0, f64::max);
            f((max / 65_535.0).max(1e-30))
        });
        Ok(Scales {
            lnu,
            lnu_offset,
            lnu_step,
            a_offset,
            a_step,
            r_step,
        })
    }
}

impl<const S: usize, const A: usize> LawerPolicy<S, A> {
    /// The records in cell order and the cell table, from the state codes and the scales.
    fn records(
        &self,
        codes: &[[u16; S]],
        count: &[u32; S],
        per_cell: &[u32; S],
        sc: &Scales<A>,
    ) -> (Vec<u32>, Vec<u16>) {
        let f = |x: f64| f64::from(x as f32);
        let cell_of = |c: &[u16; S]| {
            (0..S).fold(0usize, |cell, k| {
                cell * count[k] as usize + (u32::from(c[k]) / per_cell[k]) as usize
            })
        };
        let cells: usize = count.iter().map(|&c| c as usize).product();
        let mut order: Vec<usize> = (0..codes.len()).collect();
        order.sort_by_key(|&j| cell_of(&codes[j]));
        let mut start = vec![0u32; cells + 1];
        for c in codes {
            start[cell_of(c) + 1] += 1;
        }
        for c in 0..cells {
            start[c + 1] += start[c];
        }
        let signed = |x: f64| x.round().clamp(-CODE_MAX, CODE_MAX) as i16 as u16;
        let mut points = Vec::with_capacity(codes.len() * (S + 1 + 2 * A));
        for &j in &order {
            let p = &self.support[j];
            points.extend(codes[j]);
            points.push(signed(
                (sc.lnu[j] - sc.lnu_offset) * f64::from(1u32 << 24) / f64::from(sc.lnu_step),
            ));
            points.extend((0..A).map(|k| signed((f(p.action[k]) - sc.a_offset[k]) / sc.a_step[k])));
            points.extend((0..A).map(|k| {
                (f(p.residual[k]) / sc.r_step[k])
                    .round()
                    .clamp(0.0, 65_535.0) as u16
            }));
        }
        (start, points)
    }
}

/// Per state dim: codes per cell (the most that fit 16 bits), the value of code 0 and the
/// step (an angle's codes close the circle).
fn state_scales<const S: usize>(
    grid: &lawer_shared::grid::Grid<S>,
    angle: &[bool; S],
) -> ([u32; S], [f64; S], [f64; S]) {
    let per_cell: [u32; S] = std::array::from_fn(|k| 65_536 / grid.count[k].max(1));
    let origin: [f64; S] = std::array::from_fn(|k| f64::from(grid.origin[k]));
    let step: [f64; S] = std::array::from_fn(|k| {
        let codes = f64::from(grid.count[k] * per_cell[k]);
        if angle[k] {
            2.0 * std::f64::consts::PI / codes
        } else {
            f64::from(grid.width[k]) / f64::from(per_cell[k])
        }
    });
    (per_cell, origin, step)
}
