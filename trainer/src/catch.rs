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
//!    the fitted quadratic reward less `lambda |sqrt(D)(s - c)|^2`, for each extra cost
//!    `lambda` of [`PENALTIES`], trusted only if the model's own clipped closed loop stays
//!    near `c` (as in [`crate::lq`] step 5).
//! 3. **Switch** ([`Catch::law`]): for each box `(rho_a, rho_o)` of [`BOXES`], where
//!    `|s_k - c_k| <= rho_k / sqrt(D_k)` for every `k` (`rho_k = rho_a` on the angle dims,
//!    `rho_o` on the others: widths of the state kernel), `mu(s) = clip(mid + half (-K xi))`;
//!    elsewhere eq. 15's; with the gate of [`GATES`], only where that feedback is within
//!    the action bounds (unclipped). [`laws`] gives the `|PENALTIES| |GATES| |BOXES|` laws.
//!
//! The guard ([`crate::guard`]) offers every candidate without a catch and with each law,
//! and keeps whichever returns more, so the catch never lowers the return from the task's
//! start. Cost: [`PROBES`] plant steps per collection (on a real plant: the arm set near
//! upright and released under a small random torque for one control period, by hand or by a
//! fixture), `|PENALTIES|` model fits, and `1 + |PENALTIES| |GATES| |BOXES|` times the
//! guard's candidate episodes.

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
/// The catch's boxes: the half widths `(angles, others)` in widths of the state kernel,
/// for the angle dims and for the other dims of the state (the rates, on the swing-ups).
/// The feedback is switched on at the first state inside its box; where a swing-up enters
/// a wide box too fast to be held, a narrower or an angles-first box switches it on later,
/// nearer the top, where it may hold (docs/acrobot.md).
pub const BOXES: [(f64, f64); 4] = [(1.5, 1.5), (1.0, 1.0), (0.75, 0.75), (0.8, 3.0)];
/// The catch's extra costs `lambda |z|^2` on the state's deviation `z` in widths of the
/// state kernel, beside the fitted reward: `0` is the task's own reward, which weighs the
/// acrobot's angles only; `1` weighs every dim, rates too, and its saturated feedback holds
/// more of the acrobot's rest starts (lab/examples/catch_gain.rs, seeds 1, 6 and 9: within
/// 0.02 rad of upright 84-88%, against 52-56% with `0`; within 0.05 rad 35-37% against
/// 19-20%).
pub const PENALTIES: [f64; 2] = [0.0, 1.0];
/// Whether the catch acts only where its feedback is within the action bounds
/// ([`CatchLaw::unsaturated`]), each law coming both ways. A swing-up that crosses the box
/// too fast to be held gets a saturated feedback there, whose kick leaves it worse off than
/// eq. 15 alone: on the acrobot (seed 9) every ungated caught candidate that beat the held
/// policy from the task's start lost 39-145 in mean return from the guard's other starts,
/// against the same candidate without a catch, and failed its robustness test; the gated
/// one it then accepted lost 3.
pub const GATES: [bool; 2] = [false, true];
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
            Transition::of_step(task, s, a)
        })
        .collect()
}

/// Steps 1-3 for every extra cost of [`PENALTIES`], gate of [`GATES`] and box of [`BOXES`]
/// (in that order, the boxes inner): the laws of the gains that are accepted, or why none
/// is.
pub fn laws<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    scale: &ActionScale<A>,
    gamma: f64,
    centre: &[f64; S],
) -> Result<Vec<CatchLaw<f64, S, A>>, Refusal> {
    let (model, wide) = Catch::model(data, kernel, scale, centre)?;
    let mut laws = Vec::new();
    let mut refusal = Refusal::NotConcave;
    for penalty in PENALTIES {
        match Catch::from_model(&model, &wide, scale, gamma, centre, penalty) {
            Ok(c) => laws.extend(
                GATES
                    .iter()
                    .flat_map(|&g| BOXES.iter().map(move |&b| (b, g)))
                    .map(|(b, g)| c.law(kernel, b, g)),
            ),
            Err(e) => refusal = e,
        }
    }
    if laws.is_empty() {
        Err(refusal)
    } else {
        Ok(laws)
    }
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
    /// Steps 1-2 at `centre` on `data`, with `kernel` the state kernel of the FQI run and
    /// `penalty` the extra cost of [`PENALTIES`].
    pub fn fit(
        data: &[Transition<S, A>],
        kernel: &Kernel<f64, S>,
        scale: &ActionScale<A>,
        gamma: f64,
        centre: &[f64; S],
        penalty: f64,
    ) -> Result<Self, Refusal> {
        let (model, wide) = Self::model(data, kernel, scale, centre)?;
        Self::from_model(&model, &wide, scale, gamma, centre, penalty)
    }

    /// Step 1: the quadratic model at `centre` and the model kernel it is fitted in.
    fn model(
        data: &[Transition<S, A>],
        kernel: &Kernel<f64, S>,
        scale: &ActionScale<A>,
        centre: &[f64; S],
    ) -> Result<(lq::LocalModel, Kernel<f64, S>), Refusal> {
        let mut wide = *kernel;
        for s in &mut wide.scale {
            *s /= lq::MODEL_WIDTH;
        }
        let model = lq::fit_model_of(data, &wide, scale, centre, Dynamics::Quadratic, TOLERANCE)?;
        Ok((model, wide))
    }

    /// Step 2 for the extra cost `penalty` on the fitted `model` (kernel `wide`).
    fn from_model(
        model: &lq::LocalModel,
        wide: &Kernel<f64, S>,
        scale: &ActionScale<A>,
        gamma: f64,
        centre: &[f64; S],
        penalty: f64,
    ) -> Result<Self, Refusal> {
        let mut model = model.clone();
        // z = MODEL_WIDTH z_m, with z_m the model's coordinates.
        for k in 0..S {
            model.w[(k, k)] -= penalty * lq::MODEL_WIDTH * lq::MODEL_WIDTH;
        }
        let gain = lq::lqr_gain(&model, gamma).ok_or(Refusal::NotConcave)?;
        if !lq::trusted(&model, &gain) {
            return Err(Refusal::LeavesRegion);
        }
        Ok(Catch {
            centre: *centre,
            kernel: *wide,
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

    /// Step 3: the switched law, its box `bounds` (one of [`BOXES`]) in widths of `kernel`
    /// (the FQI's state kernel) around the set point, and acting only where the feedback is
    /// within the action bounds if `unsaturated` (one of [`GATES`]).
    pub fn law(
        &self,
        kernel: &Kernel<f64, S>,
        bounds: (f64, f64),
        unsaturated: bool,
    ) -> CatchLaw<f64, S, A> {
        let gain = std::array::from_fn(|k| {
            std::array::from_fn(|m| self.scale.half[k] * self.gain[(k, m)] * self.kernel.scale[m])
        });
        CatchLaw {
            centre: self.centre,
            radius: std::array::from_fn(|k| {
                let widths = if kernel.angle[k] { bounds.0 } else { bounds.1 };
                widths / kernel.scale[k]
            }),
            gain,
            offset: std::array::from_fn(|k| {
                self.scale.mid[k] - self.scale.half[k] * self.gain[(k, S)]
            }),
            angle: kernel.angle,
            unsaturated,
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
        fitted_with(PENALTIES[0])
    }

    fn probes_of(kernel: &Kernel<f64, 2>) -> Vec<Transition<2, 1>> {
        (1..=3)
            .flat_map(|cycle| probe(&Pendulum::STANDARD, kernel, &[0.0; 2], 5, cycle))
            .collect()
    }

    fn fitted_with(penalty: f64) -> (LawerPolicy<2, 1>, Catch<2, 1>) {
        let task = Pendulum::STANDARD;
        let problem = Problem::of(&task, &Pendulum::SETTINGS);
        let policy = LawerPolicy::initial(&problem, &LawerParams::default());
        let scale = ActionScale::of(&task.action_low(), &task.action_high());
        let data = probes_of(&policy.params.kernel);
        let catch = Catch::fit(
            &data,
            &policy.params.kernel,
            &scale,
            task.gamma(),
            &[0.0; 2],
            penalty,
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
        for penalty in PENALTIES {
            let (_, catch) = fitted_with(penalty);
            for start in [[0.3, 0.0], [-0.2, 0.5], [0.1, -0.8]] {
                let mut s = start;
                for _ in 0..100 {
                    s = task.step(&s, &task.clip_action(&catch.action(&s))).next;
                }
                assert!(
                    s[0].abs() < 0.02 && s[1].abs() < 0.05,
                    "{penalty}: {start:?} -> {s:?}"
                );
            }
        }
    }

    #[test]
    fn every_cost_gate_and_box_gives_a_law_and_the_extra_cost_a_gain_of_its_own() {
        let task = Pendulum::STANDARD;
        let (policy, _) = fitted();
        let kernel = policy.params.kernel;
        let scale = ActionScale::of(&task.action_low(), &task.action_high());
        let data = probes_of(&kernel);
        let all = laws(&data, &kernel, &scale, task.gamma(), &[0.0; 2]).unwrap();
        let per_cost = GATES.len() * BOXES.len();
        assert_eq!(all.len(), PENALTIES.len() * per_cost);
        let norm = |l: &CatchLaw<f64, 2, 1>| l.gain[0][0].hypot(l.gain[0][1]);
        let (plain, costly) = (&all[0], &all[per_cost]);
        // The pendulum's stiffer cost gives a stiffer feedback (both hold it: the test above).
        assert!(
            norm(costly) > 1.2 * norm(plain),
            "{:?} {:?}",
            costly.gain,
            plain.gain
        );
        for (i, law) in all.iter().enumerate() {
            let (angles, others) = BOXES[i % BOXES.len()];
            assert!((law.radius[0] * kernel.scale[0] - angles).abs() < 1e-12);
            assert!((law.radius[1] * kernel.scale[1] - others).abs() < 1e-12);
            assert_eq!(law.unsaturated, GATES[(i / BOXES.len()) % GATES.len()]);
            assert_eq!(law.gain, all[i - i % per_cost].gain);
        }
        // No probes, no model: the refusal says why.
        assert!(laws(&[], &kernel, &scale, task.gamma(), &[0.0; 2]).is_err());
    }

    #[test]
    fn the_law_is_the_feedback_inside_its_box_and_eq_15_outside() {
        let task = Pendulum::STANDARD;
        let (base, catch) = fitted();
        let kernel = base.params.kernel;
        let bounds = BOXES[3];
        let law = catch.law(&kernel, bounds, false);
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
        // The pendulum's angle has the box's angle width, its rate the other one.
        let edge = [
            1.01 * bounds.0 / kernel.scale[0],
            1.01 * bounds.1 / kernel.scale[1],
        ];
        for s in [[edge[0], 0.0], [0.0, -edge[1]], [-2.9, 0.0]] {
            assert_eq!(caught.mean(&s), plain.mean(&s), "{s:?}");
        }
        // Gated, the law keeps eq. 15's mean where the feedback is beyond the bounds.
        let mut gated = plain.clone();
        gated.catch = Some(catch.law(&kernel, bounds, true));
        let high = task.action_high()[0];
        let (inside, beyond) = ([0.05, -0.1], [0.5 * edge[0], 0.5 * edge[1]]);
        assert!(catch.action(&inside)[0].abs() < high && catch.action(&beyond)[0].abs() > high);
        assert_eq!(gated.mean(&inside), caught.mean(&inside));
        assert_eq!(gated.mean(&beyond), plain.mean(&beyond));
        assert_ne!(caught.mean(&beyond), plain.mean(&beyond));
        let back = LawerPolicy::<2, 1>::from_snapshot(&gated.to_snapshot()).unwrap();
        assert!(back.catch.expect("the gated law survives").unsaturated);
        // The snapshot carries the law, in f32.
        let back = LawerPolicy::<2, 1>::from_snapshot(&caught.to_snapshot()).unwrap();
        let got = back.catch.expect("the law survives the snapshot");
        assert!((got.gain[0][0] - law.gain[0][0]).abs() <= 1e-6 * law.gain[0][0].abs());
        assert!((back.mean(&[0.05, -0.1])[0] - caught.mean(&[0.05, -0.1])[0]).abs() < 1e-3);
        // The fixed-point snapshot carries the same f32 law, gate included.
        for policy in [&caught, &gated] {
            let q = policy.to_quantized_snapshot().unwrap();
            let q = lawer_runtime::QuantizedPolicy::<2, 1>::load(&q).unwrap();
            let f = policy.to_snapshot();
            let f = lawer_runtime::Policy::<2, 1>::load(&f).unwrap();
            assert_eq!(q.catch(), f.catch());
        }
    }
}
