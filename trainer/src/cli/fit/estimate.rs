//! `lawer fit`'s offline estimate of its policy's return ([`crate::offline::estimate`]): from the
//! data alone, at the data's episode starts, with a bootstrap interval and the fraction of
//! the policy's queries where the data are thin.

use super::{FitArgs, FitJob};
use crate::cli::progress;
use crate::history::Transition;
use crate::offline::episodes::Episodes;
use crate::offline::estimate::{self, Estimate};
use crate::offline::model::DataModel;
use crate::params::LawerParams;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use std::time::Instant;

/// The longest horizon estimated when the data's episodes are longer (a log of one long run
/// of a continuing task): `--horizon` sets another.
pub const MAX_HORIZON: usize = 1000;

/// The most episode starts the estimate flies from (evenly spaced through the log's): its cost
/// is starts x horizon x (1 + replicates) policy evaluations, so a million-row log of 6,667
/// episodes is judged from 100 of them, not all.
pub const MAX_STARTS: usize = 100;

/// The starts the estimate flies from: at most [`MAX_STARTS`] of the log's, evenly spaced.
pub(super) fn estimate_starts<const S: usize>(episodes: &Episodes<S>) -> Vec<[f64; S]> {
    let all = &episodes.starts;
    let k = all.len().min(MAX_STARTS);
    (0..k).map(|i| all[i * all.len() / k]).collect()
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

    /// The rollout estimate of `policy`'s mean action on `data` with `problem`'s kernels, from the starts of
    /// `episodes`; `None` where the data hold no episode start.
    pub(super) fn estimate<const S: usize, const A: usize, const SA: usize>(
        &self,
        config: &LawerParams,
        problem: &Problem<S, A>,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
        policy: &LawerPolicy<S, A>,
    ) -> Option<Estimate> {
        let horizon = self
            .horizon
            .unwrap_or_else(|| episodes.median_length().min(MAX_HORIZON));
        if episodes.starts.is_empty() || horizon == 0 || data.is_empty() {
            return None;
        }
        let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
        let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let model = DataModel::new(data, &points, (&sk, &ak), config.ridge_q, config.cutoff)
            .with_min_support(0.0);
        let mean = |s: &[f64; S]| policy.mean(s);
        let starts = estimate_starts(episodes);
        Some(estimate::by_rollouts::<S, A, SA>(
            &model,
            &mean,
            &starts,
            horizon,
            self.replicates,
            self.seed,
        ))
    }
}

impl FitJob {
    /// The offline estimate of `policy` (with a spinner meanwhile) and its seconds; `None`
    /// with `--no-estimate` or where the data hold no episode start.
    pub(super) fn offline_estimate<const S: usize, const A: usize, const SA: usize>(
        &self,
        problem: &Problem<S, A>,
        data: &[Transition<S, A>],
        episodes: &Episodes<S>,
        policy: &LawerPolicy<S, A>,
    ) -> (Option<Estimate>, Option<f64>) {
        let start = Instant::now();
        let estimate = self.estimate.and_then(|rule| {
            let spinner = progress::spinner("offline estimate of the return".to_string());
            let e = rule.estimate::<S, A, SA>(&self.config, problem, data, episodes, policy);
            spinner.finish_and_clear();
            e.map(|e| (e, start.elapsed().as_secs_f64()))
        });
        estimate.unzip()
    }
}
