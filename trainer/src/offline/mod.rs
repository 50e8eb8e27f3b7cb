//! Offline value estimates: what a policy would return, judged from logged transitions
//! alone, with no plant step. The one module behind `lawer-safe`'s choice of policy
//! ([`crate::safe`]) and behind any report of a fitted policy's quality from data.
//!
//! - [`model`]: the data as a model of the plant, eq. 13's smoother applied to the logged
//!   state changes and rewards, refusing where the data's kernel mass is low;
//! - [`rollout`]: a policy's return over an episode in that model from a start, the
//!   remaining steps of an episode that leaves the data's support scored at the data's worst
//!   reward (low support is penalised, never trusted);
//! - [`replicates`]: the same under the Poisson bootstrap over transitions, replicate by
//!   replicate, so two policies can be compared on the same resampled data (paired) and a
//!   value given an interval.
//!
//! - [`estimate`]: a fitted policy's mean return over the data's episode starts
//!   ([`episodes`]) by those rollouts, with a bootstrap interval: what `lawer fit` reports.
//!
//! The rollouts need the policy and the episode's start and length only; they take the
//! data's transitions as the truth about the plant, so they are as good as the data's
//! coverage of where the policy goes.

pub mod episodes;
pub mod estimate;
pub mod model;

use crate::neighbours::Neighbour;
use model::DataModel;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// A deterministic controller: the action at a state (a policy's mean).
pub type Controller<'a, const S: usize, const A: usize> = dyn Fn(&[f64; S]) -> [f64; A] + Sync + 'a;

/// The offline return of a policy from one start.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rollout {
    /// The return: the model's rewards while it answers, then the data's worst reward for
    /// every remaining step.
    pub value: f64,
    /// Steps the model answered before it refused (the episode's length if it never did).
    pub supported: usize,
    /// Steps answered on a kernel mass below [`model::MIN_SUPPORT`] (by a model that answers
    /// there, [`DataModel::with_min_support`]).
    pub low_support: usize,
    /// Steps answered from the state neighbours alone, the action beyond the logged ones
    /// ([`DataModel::with_state_fallback`]).
    pub extrapolated: usize,
}

/// `policy`'s return over `steps` steps from `start` in `model` (`SA = S + A`), with the
/// bootstrap `multiplicity` of the transitions if given ([`DataModel::predict`]). A step that
/// enters a state the model forbids ([`DataModel::with_forbidden`]) from one it allows ends it
/// as a refusal does; an episode that starts inside the forbidden states (a start in a puddle)
/// is not failed for being there, only if it enters them again after leaving. Where the data
/// hold terminal flags, each step's reward (and any filler after a refusal) counts with the
/// model's chance that the episode is still running ([`model::Prediction::terminal`]): the
/// expected return of an episode that the plant may end early; an episode certain to have
/// ended stops there, every step counted as answered.
pub fn rollout<const S: usize, const A: usize, const SA: usize>(
    model: &DataModel<'_, S, A>,
    policy: &(impl Fn(&[f64; S]) -> [f64; A] + ?Sized),
    start: [f64; S],
    steps: usize,
    multiplicity: Option<&[f64]>,
) -> Rollout {
    let mut buf: Vec<Neighbour<S>> = Vec::new();
    let (mut s, mut value, mut low_support, mut extrapolated) = (start, 0.0, 0, 0);
    // The chance that the episode is still running: exactly 1 without terminal flags.
    let mut running = 1.0;
    for t in 0..steps {
        let a = policy(&s);
        match model.predict::<SA>(&s, &a, multiplicity, &mut buf) {
            Some(p) if model.forbids(&p.next) && !model.forbids(&s) => {
                let filler = (steps - t - 1) as f64 * model.worst_reward();
                return Rollout {
                    value: value + running * p.reward + running * filler,
                    supported: t + 1,
                    low_support: low_support + usize::from(p.support < model::MIN_SUPPORT),
                    extrapolated: extrapolated + usize::from(p.extrapolated),
                };
            }
            Some(p) => {
                value += running * p.reward;
                s = p.next;
                low_support += usize::from(p.support < model::MIN_SUPPORT);
                extrapolated += usize::from(p.extrapolated);
                running *= 1.0 - p.terminal;
                if running == 0.0 {
                    break;
                }
            }
            None => {
                return Rollout {
                    value: value + running * (steps - t) as f64 * model.worst_reward(),
                    supported: t,
                    low_support,
                    extrapolated,
                }
            }
        }
    }
    Rollout {
        value,
        supported: steps,
        low_support,
        extrapolated,
    }
}

/// Poisson(1) multiplicities of `n` transitions for bootstrap replicate `replicate` of
/// stream `seed`: resampling with replacement, each transition independently.
pub fn poisson_multiplicity(n: usize, seed: u64, replicate: usize) -> Vec<f64> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed ^ (replicate as u64).wrapping_mul(0x9E37_79B9));
    let e1 = (-1.0f64).exp();
    (0..n)
        .map(|_| {
            // Inversion: the smallest k with P(X <= k) >= u.
            let u: f64 = rng.gen();
            let (mut k, mut p, mut cdf) = (0.0, e1, e1);
            while u > cdf && k < 20.0 {
                k += 1.0;
                p /= k;
                cdf += p;
            }
            k
        })
        .collect()
}

/// Exp(1) weights of `n` transitions for replicate `replicate` of stream `seed`: the Bayesian
/// bootstrap (Rubin 1981), every transition reweighted and none dropped, so a replicate's
/// model answers where the data's does and differs only in its regressions.
pub fn exponential_multiplicity(n: usize, seed: u64, replicate: usize) -> Vec<f64> {
    let stream = seed ^ (replicate as u64).wrapping_mul(0x9E37_79B9) ^ 0xB5AD_4ECE_DA1C_E2A9;
    let mut rng = ChaCha8Rng::seed_from_u64(stream);
    (0..n).map(|_| -(1.0 - rng.gen::<f64>()).ln()).collect()
}

/// The offline returns of every policy of `policies` from `start`, in each of `replicates`
/// Poisson-bootstrap replicates of the model's data (stream `seed`): `values[b][i]` is
/// policy `i` in replicate `b`. Deterministic for a seed, whatever the thread count.
pub fn replicates<const S: usize, const A: usize, const SA: usize>(
    model: &DataModel<'_, S, A>,
    policies: &[&Controller<'_, S, A>],
    start: [f64; S],
    steps: usize,
    replicates: usize,
    seed: u64,
) -> Vec<Vec<f64>> {
    let n = model.data().len();
    let jobs: Vec<(usize, usize)> = (0..replicates)
        .flat_map(|b| (0..policies.len()).map(move |i| (b, i)))
        .collect();
    let weights: Vec<Vec<f64>> = (0..replicates)
        .map(|b| poisson_multiplicity(n, seed, b))
        .collect();
    let values: Vec<f64> = jobs
        .par_iter()
        .map(|&(b, i)| {
            rollout::<S, A, SA>(model, policies[i], start, steps, Some(&weights[b])).value
        })
        .collect();
    values
        .chunks(policies.len().max(1))
        .map(<[f64]>::to_vec)
        .collect()
}

/// The `level` quantile (`0..=1`) of `xs` by the nearest-rank rule (`NaN` when empty).
pub fn quantile(xs: &[f64], level: f64) -> f64 {
    if xs.is_empty() {
        return f64::NAN;
    }
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    let rank = ((level * v.len() as f64).ceil() as usize).clamp(1, v.len());
    v[rank - 1]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::history::Transition;
    use lawer_shared::kernel::Kernel;

    /// A 1-D plant `s' = s + 0.1 a`, reward `-s` (linear, so the local linear smoother has no
    /// bias to hide behind), logged on a dense grid of `s` in
    /// `[-1, 1]` and `a` in `[-1, 1]`.
    fn logged() -> Vec<Transition<1, 1>> {
        let mut out = Vec::new();
        for i in 0..=40 {
            for j in 0..=10 {
                let (s, a) = (-1.0 + 0.05 * i as f64, -1.0 + 0.2 * j as f64);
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
    fn rollouts_follow_the_logged_plant_and_refuse_outside_it() {
        let data = logged();
        let points: Vec<[f64; 1]> = data.iter().map(|t| t.s).collect();
        let sk = Kernel::from_bandwidth(&[100.0], [false]);
        let ak = Kernel::from_bandwidth(&[4.0], [false]);
        let model = DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3);
        // Towards the origin: the model's return is the plant's, within a few percent.
        let towards = |s: &[f64; 1]| [(-5.0 * s[0]).clamp(-1.0, 1.0)];
        let offline = rollout::<1, 1, 2>(&model, &towards, [0.8], 30, None);
        let (mut s, mut truth) = (0.8f64, 0.0);
        for _ in 0..30 {
            truth -= s;
            s += 0.1 * (-5.0 * s).clamp(-1.0, 1.0);
        }
        assert_eq!(offline.supported, 30);
        assert!(
            (offline.value - truth).abs() < 0.03 * truth.abs(),
            "{offline:?} {truth}"
        );
        // Away from it: the state leaves the data after a few steps, and every remaining
        // step is scored at the worst logged reward (-1), below the true return.
        let away = |_: &[f64; 1]| [1.0];
        let out = rollout::<1, 1, 2>(&model, &away, [0.8], 30, None);
        assert!(out.supported < 30, "{out:?}");
        assert!(out.value <= -((30 - out.supported) as f64));
        // A replicate with every weight 1 is the model itself; replicates are seeded.
        let ones = vec![1.0; data.len()];
        let same = rollout::<1, 1, 2>(&model, &towards, [0.8], 30, Some(&ones));
        assert_eq!(same.value.to_bits(), offline.value.to_bits());
        let policies: [&Controller<'_, 1, 1>; 2] = [&towards, &away];
        let a = replicates::<1, 1, 2>(&model, &policies, [0.8], 30, 4, 9);
        assert_eq!(a, replicates::<1, 1, 2>(&model, &policies, [0.8], 30, 4, 9));
        assert!(a.iter().all(|v| v[0] > v[1]), "paired: towards beats away");
        let m = poisson_multiplicity(20_000, 3, 0);
        let mean = m.iter().sum::<f64>() / m.len() as f64;
        assert!((mean - 1.0).abs() < 0.03, "{mean}");
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.25), 1.0);
        assert_eq!(quantile(&[3.0, 1.0, 2.0, 4.0], 0.5), 2.0);
    }

    #[test]
    fn a_rollout_into_a_forbidden_state_fails_there() {
        let data = logged();
        let points: Vec<[f64; 1]> = data.iter().map(|t| t.s).collect();
        let sk = Kernel::from_bandwidth(&[100.0], [false]);
        let ak = Kernel::from_bandwidth(&[4.0], [false]);
        // Below -0.55 is forbidden; the reward (-s) alone pays for going there.
        let below = |s: &[f64; 1]| s[0] < -0.55;
        let free = DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3);
        let model =
            DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3).with_forbidden(Some(&below));
        let down = |_: &[f64; 1]| [-1.0];
        let stay = |s: &[f64; 1]| [(-5.0 * s[0]).clamp(-1.0, 1.0)];
        // Ten steps down from 0 reach -1 inside the data, earning about 0 + 0.1 + ... + 0.9.
        let unconstrained = rollout::<1, 1, 2>(&free, &down, [0.0], 10, None);
        assert_eq!(unconstrained.supported, 10);
        assert!((unconstrained.value - 4.5).abs() < 0.2, "{unconstrained:?}");
        let (d, h) = (
            rollout::<1, 1, 2>(&model, &down, [0.0], 10, None),
            rollout::<1, 1, 2>(&model, &stay, [0.0], 10, None),
        );
        // Down enters the forbidden states at its sixth step (s = -0.6) and fails there: the
        // five steps before and that one earn about 1.5, the other four the worst reward, -1.
        assert_eq!(d.supported, 6, "{d:?}");
        assert!((d.value - (1.5 - 4.0)).abs() < 0.2, "{d:?}");
        // Unconstrained, going down wins on return; the forbidden states reverse the ranking,
        // and leave a rollout that never enters them as it was.
        assert!(unconstrained.value > h.value && h.value > d.value);
        assert_eq!(h.supported, 10);
        let h_free = rollout::<1, 1, 2>(&free, &stay, [0.0], 10, None);
        assert_eq!(h.value.to_bits(), h_free.value.to_bits());
        // An episode that starts inside the forbidden states is not failed for being there:
        // `stay` leaves them and is scored as without them; `down` stays inside until the
        // model refuses (below the data), as without them.
        let out = rollout::<1, 1, 2>(&model, &stay, [-0.7], 10, None);
        let out_free = rollout::<1, 1, 2>(&free, &stay, [-0.7], 10, None);
        assert_eq!(out.supported, 10, "{out:?}");
        assert_eq!(out.value.to_bits(), out_free.value.to_bits());
        let (dn, dn_free) = (
            rollout::<1, 1, 2>(&model, &down, [-0.7], 10, None),
            rollout::<1, 1, 2>(&free, &down, [-0.7], 10, None),
        );
        assert_eq!(dn.supported, dn_free.supported, "{dn:?}");
        assert_eq!(dn.value.to_bits(), dn_free.value.to_bits());
        // Leaving and coming back fails there: from -0.6 up to -0.5, then down to -0.6.
        let back = |s: &[f64; 1]| [if s[0] < -0.58 { 1.0 } else { -1.0 }];
        let (b, b_free) = (
            rollout::<1, 1, 2>(&model, &back, [-0.6], 10, None),
            rollout::<1, 1, 2>(&free, &back, [-0.6], 10, None),
        );
        assert_eq!(b_free.supported, 10);
        assert_eq!(b.supported, 2, "{b:?}");
        assert!(b.value < b_free.value, "{b:?} {b_free:?}");
    }

    /// The same plant with a goal: reaching `s >= 1` ends the episode (logged as terminal),
    /// every step pays 1. Pushed right from 0.55 the plant ends it on the fifth step; a
    /// rollout that ignored the flags would run on past the data and score the filler.
    #[test]
    fn a_rollout_stops_paying_where_the_data_end_episodes() {
        let data: Vec<Transition<1, 1>> = logged()
            .into_iter()
            .map(|t| Transition {
                r: 1.0,
                terminal: t.next[0] >= 1.0,
                ..t
            })
            .collect();
        let points: Vec<[f64; 1]> = data.iter().map(|t| t.s).collect();
        let sk = Kernel::from_bandwidth(&[100.0], [false]);
        let ak = Kernel::from_bandwidth(&[4.0], [false]);
        let model = DataModel::new(&data, &points, (&sk, &ak), 1e-2, 1e-3).with_min_support(0.0);
        let right = |_: &[f64; 1]| [1.0];
        let out = rollout::<1, 1, 2>(&model, &right, [0.55], 30, None);
        assert!((4.0..6.5).contains(&out.value), "{out:?}");
        // Without flags the same data pay for all 30 steps.
        let free: Vec<Transition<1, 1>> = data
            .iter()
            .map(|t| Transition {
                terminal: false,
                ..*t
            })
            .collect();
        let model = DataModel::new(&free, &points, (&sk, &ak), 1e-2, 1e-3).with_min_support(0.0);
        assert_eq!(
            rollout::<1, 1, 2>(&model, &right, [0.55], 30, None).value,
            30.0
        );
    }
}
