//! Snapshots on the host: a [`LawerPolicy`] written in the current format with its spatial
//! index ([`index`]), and any snapshot read back, including format 1 ([`v1`], which `lawer
//! upgrade` converts). The format itself is [`lawer_shared::snapshot`].

pub mod index;
pub mod quantized;
pub mod v1;

use crate::policy::LawerPolicy;
use lawer_shared::angle::wrap_difference;
use lawer_shared::policy::SupportPoint;
use lawer_shared::snapshot::{
    self, CatchSection, F32s, Identity, Index, Payload, SnapshotError, U32s, DEFAULT_CUTOFF,
};
use lawer_shared::TaskId;

/// What the identity of every snapshot this build writes names as its trainer.
pub const TRAINER: &str = concat!("lawer ", env!("CARGO_PKG_VERSION"));

fn le_f32(values: impl IntoIterator<Item = f64>) -> Vec<u8> {
    values
        .into_iter()
        .flat_map(|v| (v as f32).to_le_bytes())
        .collect()
}

/// The snapshot's angle mask: bit `k` set where state component `k` is an angle.
fn angle_mask<const S: usize>(angle: &[bool; S]) -> u16 {
    (0..S.min(16))
        .filter(|&k| angle[k])
        .fold(0, |m, k| m | 1 << k)
}

fn le_u32(values: impl IntoIterator<Item = u32>) -> Vec<u8> {
    values.into_iter().flat_map(u32::to_le_bytes).collect()
}

/// The catch's values as the snapshot stores them (`f32`, little-endian), for either payload
/// kind.
pub(super) struct CatchBytes {
    centre: Vec<u8>,
    radius: Vec<u8>,
    gain: Vec<u8>,
    offset: Vec<u8>,
    unsaturated: bool,
}

impl CatchBytes {
    /// The section borrowing these bytes.
    pub(super) fn section(&self) -> CatchSection<'_> {
        CatchSection {
            centre: F32s(&self.centre),
            radius: F32s(&self.radius),
            gain: F32s(&self.gain),
            offset: F32s(&self.offset),
            unsaturated: self.unsaturated,
        }
    }
}

impl<const S: usize, const A: usize> LawerPolicy<S, A> {
    /// The policy's catch, if it has one, as snapshot bytes.
    pub(super) fn catch_bytes(&self) -> Option<CatchBytes> {
        self.catch.as_ref().map(|law| CatchBytes {
            centre: le_f32(law.centre),
            radius: le_f32(law.radius),
            gain: le_f32(law.gain.iter().flatten().copied()),
            offset: le_f32(law.offset),
            unsaturated: law.unsaturated,
        })
    }
}

impl<const S: usize, const A: usize> LawerPolicy<S, A> {
    /// The snapshot bytes of this policy (format 2, values rounded to `f32`, support points
    /// sorted by the cells of a grid for the default cut-off). Panics where
    /// [`LawerPolicy::try_snapshot`] fails: for a policy the trainer made from its own
    /// settings; a command given a user's kernel or snapshot calls `try_snapshot`.
    pub fn to_snapshot(&self) -> Vec<u8> {
        self.try_snapshot()
            .unwrap_or_else(|e| panic!("the trainer's own policy cannot be written: {e}"))
    }

    /// [`LawerPolicy::to_snapshot`], or why this policy has no valid snapshot (over the
    /// format's size, or values `f32` cannot hold): the bytes are parsed back with the
    /// loader's own checks before they are returned, so a writer never hands out a snapshot
    /// its loader rejects.
    pub fn try_snapshot(&self) -> Result<Vec<u8>, SnapshotError> {
        let bytes = self.encode_snapshot()?;
        snapshot::parse(&bytes)?;
        Ok(bytes)
    }

    fn encode_snapshot(&self) -> Result<Vec<u8>, SnapshotError> {
        let kernel = &self.params.kernel;
        let scale: [f32; S] = std::array::from_fn(|k| kernel.scale[k] as f32);
        let stored = |p: &SupportPoint<f64, S, A>| stored_state(&p.state, &kernel.angle);
        let states: Vec<[f32; S]> = self.support.iter().map(stored).collect();
        let grid = index::grid_for(&states, &scale, kernel.angle, DEFAULT_CUTOFF);
        let (order, cell_start) = index::sort_into_cells(&grid, &states)?;
        let record = |p: &SupportPoint<f64, S, A>| {
            stored(p)
                .map(f64::from)
                .into_iter()
                .chain([p.log_weight])
                .chain(p.action)
                .chain(p.residual)
        };
        let points = le_f32(order.iter().flat_map(|&j| record(&self.support[j])));
        let bandwidth = le_f32(kernel.scale.iter().map(|s| s * s));
        let low = le_f32(self.params.action_low);
        let high = le_f32(self.params.action_high);
        let sigma = le_f32(self.params.sigma_init);
        let origin = le_f32(grid.origin.map(f64::from));
        let width = le_f32(grid.width.map(f64::from));
        let count = le_u32(grid.count);
        let starts = le_u32(cell_start);
        let mask = angle_mask(&kernel.angle);
        let catch = self.catch_bytes();
        let payload = Payload {
            task: self.task.code(),
            state_dim: S as u8,
            action_dim: A as u8,
            angle_mask: mask,
            ridge: self.params.ridge as f32,
            alpha0: self.params.alpha0 as f32,
            cutoff: DEFAULT_CUTOFF,
            bandwidth: F32s(&bandwidth),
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
                trainer: TRAINER,
                settings: clip(&self.settings, snapshot::MAX_IDENTITY_LEN),
            },
            catch: catch.as_ref().map(CatchBytes::section),
        };
        let len = snapshot::encoded_len(&payload);
        if len > snapshot::MAX_SNAPSHOT_LEN {
            return Err(SnapshotError::TooLarge { len });
        }
        let mut out = vec![0u8; len];
        let n = snapshot::encode(&payload, &mut out)?;
        out.truncate(n);
        Ok(out)
    }

    /// Reads a snapshot of format 2, or of format 1, back into an `f64` policy (the values are
    /// the snapshot's `f32`s; the support in the snapshot's order).
    pub fn from_snapshot(bytes: &[u8]) -> Result<Self, SnapshotError> {
        if v1::is_v1(bytes) {
            return v1::read(bytes);
        }
        let p = snapshot::parse(bytes)?;
        let params = p.params::<f64, S, A>()?;
        let support = (0..p.support_len())
            .map(|j| p.support_point(j))
            .collect::<Result<Vec<_>, _>>()?;
        Ok(LawerPolicy {
            params,
            support,
            task: TaskId::from_code(p.task).ok_or(SnapshotError::UnknownTask(p.task))?,
            settings: p.identity.settings.to_string(),
            catch: p.catch_law()?,
        })
    }
}

/// A support state as the snapshot stores it, in `f32` with angles within `[-pi, pi]`, what
/// the loader requires (the kernel sees only wrapped differences, so this changes no
/// evaluation).
fn stored_state<const S: usize>(state: &[f64; S], angle: &[bool; S]) -> [f32; S] {
    let pi = std::f32::consts::PI;
    std::array::from_fn(|k| match angle[k] {
        true => (wrap_difference(state[k]) as f32).clamp(-pi, pi),
        false => state[k] as f32,
    })
}

/// The task code and the `(state, action)` dims of a snapshot of either format, checked as far
/// as reading them needs (format 2: every check of [`snapshot::parse`]).
pub fn shape(bytes: &[u8]) -> Result<(u8, usize, usize), SnapshotError> {
    if v1::is_v1(bytes) {
        return v1::shape(bytes);
    }
    let p = snapshot::parse(bytes)?;
    Ok((p.task, p.state_dim as usize, p.action_dim as usize))
}

/// `text` cut to at most `max` bytes on a character boundary (a settings line never makes a
/// snapshot invalid).
fn clip(text: &str, max: usize) -> &str {
    let mut end = text.len().min(max);
    while !text.is_char_boundary(end) {
        end -= 1;
    }
    &text[..end]
}
