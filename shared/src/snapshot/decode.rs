//! From a validated [`Payload`] to the typed policy, in `f64` (trainer) or `f32` (runtime):
//! the one place where the wire arrays become [`PolicyParams`], [`SupportPoint`]s and the
//! [`Grid`].

use super::{CatchSection, F32s, Payload, SnapshotError};
use crate::catch::CatchLaw;
use crate::grid::Grid;
use crate::kernel::Kernel;
use crate::policy::{PolicyParams, SupportPoint};
use crate::real::Real;
use core::ops::Range;

fn value<T: Real>(a: &F32s<'_>, i: usize) -> Result<T, SnapshotError> {
    a.get(i)
        .map(T::from_snapshot_f32)
        .ok_or(SnapshotError::Decode)
}

/// The first `N` values of `a` in `T`.
pub(crate) fn array<T: Real, const N: usize>(a: &F32s<'_>) -> Result<[T; N], SnapshotError> {
    let mut out = [T::zero(); N];
    for (k, v) in out.iter_mut().enumerate() {
        *v = value(a, k)?;
    }
    Ok(out)
}

/// One record's bytes (`S + 1 + 2 A` little-endian `f32`s) as a support point.
#[inline(always)]
fn record<T: Real, const S: usize, const A: usize>(b: &[u8]) -> SupportPoint<T, S, A> {
    let at = |i: usize| match b.get(4 * i..4 * i + 4) {
        Some(&[b0, b1, b2, b3]) => T::from_snapshot_f32(f32::from_le_bytes([b0, b1, b2, b3])),
        _ => T::zero(),
    };
    SupportPoint {
        state: core::array::from_fn(at),
        log_weight: at(S),
        action: core::array::from_fn(|k| at(S + 1 + k)),
        residual: core::array::from_fn(|k| at(S + 1 + A + k)),
    }
}

/// `DimensionMismatch` unless the declared dims are `(S, A)`.
pub(crate) fn expect_dims<const S: usize, const A: usize>(
    state_dim: u8,
    action_dim: u8,
) -> Result<(), SnapshotError> {
    let found = (state_dim as usize, action_dim as usize);
    if found != (S, A) {
        return Err(SnapshotError::DimensionMismatch {
            expected: (S, A),
            found,
        });
    }
    Ok(())
}

/// The angle components of an angle mask.
pub(crate) fn angles<const S: usize>(mask: u16) -> [bool; S] {
    core::array::from_fn(|k| k < 16 && (mask >> k) & 1 == 1)
}

/// A catch section as a typed law, with the payload's angle components (either payload kind).
pub(crate) fn catch_law<T: Real, const S: usize, const A: usize>(
    c: Option<&CatchSection<'_>>,
    angle: [bool; S],
) -> Result<Option<CatchLaw<T, S, A>>, SnapshotError> {
    let Some(c) = c else {
        return Ok(None);
    };
    let mut gain = [[T::zero(); S]; A];
    for (k, row) in gain.iter_mut().enumerate() {
        for (m, g) in row.iter_mut().enumerate() {
            *g = value(&c.gain, k * S + m)?;
        }
    }
    Ok(Some(CatchLaw {
        centre: array(&c.centre)?,
        radius: array(&c.radius)?,
        gain,
        offset: array(&c.offset)?,
        angle,
        unsaturated: c.unsaturated,
    }))
}

impl<'a> Payload<'a> {
    /// The dims `(S, A)` this payload must have, checked.
    pub fn check_dims<const S: usize, const A: usize>(&self) -> Result<(), SnapshotError> {
        expect_dims::<S, A>(self.state_dim, self.action_dim)
    }

    /// Which state components are angles.
    pub fn angles<const S: usize>(&self) -> [bool; S] {
        angles(self.angle_mask)
    }

    /// The policy's parameters (kernel, ridge, bounds, `sigma_init`, `alpha_0`) in `T`.
    pub fn params<T: Real, const S: usize, const A: usize>(
        &self,
    ) -> Result<PolicyParams<T, S, A>, SnapshotError> {
        self.check_dims::<S, A>()?;
        Ok(PolicyParams {
            kernel: Kernel::from_bandwidth(&array::<T, S>(&self.bandwidth)?, self.angles()),
            ridge: T::from_snapshot_f32(self.ridge),
            action_low: array(&self.action_low)?,
            action_high: array(&self.action_high)?,
            sigma_init: array(&self.sigma_init)?,
            alpha0: T::from_snapshot_f32(self.alpha0),
        })
    }

    /// The catch as a typed law, if the snapshot has one.
    pub fn catch_law<T: Real, const S: usize, const A: usize>(
        &self,
    ) -> Result<Option<CatchLaw<T, S, A>>, SnapshotError> {
        self.check_dims::<S, A>()?;
        catch_law(self.catch.as_ref(), self.angles())
    }

    /// The grid of the spatial index.
    pub fn grid<const S: usize>(&self) -> Result<Grid<S>, SnapshotError> {
        let ix = &self.index;
        let mut count = [0u32; S];
        for (k, c) in count.iter_mut().enumerate() {
            *c = ix.count.get(k).ok_or(SnapshotError::Decode)?;
        }
        Ok(Grid {
            origin: array(&ix.origin)?,
            width: array(&ix.width)?,
            count,
            angle: self.angles(),
        })
    }

    /// The support points of cell `cell` are these record positions (empty for a cell
    /// outside the table).
    #[inline]
    pub fn cell_points(&self, cell: usize) -> Range<usize> {
        let t = &self.index.cell_start;
        match (t.get(cell), cell.checked_add(1).and_then(|c| t.get(c))) {
            (Some(a), Some(b)) if a <= b => a as usize..b as usize,
            _ => 0..0,
        }
    }

    /// Support point `j` in `T`.
    pub fn support_point<T: Real, const S: usize, const A: usize>(
        &self,
        j: usize,
    ) -> Result<SupportPoint<T, S, A>, SnapshotError> {
        let n = S + 1 + 2 * A;
        let start = j.checked_mul(4 * n).ok_or(SnapshotError::Decode)?;
        let b = self
            .points
            .0
            .get(start..start + 4 * n)
            .ok_or(SnapshotError::Decode)?;
        Ok(record(b))
    }

    /// The support points at record positions `range`, in order (fewer if the range runs past
    /// the records): the runtime's inner loop, one bounds check per range.
    #[inline]
    pub fn support_points<T: Real, const S: usize, const A: usize>(
        &self,
        range: Range<usize>,
    ) -> impl Iterator<Item = SupportPoint<T, S, A>> + 'a {
        let n = 4 * (S + 1 + 2 * A);
        let bytes: &'a [u8] = self.points.0;
        let slice = range
            .start
            .checked_mul(n)
            .zip(range.end.checked_mul(n))
            .and_then(|(a, b)| bytes.get(a..b.min(bytes.len())))
            .unwrap_or(&[]);
        slice.chunks_exact(n).map(record)
    }
}
