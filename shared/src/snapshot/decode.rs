//! From a validated [`Payload`] to the typed policy, in `f64` (trainer) or `f32` (runtime):
//! the one place where the wire arrays become [`PolicyParams`] and [`SupportPoint`]s.

use super::{F32s, Payload, SnapshotError};
use crate::kernel::Kernel;
use crate::policy::{PolicyParams, SupportPoint};
use crate::real::Real;

fn value<T: Real>(a: &F32s<'_>, i: usize) -> Result<T, SnapshotError> {
    a.get(i)
        .map(T::from_snapshot_f32)
        .ok_or(SnapshotError::Decode)
}

fn array<T: Real, const N: usize>(a: &F32s<'_>) -> Result<[T; N], SnapshotError> {
    let mut out = [T::zero(); N];
    for (k, v) in out.iter_mut().enumerate() {
        *v = value(a, k)?;
    }
    Ok(out)
}

impl Payload<'_> {
    /// The dims `(S, A)` this payload must have, checked.
    pub fn check_dims<const S: usize, const A: usize>(&self) -> Result<(), SnapshotError> {
        let found = (self.state_dim as usize, self.action_dim as usize);
        if found != (S, A) {
            return Err(SnapshotError::DimensionMismatch {
                expected: (S, A),
                found,
            });
        }
        Ok(())
    }

    /// The policy's parameters (kernel, ridge, bounds, `sigma_init`, `alpha_0`) in `T`.
    pub fn params<T: Real, const S: usize, const A: usize>(
        &self,
    ) -> Result<PolicyParams<T, S, A>, SnapshotError> {
        self.check_dims::<S, A>()?;
        let mut angle = [false; S];
        for (k, a) in angle.iter_mut().enumerate() {
            *a = (self.angle_mask >> k) & 1 == 1;
        }
        Ok(PolicyParams {
            kernel: Kernel::from_bandwidth(&array::<T, S>(&self.bandwidth)?, angle),
            ridge: T::from_snapshot_f32(self.ridge),
            action_low: array(&self.action_low)?,
            action_high: array(&self.action_high)?,
            sigma_init: array(&self.sigma_init)?,
            alpha0: T::from_snapshot_f32(self.alpha0),
        })
    }

    /// Support point `j` in `T`.
    pub fn support_point<T: Real, const S: usize, const A: usize>(
        &self,
        j: usize,
    ) -> Result<SupportPoint<T, S, A>, SnapshotError> {
        let mut point = SupportPoint {
            state: [T::zero(); S],
            action: [T::zero(); A],
            log_weight: value(&self.log_weights, j)?,
            residual: [T::zero(); A],
        };
        for k in 0..S {
            point.state[k] = value(&self.states, j * S + k)?;
        }
        for k in 0..A {
            point.action[k] = value(&self.actions, j * A + k)?;
            point.residual[k] = value(&self.residuals, j * A + k)?;
        }
        Ok(point)
    }
}
