//! `lawer-safe`: the paper's LAWER with a policy-improvement step that needs no plant step.
//! It goes beyond the paper. Its plant interaction is the paper's: the collections, and the
//! one exploration-free episode per collection that reports the held policy's return.
//!
//! After collection `k` and its FQI run (Algorithm 1, eqs. 11-14):
//!
//! 1. **Candidates**: the eq. 15 policies `pi_{kappa,beta}` of [`crate::guard`] (greediness
//!    `kappa` in [`GREEDINESS`], kernel multiplier `beta` in [`RESOLUTION`]; the FQI run is
//!    shared, only eq. 15 differs).
//! 2. **Offline scores** ([`crate::offline`]): each candidate's return over an episode from
//!    the task's fixed start in the model of the history (eq. 13's smoother over the logged
//!    state changes and rewards); where the model refuses (little data near `(s, pi(s))`),
//!    or takes the episode from an allowed state into a forbidden one (a puddle,
//!    [`lawer_shared::Task::forbidden`]), every remaining step scores the history's worst
//!    reward. The held policy `pi*_{k-1}` is scored again on the same, newer history.
//! 3. **Acceptance**: the best-scored candidate `c` replaces `pi*_{k-1}` only if it scores
//!    higher, the lower confidence bound of the paired difference `J_b(c) - J_b(pi*_{k-1})`
//!    over [`REPLICATES`] Poisson-bootstrap replicates `b` of the history (the [`LEVEL`]
//!    quantile) is positive, and its mean offline return from the task's other starts
//!    ([`crate::starts::other_starts`], never the held-out ones) is at most [`ROBUST_SLACK`]
//!    worse than the held policy's: a high-confidence policy improvement (Thomas et al. 2015)
//!    judged on data only, that does not trade the other starts for the fixed one (as the
//!    guard's test). `pi*_1` is the best-scored candidate of the first collection.
//! 4. **Acting**: as the guard, the collections run the newest FQI run's stochastic policy,
//!    so the data are the paper's; `pi*_k` is the controller in service and the export.
//!
//! The held policy's own return is never an input: on a noisy plant there is no maximum of
//! noisy samples to ratchet up (the guard's winner's curse), and no plant step is spent on a
//! candidate. What it trusts instead is the history's coverage of where the candidates go.

use crate::guard::{
    lq_relabelled, narrowed, sharpened_mean, with_residuals, GREEDINESS, RESOLUTION,
};
use crate::history::Transition;
use crate::lq::ActionScale;
use crate::offline::model::{DataModel, Forbidden};
use crate::offline::{quantile, replicates, rollout, Controller};
use crate::params::LawerParams;
use crate::policy::LawerPolicy;
use crate::problem::Problem;
use lawer_shared::catch::CatchLaw;
use rayon::prelude::*;
use serde::Serialize;

pub use crate::guard::ROBUST_SLACK;

/// The episodes a policy is judged on offline: from `start` (the task's fixed one), and from
/// `others` for the robustness test, each `steps` long.
#[derive(Clone, Copy)]
pub struct Episodes<'a, const S: usize> {
    /// The fixed start.
    pub start: [f64; S],
    /// The other starts.
    pub others: &'a [[f64; S]],
    /// Steps per episode.
    pub steps: usize,
    /// The task's forbidden states, if it has any: an offline episode that enters one from an
    /// allowed state fails there ([`DataModel::with_forbidden`]).
    pub forbidden: Option<&'a Forbidden<'a, S>>,
}

impl<const S: usize> core::fmt::Debug for Episodes<'_, S> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        f.debug_struct("Episodes")
            .field("start", &self.start)
            .field("others", &self.others)
            .field("steps", &self.steps)
            .field("forbidden", &self.forbidden.is_some())
            .finish()
    }
}

/// A candidate's place in the grid: base (0: the FQI run's policy, 1: its local LQR
/// relabelling), `kappa`, `beta`, and the catch law it carries.
type Grid = (usize, f64, f64, Option<usize>);

/// Bootstrap replicates of the acceptance test.
pub const REPLICATES: usize = 16;

/// The quantile of the paired bootstrap differences that must be positive (one-sided 90%).
pub const LEVEL: f64 = 0.1;

/// What one offer decided, for reports and diagnostics.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Choice {
    /// `(kappa, beta)` of every candidate, in the order of the scores.
    pub candidates: Vec<(f64, f64)>,
    /// Whether each candidate's support actions are the local LQR ones (`lawer-safe-lq`).
    pub local: Vec<bool>,
    /// Which catch law each candidate carries (`lawer-safe-catch`), if any.
    pub catch: Vec<Option<usize>>,
    /// Every candidate's offline return from the fixed start.
    pub scores: Vec<f64>,
    /// The best-scored candidate (index into `candidates`).
    pub best: usize,
    /// The held policy's offline return on the same history (`None` on the first offer).
    pub held_score: Option<f64>,
    /// The lower confidence bound of the paired difference, where it was computed.
    pub lower_bound: Option<f64>,
    /// The best candidate's and the held policy's mean offline return from the other
    /// starts, where they were computed.
    pub others: Option<(f64, f64)>,
    /// Whether the best candidate replaced the held policy.
    pub accepted: bool,
}

/// The held policy of `lawer-safe` and its settings.
#[derive(Clone, Debug, Default)]
pub struct Safe<const S: usize, const A: usize> {
    held: Option<(LawerPolicy<S, A>, f64, f64, bool, bool)>,
    last: Option<Choice>,
    candidates: Vec<LawerPolicy<S, A>>,
    local: Option<(ActionScale<A>, f64)>,
    relabelled: Option<usize>,
    set_point: Option<[f64; S]>,
    catch_fitted: Option<bool>,
}

impl<const S: usize, const A: usize> Safe<S, A> {
    /// `lawer-safe-lq`: the candidates also come from the FQI run's policy with its support
    /// actions relabelled by the local LQR controllers of [`crate::lq`] (models fitted to
    /// the history, with `task`'s action bounds and discount).
    pub fn with_local_models<T: lawer_shared::Task<S, A>>(task: &T) -> Self {
        let scale = ActionScale::of(&task.action_low(), &task.action_high());
        Safe {
            local: Some((scale, task.gamma())),
            ..Safe::default()
        }
    }

    /// `lawer-safe-catch`: [`Safe::with_local_models`] whose candidates are also offered with
    /// each switched LQR catch of [`crate::catch`] at `task`'s set point, its model fitted
    /// to the history's transitions near the set point (no probe, no reset); none where
    /// the task has no set point or the model is refused.
    pub fn with_catch<T: lawer_shared::Task<S, A>>(task: &T) -> Self {
        Safe {
            set_point: task.set_point(),
            ..Safe::with_local_models(task)
        }
    }

    /// Steps 1-3 for the policy `fitted` of an FQI run on `data`, judged over `episodes`,
    /// the bootstrap seeded by `seed`: whether a candidate was accepted. Touches no plant.
    pub fn offer<const SA: usize>(
        &mut self,
        problem: &Problem<S, A>,
        params: &LawerParams,
        fitted: &LawerPolicy<S, A>,
        data: &[Transition<S, A>],
        episodes: Episodes<'_, S>,
        seed: u64,
    ) -> bool {
        let (start, steps) = (episodes.start, episodes.steps);
        let (sk, ak) = (problem.state_kernel(), problem.action_kernel());
        let points: Vec<[f64; S]> = data.iter().map(|t| t.s).collect();
        let model = DataModel::new(data, &points, (&sk, &ak), params.ridge_q, params.cutoff)
            .with_forbidden(episodes.forbidden);
        let bases = self.bases(fitted, data);
        let laws = self.laws(fitted, data);
        let catches: Vec<Option<usize>> = std::iter::once(None)
            .chain((0..laws.len()).map(Some))
            .collect();
        let catches = &catches;
        let grid: Vec<Grid> = (0..bases.len())
            .flat_map(|b| {
                catches.iter().flat_map(move |&c| {
                    RESOLUTION.iter().flat_map(move |&beta| {
                        GREEDINESS.iter().map(move |&kappa| (b, kappa, beta, c))
                    })
                })
            })
            .collect();
        self.candidates = grid
            .par_iter()
            .map(|&(b, kappa, beta, c)| {
                let mut p = narrowed(sharpened_mean(&bases[b], kappa), beta);
                p.catch = c.and_then(|i| laws.get(i).copied());
                p
            })
            .collect();
        let scores: Vec<f64> = self
            .candidates
            .par_iter()
            .map(|p| rollout::<S, A, SA>(&model, &|s| p.mean(s), start, steps, None).value)
            .collect();
        // The first best on a tie (grid order).
        let best = (0..scores.len()).fold(0, |b, i| if scores[i] > scores[b] { i } else { b });
        let mut choice = Choice {
            candidates: grid
                .iter()
                .map(|&(_, kappa, beta, _)| (kappa, beta))
                .collect(),
            local: grid.iter().map(|&(b, ..)| b > 0).collect(),
            catch: grid.iter().map(|&(.., c)| c).collect(),
            scores,
            best,
            held_score: None,
            lower_bound: None,
            others: None,
            accepted: false,
        };
        choice.accepted = match &self.held {
            None => true,
            Some((held, ..)) => {
                let best = &self.candidates[best];
                improves::<S, A, SA>(&model, best, held, episodes, seed, &mut choice)
            }
        };
        if choice.accepted {
            let (b, kappa, beta, c) = grid[best];
            let full = match (b, kappa, beta, c) {
                (0, 1.0, 1.0, None) => fitted.clone(),
                _ => with_residuals(self.candidates[best].clone()),
            };
            self.held = Some((full, kappa, beta, b > 0, c.is_some()));
        }
        let accepted = choice.accepted;
        self.last = Some(choice);
        accepted
    }

    /// The held policy `pi*_k` (`None` before the first offer).
    pub fn policy(&self) -> Option<&LawerPolicy<S, A>> {
        self.held.as_ref().map(|h| &h.0)
    }

    /// The FQI run's policy and, for `lawer-safe-lq`, its relabelling by the local LQR
    /// controllers where the local models accept some support points (from `data` alone).
    fn bases(
        &mut self,
        fitted: &LawerPolicy<S, A>,
        data: &[Transition<S, A>],
    ) -> Vec<LawerPolicy<S, A>> {
        let mut bases = vec![fitted.clone()];
        if let Some((scale, gamma)) = &self.local {
            let (count, local) = lq_relabelled(fitted, data, scale, *gamma);
            self.relabelled = Some(count);
            bases.extend(local);
        }
        bases
    }

    /// For `lawer-safe-catch`: the catch's laws at the set point, fitted to the history's
    /// transitions near it ([`crate::catch::laws`]).
    fn laws(
        &mut self,
        fitted: &LawerPolicy<S, A>,
        data: &[Transition<S, A>],
    ) -> Vec<CatchLaw<f64, S, A>> {
        let (Some(centre), Some((scale, gamma))) = (self.set_point, &self.local) else {
            return Vec::new();
        };
        let fit = crate::catch::laws(data, &fitted.params.kernel, scale, *gamma, &centre);
        self.catch_fitted = Some(fit.is_ok());
        fit.unwrap_or_default()
    }

    /// For `lawer-safe-catch`: whether the held policy carries the catch.
    pub fn caught(&self) -> Option<bool> {
        self.set_point.and(self.held.as_ref().map(|h| h.4))
    }

    /// For `lawer-safe-catch`: whether the last offer's history gave the catch a model.
    pub fn catch_fitted(&self) -> Option<bool> {
        self.catch_fitted
    }

    /// For `lawer-safe-lq`: whether the held policy's support actions are the local LQR
    /// controllers'.
    pub fn local(&self) -> Option<bool> {
        self.local.as_ref().and(self.held.as_ref().map(|h| h.3))
    }

    /// For `lawer-safe-lq`: how many support points the last offer's local models
    /// relabelled.
    pub fn relabelled(&self) -> Option<usize> {
        self.relabelled
    }

    /// The held policy's greediness and kernel multipliers.
    pub fn multipliers(&self) -> Option<(f64, f64)> {
        self.held.as_ref().map(|h| (h.1, h.2))
    }

    /// What the last offer decided.
    pub fn last_choice(&self) -> Option<&Choice> {
        self.last.as_ref()
    }

    /// The last offer's candidates, in the order of its scores (for diagnostics).
    pub fn candidates(&self) -> &[LawerPolicy<S, A>] {
        &self.candidates
    }
}

/// Step 3: whether `candidate`, the best-scored of `choice`, improves on `held` in `model`
/// with confidence; records the held policy's score, the bound and the other starts' means
/// in `choice` as far as the test got.
fn improves<const S: usize, const A: usize, const SA: usize>(
    model: &DataModel<'_, S, A>,
    candidate: &LawerPolicy<S, A>,
    held: &LawerPolicy<S, A>,
    episodes: Episodes<'_, S>,
    seed: u64,
    choice: &mut Choice,
) -> bool {
    let (start, steps) = (episodes.start, episodes.steps);
    let value = |p: &LawerPolicy<S, A>, from: [f64; S]| {
        rollout::<S, A, SA>(model, &|s| p.mean(s), from, steps, None).value
    };
    let h = value(held, start);
    choice.held_score = Some(h);
    if choice.scores[choice.best] <= h {
        return false;
    }
    let pair: [&Controller<'_, S, A>; 2] = [&|s| candidate.mean(s), &|s| held.mean(s)];
    let values = replicates::<S, A, SA>(model, &pair, start, steps, REPLICATES, seed);
    let diffs: Vec<f64> = values.iter().map(|v| v[0] - v[1]).collect();
    let lcb = quantile(&diffs, LEVEL);
    choice.lower_bound = Some(lcb);
    if lcb <= 0.0 {
        return false;
    }
    let mean = |p: &LawerPolicy<S, A>| {
        let values: Vec<f64> = episodes.others.par_iter().map(|&o| value(p, o)).collect();
        values.iter().sum::<f64>() / values.len().max(1) as f64
    };
    let (mc, mh) = (mean(candidate), mean(held));
    choice.others = Some((mc, mh));
    mc >= mh - ROBUST_SLACK * mh.abs()
}

/// How well the last offer's offline scores ranked its candidates, judged on a plant
/// (`--diagnose`: simulator reporting, never an input to learning).
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Diagnosis {
    /// Every candidate's exploration-free return on the plant, in the order of the scores.
    pub returns: Vec<f64>,
    /// Spearman's rank correlation of the offline scores and those returns.
    pub rank_correlation: f64,
    /// The truly best candidate's return less the best-scored one's (0: the right choice).
    pub regret: f64,
}

/// [`Diagnosis`] of `safe`'s last offer: its candidates' returns on `task` from `start`.
pub fn diagnose<T: lawer_shared::Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    safe: &Safe<S, A>,
    start: [f64; S],
) -> Option<Diagnosis> {
    let choice = safe.last_choice()?;
    let returns: Vec<f64> = safe
        .candidates()
        .par_iter()
        .map(|p| crate::starts::return_from(task, p, start))
        .collect();
    let top = returns.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    Some(Diagnosis {
        rank_correlation: rank_correlation(&choice.scores, &returns),
        regret: top - returns.get(choice.best).copied().unwrap_or(f64::NAN),
        returns,
    })
}

/// Spearman's rank correlation of `x` and `y` (average ranks on ties; `NaN` when either is
/// constant or they are shorter than 2).
pub fn rank_correlation(x: &[f64], y: &[f64]) -> f64 {
    fn ranks(v: &[f64]) -> Vec<f64> {
        let mut order: Vec<usize> = (0..v.len()).collect();
        order.sort_by(|&a, &b| v[a].total_cmp(&v[b]));
        let mut r = vec![0.0; v.len()];
        let mut i = 0;
        while i < order.len() {
            let mut j = i;
            while j + 1 < order.len() && v[order[j + 1]] == v[order[i]] {
                j += 1;
            }
            for &k in &order[i..=j] {
                r[k] = (i + j) as f64 / 2.0;
            }
            i = j + 1;
        }
        r
    }
    let n = x.len().min(y.len());
    if n < 2 {
        return f64::NAN;
    }
    let (rx, ry) = (ranks(&x[..n]), ranks(&y[..n]));
    let mean = (n - 1) as f64 / 2.0;
    let (mut sxy, mut sxx, mut syy) = (0.0, 0.0, 0.0);
    for k in 0..n {
        let (a, b) = (rx[k] - mean, ry[k] - mean);
        sxy += a * b;
        sxx += a * a;
        syy += b * b;
    }
    sxy / (sxx * syy).sqrt()
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::pendulum::Pendulum;
    use lawer_shared::Task;

    #[test]
    fn the_first_offer_is_taken_and_the_same_policy_again_is_no_improvement() {
        let (task, settings) = (Pendulum::STANDARD, Pendulum::SETTINGS);
        let problem = Problem::of(&task, &settings);
        let params = LawerParams::default();
        let data: Vec<_> = crate::bench::pendulum_data(1500, 2)
            .transitions()
            .copied()
            .collect();
        let fitted = crate::lawer::fit::<2, 1, 3>(&params, &problem, &data, 5);
        let others = crate::starts::other_starts(&task);
        let episode = Episodes {
            start: task.fixed_start(),
            others: &others,
            steps: task.episode_steps(),
            forbidden: None,
        };
        let mut safe = Safe::default();
        assert!(safe.offer::<3>(&problem, &params, &fitted, &data, episode, 1));
        let first = safe.last_choice().unwrap().clone();
        assert_eq!(first.scores.len(), GREEDINESS.len() * RESOLUTION.len());
        assert_eq!(safe.multipliers(), Some(first.candidates[first.best]));
        // The held policy is the best of the same candidates on the same data: no candidate
        // scores higher, so nothing replaces it.
        assert!(!safe.offer::<3>(&problem, &params, &fitted, &data, episode, 1));
        let again = safe.last_choice().unwrap();
        assert_eq!(again.held_score, Some(first.scores[first.best]));
        assert_eq!(again.lower_bound, None);
    }

    #[test]
    fn rank_correlation_is_spearman_s() {
        assert_eq!(rank_correlation(&[1.0, 2.0, 3.0], &[10.0, 20.0, 30.0]), 1.0);
        assert_eq!(rank_correlation(&[1.0, 2.0, 3.0], &[3.0, 2.0, 1.0]), -1.0);
        assert!(rank_correlation(&[1.0, 1.0], &[1.0, 2.0]).is_nan());
        // Ties take the average rank: x ranks (0, 1.5, 1.5, 3).
        let r = rank_correlation(&[1.0, 2.0, 2.0, 4.0], &[1.0, 2.0, 3.0, 4.0]);
        assert!((r - 0.948_683).abs() < 1e-5, "{r}");
    }
}
