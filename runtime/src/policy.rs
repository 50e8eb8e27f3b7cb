//! Loading a snapshot into fixed-capacity storage and evaluating it.

use heapless::Vec;
use lawer_shared::kernel::Kernel;
use lawer_shared::policy::{EvalError, PolicyOutput, PolicyParams, SupportPoint};
use lawer_shared::snapshot::{self, Payload, SnapshotError};
use lawer_shared::TaskId;

/// A loaded policy with `S` state dims, `A` action dims and room for `M` support points.
///
/// Its size is fixed at compile time: about `M * 4 * (S + 2 A + 1)` bytes plus a header
/// (see [`Policy::ram_bytes`]).
#[derive(Clone, Debug)]
pub struct Policy<const S: usize, const A: usize, const M: usize> {
    task: TaskId,
    params: PolicyParams<f32, S, A>,
    support: Vec<SupportPoint<f32, S, A>, M>,
}

impl<const S: usize, const A: usize, const M: usize> Policy<S, A, M> {
    /// The bytes of RAM this policy type occupies.
    pub const fn ram_bytes() -> usize {
        core::mem::size_of::<Self>()
    }

    /// The capacity `M`.
    pub const fn capacity() -> usize {
        M
    }

    /// A policy with no support and all-zero parameters (so a `static` of it lives in
    /// `.bss`, costing no flash); fill it with [`Policy::load_into`]. Until then it
    /// evaluates to the centre of zero-width bounds.
    pub const fn empty() -> Self {
        Policy {
            task: TaskId::Pendulum,
            params: PolicyParams {
                kernel: Kernel {
                    scale: [0.0; S],
                    angle: [false; S],
                },
                ridge: 0.0,
                action_low: [0.0; A],
                action_high: [0.0; A],
                sigma_init: [0.0; A],
                alpha0: 0.0,
            },
            support: Vec::new(),
        }
    }

    /// Loads and validates a snapshot.
    ///
    /// The value is returned on the stack; for large `M` prefer [`Policy::load_into`].
    pub fn load(bytes: &[u8]) -> Result<Self, SnapshotError> {
        let payload = snapshot::parse(bytes)?;
        let mut p = Policy {
            task: TaskId::Pendulum,
            params: Self::params_of(&payload)?,
            support: Vec::new(),
        };
        p.fill(&payload)?;
        Ok(p)
    }

    /// Loads and validates a snapshot into `self`. On error `self` is left empty (no support
    /// points), so it can never hold a half-loaded policy.
    pub fn load_into(&mut self, bytes: &[u8]) -> Result<(), SnapshotError> {
        self.support.clear();
        let payload = snapshot::parse(bytes)?;
        self.params = Self::params_of(&payload)?;
        let r = self.fill(&payload);
        if r.is_err() {
            self.support.clear();
        }
        r
    }

    fn params_of(p: &Payload<'_>) -> Result<PolicyParams<f32, S, A>, SnapshotError> {
        p.params::<f32, S, A>()
    }

    fn fill(&mut self, p: &Payload<'_>) -> Result<(), SnapshotError> {
        let m = p.support_len();
        if m > M {
            return Err(SnapshotError::CapacityExceeded {
                needed: m,
                capacity: M,
            });
        }
        self.task = TaskId::from_code(p.task).ok_or(SnapshotError::UnknownTask(p.task))?;
        for j in 0..m {
            self.support.push(p.support_point(j)?).map_err(|_| {
                SnapshotError::CapacityExceeded {
                    needed: m,
                    capacity: M,
                }
            })?;
        }
        Ok(())
    }

    /// The task the snapshot was trained on.
    pub fn task(&self) -> TaskId {
        self.task
    }

    /// The number of support points loaded.
    pub fn support_len(&self) -> usize {
        self.support.len()
    }

    /// The policy's parameters (kernel, ridge, bounds, `sigma_init`, `alpha_0`).
    pub fn params(&self) -> &PolicyParams<f32, S, A> {
        &self.params
    }

    /// Evaluates eq. 15 at `state`: mean action (within bounds), its std and the total kernel
    /// weight. NaN or infinite state components give an error.
    pub fn evaluate(&self, state: &[f32; S]) -> Result<PolicyOutput<f32, A>, EvalError> {
        self.params.evaluate(&self.support, state)
    }
}
