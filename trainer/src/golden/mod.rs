//! Golden vectors of any snapshot for the target's self-test ([`lawer_runtime::selftest`],
//! C `lawer_selftest`): states, and the host's outputs at them.
//!
//! For an `f32` snapshot the outputs are the trainer's `f64` evaluation of eq. 15
//! ([`LawerPolicy::evaluate_within`], `f64`) with the
//! snapshot's values and its cut-off, the catch applied where it has one: the runtime's
//! arithmetic is what is measured. For a fixed-point snapshot they are the host's run of the
//! same integer code ([`lawer_runtime::QuantizedPolicy`]): a target must reproduce it.
//!
//! States: each near a support point drawn at random (uniform within one kernel width
//! `D^-1/2` per dim), or the caller's. A state where some support point's scaled distance
//! lies within 1e-3 of the cut-off (where `f32` and `f64` could count it differently), or
//! where no point is within it (the nearest-cell fallback), is not checkable to the `f32`
//! tolerance and is left out (drawn states are redrawn; given ones are counted as dropped).

use crate::policy::LawerPolicy;
use lawer_runtime::selftest::Tolerance;
use lawer_runtime::QuantizedPolicy;
use lawer_shared::policy::{Cutoff, PolicyOutput, RELATIVE_LOG_CUTOFF};
use lawer_shared::snapshot::{self, SnapshotError};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// How close to the cut-off (relative) a support point's scaled distance may be at a golden
/// state.
pub const EDGE: f64 = 1e-3;
/// With a catch, one drawn golden state in this many is drawn in its box.
pub const CATCH_SHARE: usize = 4;

/// Golden vectors of one snapshot.
#[derive(Clone, Debug, PartialEq)]
pub struct GoldenSet {
    /// The snapshot's content digest.
    pub digest: [u8; 32],
    /// Whether it is fixed point.
    pub fixed_point: bool,
    /// State and action dims.
    pub dims: (usize, usize),
    /// `high - low` per action component.
    pub action_range: Vec<f32>,
    /// The tolerance the target must meet.
    pub tolerance: Tolerance,
    /// The states.
    pub states: Vec<Vec<f32>>,
    /// Mean, std (per action component) and kernel weight at each.
    pub outputs: Vec<Output>,
    /// Given states left out (not checkable, see the module docs).
    pub dropped: usize,
}

/// The host's mean, std (per action component) and kernel weight at one state.
pub type Output = (Vec<f32>, Vec<f32>, f32);

/// Where the golden states come from.
#[derive(Clone, Debug, PartialEq)]
pub enum States {
    /// `n` states near support points drawn with `seed`.
    Drawn {
        /// How many.
        n: usize,
        /// The seed of the draw.
        seed: u64,
    },
    /// These states (each of `S` values).
    Given(Vec<Vec<f64>>),
}

/// Why no golden vectors could be made.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum GoldenError {
    /// The snapshot does not load.
    Snapshot(SnapshotError),
    /// A given state has the wrong number of values or a non-finite one.
    BadState(usize),
    /// The snapshot has no support to draw states near, or no state is checkable.
    NoStates,
}

impl std::fmt::Display for GoldenError {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        match self {
            GoldenError::Snapshot(e) => write!(f, "{e}"),
            GoldenError::BadState(i) => {
                write!(f, "state {i}: wrong number of values or not finite")
            }
            GoldenError::NoStates => f.write_str(
                "no checkable state: the snapshot has no support, or every given state is at the \
                 cut-off's edge or outside the data",
            ),
        }
    }
}

/// The golden vectors of `bytes` (a snapshot with `S` state and `A` action dims).
pub fn golden<const S: usize, const A: usize>(
    bytes: &[u8],
    states: &States,
) -> Result<GoldenSet, GoldenError> {
    let frame = snapshot::frame(bytes).map_err(GoldenError::Snapshot)?;
    if frame.quantized {
        fixed_point::<S, A>(bytes, states)
    } else {
        float::<S, A>(bytes, states)
    }
}

fn float<const S: usize, const A: usize>(
    bytes: &[u8],
    states: &States,
) -> Result<GoldenSet, GoldenError> {
    let runtime = lawer_runtime::Policy::<S, A>::load(bytes).map_err(GoldenError::Snapshot)?;
    let policy = LawerPolicy::<S, A>::from_snapshot(bytes).map_err(GoldenError::Snapshot)?;
    let cut = f64::from(runtime.cutoff());
    let support: Vec<[f64; S]> = policy.support.iter().map(|p| p.state).collect();
    let widths = policy.params.kernel.scale.map(|x| 1.0 / x);
    let checkable = |s: &[f64; S]| {
        if near_catch_edge(&policy, s) {
            return false;
        }
        let mut within = false;
        for p in &support {
            let d2 = policy
                .params
                .kernel
                .distance2(&policy.params.kernel.scaled_difference(p, s));
            if (d2 - cut).abs() <= EDGE * cut {
                return false;
            }
            within |= d2 <= cut;
        }
        within
    };
    let evaluate = |s: &[f64; S]| {
        let out = evaluate_cut(&policy, s, cut);
        (
            out.mean.map(|x| x as f32),
            out.std.map(|x| x as f32),
            out.kernel_weight as f32,
        )
    };
    let catch_box = policy.catch.as_ref().map(|c| (c.centre, c.radius));
    let (chosen, dropped) = choose(states, &support, &widths, catch_box, checkable)?;
    let (lo, hi) = (policy.params.action_low, policy.params.action_high);
    Ok(GoldenSet {
        digest: runtime.content_digest(),
        fixed_point: false,
        dims: (S, A),
        action_range: (0..A).map(|k| (hi[k] - lo[k]) as f32).collect(),
        tolerance: Tolerance::F32,
        outputs: chosen.iter().map(|s| to_vecs(evaluate(s))).collect(),
        states: chosen
            .iter()
            .map(|s| s.map(|x| x as f32).to_vec())
            .collect(),
        dropped,
    })
}

/// Whether `s` is within [`EDGE`] (relative) of a decision of the policy's catch: a face of
/// its box or, for a gated law, an action bound of its feedback. There the `f64` host and an
/// `f32` target may decide differently, and a golden state would test the rounding.
fn near_catch_edge<const S: usize, const A: usize>(
    policy: &LawerPolicy<S, A>,
    s: &[f64; S],
) -> bool {
    let Some(law) = &policy.catch else {
        return false;
    };
    let d = law.deviation(s);
    let face = d
        .iter()
        .zip(&law.radius)
        .any(|(d, r)| (d.abs() - r).abs() <= EDGE * r);
    let (lo, hi) = (policy.params.action_low, policy.params.action_high);
    let a = law.action(s);
    let bound = law.unsaturated
        && (0..A).any(|k| {
            let range = hi[k] - lo[k];
            (a[k] - lo[k]).abs() <= EDGE * range || (a[k] - hi[k]).abs() <= EDGE * range
        });
    face || bound
}

/// Eq. 15 in `f64` over the support points within squared scaled distance `cut`, as the
/// runtime counts them, then the catch where the policy has one.
pub fn evaluate_cut<const S: usize, const A: usize>(
    policy: &LawerPolicy<S, A>,
    s: &[f64; S],
    cut: f64,
) -> PolicyOutput<f64, A> {
    let cutoff = Cutoff {
        distance2: cut,
        relative_log: f64::from(RELATIVE_LOG_CUTOFF),
    };
    policy.evaluate_within(s, &cutoff)
}

fn fixed_point<const S: usize, const A: usize>(
    bytes: &[u8],
    states: &States,
) -> Result<GoldenSet, GoldenError> {
    let policy = QuantizedPolicy::<S, A>::load(bytes).map_err(GoldenError::Snapshot)?;
    let payload = policy.payload();
    let rec = payload.record_len();
    let support: Vec<[f64; S]> = (0..payload.support_len())
        .map(|j| {
            std::array::from_fn(|k| {
                let code = payload.points.get(j * rec + k).unwrap_or(0);
                let (o, st) = (
                    payload.state_origin.get(k).unwrap_or(0.0),
                    payload.state_step.get(k).unwrap_or(1.0),
                );
                f64::from(o) + f64::from(code) * f64::from(st)
            })
        })
        .collect();
    let params = policy.params();
    let widths = params.kernel.scale.map(|x| 1.0 / f64::from(x));
    // The same integer code on every target: no state is at an edge it could round across,
    // but the nearest-cell fallback is left out as for f32.
    let checkable = |s: &[f64; S]| {
        let state = s.map(|x| x as f32);
        policy
            .evaluate_traced(&state)
            .is_ok_and(|(_, trace)| !trace.nearest)
    };
    let catch_box = policy
        .catch()
        .map(|c| (c.centre.map(f64::from), c.radius.map(f64::from)));
    let (chosen, dropped) = choose(states, &support, &widths, catch_box, checkable)?;
    let mut outputs = Vec::with_capacity(chosen.len());
    for s in &chosen {
        let out = policy
            .evaluate(&s.map(|x| x as f32))
            .map_err(|_| GoldenError::NoStates)?;
        outputs.push(to_vecs((out.mean, out.std, out.kernel_weight)));
    }
    let (lo, hi) = (params.action_low, params.action_high);
    Ok(GoldenSet {
        digest: policy.content_digest(),
        fixed_point: true,
        dims: (S, A),
        action_range: (0..A).map(|k| hi[k] - lo[k]).collect(),
        tolerance: Tolerance::FIXED_POINT,
        outputs,
        states: chosen
            .iter()
            .map(|s| s.map(|x| x as f32).to_vec())
            .collect(),
        dropped,
    })
}

fn to_vecs<const A: usize>(o: ([f32; A], [f32; A], f32)) -> Output {
    (o.0.to_vec(), o.1.to_vec(), o.2)
}

/// The golden states: drawn near `support` (within `widths` per dim) until `n` are
/// checkable, or the given ones that are (and how many were not). With a catch (its box's
/// centre and half widths), one drawn state in [`CATCH_SHARE`] is uniform in its box, so the
/// self-test checks the feedback too (the box is small against the data: drawn near the
/// support alone, 1 of the pendulum catch fixture's 256 states fell in it). States are
/// rounded to `f32` first: what the target is given.
fn choose<const S: usize>(
    states: &States,
    support: &[[f64; S]],
    widths: &[f64; S],
    catch_box: Option<([f64; S], [f64; S])>,
    checkable: impl Fn(&[f64; S]) -> bool,
) -> Result<(Vec<[f64; S]>, usize), GoldenError> {
    let as_f32 = |s: [f64; S]| s.map(|x| f64::from(x as f32));
    let chosen = match states {
        States::Given(given) => {
            let mut out = Vec::new();
            for (i, s) in given.iter().enumerate() {
                let s: [f64; S] = s
                    .as_slice()
                    .try_into()
                    .map_err(|_| GoldenError::BadState(i))?;
                if s.iter()
                    .any(|x| !(x.is_finite() && x.abs() < f64::from(f32::MAX)))
                {
                    return Err(GoldenError::BadState(i));
                }
                let s = as_f32(s);
                if checkable(&s) {
                    out.push(s);
                }
            }
            let dropped = given.len() - out.len();
            (out, dropped)
        }
        States::Drawn { n, seed } => {
            let mut rng = ChaCha8Rng::seed_from_u64(*seed);
            let mut out = Vec::with_capacity(*n);
            let mut tries = 0usize;
            while out.len() < *n && !support.is_empty() && tries < 100 * n.max(&1) {
                tries += 1;
                let (p, w) = match catch_box {
                    Some((c, r)) if tries.is_multiple_of(CATCH_SHARE) => (c, r),
                    _ => (support[rng.gen_range(0..support.len())], *widths),
                };
                let s = as_f32(std::array::from_fn(|k| {
                    p[k] + w[k] * rng.gen_range(-1.0..1.0)
                }));
                if checkable(&s) {
                    out.push(s);
                }
            }
            (out, 0)
        }
    };
    if chosen.0.is_empty() {
        return Err(GoldenError::NoStates);
    }
    Ok(chosen)
}

pub mod emit;

impl GoldenSet {
    /// The states and expected outputs as the runtime's types, `None` if the dims are not
    /// `S` and `A`.
    pub fn runtime_parts<const S: usize, const A: usize>(
        &self,
    ) -> Option<(Vec<[f32; S]>, Vec<lawer_runtime::selftest::Expected<A>>)> {
        if self.dims != (S, A) {
            return None;
        }
        let states = self
            .states
            .iter()
            .map(|s| s.as_slice().try_into().ok())
            .collect::<Option<Vec<[f32; S]>>>()?;
        let expected = self
            .outputs
            .iter()
            .map(|(m, sd, w)| {
                Some(lawer_runtime::selftest::Expected {
                    mean: m.as_slice().try_into().ok()?,
                    std: sd.as_slice().try_into().ok()?,
                    kernel_weight: *w,
                })
            })
            .collect::<Option<Vec<_>>>()?;
        Some((states, expected))
    }

    /// The runtime's [`lawer_runtime::Golden`] over `parts` (from [`Self::runtime_parts`]).
    pub fn as_runtime<'g, const S: usize, const A: usize>(
        &self,
        parts: &'g (Vec<[f32; S]>, Vec<lawer_runtime::selftest::Expected<A>>),
    ) -> lawer_runtime::Golden<'g, S, A> {
        lawer_runtime::Golden {
            digest: self.digest,
            fixed_point: self.fixed_point,
            tolerance: self.tolerance,
            action_range: std::array::from_fn(|k| self.action_range.get(k).copied().unwrap_or(1.0)),
            states: &parts.0,
            expected: &parts.1,
        }
    }
}
