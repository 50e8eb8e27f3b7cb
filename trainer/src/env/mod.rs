//! Online LAWER (paper section 2, last paragraph) on a plant that is stepped, not simulated
//! from a chosen state: a gymnasium environment (the Python face) or a physical plant behind
//! any driver. Only what such a plant allows is used: `reset` to its own start distribution
//! and `step`. There are no resets to chosen states, no re-evaluation from stored states and
//! no probes, so of the variants only the paper's LAWER runs here; every step is counted in
//! the plant's ledger ([`PlantSteps`]).
//!
//! Each collection runs `episodes` episodes with the stochastic policy (eq. 15's Gaussian),
//! ending an episode when the plant says `terminated` (the Bellman backup stops there:
//! the transition is terminal), `truncated` (the backup continues: a time limit is not a
//! state of the plant) or after `steps` steps; the history forgets locally (section 4.1)
//! and FQI by AWR ([`crate::lawer::fit`]) rebuilds the policy, which the next collection
//! explores with.

use crate::bandwidth;
use crate::history::{Dataset, Transition};
use crate::lawer;
use crate::offline::estimate;
use crate::offline::model::DataModel;
use crate::params::{Forgetting, LawerParams};
use crate::plant::PlantSteps;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use serde::Serialize;
use std::time::Instant;

mod ledger;
use ledger::Ledger;

/// What one step of an [`Env`] gives back (gymnasium's `step` less `info`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct EnvStep<const S: usize> {
    /// The observation after the step: the state the policy sees.
    pub observation: [f64; S],
    /// The step's reward.
    pub reward: f64,
    /// The plant reached a terminal state: no value beyond it.
    pub terminated: bool,
    /// The episode was cut (a time limit): the state has a value beyond it.
    pub truncated: bool,
}

/// A plant with `S` observation and `A` action dims that is reset and stepped.
pub trait Env<const S: usize, const A: usize> {
    /// Why the plant could not be reset or stepped.
    type Error;
    /// Starts an episode from the plant's own start distribution, seeded with `seed`;
    /// returns the first observation.
    fn reset(&mut self, seed: u64) -> Result<[f64; S], Self::Error>;
    /// Applies `action` (within the problem's bounds) for one step.
    fn step(&mut self, action: &[f64; A]) -> Result<EnvStep<S>, Self::Error>;
}

/// When [`train_env`] chooses the kernels from the data.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize)]
#[serde(rename_all = "kebab-case")]
#[non_exhaustive]
pub enum Selection {
    /// Never: the problem's kernels.
    Given,
    /// Once, on the first collection's data (the initial policy's exploration).
    First,
    /// Once, on the first collection's data, then narrowed as the data grow at the rate of
    /// a local linear regression's best bandwidth: width `h ~ N^(-1 / (d + 4))` in the
    /// kernel's `d = S + A` dims, so each `D` (an inverse squared width) is the chosen one
    /// times `(N / N_1)^(2 / (S + A + 4))`, `N` the transitions collected so far and `N_1`
    /// those of the first collection ([`rate_scale`]). A kernel chosen on the first,
    /// random-action collection is the best one for that many data; ten times the data
    /// resolve finer.
    FirstScaled,
    /// On the first collection's data, and again on the history whenever it has doubled
    /// since the last choice: the kernels follow the data into the regions the policy
    /// reaches, at a logarithmic number of choices.
    Doubling,
}

/// The settings of [`train_env`].
#[derive(Clone, Debug, PartialEq)]
pub struct EnvParams {
    /// Data collections.
    pub collections: usize,
    /// Episodes per collection, with the stochastic policy.
    pub episodes: usize,
    /// Steps at most per episode (the plant may end it sooner).
    pub steps: usize,
    /// FQI iterations per collection.
    pub iterations: usize,
    /// LAWER regressor and policy settings.
    pub lawer: LawerParams,
    /// Local forgetting of the history.
    pub forgetting: Forgetting,
    /// Choose the kernels from the data by leave-one-out error ([`bandwidth::select`])
    /// instead of taking the problem's.
    pub select_kernels: Selection,
    /// Exploration-free episodes per collection that judge its policy (counted as
    /// evaluation); the best judged is exported.
    pub evaluation_episodes: usize,
    /// Without evaluation episodes: export the collection's policy whose offline estimate
    /// ([`crate::offline::estimate`], no plant step) on the history of that collection is
    /// the highest; `false` exports the last collection's (the paper's loop).
    pub offline_choice: bool,
    /// Steps each exploring action is held (1: a fresh draw every step, the paper's
    /// exploration). Beyond the paper: a draw from eq. 15's Gaussian at the state where it is
    /// made, applied for `hold` steps, is temporally correlated noise of the same marginal,
    /// which crosses distances that per-step noise averages away (a sparse goal behind an
    /// energy barrier). The transitions are the plant's whatever chose the action, so FQI
    /// learns from them unchanged.
    pub hold: usize,
    /// Seed of every random stream (the plant's resets included).
    pub seed: u64,
}

/// One line of [`train_env`]'s learning curve.
#[derive(Clone, Debug, Default, PartialEq, Serialize)]
pub struct EnvCycle {
    /// 1-based collection number.
    pub cycle: usize,
    /// Transitions in the history after forgetting.
    pub transitions: usize,
    /// The mean return of this collection's exploring episodes.
    pub exploring_return: f64,
    /// The mean exploration-free return of the policy this collection fitted, when
    /// evaluation episodes were asked for.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub evaluation_return: Option<f64>,
    /// The offline estimate of that policy's return from the history's episode starts,
    /// when the export is chosen offline.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub offline_estimate: Option<f64>,
    /// The plant steps of this collection, by use.
    pub plant: PlantSteps,
    /// Wall time of this collection, FQI run and evaluation.
    pub seconds: f64,
    /// Of these, the seconds spent in the plant's `reset` and `step` calls.
    pub plant_seconds: f64,
}

/// The result of [`train_env`].
pub struct EnvOutcome<const S: usize, const A: usize> {
    /// The exported policy: the best evaluated one, or the last.
    pub policy: LawerPolicy<S, A>,
    /// The collection (1-based) whose policy is exported.
    pub exported_cycle: usize,
    /// The problem with the kernels used.
    pub problem: Problem<S, A>,
    /// The learning curve.
    pub cycles: Vec<EnvCycle>,
    /// The history at the end.
    pub data: Dataset<S, A>,
    /// Every plant step of the run, by use.
    pub plant: PlantSteps,
    /// Total wall time.
    pub seconds: f64,
}

/// A seed for episode `e` of collection `cycle` (`evaluation` for the judging episodes):
/// distinct for every episode of a run and a function of the run's seed only. Mixed
/// (SplitMix64's finaliser) so that any bits of it, such as the 31 a gymnasium environment
/// is seeded with, differ between episodes.
fn episode_seed(seed: u64, cycle: usize, e: usize, evaluation: bool) -> u64 {
    let stream = if evaluation { 0xE7A1 } else { 0x5EED };
    let mut z = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15)
        ^ ((cycle as u64) << 32)
        ^ ((e as u64) << 8)
        ^ stream;
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// Trains the paper's LAWER on `env` with `problem`'s bounds, angle dims and discount (and
/// its kernels unless [`EnvParams::select_kernels`] says otherwise); `progress` sees every
/// collection as it finishes. Stops at the plant's first error.
pub fn train_env<E, const S: usize, const A: usize, const SA: usize>(
    env: &mut E,
    problem: &Problem<S, A>,
    params: &EnvParams,
    mut progress: impl FnMut(&EnvCycle),
) -> Result<EnvOutcome<S, A>, E::Error>
where
    E: Env<S, A>,
{
    let start = Instant::now();
    let mut problem = *problem;
    let mut ledger = Ledger {
        env,
        steps: PlantSteps::default(),
        seconds: 0.0,
    };
    let mut explorer = LawerPolicy::initial(&problem, &params.lawer);
    let mut history = History {
        data: Dataset::new(),
        starts: Vec::new(),
        chosen_at: 0,
        chosen: None,
    };
    let mut cycles = Vec::with_capacity(params.collections);
    let mut kept: Option<(LawerPolicy<S, A>, usize, f64)> = None;
    for cycle in 1..=params.collections {
        let t0 = Instant::now();
        let (before, plant_before) = (ledger.steps, ledger.seconds);
        let exploring = history.collect(&mut ledger, &problem, params, &explorer, cycle)?;
        history.choose_kernels::<SA>(&mut problem, params, cycle, ledger.steps.data as usize);
        history
            .data
            .forget(&problem.state_kernel(), &params.forgetting);
        let transitions: Vec<_> = history.data.transitions().copied().collect();
        let fitted =
            lawer::fit::<S, A, SA>(&params.lawer, &problem, &transitions, params.iterations);
        let evaluation = evaluate(&mut ledger, &problem, params, &fitted, cycle)?;
        let offline = (evaluation.is_none() && params.offline_choice).then(|| {
            let starts = &history.starts;
            offline_value::<S, A, SA>(
                &problem,
                &params.lawer,
                &transitions,
                &fitted,
                starts,
                params.steps,
            )
        });
        let report = EnvCycle {
            cycle,
            transitions: history.data.len(),
            exploring_return: exploring,
            evaluation_return: evaluation,
            offline_estimate: offline,
            plant: ledger.steps.since(&before),
            seconds: t0.elapsed().as_secs_f64(),
            plant_seconds: ledger.seconds - plant_before,
        };
        progress(&report);
        cycles.push(report);
        let score = evaluation.or(offline).unwrap_or(f64::INFINITY);
        if kept.as_ref().is_none_or(|k| score >= k.2) {
            kept = Some((fitted.clone(), cycle, score));
        }
        explorer = fitted;
    }
    let (policy, exported_cycle, _) = kept.unwrap_or((explorer, 0, f64::NEG_INFINITY));
    Ok(EnvOutcome {
        policy,
        exported_cycle,
        problem,
        cycles,
        data: history.data,
        plant: ledger.steps,
        seconds: start.elapsed().as_secs_f64(),
    })
}

/// The factor by which [`Selection::FirstScaled`] multiplies every `D` chosen on
/// `chosen_on` transitions once `collected` have been: `(collected / chosen_on)^(2 / (d + 4))`
/// for a kernel over `d` dims (the asymptotically best bandwidth of local linear regression,
/// `h ~ N^(-1 / (d + 4))`, Fan and Gijbels 1996, with `D ~ h^-2`). Never below 1.
pub fn rate_scale(collected: usize, chosen_on: usize, d: usize) -> f64 {
    if chosen_on == 0 || collected <= chosen_on {
        return 1.0;
    }
    (collected as f64 / chosen_on as f64).powf(2.0 / (d as f64 + 4.0))
}

/// What the loop keeps between collections: the history, the episodes' start observations
/// (where the offline estimate flies from), the history's size at the last kernel choice
/// and the kernels as last chosen.
struct History<const S: usize, const A: usize> {
    data: Dataset<S, A>,
    starts: Vec<[f64; S]>,
    chosen_at: usize,
    chosen: Option<([f64; S], [f64; A])>,
}

impl<const S: usize, const A: usize> History<S, A> {
    /// Collection `cycle`: the episodes with the stochastic `explorer`, added to the
    /// history; returns their mean return.
    fn collect<E: Env<S, A>>(
        &mut self,
        ledger: &mut Ledger<'_, E>,
        problem: &Problem<S, A>,
        params: &EnvParams,
        explorer: &LawerPolicy<S, A>,
        cycle: usize,
    ) -> Result<f64, E::Error> {
        let mut sum = 0.0;
        for e in 0..params.episodes {
            let seed = episode_seed(params.seed, cycle, e, false);
            let mut rng = ChaCha8Rng::seed_from_u64(seed);
            let (hold, mut t, mut held) = (params.hold.max(1), 0usize, None);
            let (ts, total) = ledger.episode(problem, seed, params.steps, true, |s| {
                if t % hold == 0 || held.is_none() {
                    held = Some(explorer.sample(s, &mut rng));
                }
                t += 1;
                held.unwrap_or_else(|| explorer.mean(s))
            })?;
            sum += total;
            self.starts.extend(ts.first().map(|t| t.s));
            self.data.extend(ts);
        }
        Ok(sum / params.episodes.max(1) as f64)
    }

    /// Sets `problem`'s kernels from the history when [`EnvParams::select_kernels`] says
    /// this collection is due (or narrows the first choice to `collected`, the plant's data
    /// steps so far, for [`Selection::FirstScaled`]).
    fn choose_kernels<const SA: usize>(
        &mut self,
        problem: &mut Problem<S, A>,
        params: &EnvParams,
        cycle: usize,
        collected: usize,
    ) {
        let due = match params.select_kernels {
            Selection::Given => false,
            Selection::First | Selection::FirstScaled => cycle == 1,
            Selection::Doubling => cycle == 1 || self.data.len() >= 2 * self.chosen_at,
        };
        if !due {
            if let (Selection::FirstScaled, Some((state, action))) =
                (params.select_kernels, self.chosen)
            {
                let c = rate_scale(collected, self.chosen_at, S + A);
                problem.state_bandwidth = state.map(|d| d * c);
                problem.action_bandwidth = action.map(|d| d * c);
            }
            return;
        }
        self.chosen_at = self.data.len();
        let transitions: Vec<_> = self.data.transitions().copied().collect();
        let chosen = bandwidth::select::<S, A, SA>(
            &params.lawer,
            &transitions,
            problem.angle_mask,
            problem.gamma,
            params.iterations,
            bandwidth::ROUNDS,
        );
        problem.state_bandwidth = chosen.state;
        problem.action_bandwidth = chosen.action;
        self.chosen = Some((chosen.state, chosen.action));
    }
}

/// The mean exploration-free return of `policy` over [`EnvParams::evaluation_episodes`]
/// episodes (counted as evaluation); `None` when none are asked for.
fn evaluate<E: Env<S, A>, const S: usize, const A: usize>(
    ledger: &mut Ledger<'_, E>,
    problem: &Problem<S, A>,
    params: &EnvParams,
    policy: &LawerPolicy<S, A>,
    cycle: usize,
) -> Result<Option<f64>, E::Error> {
    let n = params.evaluation_episodes;
    if n == 0 {
        return Ok(None);
    }
    let mut sum = 0.0;
    for e in 0..n {
        let seed = episode_seed(params.seed, cycle, e, true);
        sum += ledger
            .episode(problem, seed, params.steps, false, |s| policy.mean(s))?
            .1;
    }
    Ok(Some(sum / n as f64))
}

/// The offline estimate of `policy`'s return over `horizon` steps from `starts` in the model
/// of `data`, pessimistic where the data are thin: the model refuses below one datum's kernel
/// mass ([`crate::offline::model::MIN_SUPPORT`], as for `lawer-safe`) and every later step
/// scores the worst reward. `lawer fit`'s report answers down to any datum instead: it
/// estimates one policy, this ranks several, and leaving the data must not win.
fn offline_value<const S: usize, const A: usize, const SA: usize>(
    problem: &Problem<S, A>,
    config: &LawerParams,
    data: &[Transition<S, A>],
    policy: &LawerPolicy<S, A>,
    starts: &[[f64; S]],
    horizon: usize,
) -> f64 {
    let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
    let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
    let model = DataModel::new(data, &points, (&sk, &ak), config.ridge_q, config.cutoff);
    let act = |s: &[f64; S]| policy.mean(s);
    estimate::by_rollouts::<S, A, SA>(&model, &act, starts, horizon, 0, 0).value
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A point on [-1, 1] pushed by the action: either end terminates, 20 steps truncate.
    struct Corridor {
        x: f64,
        t: usize,
        resets: Vec<u64>,
        terminated: usize,
    }

    impl Env<1, 1> for Corridor {
        type Error = String;
        fn reset(&mut self, seed: u64) -> Result<[f64; 1], String> {
            self.resets.push(seed);
            self.t = 0;
            self.x = ((seed % 1000) as f64 / 1000.0) - 0.5;
            Ok([self.x])
        }
        fn step(&mut self, a: &[f64; 1]) -> Result<EnvStep<1>, String> {
            assert!(
                (-1.0..=1.0).contains(&a[0]),
                "actions come within the bounds"
            );
            self.t += 1;
            self.x += 0.3 * a[0];
            let terminated = self.x.abs() >= 1.0;
            self.terminated += usize::from(terminated);
            Ok(EnvStep {
                observation: [self.x.clamp(-1.0, 1.0)],
                reward: -self.x.abs(),
                terminated,
                truncated: self.t >= 20,
            })
        }
    }

    fn params(selection: Selection) -> EnvParams {
        EnvParams {
            collections: 3,
            episodes: 4,
            steps: 50,
            iterations: 5,
            lawer: LawerParams::default(),
            forgetting: Forgetting {
                per_cell: 100_000,
                ..Forgetting::default()
            },
            select_kernels: selection,
            evaluation_episodes: 0,
            offline_choice: true,
            hold: 1,
            seed: 9,
        }
    }

    fn problem() -> Problem<1, 1> {
        Problem {
            id: lawer_shared::TaskId::Custom,
            angle_mask: [false],
            state_bandwidth: [20.0],
            action_bandwidth: [4.0],
            action_low: [-1.0],
            action_high: [1.0],
            gamma: 0.95,
        }
    }

    fn corridor() -> Corridor {
        Corridor {
            x: 0.0,
            t: 0,
            resets: Vec::new(),
            terminated: 0,
        }
    }

    #[test]
    fn every_step_is_counted_and_only_terminated_ends_the_backup() {
        let mut env = corridor();
        let out = train_env::<_, 1, 1, 2>(&mut env, &problem(), &params(Selection::Given), |_| ())
            .unwrap();
        assert_eq!(env.resets.len(), 12);
        let mut seeds = env.resets.clone();
        seeds.sort_unstable();
        seeds.dedup();
        assert_eq!(seeds.len(), 12, "a distinct seed per episode");
        assert_eq!(
            out.plant.data as usize,
            out.data.len(),
            "nothing forgotten here"
        );
        assert_eq!((out.plant.evaluation, out.plant.resets), (0, 0));
        let terminals = out.data.transitions().filter(|t| t.terminal).count();
        assert_eq!(
            terminals, env.terminated,
            "a truncated episode leaves no terminal"
        );
        assert!(out.data.len() <= 12 * 20, "episodes end at the truncation");
        assert!(out.cycles.iter().all(|c| c.offline_estimate.is_some()));
    }

    #[test]
    fn held_exploration_repeats_each_draw_for_hold_steps() {
        let run = |hold| {
            let mut env = corridor();
            let params = EnvParams {
                hold,
                collections: 1,
                episodes: 1,
                ..params(Selection::Given)
            };
            let out = train_env::<_, 1, 1, 2>(&mut env, &problem(), &params, |_| ()).unwrap();
            out.data.transitions().map(|t| t.a[0]).collect::<Vec<_>>()
        };
        let (plain, held) = (run(1), run(4));
        assert!(held.len() > 4 && plain.len() > 4);
        for (t, a) in held.iter().enumerate() {
            assert_eq!(
                *a,
                held[t - t % 4],
                "step {t}: the draw of step {}",
                t - t % 4
            );
        }
        // Per-step draws differ within a block (clipped draws at a bound may repeat).
        assert!(plain.chunks(4).any(|c| c.iter().any(|a| *a != c[0])));
    }

    #[test]
    fn the_same_seed_gives_the_same_policy_and_kernels_follow_the_data() {
        let run = |selection| {
            let mut env = corridor();
            train_env::<_, 1, 1, 2>(&mut env, &problem(), &params(selection), |_| ()).unwrap()
        };
        let (a, b) = (run(Selection::Doubling), run(Selection::Doubling));
        assert_eq!(a.policy.to_snapshot(), b.policy.to_snapshot());
        assert_ne!(
            a.problem.state_bandwidth,
            problem().state_bandwidth,
            "chosen from data"
        );
    }

    #[test]
    fn scaled_kernels_narrow_at_the_regression_rate_as_the_data_grow() {
        assert_eq!(rate_scale(1000, 1000, 4), 1.0);
        assert_eq!(rate_scale(500, 1000, 4), 1.0, "never wider than chosen");
        assert!((rate_scale(10_000, 1000, 4) - 10f64.powf(0.25)).abs() < 1e-12);
        let run = |selection| {
            let mut env = corridor();
            train_env::<_, 1, 1, 2>(&mut env, &problem(), &params(selection), |_| ()).unwrap()
        };
        let (first, scaled) = (run(Selection::First), run(Selection::FirstScaled));
        assert_eq!(
            first.cycles[0].transitions, scaled.cycles[0].transitions,
            "the same first collection, so the same first choice"
        );
        // Nothing is forgotten here: the first collection's history is all it collected,
        // and the plant's data steps are all the run collected.
        let (n1, n) = (scaled.cycles[0].transitions, scaled.plant.data as usize);
        let c = rate_scale(n, n1, 2);
        assert!(c > 1.1, "three collections narrow the kernel: {c}");
        let close = |a: f64, b: f64| (a - b).abs() <= 1e-9 * b.abs();
        let (fs, ss) = (first.problem, scaled.problem);
        assert!(
            close(ss.state_bandwidth[0], fs.state_bandwidth[0] * c)
                && close(ss.action_bandwidth[0], fs.action_bandwidth[0] * c),
            "{:?} {:?} vs {:?} {:?} x {c}",
            ss.state_bandwidth,
            ss.action_bandwidth,
            fs.state_bandwidth,
            fs.action_bandwidth
        );
    }
}
