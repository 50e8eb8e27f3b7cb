//! From a [`TaskId`] to code monomorphised for that task's dimensions, with its plant and
//! its learning settings.

use lawer_shared::acrobot::Acrobot;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::puddle::Puddle;
use lawer_shared::settings::TaskSettings;
use lawer_shared::{Task, TaskId};

/// Work that runs on any task: `S` state dims, `A` action dims, `SA = S + A`.
pub trait TaskJob {
    /// What the job returns.
    type Output;
    /// Runs the job on `task`, learnt with `settings`.
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> Self::Output;
}

/// Runs `job` on the built-in task `id`; gives the job back for [`TaskId::Custom`], which has
/// no built-in plant.
pub fn dispatch<J: TaskJob>(id: TaskId, job: J) -> Result<J::Output, J> {
    Ok(match id {
        TaskId::Pendulum => job.run::<_, 2, 1, 3>(&Pendulum::STANDARD, &Pendulum::SETTINGS),
        TaskId::PendulumC2 => job.run::<_, 2, 1, 3>(&Pendulum::COSTLY_TORQUE, &Pendulum::SETTINGS),
        TaskId::Acrobot => job.run::<_, 4, 1, 5>(&Acrobot, &Acrobot::SETTINGS),
        TaskId::Puddle2d => job.run::<_, 4, 2, 6>(&Puddle::<2>, &Puddle::<2>::SETTINGS),
        TaskId::Puddle3d => job.run::<_, 6, 3, 9>(&Puddle::<3>, &Puddle::<3>::SETTINGS),
        // TaskId is non_exhaustive for users of lawer-shared.
        #[allow(unreachable_patterns)]
        _ => return Err(job),
    })
}

/// Work that needs only the dims: `S` state dims, `A` action dims, `SA = S + A`. Used for
/// snapshots and data of custom tasks, whose plant lawer does not know.
pub trait DimsJob {
    /// What the job returns.
    type Output;
    /// Runs the job.
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output;
}

/// State dims a custom task may have (`1..=MAX_CUSTOM_STATE_DIMS`); every pair is compiled in.
pub const MAX_CUSTOM_STATE_DIMS: usize = 6;
/// Action dims a custom task may have (`1..=MAX_CUSTOM_ACTION_DIMS`).
pub const MAX_CUSTOM_ACTION_DIMS: usize = 3;

macro_rules! dims_table {
    ($s:expr, $a:expr, $job:expr; $(($S:literal, $A:literal, $SA:literal)),* $(,)?) => {
        match ($s, $a) {
            $(($S, $A) => Ok($job.run::<$S, $A, $SA>()),)*
            _ => Err($job),
        }
    };
}

/// Runs `job` with `s` state and `a` action dims; gives the job back when those dims are not
/// compiled in (see [`MAX_CUSTOM_STATE_DIMS`], [`MAX_CUSTOM_ACTION_DIMS`]).
pub fn dispatch_dims<J: DimsJob>(s: usize, a: usize, job: J) -> Result<J::Output, J> {
    dims_table!(s, a, job;
        (1, 1, 2), (2, 1, 3), (3, 1, 4), (4, 1, 5), (5, 1, 6), (6, 1, 7),
        (1, 2, 3), (2, 2, 4), (3, 2, 5), (4, 2, 6), (5, 2, 7), (6, 2, 8),
        (1, 3, 4), (2, 3, 5), (3, 3, 6), (4, 3, 7), (5, 3, 8), (6, 3, 9),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Dims;
    impl DimsJob for Dims {
        type Output = (usize, usize, usize);
        fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
            (S, A, SA)
        }
    }

    #[test]
    fn every_supported_pair_dispatches_to_its_own_dims() {
        for s in 1..=MAX_CUSTOM_STATE_DIMS {
            for a in 1..=MAX_CUSTOM_ACTION_DIMS {
                assert_eq!(dispatch_dims(s, a, Dims).ok(), Some((s, a, s + a)));
            }
        }
        assert!(dispatch_dims(0, 1, Dims).is_err());
        assert!(dispatch_dims(7, 1, Dims).is_err());
        assert!(dispatch_dims(2, 4, Dims).is_err());
    }
}
