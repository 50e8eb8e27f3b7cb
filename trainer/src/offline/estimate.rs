//! The offline estimate `lawer fit` reports of its policy's return, with no plant: the
//! policy's exploration-free episodes from the data's episode starts ([`super::episodes`]),
//! flown in the data's model of the plant ([`super::model::DataModel`], eq. 13's smoother
//! applied to the logged state changes and rewards), averaged over the starts.
//!
//! - The model answers wherever its regression has a datum within the kernel cut-off; a step
//!   on a kernel mass below [`super::model::MIN_SUPPORT`] (one datum's worth at the query) is counted as low
//!   support and reported, since there the model extrapolates. A step whose action is
//!   beyond every logged one near its state (no joint weight within the cut-off, some state
//!   weight) is answered from the state neighbours alone, linear in the action
//!   ([`super::model::DataModel::with_state_fallback`], counted in `extrapolated_fraction`);
//!   a step with no datum near its state at all ends the episode's model, and its remaining
//!   steps are scored at the data's worst reward. The estimate's model is the caller's:
//!   `lawer fit` builds it with the fallback, a ranking of candidates without.
//! - Uncertainty: the Bayesian bootstrap over transitions
//!   ([`super::exponential_multiplicity`], Exp(1) weights) reweights the model's regressions,
//!   and the [`LEVEL`] percentile interval of the replicates' estimates is reported. Not the
//!   Poisson bootstrap: it drops a third of the transitions from each replicate, and on a
//!   thinned log (a few per cell) that removes support the data have, so its replicates fall
//!   below the estimate (measured: an interval of [-169.0, -104.1] about -104.1 on the foreign
//!   `good` log). It measures the variance from the data's finiteness, not the smoother's
//!   bias; the low-support fraction says where to distrust the figure. The replicates fly
//!   from at most [`REPLICATE_STARTS`] of the starts (evenly spaced), and each replicate's
//!   deviation from the plain model on those starts is added to the estimate over all of
//!   them: the interval is the data's variance measured on a subset of the starts, at a
//!   fifth of the cost of flying every replicate from every start (on 15,000 foreign
//!   transitions that was 150 s of a 211 s fit).
//!
//! Why rollouts and not fitted Q evaluation (FQE, iterating `Q_k(s, a) = E[r + Q_{k-1}(s',
//! pi(s'))]` through the same smoother): eq. 13's local linear rows are not an averager
//! (their coefficients are signed and their absolute sum exceeds 1), so iterated over a
//! 150-step horizon the backups compound their errors; and the value of a policy that holds
//! an unstable equilibrium is nearly discontinuous (held or fallen), which a smoother
//! blurs at every backup. Measured on the foreign pendulum mixture log (docs/batch.md) with
//! the paper's kernels: FQE -43.9 / -100.9 / -260.0 after 10 / 40 / 150 steps against the
//! plant's -44.9 / -84.9 / -86.2 from the same 100 starts (and divergent with kernels four
//! times narrower), where these rollouts give -88.9 for 150 steps: the dynamics are smooth
//! where the value is not.

use super::model::DataModel;
use super::{exponential_multiplicity, quantile, rollout, Controller, Rollout};
use rayon::prelude::*;
use serde::Serialize;

/// Bootstrap replicates `lawer fit` runs by default.
pub const REPLICATES: usize = 20;

/// The most starts each bootstrap replicate flies from.
pub const REPLICATE_STARTS: usize = 20;

/// The two-sided level of the reported percentile interval.
pub const LEVEL: f64 = 0.9;

/// An offline estimate of a policy's return.
#[derive(Clone, Debug, PartialEq, Serialize)]
pub struct Estimate {
    /// The mean return over the starts, in the model of the data as they are.
    pub value: f64,
    /// The [`LEVEL`] percentile interval of the bootstrap replicates' estimates
    /// (`[value, value]` without replicates).
    pub interval: [f64; 2],
    /// The interval's level.
    pub level: f64,
    /// Bootstrap replicates.
    pub replicates: usize,
    /// Start states averaged over.
    pub starts: usize,
    /// Steps per episode (the return is their undiscounted sum).
    pub horizon: usize,
    /// Fraction of the episodes' steps answered on a kernel mass below [`super::model::MIN_SUPPORT`].
    pub low_support_fraction: f64,
    /// Fraction of the steps after the model found no datum (scored at the worst reward).
    pub unanswered_fraction: f64,
    /// Fraction of the steps answered from the state neighbours alone, the policy's action
    /// beyond the logged ones near that state (a model [`DataModel::with_state_fallback`];
    /// these steps are low-support steps too).
    pub extrapolated_fraction: f64,
}

/// The estimate of `policy`'s mean return over `horizon` steps from `starts` in `model`
/// (which should answer wherever it has data: [`DataModel::with_min_support`] 0), with
/// `replicates` Bayesian-bootstrap replicates of stream `seed`. Deterministic for a seed,
/// whatever the thread count.
pub fn by_rollouts<const S: usize, const A: usize, const SA: usize>(
    model: &DataModel<'_, S, A>,
    policy: &Controller<'_, S, A>,
    starts: &[[f64; S]],
    horizon: usize,
    replicates: usize,
    seed: u64,
) -> Estimate {
    let n = model.data().len();
    let run = |starts: &[[f64; S]], m: Option<&[f64]>| -> Vec<Rollout> {
        starts
            .par_iter()
            .map(|s| rollout::<S, A, SA>(model, policy, *s, horizon, m))
            .collect()
    };
    let mean = |out: &[Rollout]| out.iter().map(|r| r.value).sum::<f64>() / out.len().max(1) as f64;
    let plain = run(starts, None);
    let steps = (plain.len() * horizon).max(1) as f64;
    let low = plain.iter().map(|r| r.low_support).sum::<usize>() as f64 / steps;
    let lost = plain.iter().map(|r| horizon - r.supported).sum::<usize>() as f64 / steps;
    let beyond = plain.iter().map(|r| r.extrapolated).sum::<usize>() as f64 / steps;
    let value = mean(&plain);
    let m = starts.len().clamp(1, REPLICATE_STARTS);
    let picks: Vec<usize> = (0..m).map(|k| k * starts.len() / m).collect();
    let few: Vec<[f64; S]> = picks
        .iter()
        .filter_map(|&i| starts.get(i).copied())
        .collect();
    let few_plain: Vec<Rollout> = picks
        .iter()
        .filter_map(|&i| plain.get(i).copied())
        .collect();
    let shift = value - mean(&few_plain);
    let draws: Vec<f64> = (0..replicates)
        .map(|b| mean(&run(&few, Some(&exponential_multiplicity(n, seed, b)))) + shift)
        .collect();
    let tail = (1.0 - LEVEL) / 2.0;
    let interval = if draws.is_empty() {
        [value, value]
    } else {
        [quantile(&draws, tail), quantile(&draws, 1.0 - tail)]
    };
    Estimate {
        value,
        interval,
        level: LEVEL,
        replicates,
        starts: starts.len(),
        horizon,
        low_support_fraction: low,
        unanswered_fraction: lost,
        extrapolated_fraction: beyond,
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::history::Transition;
    use lawer_shared::kernel::Kernel;

    /// `s' = s + 0.1 a`, reward `-s` (linear: the local linear smoother has no bias), logged on a grid of `s` in `[-1, 1]`, `a` in
    /// `[-1, 1]`.
    fn logged() -> Vec<Transition<1, 1>> {
        let mut out = Vec::new();
        for i in 0..=40 {
            for j in 0..=10 {
                let (s, a) = (-1.0 + 0.05 * f64::from(i), -1.0 + 0.2 * f64::from(j));
                out.push(Transition {
                    s: [s],
                    a: [a],
                    r: -s,
                    next: [s + 0.1 * a],
                    terminal: false,
                });
            }
        }
        out
    }

    #[test]
    fn the_estimate_follows_the_plant_and_flags_where_the_policy_leaves_the_data() {
        let data = logged();
        let points: Vec<[f64; 1]> = data.iter().map(|t| t.s).collect();
        let (sk, ak) = (
            Kernel::from_bandwidth(&[100.0], [false]),
            Kernel::from_bandwidth(&[4.0], [false]),
        );
        let model = DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3).with_min_support(0.0);
        let towards = |s: &[f64; 1]| [(-5.0 * s[0]).clamp(-1.0, 1.0)];
        let starts = [[0.8], [0.5], [0.3]];
        let e = by_rollouts::<1, 1, 2>(&model, &towards, &starts, 30, 8, 1);
        let truth: f64 = starts
            .iter()
            .map(|&[mut s]| {
                (0..30)
                    .map(|_| {
                        let r = -s;
                        s += 0.1 * (-5.0 * s).clamp(-1.0, 1.0);
                        r
                    })
                    .sum::<f64>()
            })
            .sum::<f64>()
            / 3.0;
        assert!(
            (e.value - truth).abs() < 0.05 * truth.abs(),
            "{e:?} {truth}"
        );
        assert!(
            e.interval[0] <= e.interval[1] && e.interval[1] - e.interval[0] < 0.2 * truth.abs()
        );
        assert_eq!((e.starts, e.horizon, e.replicates), (3, 30, 8));
        assert_eq!(e.unanswered_fraction, 0.0);
        assert_eq!(
            e,
            by_rollouts::<1, 1, 2>(&model, &towards, &starts, 30, 8, 1),
            "seeded"
        );
        // Pushed out of the data (s > 1 after a few steps): low support, then no datum at all,
        // and the estimate falls to the worst reward for the rest.
        let away = |_: &[f64; 1]| [1.0];
        let out = by_rollouts::<1, 1, 2>(&model, &away, &[[0.8]], 30, 0, 1);
        assert!(
            out.low_support_fraction > 0.0 && out.unanswered_fraction > 0.5,
            "{out:?}"
        );
        assert_eq!(out.interval, [out.value, out.value]);
    }
}
