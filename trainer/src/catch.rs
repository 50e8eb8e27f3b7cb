//! The balancing catch (`--algo lawer-guard-catch`, beyond the paper): inside a box around a
//! task's unstable set point (the upright of the swing-ups, [`lawer_shared::Task::set_point`])
//! the policy's mean becomes the saturated LQR feedback of a plant model fitted to probes of
//! the plant there ([`lawer_shared::catch`], which the runtime evaluates the same way).
//!
//! Why (docs/acrobot.md): the acrobot's upright can be held only inside a slab
//! `|0.92 phi1 + 0.30 theta2 + 0.24 theta1' + 0.08 theta2'| <= 0.18`, thinner than LAWER's
//! kernels, and an exact-model planner meets the success criterion only with a high-gain
//! feedback near the top. Eq. 15 averages the data's actions; nothing in it is such a
//! feedback, and a feedback blended into its support acts over a whole kernel width, where
//! the swing-up still needs LAWER's actions (tried: every such candidate returned less than
//! the same candidate without it). So the feedback is switched, not blended.
//!
//! The steps, after each FQI run, with `c` the set point, `z = sqrt(D_m)(s - c)` in the
//! model kernel `D_m` (the state kernel widened by [`lq::MODEL_WIDTH`]) and `u` the
//! normalised action of [`lq::ActionScale`]:
//!
//! 0. **Probes** ([`probe`]): [`PROBES`] one-step transitions from states within
//!    [`PROBE_SPREAD`] kernel widths of `c` under small random actions, kept apart from the
//!    FQI's data (the paper's collections are unchanged). The swing-up's own passes over the
//!    top are too fast for a model of the set point: there, and under full-range actions,
//!    the quadratic fit below leaves residuals of 0.24-0.56 widths on the acrobot, against
//!    0.001-0.003 on the probes.
//! 1. **Model** ([`lq::fit_model_of`] with [`lq::Dynamics::Quadratic`]): the next state and
//!    the reward regressed on `[1, x, x_k x_l]`, `x = [z; u]`, over the heaviest
//!    [`lq::NEIGHBOURS`] probes around `c`; the linear part `xi' = F xi + G u`
//!    (`xi = [z; 1]`) is the plant's Jacobian at `c`. The refit's residual must be at most
//!    [`TOLERANCE`] kernel widths.
//! 2. **Gain** ([`lq::lqr_gain`]): the discounted LQR feedback `u = -K xi` of that model and
//!    the fitted quadratic reward, trusted only if the model's own clipped closed loop stays
//!    near `c` (as in [`crate::lq`] step 5).
//! 3. **Switch** ([`Catch::law`]): where `|s_k - c_k| <= RADIUS / sqrt(D_k)` for every `k`
//!    ([`RADIUS`] widths of the state kernel), `mu(s) = clip(mid + half (-K xi))`; elsewhere
//!    eq. 15's.
//!
//! The guard ([`crate::guard`]) offers every candidate with and without the catch and keeps
//! whichever returns more, so the catch never lowers the return from the task's start. Cost:
//! [`PROBES`] plant steps per collection (on a real plant: the arm set near upright and
//! released under a small random torque for one control period, by hand or by a fixture),
//! one model fit, and twice the guard's candidate episodes.

use crate::history::Transition;
use crate::lq::{self, ActionScale, Dynamics, Refusal};
use lawer_shared::angle::wrap;
use lawer_shared::catch::CatchLaw;
use lawer_shared::kernel::Kernel;
use lawer_shared::Task;
use nalgebra::DMatrix;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// The largest weighted RMS residual of the set point's dynamics refit, in model kernel
/// widths (the quadratic model is asked for half the accuracy of the relabelling's linear
/// one: the LQR gain tolerates model error that a one-step plan does not).
pub const TOLERANCE: f64 = 0.1;
/// The half width of the catch's box, per state dim, in widths of the state kernel.
pub const RADIUS: f64 = 1.5;
/// Probes per collection ([`probe`]).
pub const PROBES: usize = 100;
/// The probing actions' range, as a fraction of the action bounds' half range around
/// their centre.
pub const PROBE_ACTION: f64 = 0.05;
/// How far from the set point a probe starts, per state dim, in widths of the state kernel.
pub const PROBE_SPREAD: f64 = 0.25;

/// Step 0, the plant data of the model: [`PROBES`] one-step transitions, each from a state
/// drawn uniformly within [`PROBE_SPREAD`] widths of `kernel` around `centre`, under an
/// action drawn uniformly within [`PROBE_ACTION`] of the bounds' half range around their
/// centre (wider probes leave the region where a quadratic model holds: on the acrobot,
/// full-range actions give residuals of 0.3 widths). Deterministic for `(seed, cycle)`.
pub fn probe<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    kernel: &Kernel<f64, S>,
    centre: &[f64; S],
    seed: u64,
    cycle: usize,
) -> Vec<Transition<S, A>> {
    let mut rng = ChaCha8Rng::seed_from_u64(
        seed.wrapping_mul(0xD1B5_4A32_D192_ED03) ^ ((cycle as u64) << 32) ^ 0xCA7C,
    );
    let scale = ActionScale::of(&task.action_low(), &task.action_high());
    (0..PROBES)
        .map(|_| {
            let s: [f64; S] = std::array::from_fn(|k| {
                let x = centre[k] + PROBE_SPREAD * rng.gen_range(-1.0..1.0) / kernel.scale[k];
                if kernel.angle[k] {
                    wrap(x)
                } else {
                    x
                }
            });
            let a: [f64; A] = std::array::from_fn(|k| {
                scale.mid[k] + PROBE_ACTION * scale.half[k] * rng.gen_range(-1.0..1.0)
            });
            let step = task.step(&s, &a);
            Transition {
                s,
                a,
                r: step.reward,
                next: step.next,
                terminal: false,
            }
        })
        .collect()
}

/// The fitted feedback at the set point: `a(s) = mid + half (-K [z(s); 1])`.
#[derive(Clone, Debug, PartialEq)]
pub struct Catch<const S: usize, const A: usize> {
    centre: [f64; S],
    kernel: Kernel<f64, S>,
    gain: DMatrix<f64>,
    scale: ActionScale<A>,
}

impl<const S: usize, const A: usize> Catch<S, A> {
    /// Steps 1-2 at `centre` on `data`, with `kernel` the state kernel of the FQI run.
    pub fn fit(
        data: &[Transition<S, A>],
        kernel: &Kernel<f64, S>,
        scale: &ActionScale<A>,
        gamma: f64,
        centre: &[f64; S],
    ) -> Result<Self, Refusal> {
        let mut wide = *kernel;
        for s in &mut wide.scale {
            *s /= lq::MODEL_WIDTH;
        }
        let model = lq::fit_model_of(data, &wide, scale, centre, Dynamics::Quadratic, TOLERANCE)?;
        let gain = lq::lqr_gain(&model, gamma).ok_or(Refusal::NotConcave)?;
        if !lq::trusted(&model, &gain) {
            return Err(Refusal::LeavesRegion);
        }
        Ok(Catch {
            centre: *centre,
            kernel: wide,
            gain,
            scale: *scale,
        })
    }

    /// The feedback's action at `s`, not clipped to the bounds (in the model's own
    /// coordinates; [`Catch::law`] is the same map in the state's).
    pub fn action(&self, s: &[f64; S]) -> [f64; A] {
        let z = self.kernel.scaled_difference(s, &self.centre);
        std::array::from_fn(|k| {
            let mut u = -self.gain[(k, S)];
            for (m, zm) in z.iter().enumerate() {
                u -= self.gain[(k, m)] * zm;
            }
            self.scale.mid[k] + self.scale.half[k] * u
        })
    }

    /// Step 3: the switched law, its box [`RADIUS`] widths of `kernel` (the FQI's state
    /// kernel) around the set point.
    pub fn law(&self, kernel: &Kernel<f64, S>) -> CatchLaw<f64, S, A> {
        let gain = std::array::from_fn(|k| {
            std::array::from_fn(|m| self.scale.half[k] * self.gain[(k, m)] * self.kernel.scale[m])
        });
        CatchLaw {
            centre: self.centre,
            radius: std::array::from_fn(|k| RADIUS / kernel.scale[k]),
            gain,
            offset: std::array::from_fn(|k| {
                self.scale.mid[k] - self.scale.half[k] * self.gain[(k, S)]
            }),
            angle: kernel.angle,
            unsaturated: false,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::params::LawerParams;
    use crate::policy::LawerPolicy;
    use crate::problem::Problem;
    use lawer_shared::pendulum::Pendulum;
    use lawer_shared::Task;

    fn fitted() -> (LawerPolicy<2, 1>, Catch<2, 1>) {
        let task = Pendulum::STANDARD;
        let problem = Problem::of(&task, &Pendulum::SETTINGS);
        let policy = LawerPolicy::initial(&problem, &LawerParams::default());
        let scale = ActionScale::of(&task.action_low(), &task.action_high());
        let kernel = &policy.params.kernel;
        let data: Vec<_> = (1..=3)
            .flat_map(|cycle| probe(&task, kernel, &[0.0; 2], 5, cycle))
            .collect();
        let catch = Catch::fit(
            &data,
            &policy.params.kernel,
            &scale,
            task.gamma(),
            &[0.0; 2],
        )
        .expect("the pendulum's upright fits a model");
        (policy, catch)
    }

    #[test]
    fn probes_start_near_the_set_point_with_small_actions_and_repeat_for_a_seed() {
        let task = Pendulum::STANDARD;
        let (policy, _) = fitted();
        let kernel = &policy.params.kernel;
        let a = probe(&task, kernel, &[0.0; 2], 1, 2);
        assert_eq!(a.len(), PROBES);
        assert_eq!(a, probe(&task, kernel, &[0.0; 2], 1, 2));
        assert_ne!(a, probe(&task, kernel, &[0.0; 2], 1, 3));
        let half = 0.5 * (task.action_high()[0] - task.action_low()[0]);
        for t in &a {
            for k in 0..2 {
                assert!(t.s[k].abs() <= PROBE_SPREAD / kernel.scale[k] + 1e-12);
            }
            assert!(t.a[0].abs() <= PROBE_ACTION * half);
            assert_eq!(t.next, task.step(&t.s, &t.a).next);
        }
    }

    #[test]
    fn the_fitted_feedback_holds_the_pendulum_upright() {
        let task = Pendulum::STANDARD;
        let (_, catch) = fitted();
        for start in [[0.3, 0.0], [-0.2, 0.5], [0.1, -0.8]] {
            let mut s = start;
            for _ in 0..100 {
                s = task.step(&s, &task.clip_action(&catch.action(&s))).next;
            }
            assert!(s[0].abs() < 0.02 && s[1].abs() < 0.05, "{start:?} -> {s:?}");
        }
    }

    #[test]
    fn the_law_is_the_feedback_inside_its_box_and_eq_15_outside() {
        let task = Pendulum::STANDARD;
        let (base, catch) = fitted();
        let kernel = base.params.kernel;
        let law = catch.law(&kernel);
        let support = (0..40)
            .map(|i| {
                (
                    [-3.0 + 0.15 * i as f64, 0.5 * ((i % 5) as f64 - 2.0)],
                    [1.0],
                    0.0,
                )
            })
            .collect();
        let plain = base.with_support(support);
        let mut caught = plain.clone();
        caught.catch = Some(law);
        for s in [[0.0, 0.0], [0.05, -0.1], [-0.1, 0.2]] {
            let a = catch.action(&s)[0];
            assert!((law.action(&s)[0] - a).abs() < 1e-9);
            assert!((caught.mean(&s)[0] - task.clip_action(&[a])[0]).abs() < 1e-9);
        }
        let edge: [f64; 2] = std::array::from_fn(|k| 1.01 * RADIUS / kernel.scale[k]);
        for s in [[edge[0], 0.0], [0.0, -edge[1]], [-2.9, 0.0]] {
            assert_eq!(caught.mean(&s), plain.mean(&s), "{s:?}");
        }
        // The snapshot carries the law, in f32.
        let back = LawerPolicy::<2, 1>::from_snapshot(&caught.to_snapshot()).unwrap();
        let got = back.catch.expect("the law survives the snapshot");
        assert!((got.gain[0][0] - law.gain[0][0]).abs() <= 1e-6 * law.gain[0][0].abs());
        assert!((back.mean(&[0.05, -0.1])[0] - caught.mean(&[0.05, -0.1])[0]).abs() < 1e-3);
        assert!(caught.to_quantized_snapshot().is_err());
    }
}
