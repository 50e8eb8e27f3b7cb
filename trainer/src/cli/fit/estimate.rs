//! `lawer fit`'s offline estimate of its policy's return ([`crate::offline::estimate`]): from the
//! data alone, at the data's episode starts, with a bootstrap interval and the fraction of
//! the policy's queries where the data are thin.

use super::{FitArgs, FitJob};
use crate::cli::progress;
use crate::guard::{narrowed, sharpened_mean, with_residuals, RESOLUTION};
use crate::history::Transition;
use crate::offline::episodes::Episodes;
use crate::offline::estimate::{self, Estimate};
use crate::offline::model::DataModel;
use crate::params::LawerParams;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use std::time::Instant;

/// The greediness multipliers `kappa` that `--choose offline` scores: lawer-safe's
/// [`crate::guard::GREEDINESS`] and, below them, the behaviour's end of eq. 15: `kappa = 0`
/// gives every datum `u_j = 1`, the local linear regression of the logged actions (the
/// behaviour policy's mean), and `1/4` continues the ladder's halving towards it. Online the
/// behaviour is the learner's own noisy explorer and cloning it gains nothing; a batch log may
/// hold a controller better than the FQI run's greedy policy (docs/batch.md: on 20 expert
/// swing-ups the FQI run's policy spins past the top, `kappa = 1/4` flies the expert's return).
pub const BATCH_GREEDINESS: [f64; 8] = [1.0, 0.5, 2.0, 4.0, 8.0, 16.0, 0.25, 0.0];

/// The longest horizon estimated when the data's episodes are longer (a log of one long run
/// of a continuing task): `--horizon` sets another.
pub const MAX_HORIZON: usize = 1000;

/// The most episode starts the estimate flies from (evenly spaced through the log's): its cost
/// is starts x horizon x (1 + replicates) policy evaluations, so a million-row log of 6,667
/// episodes is judged from 100 of them, not all.
pub const MAX_STARTS: usize = 100;

/// The starts the estimate flies from: at most [`MAX_STARTS`] of the log's, evenly spaced.
pub(super) fn estimate_starts<const S: usize>(episodes: &Episodes<S>) -> Vec<[f64; S]> {
    evenly(&episodes.starts, MAX_STARTS)
}

/// At most `k` of `all`, evenly spaced, the first among them.
fn evenly<const S: usize>(all: &[[f64; S]], k: usize) -> Vec<[f64; S]> {
    let k = all.len().min(k);
    (0..k).map(|i| all[i * all.len() / k]).collect()
}

/// Why the data give neither an offline estimate nor a choice of export.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub(super) enum Withheld {
    /// No transition, or no episode start to fly from.
    NoStart,
    /// A horizon of one step scores a start's reward and nothing of where the policy leads
    /// (a log of independent rows has a median episode length of 1). Not where most of the
    /// data's episodes end on a terminal flag: there one step is the whole episode.
    OneStep,
}

impl Withheld {
    /// What the report says.
    pub(super) fn message(self) -> &'static str {
        match self {
            Withheld::NoStart => "the data hold no episode start to fly from",
            Withheld::OneStep => {
                "a horizon of one step scores only the start's reward (the data's episodes are one row long and not terminal: independent rows); give --horizon N, N >= 2, to fly N steps in the data's model"
            }
        }
    }
}

impl serde::Serialize for Withheld {
    fn serialize<Z: serde::Serializer>(&self, s: Z) -> Result<Z::Ok, Z::Error> {
        s.serialize_str(self.message())
    }
}

/// What the estimate needs besides the data and the policy.
#[derive(Clone, Copy, Debug)]
pub(super) struct EstimateRule {
    /// Steps per episode (`None`: the data's median episode length, at most [`MAX_HORIZON`]).
    pub horizon: Option<usize>,
    /// Bootstrap replicates (0: the estimate without an interval).
    pub replicates: usize,
    /// Seed of the bootstrap.
    pub seed: u64,
}

impl EstimateRule {
    /// The rule of the command line; `None` with `--no-estimate`.
    pub(super) fn of(args: &FitArgs) -> Option<Self> {
        (!args.no_estimate).then_some(EstimateRule {
            horizon: args.horizon,
            replicates: args.replicates,
            seed: args.seed,
        })
    }

    /// The rule `--choose offline` scores the candidates by (with or without
    /// `--no-estimate`); `None` with `--choose fitted`.
    pub(super) fn for_choice(args: &FitArgs) -> Option<Self> {
        (args.export_rule() == super::Choose::Offline).then_some(EstimateRule {
            horizon: args.horizon,
            replicates: 0,
            seed: args.seed,
        })
    }

    /// The steps each estimated episode flies (`--horizon`, or the data's median episode
    /// length up to [`MAX_HORIZON`]), or why the data give no estimate.
    fn horizon<const S: usize, const A: usize>(
        &self,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
    ) -> Result<usize, Withheld> {
        let horizon = self
            .horizon
            .unwrap_or_else(|| episodes.median_length().min(MAX_HORIZON));
        if episodes.starts.is_empty() || data.is_empty() {
            Err(Withheld::NoStart)
        } else if horizon < 2 && 2 * episodes.terminated <= episodes.count {
            Err(Withheld::OneStep)
        } else {
            Ok(horizon)
        }
    }

    /// The rollout estimate of `policy`'s mean action on `data` with `problem`'s kernels, from
    /// the starts of `episodes`, or why there is none.
    pub(super) fn estimate<const S: usize, const A: usize, const SA: usize>(
        &self,
        config: &LawerParams,
        problem: &Problem<S, A>,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
        policy: &LawerPolicy<S, A>,
    ) -> Result<Estimate, Withheld> {
        let horizon = self.horizon(data, episodes)?;
        let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
        let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let model = estimating(DataModel::new(
            data,
            &points,
            (&sk, &ak),
            config.ridge_q,
            config.cutoff,
        ));
        let mean = |s: &[f64; S]| policy.mean(s);
        let starts = estimate_starts(episodes);
        Ok(estimate::by_rollouts::<S, A, SA>(
            &model,
            &mean,
            &starts,
            horizon,
            self.replicates,
            self.seed,
        ))
    }
}

/// The estimate's model of the data from `model`: answering down to any datum, and from the
/// state's neighbours where the action is beyond every logged one near it. The report's
/// estimate and the export's confirmation rate with this one model.
fn estimating<'a, const S: usize, const A: usize>(
    model: DataModel<'a, S, A>,
) -> DataModel<'a, S, A> {
    model.with_min_support(0.0).with_state_fallback()
}

/// The starts a candidate is scored from when the export is chosen offline (evenly spaced
/// through the estimate's starts).
pub const CHOICE_STARTS: usize = 20;

/// What `--choose offline` decided.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub(super) struct OfflineChoice {
    /// The best-scored candidate's greediness and kernel multipliers.
    pub kappa: f64,
    /// See `kappa`.
    pub beta: f64,
    /// The FQI run's policy's and the candidate's returns in the estimate's model (from
    /// all of its starts), where the candidate is not the FQI run's policy itself.
    pub confirmation: Option<(f64, f64)>,
    /// The fraction of the candidate's confirming steps where the estimate's model found
    /// no datum for the action: answered from the state neighbours alone
    /// ([`Estimate::extrapolated_fraction`]) or, with none either, scored at the data's worst
    /// reward ([`Estimate::unanswered_fraction`]).
    pub unanswered: Option<f64>,
    /// Whether the candidate is exported (it scored best and the confirmation agreed; the
    /// FQI run's policy, `kappa = beta = 1`, where the choice was withheld).
    pub exported: bool,
    /// Why no candidate was scored, where none was.
    pub withheld: Option<Withheld>,
}

/// The largest fraction of a candidate's confirming steps that may be unanswered by a datum
/// near the action: a rating that is mostly the worst reward filled in, or mostly the state
/// neighbours' extrapolation to actions nobody logged, says little about the policy (a review
/// found a candidate exported on a rating 69% filler, which lost 43 from the bottom).
pub const MAX_UNANSWERED: f64 = 0.5;

/// The fraction of `e`'s steps without a datum near the action (extrapolated or unanswered).
fn unanswered(e: &Estimate) -> f64 {
    e.unanswered_fraction + e.extrapolated_fraction
}

/// Whether the estimate's own model confirms a candidate rated `after` over the FQI run's
/// policy rated `before`: it rates the candidate higher, on steps at least half of which it
/// answered from data near the action ([`MAX_UNANSWERED`]).
fn confirms(before: &Estimate, after: &Estimate) -> bool {
    after.value > before.value && unanswered(after) <= MAX_UNANSWERED
}

impl EstimateRule {
    /// `--choose offline`: among lawer-safe's candidates of `fitted` (greediness `kappa` in
    /// [`BATCH_GREEDINESS`], kernel multiplier `beta` in [`RESOLUTION`]: eq. 15 of the same fit),
    /// the one with the highest mean return in the data's pessimistic model (lawer-safe's:
    /// where the data's kernel mass is below one datum, the rest of the episode scores the
    /// data's worst reward) from [`CHOICE_STARTS`] of the data's starts; exported only if the
    /// estimate's own model (answering down to any datum, from all of the estimate's starts,
    /// most of them unseen by the choice) also rates it above `fitted` and answers at least
    /// half of its steps ([`MAX_UNANSWERED`]). Otherwise, and where the estimate is withheld
    /// ([`Withheld`]), `fitted`.
    pub(super) fn choose<const S: usize, const A: usize, const SA: usize>(
        &self,
        config: &LawerParams,
        problem: &Problem<S, A>,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
        fitted: LawerPolicy<S, A>,
    ) -> (LawerPolicy<S, A>, OfflineChoice) {
        let mut choice = OfflineChoice {
            kappa: 1.0,
            beta: 1.0,
            confirmation: None,
            unanswered: None,
            exported: true,
            withheld: None,
        };
        let horizon = match self.horizon(data, episodes) {
            Ok(h) => h,
            Err(why) => {
                choice.withheld = Some(why);
                return (fitted, choice);
            }
        };
        let all = estimate_starts(episodes);
        let few = evenly(&all, CHOICE_STARTS);
        let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
        let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let model = DataModel::new(data, &points, (&sk, &ak), config.ridge_q, config.cutoff);
        // A policy's rating: its estimate without replicates (the mean return) in `model`.
        let rate = |model: &DataModel<'_, S, A>, p: &LawerPolicy<S, A>, starts: &[[f64; S]]| {
            estimate::by_rollouts::<S, A, SA>(model, &|x| p.mean(x), starts, horizon, 0, self.seed)
        };
        let grid: Vec<(f64, f64)> = RESOLUTION
            .iter()
            .flat_map(|&beta| BATCH_GREEDINESS.iter().map(move |&kappa| (kappa, beta)))
            .collect();
        let candidate = |(kappa, beta): (f64, f64)| narrowed(sharpened_mean(&fitted, kappa), beta);
        let scores: Vec<f64> = grid
            .iter()
            .map(|&g| rate(&model, &candidate(g), &few).value)
            .collect();
        // The first best on a tie: grid[0] is (1, 1), the FQI run's policy.
        let best = (0..scores.len()).fold(0, |b, i| if scores[i] > scores[b] { i } else { b });
        (choice.kappa, choice.beta) = grid[best];
        if best == 0 {
            return (fitted, choice);
        }
        let plain = estimating(model);
        let best = candidate(grid[best]);
        let (before, after) = (rate(&plain, &fitted, &all), rate(&plain, &best, &all));
        choice.confirmation = Some((before.value, after.value));
        choice.unanswered = Some(unanswered(&after));
        choice.exported = confirms(&before, &after);
        if choice.exported {
            (with_residuals(best), choice)
        } else {
            (fitted, choice)
        }
    }
}

impl FitJob {
    /// The policy exported from the FQI run's `fitted` (`--choose`), and what
    /// `--choose offline` decided.
    pub(super) fn export<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &Problem<S, A>,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
        fitted: LawerPolicy<S, A>,
    ) -> (LawerPolicy<S, A>, Option<OfflineChoice>) {
        match self.choice {
            Some(rule) => {
                let (p, c) = rule.choose::<S, A, SA>(&self.config, problem, data, episodes, fitted);
                (p, Some(c))
            }
            None => (fitted, None),
        }
    }

    /// The offline estimate of `policy` (with a spinner meanwhile) or why the data give none,
    /// and its seconds; all `None` with `--no-estimate`.
    pub(super) fn offline_estimate<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &Problem<S, A>,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
        policy: &LawerPolicy<S, A>,
    ) -> (Option<Estimate>, Option<Withheld>, Option<f64>) {
        let Some(rule) = self.estimate else {
            return (None, None, None);
        };
        let start = Instant::now();
        let spinner = progress::spinner("offline estimate of the return".to_string());
        let e = rule.estimate::<S, A, SA>(&self.config, problem, data, episodes, policy);
        spinner.finish_and_clear();
        let seconds = Some(start.elapsed().as_secs_f64());
        match e {
            Ok(e) => (Some(e), None, seconds),
            Err(why) => (None, Some(why), seconds),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::{confirms, Estimate, BATCH_GREEDINESS, MAX_UNANSWERED};
    use crate::guard::GREEDINESS;

    fn rated(value: f64, unanswered_fraction: f64) -> Estimate {
        Estimate {
            value,
            interval: [value, value],
            level: 0.9,
            replicates: 0,
            starts: 20,
            horizon: 150,
            low_support_fraction: 0.0,
            unanswered_fraction,
            extrapolated_fraction: 0.0,
        }
    }

    /// No log here makes the best-scored candidate's confirmation mostly filler any more
    /// (docs/batch.md): the rule is checked on its own.
    #[test]
    fn a_confirmation_mostly_filled_in_or_rated_lower_refuses() {
        let fitted = rated(-200.0, 0.0);
        assert!(confirms(&fitted, &rated(-150.0, 0.0)));
        assert!(confirms(&fitted, &rated(-150.0, MAX_UNANSWERED)));
        assert!(
            !confirms(&fitted, &rated(-150.0, 0.69)),
            "the review's 69% filler"
        );
        assert!(
            !confirms(&fitted, &rated(-200.0, 0.0)),
            "a tie keeps the FQI run's"
        );
        assert!(!confirms(&fitted, &rated(-250.0, 0.0)));
        // Steps answered from the state neighbours alone count against it as filler did.
        let beyond = Estimate {
            extrapolated_fraction: 0.4,
            ..rated(-150.0, 0.2)
        };
        assert!(!confirms(&fitted, &beyond));
        assert!(confirms(
            &fitted,
            &Estimate {
                unanswered_fraction: 0.1,
                ..beyond
            }
        ));
    }

    #[test]
    fn the_batch_ladder_is_lawer_safe_s_then_down_to_cloning() {
        // grid[0] must stay (1, 1), the FQI run's own policy, which a tie keeps.
        assert_eq!(BATCH_GREEDINESS[..GREEDINESS.len()], GREEDINESS);
        assert_eq!(BATCH_GREEDINESS[0], 1.0);
        assert_eq!(BATCH_GREEDINESS.last(), Some(&0.0));
    }
}
