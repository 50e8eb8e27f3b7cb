//! From a [`TaskId`] to code monomorphised for that task's dimensions.

use lawer_shared::acrobot::Acrobot;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::puddle::Puddle;
use lawer_shared::{Task, TaskId};

/// Work that runs on any task: `S` state dims, `A` action dims, `SA = S + A`.
pub trait TaskJob {
    /// What the job returns.
    type Output;
    /// Runs the job on `task`.
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
    ) -> Self::Output;
}

/// Runs `job` on the built-in task `id`.
pub fn dispatch<J: TaskJob>(id: TaskId, job: J) -> J::Output {
    match id {
        TaskId::Pendulum => job.run::<_, 2, 1, 3>(&Pendulum::STANDARD),
        TaskId::PendulumC2 => job.run::<_, 2, 1, 3>(&Pendulum::COSTLY_TORQUE),
        TaskId::Acrobot => job.run::<_, 4, 1, 5>(&Acrobot),
        TaskId::Puddle2d => job.run::<_, 4, 2, 6>(&Puddle::<2>),
        TaskId::Puddle3d => job.run::<_, 6, 3, 9>(&Puddle::<3>),
        // TaskId is non_exhaustive for users of lawer-shared; every variant is listed above.
        #[allow(unreachable_patterns)]
        _ => unreachable!("unknown built-in task"),
    }
}
