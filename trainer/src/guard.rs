//! Guarded LAWER (`--algo lawer-guard`): the paper's LAWER with a safe policy-improvement
//! step, so that the policy a user holds after a collection is never worse from the task's
//! start than the one they held before, and not much worse from the other starts. It goes
//! beyond the paper.
//!
//! Why: online LAWER refits `Q` from scratch after every collection, and the new eq. 15
//! policy is taken whatever it does. On the pendulum (docs/pendulum.md) neighbouring
//! collections differ by 30-170 in return: a small change of the policy changes how many
//! swings the swing-up takes. A user on a real plant cannot run ten trials and keep the best;
//! they need each collection to be at least as good as the last.
//!
//! The step, after collection `k` and its FQI run (Algorithm 1, eqs. 11-14), which gives the
//! log advantage weights `ln u_i = tau Abar_i` of eq. 11:
//!
//! 1. **Candidates.** For each `kappa` in [`GREEDINESS`] and `beta` in [`RESOLUTION`], the
//!    eq. 15 policy `pi_{kappa,beta}` over the data with weights `ln u_i^kappa = kappa ln u_i`
//!    and the state kernel `beta D`: eq. 15 with greediness `kappa tau` (the soft-max of
//!    eq. 11 sharpened towards the locally best actions) and a mean more local than the
//!    Q-function's kernel (`beta > 1`). The FQI run is shared; only eq. 15 differs.
//!    With local models (`lawer-guard-lq`, [`Guard::with_local_models`]) every candidate
//!    comes twice: as above, and with the support actions that [`crate::lq`] relabels
//!    replaced by the local LQR controllers' actions (the log weights unchanged).
//!    With the catch (`lawer-guard-catch`, [`Guard::with_catch`]) every candidate so far
//!    comes 17 times: as it is, and with each of the set point's 16 switched LQR laws
//!    ([`crate::catch::laws`]: two costs, gated or not, four boxes), where the task has a
//!    set point and the probes there fit a model.
//! 2. **Scores.** `R_0(pi)`, the exploration-free return from the task's fixed start (the
//!    paper's criterion), and `R_o(pi)`, the mean return from the fixed other starts of
//!    [`crate::starts`].
//! 3. **Acceptance.** Going through the candidates by decreasing `R_0`, the first with
//!    `R_0(pi_kappa) > R_0(pi*_{k-1})` and `R_o(pi_kappa) >= R_o(pi*_{k-1}) - ROBUST_SLACK
//!    |R_o(pi*_{k-1})|` becomes the held policy `pi*_k`; if none passes, `pi*_{k-1}` stays
//!    (`pi*_1` is the best candidate of the first collection). So the return from the task's
//!    start never decreases, and no accepted policy trades it for a much worse one from the
//!    other starts. This is the deterministic form of high-confidence policy improvement
//!    (Thomas et al. 2015; SPIBB, Laroche et al. 2019): exact here because the plant and the
//!    evaluation are deterministic.
//! 4. **Acting.** `pi*_k` is the controller in service and the export (after the last
//!    collection, already judged on every start). The collections keep running the newest
//!    FQI run's stochastic policy, as in the paper, so the data are what the paper's LAWER
//!    would gather and the guard only ever adds to it. Collecting with `pi*_k` instead
//!    starved the FQI: exploring around a policy that no longer changes gives candidates
//!    like it (pendulum, seeds 7 and 9: stuck at -247 and -259 from collection 2 to 20).
//!
//! Cost: `|GREEDINESS| |RESOLUTION|` exploration-free episodes per collection beside the
//! paper's one (the candidates' means need no residuals, so each costs one episode), and
//! the other starts' 8 for each candidate that beats the held policy from the fixed start;
//! on a real plant as many extra episodes; with local models twice as many candidates and
//! one local fit per support point (the models need no episodes). The timing table
//! (docs/results.md) gives the seconds.

use crate::catch;
use crate::collect::evaluation_episode;
use crate::history::Transition;
use crate::lq::{self, ActionScale};
use crate::params::Variant;
use crate::policy::LawerPolicy;
use crate::starts::{return_after, returns_from_starts, StartReturns};
use lawer_shared::catch::CatchLaw;
use lawer_shared::kernel::Kernel;
use lawer_shared::Task;
use rayon::prelude::*;
use std::collections::HashMap;

/// The policy greediness multipliers `kappa` of the candidates.
pub const GREEDINESS: [f64; 6] = [1.0, 0.5, 2.0, 4.0, 8.0, 16.0];

/// The multipliers `beta` of the policy kernel's `D` (eq. 15 only; the FQI keeps its
/// kernels): `beta > 1` makes the policy's mean more local than the Q-function's.
pub const RESOLUTION: [f64; 3] = [1.0, 2.0, 4.0];

/// How much worse (relative) than the held policy's a candidate's mean return from the other
/// starts may be.
pub const ROBUST_SLACK: f64 = 0.05;

/// `fitted` with every log weight `ln u_i` multiplied by `kappa`, its residuals left as they
/// were: the mean of eq. 15 does not use them, so exploration-free returns are exact, at `1/M`
/// of the cost of recomputing them ([`with_residuals`], once a candidate is accepted).
pub(crate) fn sharpened_mean<const S: usize, const A: usize>(
    fitted: &LawerPolicy<S, A>,
    kappa: f64,
) -> LawerPolicy<S, A> {
    let mut p = fitted.clone();
    for point in &mut p.support {
        point.log_weight *= kappa;
    }
    p
}

/// `policy` with the residuals `(a_j - mu(s_j))^2` of eq. 15 computed for its own mean.
pub(crate) fn with_residuals<const S: usize, const A: usize>(
    policy: LawerPolicy<S, A>,
) -> LawerPolicy<S, A> {
    let points = policy
        .support
        .iter()
        .map(|p| (p.state, p.action, p.log_weight))
        .collect();
    let mut base = policy;
    base.support.clear();
    base.with_support(points)
}

/// `policy` with its kernel's `D` multiplied by `beta` (its scale `sqrt(D)` by `sqrt(beta)`).
pub(crate) fn narrowed<const S: usize, const A: usize>(
    mut policy: LawerPolicy<S, A>,
    beta: f64,
) -> LawerPolicy<S, A> {
    for s in &mut policy.params.kernel.scale {
        *s *= beta.sqrt();
    }
    policy
}

/// `policy` with the support actions that `local` names replaced ([`crate::lq`]); its
/// residuals are stale until [`with_residuals`].
pub(crate) fn relabelled<const S: usize, const A: usize>(
    policy: &LawerPolicy<S, A>,
    local: &[Option<[f64; A]>],
) -> LawerPolicy<S, A> {
    let mut p = policy.clone();
    for (point, a) in p.support.iter_mut().zip(local) {
        if let Some(a) = a {
            point.action = *a;
        }
    }
    p
}

/// The FQI run `fitted` with its support actions relabelled by the local LQR controllers of
/// [`crate::lq`] (models fitted to `data`), and how many points they relabelled; no policy
/// where they relabel none.
pub(crate) fn lq_relabelled<const S: usize, const A: usize>(
    fitted: &LawerPolicy<S, A>,
    data: &[Transition<S, A>],
    scale: &ActionScale<A>,
    gamma: f64,
) -> (usize, Option<LawerPolicy<S, A>>) {
    let actions = lq::relabel(data, &fitted.params.kernel, scale, gamma);
    let actions: Vec<Option<[f64; A]>> = actions.into_iter().map(Result::ok).collect();
    let count = actions.iter().filter(|a| a.is_some()).count();
    (count, (count > 0).then(|| relabelled(fitted, &actions)))
}

/// Step 2's `R_0` of every candidate of `grid` (in its order), built from `bases` and
/// `laws`, and how many episodes were restarted mid-way. Each candidate's episode without a
/// catch runs once; with a catch, only the steps from the first where its law acts run
/// again ([`return_after`], the same sums; on a plant, a reset to that state).
#[allow(clippy::type_complexity)]
fn scored<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    bases: &[(LawerPolicy<S, A>, bool)],
    grid: &[(usize, Candidate)],
    laws: &[CatchLaw<f64, S, A>],
) -> (Vec<(LawerPolicy<S, A>, f64, Candidate)>, usize) {
    let plain: Vec<_> = grid
        .par_iter()
        .filter(|(_, c)| c.catch.is_none())
        .map(|&(b, c)| {
            let p = narrowed(sharpened_mean(&bases[b].0, c.kappa), c.beta);
            let e = evaluation_episode(task, &p);
            ((b, c.kappa.to_bits(), c.beta.to_bits()), (p, e))
        })
        .collect();
    let plain: HashMap<_, _> = plain.into_iter().collect();
    let scored: Vec<_> = grid
        .par_iter()
        .map(|&(b, c)| {
            let (base, e) = &plain[&(b, c.kappa.to_bits(), c.beta.to_bits())];
            let mut p = base.clone();
            let (r, restarted) = match c.catch.and_then(|i| laws.get(i)) {
                None => (e.iter().map(|x| x.r).sum(), false),
                Some(law) => {
                    p.catch = Some(*law);
                    let acts = |s: &[f64; S]| law.acts(&p.params, s);
                    (
                        return_after(task, e, &p, acts),
                        e.iter().any(|x| acts(&x.s)),
                    )
                }
            };
            ((p, r, c), restarted)
        })
        .collect();
    let restarts = scored.iter().filter(|x| x.1).count();
    (scored.into_iter().map(|x| x.0).collect(), restarts)
}

/// A candidate's settings: greediness `kappa`, kernel multiplier `beta`, whether its
/// support actions are the local LQR ones ([`crate::lq`]) and whether it carries the catch
/// ([`crate::catch`]).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Candidate {
    /// Multiplier of the log weights.
    pub kappa: f64,
    /// Multiplier of the policy kernel's `D`.
    pub beta: f64,
    /// Whether the support actions were relabelled by the local LQR controllers.
    pub local: bool,
    /// Which of the set point's catch laws it carries ([`crate::catch::laws`], in their
    /// order), if any.
    pub catch: Option<usize>,
}

/// The held policy of the acceptance test, its returns from the starts and its settings.
#[derive(Clone, Debug, Default)]
pub struct Guard<const S: usize, const A: usize> {
    held: Option<(LawerPolicy<S, A>, StartReturns, Candidate)>,
    local: bool,
    relabelled: Option<usize>,
    catch: bool,
    caught: Option<bool>,
    probes: Vec<Transition<S, A>>,
    restarts: usize,
}

impl<const S: usize, const A: usize> Guard<S, A> {
    /// A guard whose candidates include the local LQR relabelling (`lawer-guard-lq`).
    pub fn with_local_models() -> Self {
        Guard {
            local: true,
            ..Self::default()
        }
    }

    /// A guard with local models whose candidates also come with the set point's catch
    /// (`lawer-guard-catch`).
    pub fn with_catch() -> Self {
        Guard {
            catch: true,
            ..Self::with_local_models()
        }
    }

    /// The guard of `variant`: with local models for [`Variant::GuardLq`], and the catch
    /// as well for [`Variant::GuardCatch`] (the paper's LAWER never offers it a policy).
    pub fn for_variant(variant: Variant) -> Self {
        match variant {
            Variant::GuardLq => Self::with_local_models(),
            Variant::GuardCatch => Self::with_catch(),
            _ => Self::default(),
        }
    }

    /// With the catch, and where the task has a set point: probes the plant there for
    /// collection `cycle` ([`crate::catch::probe`]) and keeps the transitions for the
    /// catch's model. Returns how many were added.
    pub fn probe<T: Task<S, A>>(
        &mut self,
        task: &T,
        kernel: &Kernel<f64, S>,
        seed: u64,
        cycle: usize,
    ) -> usize {
        match (self.catch, task.set_point()) {
            (true, Some(centre)) => {
                let new = catch::probe(task, kernel, &centre, seed, cycle);
                self.probes.extend_from_slice(&new);
                new.len()
            }
            _ => 0,
        }
    }

    /// The catch's laws for the FQI run `fitted`, from the probes so far
    /// ([`crate::catch::laws`]); none without the catch, without a set point, or where the
    /// model is refused.
    fn fit_catch<T: Task<S, A>>(
        &mut self,
        task: &T,
        fitted: &LawerPolicy<S, A>,
        scale: &ActionScale<A>,
    ) -> Vec<CatchLaw<f64, S, A>> {
        let Some(centre) = task.set_point().filter(|_| self.catch) else {
            return Vec::new();
        };
        let kernel = &fitted.params.kernel;
        let fit = catch::laws(&self.probes, kernel, scale, task.gamma(), &centre);
        self.caught = Some(fit.is_ok());
        fit.unwrap_or_default()
    }

    /// Steps 1-3 for the policy `fitted` of a new FQI run on `data` (its support, in order):
    /// returns whether a candidate was accepted.
    pub fn offer<T: Task<S, A>>(
        &mut self,
        task: &T,
        fitted: &LawerPolicy<S, A>,
        data: &[Transition<S, A>],
    ) -> bool {
        let mut bases = vec![(fitted.clone(), false)];
        let scale = ActionScale::of(&task.action_low(), &task.action_high());
        if self.local {
            let (count, local) = lq_relabelled(fitted, data, &scale, task.gamma());
            self.relabelled = Some(count);
            bases.extend(local.map(|p| (p, true)));
        }
        let laws = self.fit_catch(task, fitted, &scale);
        let catches: Vec<Option<usize>> = std::iter::once(None)
            .chain((0..laws.len()).map(Some))
            .collect();
        let catches = &catches;
        let grid: Vec<(usize, Candidate)> = (0..bases.len())
            .flat_map(|b| {
                catches.iter().flat_map(move |&catch| {
                    RESOLUTION.iter().flat_map(move |&beta| {
                        GREEDINESS.iter().map(move |&kappa| {
                            let local = b > 0;
                            (
                                b,
                                Candidate {
                                    kappa,
                                    beta,
                                    local,
                                    catch,
                                },
                            )
                        })
                    })
                })
            })
            .collect();
        let (mut candidates, restarts) = scored(task, &bases, &grid, &laws);
        self.restarts += restarts;
        // By decreasing R_0; on a tie the one first in the grid (a stable sort).
        candidates.sort_by(|a, b| b.1.total_cmp(&a.1));
        for (p, fixed, c) in candidates {
            if self.held.as_ref().is_some_and(|(_, r, _)| fixed <= r.fixed) {
                break;
            }
            let r = returns_from_starts(task, &p);
            let robust = self.held.as_ref().is_none_or(|(_, h, _)| {
                r.others_mean() >= h.others_mean() - ROBUST_SLACK * h.others_mean().abs()
            });
            if robust {
                // The fitted policy's residuals are already its own.
                let full = match (c.kappa, c.beta, c.local, c.catch) {
                    (1.0, 1.0, false, None) => fitted.clone(),
                    _ => with_residuals(p),
                };
                self.held = Some((full, r, c));
                return true;
            }
        }
        false
    }

    /// How many candidate episodes the offers so far restarted mid-way from a stored state
    /// (the catch's candidates, [`return_after`]): on a plant, each is a reset.
    pub fn restarts(&self) -> usize {
        self.restarts
    }

    /// The held policy `pi*_k` (`None` before the first offer).
    pub fn policy(&self) -> Option<&LawerPolicy<S, A>> {
        self.held.as_ref().map(|(p, _, _)| p)
    }

    /// The held policy's returns from the starts.
    pub fn returns(&self) -> Option<&StartReturns> {
        self.held.as_ref().map(|(_, r, _)| r)
    }

    /// The held policy's greediness multiplier `kappa`.
    pub fn kappa(&self) -> Option<f64> {
        self.held.as_ref().map(|(_, _, c)| c.kappa)
    }

    /// The held policy's kernel multiplier `beta`.
    pub fn beta(&self) -> Option<f64> {
        self.held.as_ref().map(|(_, _, c)| c.beta)
    }

    /// How many support points of the last offered FQI run the local models relabelled
    /// (`None` without local models).
    pub fn relabelled(&self) -> Option<usize> {
        self.relabelled
    }

    /// Whether the held policy's support actions are the local LQR ones (`None` without
    /// local models).
    pub fn local(&self) -> Option<bool> {
        let held = self.held.as_ref().filter(|_| self.local);
        held.map(|(_, _, c)| c.local)
    }

    /// Whether the held policy carries the set point's catch (`None` without the catch).
    pub fn caught(&self) -> Option<bool> {
        let held = self.held.as_ref().filter(|_| self.catch);
        held.map(|(_, _, c)| c.catch.is_some())
    }

    /// Whether the catch could be fitted for the last offered FQI run (`None` without the
    /// catch or without a set point).
    pub fn catch_fitted(&self) -> Option<bool> {
        self.caught
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::LawerParams;
    use crate::problem::Problem;
    use lawer_shared::pendulum::Pendulum;

    fn policy(actions: &[f64]) -> LawerPolicy<2, 1> {
        let task = Pendulum::STANDARD;
        let problem = Problem::of(&task, &Pendulum::SETTINGS);
        let support = actions
            .iter()
            .enumerate()
            .map(|(i, &a)| ([i as f64 * 0.3 - 1.5, 0.0], [a], i as f64 * 0.1))
            .collect();
        LawerPolicy::initial(&problem, &LawerParams::default()).with_support(support)
    }

    #[test]
    fn sharpening_scales_the_log_weights_only() {
        let p = policy(&[1.0, -1.0, 2.0, 0.5]);
        let q = with_residuals(sharpened_mean(&p, 4.0));
        for (a, b) in p.support.iter().zip(&q.support) {
            assert_eq!((a.state, a.action), (b.state, b.action));
            assert!((b.log_weight - 4.0 * a.log_weight).abs() < 1e-12);
        }
        assert_eq!(with_residuals(sharpened_mean(&p, 1.0)).support, p.support);
    }

    #[test]
    fn narrowing_scales_the_kernel_of_eq_15_only() {
        let p = policy(&[1.0, -1.0, 2.0, 0.5]);
        let q = narrowed(p.clone(), 4.0);
        assert_eq!(q.support, p.support);
        for k in 0..2 {
            assert!((q.params.kernel.scale[k] - 2.0 * p.params.kernel.scale[k]).abs() < 1e-12);
        }
        // Off the support every kernel weight exp(-beta d^2) is smaller.
        let s = [-1.35, 0.0];
        assert!(q.evaluate(&s).kernel_weight < p.evaluate(&s).kernel_weight);
    }

    #[test]
    fn the_mean_of_a_sharpened_policy_does_not_need_its_residuals() {
        let p = policy(&[1.0, -1.0, 2.0, 0.5]);
        let (full, mean_only) = (
            with_residuals(sharpened_mean(&p, 4.0)),
            sharpened_mean(&p, 4.0),
        );
        for s in [[-1.0, 0.0], [0.2, 0.5], [1.5, -2.0], [3.0, 1.0]] {
            assert_eq!(full.mean(&s), mean_only.mean(&s));
        }
        assert_ne!(full.evaluate(&[0.2, 0.5]).std, p.evaluate(&[0.2, 0.5]).std);
    }

    #[test]
    fn the_catch_only_adds_candidates_and_needs_a_set_point() {
        let task = Pendulum::STANDARD;
        let p = policy(&[2.0, 2.0, -2.0, -2.0]);
        let (mut plain, mut caught) = (Guard::with_local_models(), Guard::with_catch());
        assert_eq!(plain.probe(&task, &p.params.kernel, 1, 1), 0);
        let probes = caught.probe(&task, &p.params.kernel, 1, 1);
        assert_eq!(probes, crate::catch::PROBES);
        assert!(plain.offer(&task, &p, &[]) && caught.offer(&task, &p, &[]));
        assert_eq!(caught.catch_fitted(), Some(true));
        assert_eq!((plain.catch_fitted(), plain.caught()), (None, None));
        // A superset of the candidates: the held return from the start is never lower.
        assert!(caught.returns().unwrap().fixed >= plain.returns().unwrap().fixed);
        // Without a set point there is nothing to probe and no catch to offer.
        let puddle = lawer_shared::puddle::Puddle::<2>;
        let mut none = Guard::<4, 2>::with_catch();
        assert_eq!(none.probe(&puddle, &p_kernel_4(), 1, 1), 0);
    }

    #[test]
    fn a_catch_candidate_reuses_the_plain_episode_and_returns_the_same_to_the_bit() {
        let task = Pendulum::STANDARD;
        let plain = policy(&[2.0, 2.0, -2.0, -2.0, 1.0, -1.0]);
        let episode = evaluation_episode(&task, &plain);
        let law = |centre: f64, radius: f64, unsaturated| CatchLaw {
            centre: [centre, 0.0],
            radius: [radius, 3.0],
            gain: [[8.0, 2.0]],
            offset: [0.0],
            angle: [true, false],
            unsaturated,
        };
        let mut acted = 0;
        for (centre, radius) in [(0.0, 0.5), (0.0, 4.0), (3.0, 0.3), (-2.0, 0.8)] {
            for unsaturated in [false, true] {
                let law = law(centre, radius, unsaturated);
                let mut caught = plain.clone();
                caught.catch = Some(law);
                acted += usize::from(episode.iter().any(|x| law.acts(&plain.params, &x.s)));
                let reused = return_after(&task, &episode, &caught, |s| law.acts(&plain.params, s));
                let full = crate::starts::return_from(&task, &caught, task.fixed_start());
                assert_eq!(reused.to_bits(), full.to_bits(), "{law:?}");
            }
        }
        assert!(acted >= 4, "the laws act on the episode: {acted}");
    }

    fn p_kernel_4() -> lawer_shared::kernel::Kernel<f64, 4> {
        lawer_shared::kernel::Kernel::from_bandwidth(&[100.0, 100.0, 10.0, 10.0], [false; 4])
    }

    #[test]
    fn the_held_policy_is_replaced_only_by_a_better_candidate() {
        let task = Pendulum::STANDARD;
        let (good, bad) = (policy(&[2.0, 2.0, -2.0, -2.0]), policy(&[0.0; 4]));
        let mut guard = Guard::default();
        assert!(
            guard.offer(&task, &bad, &[]),
            "the first offer is always taken"
        );
        let first = guard.returns().unwrap().fixed;
        let took_good = guard.offer(&task, &good, &[]);
        let second = guard.returns().unwrap().fixed;
        assert!(second >= first);
        assert_eq!(took_good, second > first);
        // Offering the worse one again never lowers the return.
        assert!(!guard.offer(&task, &bad, &[]));
        assert_eq!(guard.returns().unwrap().fixed, second);
        assert!(GREEDINESS.contains(&guard.kappa().unwrap()));
        assert!(RESOLUTION.contains(&guard.beta().unwrap()));
    }
}
