//! `lawer_selftest`: the runtime's golden self-test ([`lawer_runtime::selftest`]) over the
//! flat arrays of a `lawer golden` C header, and `lawer_info`'s record.

use crate::checks::aligned;
use crate::codes::{E_GOLDEN, E_SELFTEST_IDENTITY, E_SELFTEST_MISMATCH, E_STATE};
use lawer_runtime::controller::Evaluate;
use lawer_runtime::selftest::{Check, Expected, SelftestError, Summary, Tolerance};

/// The golden vectors as C hands them (`lawer_golden_t` in `lawer.h`; `golden.h`'s
/// `LAWER_GOLDEN_INIT` fills one): row-major arrays of `count` states.
#[repr(C)]
#[allow(non_camel_case_types)]
pub struct lawer_golden_t {
    /// 32 bytes: the content digest of the snapshot the vectors were made from.
    pub digest: *const u8,
    /// Golden states.
    pub count: usize,
    /// State dims.
    pub state_dim: usize,
    /// Action dims.
    pub action_dim: usize,
    /// `count * state_dim` floats.
    pub states: *const f32,
    /// `count * action_dim` floats.
    pub mean: *const f32,
    /// `count * action_dim` floats.
    pub std: *const f32,
    /// `count` floats.
    pub kernel_weight: *const f32,
    /// `action_dim` floats: `high - low`.
    pub action_range: *const f32,
    /// 3 floats: the mean's tolerance (fraction of the range), the std's and the kernel
    /// weight's (relative).
    pub tolerance: *const f32,
}

/// What `lawer_info` writes of a loaded policy (`lawer_info_t` in `lawer.h`).
#[repr(C)]
#[allow(non_camel_case_types)]
pub struct lawer_info_t {
    /// SHA-256 of the snapshot's content flags and payload: its identity.
    pub content_digest: [u8; 32],
    /// The snapshot format version.
    pub format: u32,
    /// Support points `M`.
    pub support_points: u32,
    /// The kernel cut-off `d^2`.
    pub cutoff: f32,
    /// State dims.
    pub state_dim: u8,
    /// Action dims.
    pub action_dim: u8,
    /// 1 for a fixed-point snapshot, 0 for `f32`.
    pub fixed_point: u8,
    /// Reserved, 0.
    pub reserved: u8,
}

/// The golden vectors as checked slices.
pub(crate) struct Flat<'a> {
    pub(crate) digest: &'a [u8; 32],
    pub(crate) count: usize,
    pub(crate) states: &'a [f32],
    pub(crate) mean: &'a [f32],
    pub(crate) std: &'a [f32],
    pub(crate) kernel_weight: &'a [f32],
    pub(crate) action_range: &'a [f32],
    pub(crate) tolerance: Tolerance,
}

/// The self-test of `policy` (`S` x `A`) against `g`: `Err((code, index))` names the first
/// state out of tolerance (index 0 for an identity failure).
pub(crate) fn run<const S: usize, const A: usize>(
    policy: &dyn Evaluate<S, A>,
    g: &Flat<'_>,
) -> Result<(), (i32, usize)> {
    if policy.content_digest() != *g.digest {
        return Err((E_SELFTEST_IDENTITY, 0));
    }
    let range: [f32; A] = core::array::from_fn(|k| g.action_range.get(k).copied().unwrap_or(0.0));
    let check = Check {
        tolerance: &g.tolerance,
        action_range: &range,
    };
    let mut summary = Summary::default();
    let rows = g
        .states
        .chunks_exact(S)
        .zip(g.mean.chunks_exact(A).zip(g.std.chunks_exact(A)))
        .zip(&g.kernel_weight[..g.count.min(g.kernel_weight.len())]);
    for (index, ((state, (mean, std)), &kernel_weight)) in rows.enumerate().take(g.count) {
        let state: [f32; S] = core::array::from_fn(|k| state[k]);
        let want = Expected {
            mean: core::array::from_fn(|k| mean[k]),
            std: core::array::from_fn(|k| std[k]),
            kernel_weight,
        };
        check
            .state(policy, index, &state, &want, &mut summary)
            .map_err(|e| match e {
                SelftestError::Eval { index } => (E_STATE, index),
                SelftestError::Mismatch { index, .. } => (E_SELFTEST_MISMATCH, index),
                _ => (E_SELFTEST_MISMATCH, index),
            })?;
    }
    Ok(())
}

/// The arrays of `g` as slices, checked against the loaded `shape`.
///
/// # Safety
/// `g`'s arrays must be NULL or readable for the lengths its counts give.
pub(crate) unsafe fn arrays(g: &lawer_golden_t, shape: (usize, usize)) -> Result<Flat<'_>, i32> {
    let (s, a) = shape;
    if (g.state_dim, g.action_dim) != shape || g.count == 0 {
        return Err(E_GOLDEN);
    }
    let n = g.count;
    let lengths = [
        n.checked_mul(s),
        n.checked_mul(a),
        n.checked_mul(a),
        Some(n),
        Some(a),
        Some(3),
    ];
    let pointers = [
        g.states,
        g.mean,
        g.std,
        g.kernel_weight,
        g.action_range,
        g.tolerance,
    ];
    let mut slices: [&[f32]; 6] = [&[]; 6];
    for ((p, len), out) in pointers.iter().zip(lengths).zip(slices.iter_mut()) {
        let len = len.ok_or(E_GOLDEN)?;
        if p.is_null() || g.digest.is_null() {
            return Err(E_GOLDEN);
        }
        aligned(*p)?;
        if p.addr().checked_add(len * 4).is_none() {
            return Err(E_GOLDEN);
        }
        // SAFETY: non-null, aligned, not wrapping; readable for `len` floats by the caller's
        // guarantee.
        *out = unsafe { core::slice::from_raw_parts(*p, len) };
    }
    let [states, mean, std, kernel_weight, action_range, tol] = slices;
    Ok(Flat {
        // SAFETY: non-null (checked); 32 readable bytes by the caller's guarantee.
        digest: unsafe { &*(g.digest as *const [u8; 32]) },
        count: n,
        states,
        mean,
        std,
        kernel_weight,
        action_range,
        tolerance: lawer_runtime::selftest::Tolerance {
            mean: tol[0],
            std: tol[1],
            kernel_weight: tol[2],
        },
    })
}
