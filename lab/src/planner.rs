//! What a controller that knows the plant exactly reaches: receding-horizon planning by the
//! cross-entropy method (CEM-MPC) on the task's own `step`.
//!
//! This is not part of LAWER and learns nothing. It answers whether a task's success
//! criterion is within reach of any controller with the task's action bound and control
//! period when the dynamics are known (docs/acrobot.md): if exact-model planning cannot end
//! an acrobot episode held in the goal box, no learner of the same task can be asked to.
//!
//! Every control step, CEM searches action sequences of `horizon` steps: it draws `samples`
//! sequences from independent Gaussians per step (per `block` of steps), clipped to the action
//! bound, scores each by the task's return over the horizon with the success criterion's
//! states weighted up ([`Cem::hold_penalty`], [`Cem::hold_weight`]), refits the Gaussians to
//! the best `elites`, repeats `iterations` times, applies the first action of the best
//! sequence found and shifts the rest for the next step (warm start). An optional [`Catch`]
//! adds an upright LQR feedback inside every rollout, since open-loop sequences cannot
//! balance an unstable equilibrium over a long horizon.

use lawer_shared::Task;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};
use rayon::prelude::*;

/// The planner's settings.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Cem {
    /// Steps planned ahead.
    pub horizon: usize,
    /// Sequences drawn per iteration.
    pub samples: usize,
    /// Sequences kept to refit the sampling distribution.
    pub elites: usize,
    /// Refits per control step.
    pub iterations: usize,
    /// Initial standard deviation, as a fraction of the action range's half-width.
    pub spread: f64,
    /// Steps that share one noise draw: sampled sequences deviate from the mean in blocks of
    /// this many steps (1: independently every step), which explores smoother torques.
    pub block: usize,
    /// Score lost for every state of the episode's last tenth outside the goal.
    pub hold_penalty: f64,
    /// Extra weight of the rewards earned in the episode's last tenth: they count
    /// `1 + hold_weight` times (a continuous pull towards the goal where it is judged).
    pub hold_weight: f64,
    /// States before the last tenth also judged (arrive early, to have room for error).
    pub margin: usize,
}

/// A state feedback added to the planned actions near the goal: `a = clip(u - K s)` while
/// every angle coordinate of `s` is within `radius` of zero, `a = clip(u)` elsewhere. Open-loop
/// sequences cannot balance an unstable upright over a long horizon (the acrobot's fast mode
/// grows 2.76-fold a period, so a 20-step sequence would need torques exact to 1e-8); with the
/// feedback in the loop the search only has to bring the plant into its basin.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Catch<const S: usize, const A: usize> {
    /// The gain `K`, one row per action coordinate.
    pub gain: [[f64; S]; A],
    /// Where the feedback acts.
    pub radius: f64,
}

impl<const S: usize, const A: usize> Catch<S, A> {
    /// The action applied at `s` when the plan says `u`.
    pub fn apply<T: Task<S, A>>(&self, task: &T, s: &[f64; S], u: &[f64; A]) -> [f64; A] {
        let mask = task.angle_mask();
        let near = (0..S).all(|k| !mask[k] || s[k].abs() <= self.radius);
        let a: [f64; A] = std::array::from_fn(|j| {
            let fb: f64 = (0..S).map(|k| self.gain[j][k] * s[k]).sum();
            if near {
                u[j] - fb
            } else {
                u[j]
            }
        });
        task.clip_action(&a)
    }
}

/// The action applied at `s` for the planned `u`, with the optional [`Catch`].
fn applied<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    catch: Option<&Catch<S, A>>,
    s: &[f64; S],
    u: &[f64; A],
) -> [f64; A] {
    match catch {
        Some(c) => c.apply(task, s, u),
        None => task.clip_action(u),
    }
}

/// One planned episode.
#[derive(Clone, Debug, PartialEq)]
pub struct Plan<const S: usize, const A: usize> {
    /// States visited, the start included (`episode_steps + 1` of them).
    pub states: Vec<[f64; S]>,
    /// Actions applied.
    pub actions: Vec<[f64; A]>,
    /// The episode's undiscounted return.
    pub ret: f64,
}

/// The score of `actions` applied from `start`, the episode's state number `t`: the
/// undiscounted return, less `hold_penalty` for every state visited in the episode's last
/// tenth (states `N - N/10 .. N` of an `N`-step episode, as the success criterion counts
/// them) that is not at the goal, with the rewards earned from those states weighted by
/// `1 + hold_weight`.
fn score<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    start: &[f64; S],
    t: usize,
    actions: &[[f64; A]],
    cem: &Cem,
    catch: Option<&Catch<S, A>>,
) -> f64 {
    let n = task.episode_steps();
    let judged = (n - n / 10).saturating_sub(cem.margin)..n;
    let mut s = *start;
    let mut total = 0.0;
    for (k, a) in actions.iter().enumerate() {
        let weight = if judged.contains(&(t + k)) {
            if !task.at_goal(&s) {
                total -= cem.hold_penalty;
            }
            1.0 + cem.hold_weight
        } else {
            1.0
        };
        let step = task.step(&s, &applied(task, catch, &s, a));
        total += weight * step.reward;
        s = step.next;
    }
    if judged.contains(&(t + actions.len())) && !task.at_goal(&s) {
        total -= cem.hold_penalty;
    }
    total
}

/// The action range's midpoint and half-width.
fn range<T: Task<S, A>, const S: usize, const A: usize>(task: &T) -> ([f64; A], [f64; A]) {
    let (low, high) = (task.action_low(), task.action_high());
    (
        std::array::from_fn(|k| 0.5 * (low[k] + high[k])),
        std::array::from_fn(|k| 0.5 * (high[k] - low[k])),
    )
}

/// One CEM optimisation of the sequence `mean` applied from `s` (the episode's state number
/// `t`): the best sequence seen and its [`score`], `mean` itself included, so the result never
/// scores below it. Sample `j` of iteration `it` draws from ChaCha8 stream
/// `(key * iterations + it) * samples + j` of `seed`.
fn search<T: Task<S, A> + Sync, const S: usize, const A: usize>(
    task: &T,
    s: &[f64; S],
    t: usize,
    mut mean: Vec<[f64; A]>,
    cem: &Cem,
    catch: Option<&Catch<S, A>>,
    (seed, key): (u64, usize),
) -> (f64, Vec<[f64; A]>) {
    let (low, high) = (task.action_low(), task.action_high());
    let (_, half) = range(task);
    let len = mean.len();
    let mut std: Vec<[f64; A]> = vec![std::array::from_fn(|k| cem.spread * half[k]); len];
    let mut best = (score(task, s, t, &mean, cem, catch), mean.clone());
    let block = cem.block.max(1);
    for it in 0..cem.iterations {
        let mut scored: Vec<(f64, Vec<[f64; A]>)> = (0..cem.samples)
            .into_par_iter()
            .map(|j| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(((key * cem.iterations + it) * cem.samples + j) as u64);
                let mut z = [0.0; A];
                let seq: Vec<[f64; A]> = (0..len)
                    .map(|h| {
                        if h % block == 0 {
                            z = std::array::from_fn(|_| StandardNormal.sample(&mut rng));
                        }
                        std::array::from_fn(|k| {
                            (mean[h][k] + std[h][k] * z[k]).clamp(low[k], high[k])
                        })
                    })
                    .collect();
                (score(task, s, t, &seq, cem, catch), seq)
            })
            .collect();
        scored.sort_by(|a, b| b.0.total_cmp(&a.0));
        scored.truncate(cem.elites.max(1));
        if scored[0].0 > best.0 {
            best = scored[0].clone();
        }
        let n = scored.len() as f64;
        for h in 0..len {
            for k in 0..A {
                let m = scored.iter().map(|e| e.1[h][k]).sum::<f64>() / n;
                let v = scored.iter().map(|e| (e.1[h][k] - m).powi(2)).sum::<f64>() / n;
                mean[h][k] = m;
                std[h][k] = v.sqrt().max(1e-3 * half[k]);
            }
        }
    }
    best
}

/// Applies `actions` from `start` and records the episode.
pub fn replay<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    start: [f64; S],
    actions: &[[f64; A]],
) -> Plan<S, A> {
    let mut states = vec![start];
    let mut ret = 0.0;
    let mut s = start;
    for a in actions {
        let step = task.step(&s, a);
        ret += step.reward;
        s = step.next;
        states.push(s);
    }
    Plan {
        states,
        actions: actions.to_vec(),
        ret,
    }
}

/// Runs one episode of CEM-MPC from `start`. The first search starts from the action range's
/// midpoint; every later step searches the next `horizon` actions from the previous step's
/// best sequence, shifted.
/// `seed` fixes the sampling, so the plan is the same whatever rayon's thread count.
pub fn plan<T: Task<S, A> + Sync, const S: usize, const A: usize>(
    task: &T,
    start: [f64; S],
    cem: &Cem,
    catch: Option<&Catch<S, A>>,
    seed: u64,
) -> Plan<S, A> {
    let (mid, _) = range(task);
    let n = task.episode_steps();
    let mut mean = vec![mid; cem.horizon.min(n)];
    let mut actions = Vec::with_capacity(n);
    let mut s = start;
    for t in 0..n {
        let len = cem.horizon.min(n - t);
        mean.truncate(len);
        let best = search(task, &s, t, mean, cem, catch, (seed, t)).1;
        let a = applied(task, catch, &s, &best[0]);
        s = task.step(&s, &a).next;
        actions.push(a);
        mean = best[1..].to_vec();
        mean.push(mid);
    }
    replay(task, start, &actions)
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::acrobot::Acrobot;
    use lawer_shared::pendulum::Pendulum;
    use lawer_trainer::experiment::succeeded;

    const SMALL: Cem = Cem {
        horizon: 20,
        samples: 64,
        elites: 6,
        iterations: 3,
        spread: 1.0,
        block: 2,
        hold_penalty: 10.0,
        hold_weight: 5.0,
        margin: 0,
    };

    #[test]
    fn mpc_swings_the_pendulum_up_and_holds_it() {
        let task = Pendulum::STANDARD;
        let p = plan(&task, task.fixed_start(), &SMALL, None, 1);
        assert_eq!(p.states.len(), task.episode_steps() + 1);
        assert!(
            succeeded(&task, &p.states[..task.episode_steps()]),
            "{:?}",
            &p.states[135..]
        );
        // A torque-free episode stays hanging: the plan earned its return.
        let idle = replay(
            &task,
            task.fixed_start(),
            &vec![[0.0]; task.episode_steps()],
        );
        assert!(p.ret > idle.ret + 100.0, "{} against {}", p.ret, idle.ret);
    }

    #[test]
    fn plans_do_not_depend_on_the_thread_count() {
        let task = Acrobot;
        let cem = Cem {
            samples: 16,
            ..SMALL
        };
        let one = rayon::ThreadPoolBuilder::new()
            .num_threads(1)
            .build()
            .unwrap();
        let four = rayon::ThreadPoolBuilder::new()
            .num_threads(4)
            .build()
            .unwrap();
        let a = one.install(|| plan(&task, task.fixed_start(), &cem, None, 3));
        let b = four.install(|| plan(&task, task.fixed_start(), &cem, None, 3));
        assert_eq!(a, b);
        let c = four.install(|| plan(&task, task.fixed_start(), &cem, None, 4));
        assert_ne!(a.actions, c.actions);
    }

    #[test]
    fn search_never_scores_below_its_start_and_counts_misses_in_the_last_tenth() {
        let task = Acrobot;
        let start = task.fixed_start();
        let n = task.episode_steps();
        let idle = vec![[0.0]; n];
        let cem = Cem {
            samples: 16,
            ..SMALL
        };
        let from_idle = search(&task, &start, 0, idle.clone(), &cem, None, (9, 0));
        assert!(from_idle.0 >= score(&task, &start, 0, &idle, &cem, None));
        assert_eq!(
            from_idle.0,
            score(&task, &start, 0, &from_idle.1, &cem, None)
        );
        // Hanging still, every state of the last tenth is a miss.
        let plain = Cem {
            hold_penalty: 0.0,
            hold_weight: 0.0,
            ..cem
        };
        let penalised = Cem {
            hold_weight: 0.0,
            ..cem
        };
        let gap = score(&task, &start, 0, &idle, &plain, None)
            - score(&task, &start, 0, &idle, &penalised, None);
        assert!(
            (gap - cem.hold_penalty * (n / 10) as f64).abs() < 1e-9,
            "{gap}"
        );
        let early = Cem {
            margin: 5,
            ..penalised
        };
        let gap = score(&task, &start, 0, &idle, &plain, None)
            - score(&task, &start, 0, &idle, &early, None);
        assert!(
            (gap - cem.hold_penalty * (n / 10 + 5) as f64).abs() < 1e-9,
            "{gap}"
        );
    }

    #[test]
    fn the_catch_acts_only_near_the_goal_and_within_the_bound() {
        let task = Acrobot;
        let catch = Catch {
            gain: [[100.0, 0.0, 0.0, 0.0]],
            radius: 0.3,
        };
        assert_eq!(catch.apply(&task, &[0.01, 0.0, 9.0, 9.0], &[0.5]), [-0.5]);
        assert_eq!(catch.apply(&task, &[0.2, 0.0, 0.0, 0.0], &[0.0]), [-5.0]);
        assert_eq!(catch.apply(&task, &[0.4, 0.0, 0.0, 0.0], &[1.0]), [1.0]);
        assert_eq!(catch.apply(&task, &[0.0, -0.31, 0.0, 0.0], &[9.0]), [5.0]);
    }
}
