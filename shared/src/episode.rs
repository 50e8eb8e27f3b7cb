//! The closed control loop, once for everyone: the trainer's data collection, the runtime's
//! simulated controller and the firmware all step a plant through [`run`].

use crate::task::Task;

/// One step of an episode, as it happened.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StepRecord<const S: usize, const A: usize> {
    /// The state `s_t` the controller saw.
    pub state: [f64; S],
    /// The action `a_t` applied (clipped to the task's bounds).
    pub action: [f64; A],
    /// The reward of the step.
    pub reward: f64,
    /// The next state `s_{t+1}`.
    pub next: [f64; S],
}

/// Runs `steps` steps of `task` from `start`: `act` chooses each action (it may fail, which
/// ends the episode with its error), the action is clipped to the bounds, the plant steps,
/// and `record` sees the step. Returns the state after the last step.
pub fn run<T, E, const S: usize, const A: usize>(
    task: &T,
    start: [f64; S],
    steps: usize,
    mut act: impl FnMut(&[f64; S]) -> Result<[f64; A], E>,
    mut record: impl FnMut(&StepRecord<S, A>),
) -> Result<[f64; S], E>
where
    T: Task<S, A> + ?Sized,
{
    let mut state = start;
    for _ in 0..steps {
        let action = task.clip_action(&act(&state)?);
        let step = task.step(&state, &action);
        record(&StepRecord {
            state,
            action,
            reward: step.reward,
            next: step.next,
        });
        state = step.next;
    }
    Ok(state)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::pendulum::Pendulum;

    #[test]
    fn records_clipped_actions_and_chains_the_states() {
        let task = Pendulum::STANDARD;
        let mut seen = [[0.0; 2]; 3];
        let mut k = 0;
        let end = run::<_, (), 2, 1>(
            &task,
            task.fixed_start(),
            3,
            |_| Ok([50.0]),
            |r| {
                assert_eq!(r.action, [5.0], "clipped to the torque bound");
                assert_eq!(task.step(&r.state, &r.action).next, r.next);
                seen[k] = r.next;
                k += 1;
            },
        )
        .unwrap();
        assert_eq!(k, 3);
        assert_eq!(end, seen[2]);
        let failed = run::<_, &str, 2, 1>(&task, end, 5, |_| Err("no"), |_| unreachable!());
        assert_eq!(failed, Err("no"));
    }
}
