//! Data collection (paper section 5): episodes with the stochastic LAWER policy from the
//! task's fixed start and from random starts, and batch data from an untrained controller.

use crate::history::Transition;
use crate::params::LawerParams;
use crate::plant::View;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use lawer_shared::episode;
use lawer_shared::settings::TaskSettings;
use lawer_shared::Task;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Runs one episode of `steps` steps from `start`; with `explore` the actions are sampled from
/// the Gaussian policy, else the mean is used.
pub fn episode<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
    start: [f64; S],
    steps: usize,
    rng: Option<&mut ChaCha8Rng>,
) -> Vec<Transition<S, A>> {
    let mut rng = rng;
    rollout(task, start, steps, |s| match rng.as_deref_mut() {
        Some(r) => policy.sample(s, r),
        None => policy.mean(s),
    })
}

/// The exploration-free episode (mean action) from the task's fixed start, the whole episode
/// long: the one a policy's return is judged on.
pub fn evaluation_episode<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
) -> Vec<Transition<S, A>> {
    episode(task, policy, task.fixed_start(), task.episode_steps(), None)
}

/// Runs one episode of `steps` steps from `start` with the controller `act`; actions are
/// clipped to the bounds before they are applied and recorded ([`episode::run`]).
pub fn rollout<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    start: [f64; S],
    steps: usize,
    mut act: impl FnMut(&[f64; S]) -> [f64; A],
) -> Vec<Transition<S, A>> {
    let mut out = Vec::with_capacity(steps);
    let done = episode::run::<_, std::convert::Infallible, S, A>(
        task,
        start,
        steps,
        |s| Ok(act(s)),
        |r| {
            out.push(Transition {
                s: r.state,
                a: r.action,
                r: r.reward,
                next: r.next,
                terminal: false,
            })
        },
    );
    let Ok(_) = done;
    out
}

/// One data collection (paper section 5): the task's episodes from the fixed start and from
/// random starts, with the stochastic policy, on `plant` (whose start jitter, if any, moves
/// every start). Each episode has its own random stream derived from `(seed, cycle,
/// episode)`, so the result does not depend on the thread count.
pub fn collect<T: Task<S, A>, const S: usize, const A: usize>(
    plant: &View<'_, '_, T>,
    settings: &TaskSettings<S, A>,
    policy: &LawerPolicy<S, A>,
    seed: u64,
    cycle: usize,
) -> Vec<Transition<S, A>> {
    let (fixed, random) = settings.episodes_per_cycle;
    let episodes: Vec<Vec<Transition<S, A>>> = (0..fixed + random)
        .into_par_iter()
        .map(|e| {
            let salt =
                seed.wrapping_mul(0x9E37_79B9_7F4A_7C15) ^ ((cycle as u64) << 32) ^ (e as u64);
            let mut rng = ChaCha8Rng::seed_from_u64(salt);
            let start = if e < fixed {
                plant.fixed_start()
            } else {
                let u: [f64; S] = std::array::from_fn(|_| rng.gen::<f64>());
                plant.random_start(&u)
            };
            let start = plant.start::<S, A>(start, salt);
            episode(plant, policy, start, plant.episode_steps(), Some(&mut rng))
        })
        .collect();
    episodes.into_iter().flatten().collect()
}

/// Batch data from an untrained controller: `episodes` episodes from random starts with the
/// initial policy of [`LawerPolicy::initial`] (actions drawn around the centre of the bounds,
/// std half their range). Deterministic for a seed, whatever the thread count.
pub fn explore<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    settings: &TaskSettings<S, A>,
    seed: u64,
    episodes: usize,
) -> Vec<Transition<S, A>> {
    let problem = Problem::of(task, settings);
    let policy = LawerPolicy::initial(&problem, &LawerParams::default());
    let runs: Vec<Vec<Transition<S, A>>> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            let mut rng = ChaCha8Rng::seed_from_u64(seed ^ ((e as u64) << 20) ^ 0x5EED);
            let u: [f64; S] = std::array::from_fn(|_| rng.gen::<f64>());
            episode(
                task,
                &policy,
                task.random_start(&u),
                task.episode_steps(),
                Some(&mut rng),
            )
        })
        .collect();
    runs.into_iter().flatten().collect()
}
