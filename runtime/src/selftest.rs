//! Golden self-tests: a snapshot checked on its target against outputs the host computed
//! (`lawer golden SNAPSHOT --out DIR` writes them as JSON, a Rust `const` module of
//! [`Golden`] and a C header).
//!
//! Two checks, each failing with its own error:
//! - **identity**: the loaded snapshot's content digest is the one the vectors were made
//!   from. Any change of the policy (a support action moved by the smallest step, a kernel,
//!   a flag) fails here, whatever the states probe.
//! - **arithmetic**: at every golden state, the target's evaluation (mean action, std, total
//!   kernel weight) is within the tolerance of the host's. This catches what the digest
//!   cannot: a build that computes differently (fast-math, a soft-float library, a flash
//!   read error after the digest was taken, a miscompiled core).
//!
//! The host's outputs for an `f32` snapshot are the trainer's `f64` evaluation of eq. 15 with
//! the snapshot's values and cut-off ([`Tolerance::F32`]); for a fixed-point snapshot they are
//! the host's run of the same integer code ([`Tolerance::FIXED_POINT`], f32 rounding of the
//! conversions only). Golden states are chosen away from the cut-off's edge, where `f32` and
//! `f64` could count a point differently.

use crate::controller::Evaluate;
use crate::PolicyOutput;

/// How far a target's output may be from the host's, per golden state.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Tolerance {
    /// `|mean - expected|` at most this fraction of the action range, per component.
    pub mean: f32,
    /// `|std - expected|` at most this fraction of `std + sigma_floor`, where `sigma_floor`
    /// is `mean`'s fraction of the action range (a std near 0 is compared absolutely).
    pub std: f32,
    /// `|kernel weight - expected|` at most this fraction of `expected + 1e-6`.
    pub kernel_weight: f32,
}

impl Tolerance {
    /// `f32` evaluation against the trainer's `f64`: 2e-5 of the action range for the mean,
    /// 1e-4 relative for the std and the kernel weight. On the test snapshots (pendulum
    /// fixture, a `lawer fit` 4x2 custom policy) the measured worst cases are below a fifth
    /// of these (`tests/tests/selftest.rs` prints them); moving one support action by 1e-3 of
    /// its range moves the mean at states near it by more.
    pub const F32: Tolerance = Tolerance {
        mean: 2e-5,
        std: 1e-4,
        kernel_weight: 1e-4,
    };
    /// Fixed point against the host's run of the same integer code: only the conversions to
    /// `f32` at the end may round differently.
    pub const FIXED_POINT: Tolerance = Tolerance {
        mean: 1e-6,
        std: 1e-5,
        kernel_weight: 1e-5,
    };
}

/// The host's output at one golden state.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Expected<const A: usize> {
    /// Mean action.
    pub mean: [f32; A],
    /// Its standard deviation.
    pub std: [f32; A],
    /// Total kernel weight `sum_j w_j(s)`.
    pub kernel_weight: f32,
}

/// Golden vectors for one snapshot (`lawer golden` writes them as a `static`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Golden<'g, const S: usize, const A: usize> {
    /// The content digest of the snapshot they were made from.
    pub digest: [u8; 32],
    /// Whether that snapshot is fixed point.
    pub fixed_point: bool,
    /// The tolerance the target must meet.
    pub tolerance: Tolerance,
    /// Action range per component (`high - low`), the scale of the mean's tolerance.
    pub action_range: [f32; A],
    /// The golden states.
    pub states: &'g [[f32; S]],
    /// The host's output at each, in the same order.
    pub expected: &'g [Expected<A>],
}

/// What a passed self-test measured.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
pub struct Summary {
    /// States checked.
    pub states: usize,
    /// The largest mean error, as a fraction of the action range.
    pub worst_mean: f32,
    /// The largest std error, relative.
    pub worst_std: f32,
    /// The largest kernel-weight error, relative.
    pub worst_kernel_weight: f32,
}

/// Which output of a golden state is out of tolerance.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum Output {
    /// Action component `k` of the mean.
    Mean(usize),
    /// Action component `k` of the std.
    Std(usize),
    /// The total kernel weight.
    KernelWeight,
}

/// Why a self-test failed.
#[derive(Clone, Copy, Debug, PartialEq)]
#[cfg_attr(feature = "defmt", derive(defmt::Format))]
#[non_exhaustive]
pub enum SelftestError {
    /// The loaded snapshot is not the one the golden vectors were made from.
    OtherSnapshot {
        /// Its content digest.
        found: [u8; 32],
    },
    /// The golden vectors are malformed: `states` and `expected` differ in length, or none.
    Malformed,
    /// A golden state could not be evaluated.
    Eval {
        /// Index of the state.
        index: usize,
    },
    /// An output is out of tolerance.
    Mismatch {
        /// Index of the state.
        index: usize,
        /// Which output.
        output: Output,
        /// The host's value.
        expected: f32,
        /// The target's.
        found: f32,
    },
}

impl core::fmt::Display for SelftestError {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        match self {
            SelftestError::OtherSnapshot { .. } => {
                f.write_str("the snapshot is not the one the golden vectors were made from")
            }
            SelftestError::Malformed => f.write_str("golden vectors malformed (lengths differ)"),
            SelftestError::Eval { index } => write!(f, "golden state {index} failed to evaluate"),
            SelftestError::Mismatch {
                index,
                output,
                expected,
                found,
            } => write!(
                f,
                "golden state {index}: {output:?} is {found}, expected {expected}"
            ),
        }
    }
}

impl core::error::Error for SelftestError {}

/// Checks `policy` against `golden`: first its identity (the content digest of the loaded
/// snapshot, one SHA-256 pass over it), then its arithmetic at every state.
pub fn selftest<P: Evaluate<S, A>, const S: usize, const A: usize>(
    policy: &P,
    golden: &Golden<'_, S, A>,
) -> Result<Summary, SelftestError> {
    let digest = policy.content_digest();
    if digest != golden.digest {
        return Err(SelftestError::OtherSnapshot { found: digest });
    }
    check_values(policy, golden)
}

/// The arithmetic check alone: every golden state evaluated and compared, whatever snapshot
/// is loaded (for a policy whose identity is checked otherwise).
pub fn check_values<P: Evaluate<S, A>, const S: usize, const A: usize>(
    policy: &P,
    golden: &Golden<'_, S, A>,
) -> Result<Summary, SelftestError> {
    if golden.states.len() != golden.expected.len() || golden.states.is_empty() {
        return Err(SelftestError::Malformed);
    }
    let mut summary = Summary::default();
    for (index, (state, want)) in golden.states.iter().zip(golden.expected).enumerate() {
        let check = Check {
            tolerance: &golden.tolerance,
            action_range: &golden.action_range,
        };
        check.state(policy, index, state, want, &mut summary)?;
    }
    Ok(summary)
}

/// The comparison of one golden state, for golden vectors held otherwise than in a
/// [`Golden`] (the C API's flat arrays).
#[derive(Clone, Copy, Debug)]
pub struct Check<'t, const A: usize> {
    /// The tolerance.
    pub tolerance: &'t Tolerance,
    /// `high - low` per action component.
    pub action_range: &'t [f32; A],
}

impl<const A: usize> Check<'_, A> {
    /// Evaluates golden state `index` and compares it with `want`; the worst errors so far
    /// are kept in `summary`, whose state count it increments.
    pub fn state<P: Evaluate<S, A> + ?Sized, const S: usize>(
        &self,
        policy: &P,
        index: usize,
        state: &[f32; S],
        want: &Expected<A>,
        summary: &mut Summary,
    ) -> Result<(), SelftestError> {
        let got = policy
            .evaluate(state)
            .map_err(|_| SelftestError::Eval { index })?;
        self.compare(want, &got, index, summary)?;
        summary.states += 1;
        Ok(())
    }

    /// One state's outputs against the host's, the worst errors kept in `summary`.
    fn compare(
        &self,
        want: &Expected<A>,
        got: &PolicyOutput<f32, A>,
        index: usize,
        summary: &mut Summary,
    ) -> Result<(), SelftestError> {
        let tol = self.tolerance;
        let fail = |output, expected, found| SelftestError::Mismatch {
            index,
            output,
            expected,
            found,
        };
        for k in 0..A {
            let range = self.action_range[k].abs().max(f32::MIN_POSITIVE);
            let e = (got.mean[k] - want.mean[k]).abs() / range;
            if !within(e, tol.mean) {
                return Err(fail(Output::Mean(k), want.mean[k], got.mean[k]));
            }
            summary.worst_mean = summary.worst_mean.max(e);
            let e = (got.std[k] - want.std[k]).abs() / (want.std[k].abs() + tol.mean * range);
            if !within(e, tol.std) {
                return Err(fail(Output::Std(k), want.std[k], got.std[k]));
            }
            summary.worst_std = summary.worst_std.max(e);
        }
        let e = (got.kernel_weight - want.kernel_weight).abs() / (want.kernel_weight.abs() + 1e-6);
        if !within(e, tol.kernel_weight) {
            return Err(fail(
                Output::KernelWeight,
                want.kernel_weight,
                got.kernel_weight,
            ));
        }
        summary.worst_kernel_weight = summary.worst_kernel_weight.max(e);
        Ok(())
    }
}

/// `e <= tol`, false for a NaN error.
fn within(e: f32, tol: f32) -> bool {
    matches!(
        e.partial_cmp(&tol),
        Some(core::cmp::Ordering::Less | core::cmp::Ordering::Equal)
    )
}
