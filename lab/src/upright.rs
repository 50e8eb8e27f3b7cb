//! How much of a swing-up task's goal region a bounded action can hold at the task's control
//! rate: a linear analysis at the upright equilibrium `s = 0, a = 0`.
//!
//! This is not part of LAWER. It answers a question about the tasks that the learning curves
//! cannot: whether "ends upright and holds there" is within reach of any controller with the
//! task's action bound and control period (docs/acrobot.md).
//!
//! One control period of the plant, linearised at `s = 0, a = 0`, is `s' = A s + B a`. For a
//! real eigenvalue `lambda` of `A` with `|lambda| > 1` and left eigenvector `w`
//! (`w^T A = lambda w^T`) the mode `z = w^T s` evolves exactly, in the linear model, as
//! `z' = lambda z + w^T B a`. With `|a_k| <= a_max_k` the action moves `z` by at most
//! `c = sum_k |w^T B_k| a_max_k` a step, so once `|z| > c / (|lambda| - 1)` the mode's
//! magnitude grows every step whatever the action: the state falls. The set that can be held
//! lies inside the slab `|w^T s| <= c / (|lambda| - 1)` of every unstable mode.

use lawer_shared::angle::wrap;
use lawer_shared::Task;
use nalgebra::{SMatrix, SVector};
use rand::{Rng, SeedableRng};

/// `s' = A s + B a`: one control period linearised at `s = 0, a = 0`.
#[derive(Clone, Debug, PartialEq)]
pub struct Linearisation<const S: usize, const A: usize> {
    /// `ds'/ds`.
    pub a: SMatrix<f64, S, S>,
    /// `ds'/da`.
    pub b: SMatrix<f64, S, A>,
}

/// A real unstable mode of a [`Linearisation`] and the slab of states its action can recover.
#[derive(Clone, Debug, PartialEq)]
pub struct UnstableMode<const S: usize> {
    /// The eigenvalue `lambda` (`|lambda| > 1`): the mode's growth per control period.
    pub eigenvalue: f64,
    /// The left eigenvector `w`, unit length: the mode's coordinate is `z = w^T s`.
    pub left: [f64; S],
    /// `c = sum_k |w^T B_k| a_max_k`: the most the action can move `z` in one period.
    pub authority: f64,
    /// `c / (|lambda| - 1)`: states with `|z|` beyond it fall whatever the action.
    pub bound: f64,
}

impl<const S: usize> UnstableMode<S> {
    /// The largest `|s_k|` this mode can recover from with every other coordinate zero
    /// (infinite where the mode does not involve coordinate `k`).
    pub fn limit(&self, k: usize) -> f64 {
        self.bound / self.left[k].abs()
    }

    /// Whether `s` lies in the mode's slab `|w^T s| <= bound` (necessary for holding `s`).
    pub fn admits(&self, s: &[f64; S]) -> bool {
        let z: f64 = (0..S).map(|k| self.left[k] * s[k]).sum();
        z.abs() <= self.bound
    }
}

/// The largest action magnitude per dimension, `max(|low_k|, |high_k|)`: the bound to give
/// [`Linearisation::unstable_modes`].
pub fn action_bound<T: Task<S, A>, const S: usize, const A: usize>(task: &T) -> [f64; A] {
    let (low, high) = (task.action_low(), task.action_high());
    std::array::from_fn(|k| low[k].abs().max(high[k].abs()))
}

/// Central differences of `task.step` at `s = 0, a = 0`, with step `eps`; differences of
/// angle coordinates are wrapped.
pub fn linearise<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    eps: f64,
) -> Linearisation<S, A> {
    let mask = task.angle_mask();
    let diff = |p: [f64; S], m: [f64; S]| -> SVector<f64, S> {
        SVector::from_fn(|k, _| {
            let d = p[k] - m[k];
            (if mask[k] { wrap(d) } else { d }) / (2.0 * eps)
        })
    };
    let next = |s: [f64; S], a: [f64; A]| task.step(&s, &a).next;
    let mut lin = Linearisation::<S, A> {
        a: SMatrix::zeros(),
        b: SMatrix::zeros(),
    };
    for j in 0..S {
        let (mut p, mut m) = ([0.0; S], [0.0; S]);
        p[j] = eps;
        m[j] = -eps;
        lin.a
            .set_column(j, &diff(next(p, [0.0; A]), next(m, [0.0; A])));
    }
    for j in 0..A {
        let (mut p, mut m) = ([0.0; A], [0.0; A]);
        p[j] = eps;
        m[j] = -eps;
        lin.b
            .set_column(j, &diff(next([0.0; S], p), next([0.0; S], m)));
    }
    lin
}

impl<const S: usize, const A: usize> Linearisation<S, A> {
    /// The real eigenvalues of `A` with `|lambda| > 1`, fastest first, with the slab each
    /// leaves recoverable under `|a_k| <= action_bound[k]`. Found by power iteration with
    /// deflation, which needs the unstable eigenvalues real and of distinct magnitude (true
    /// of the swing-up tasks); the search stops at the first that is not, so the list can
    /// then be short.
    pub fn unstable_modes(&self, action_bound: &[f64; A]) -> Vec<UnstableMode<S>> {
        let mut modes = Vec::new();
        let mut m = self.a;
        while modes.len() < S {
            let (Some((lambda, v)), Some((_, w))) = (dominant(&m), dominant(&m.transpose())) else {
                break;
            };
            if lambda.abs() <= 1.0 {
                break;
            }
            let wb = w.transpose() * self.b;
            let authority: f64 = (0..A).map(|k| wb[k].abs() * action_bound[k]).sum();
            modes.push(UnstableMode {
                eigenvalue: lambda,
                left: w.into(),
                authority,
                bound: authority / (lambda.abs() - 1.0),
            });
            // Remove the mode; the others keep their left and right eigenvectors.
            m -= v * w.transpose() * (lambda / w.dot(&v));
        }
        modes
    }

    /// The discrete LQR gain `K` (action `a = -K s`) for the cost `s^T diag(q) s + r |a|^2`,
    /// by iterating the Riccati equation; `None` if it does not converge.
    pub fn lqr_gain(&self, q: &[f64; S], r: f64) -> Option<SMatrix<f64, A, S>> {
        let q = SMatrix::<f64, S, S>::from_diagonal(&SVector::from(*q));
        let (a, b) = (&self.a, &self.b);
        let mut p = q;
        for _ in 0..100_000 {
            let s = SMatrix::<f64, A, A>::identity() * r + b.transpose() * p * b;
            let k = s.try_inverse()? * b.transpose() * p * a;
            let next = q + a.transpose() * p * (a - b * k);
            let change = (next - p).norm();
            p = next;
            if change <= 1e-12 * p.norm() {
                return Some(k);
            }
        }
        None
    }
}

/// The eigenvalue of largest magnitude of `m` and its unit eigenvector (sign fixed so that
/// the largest entry is positive), by power iteration; `None` unless it converges to a real
/// eigenpair.
fn dominant<const S: usize>(m: &SMatrix<f64, S, S>) -> Option<(f64, SVector<f64, S>)> {
    let mut v = SVector::<f64, S>::from_fn(|k, _| 1.0 + 0.1 * k as f64);
    v /= v.norm();
    for _ in 0..20_000 {
        let next = m * v;
        let norm = next.norm();
        if norm == 0.0 || !norm.is_finite() {
            return None;
        }
        v = next / norm;
    }
    let big = v
        .iter()
        .fold(0.0f64, |b, &x| if x.abs() > b.abs() { x } else { b });
    v *= big.signum();
    let lambda = v.dot(&(m * v));
    let residual = (m * v - v * lambda).norm();
    (residual <= 1e-9 * lambda.abs().max(1.0)).then_some((lambda, v))
}

/// Whether the saturated state feedback `a = clip(-K s)` started at `start` has the task
/// [`Task::at_goal`] in each of the last `steps / 2` of `steps` steps.
pub fn holds<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    gain: &SMatrix<f64, A, S>,
    start: [f64; S],
    steps: usize,
) -> bool {
    let mut s = start;
    let mut held = true;
    for t in 0..steps {
        let u = -(gain * SVector::from(s));
        s = task.step(&s, &task.clip_action(&u.into())).next;
        if t >= steps - steps / 2 {
            held &= task.at_goal(&s);
        }
    }
    held
}

/// The fraction of `trials` rest starts (angle coordinates uniform in `[-radius, radius]`,
/// everything else zero) from which [`holds`] is true over twice the task's episode.
pub fn hold_fraction<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    gain: &SMatrix<f64, A, S>,
    radius: f64,
    trials: usize,
    seed: u64,
) -> f64 {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    let mask = task.angle_mask();
    let held = (0..trials)
        .filter(|_| {
            let start: [f64; S] = std::array::from_fn(|k| {
                if mask[k] {
                    radius * rng.gen_range(-1.0..=1.0)
                } else {
                    0.0
                }
            });
            holds(task, gain, start, 2 * task.episode_steps())
        })
        .count();
    held as f64 / trials as f64
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::acrobot::Acrobot;
    use lawer_shared::pendulum::Pendulum;

    #[test]
    fn pendulum_linearisation_is_rk4_of_the_linear_plant() {
        // theta'' = 2 g theta + 2 u at upright (0.5 m l^2 theta'' = m g sin theta + u); one
        // RK4 step of a linear ODE is the 4th-order Taylor polynomial of exp(M h).
        let p = Pendulum::STANDARD;
        let lin = linearise(&p, 1e-6);
        let h: f64 = 0.05;
        let m = nalgebra::Matrix2::new(0.0, 1.0, 2.0 * 9.81, 0.0);
        let id = nalgebra::Matrix2::identity();
        let taylor = id + m * h + m * m * (h * h / 2.0) + m * m * m * (h.powi(3) / 6.0);
        let exp4 = taylor + m * m * m * m * (h.powi(4) / 24.0);
        // B = (h + M h^2/2 + M^2 h^3/6 + M^3 h^4/24) b with b = (0, 2).
        let b = (id * h
            + m * (h * h / 2.0)
            + m * m * (h.powi(3) / 6.0)
            + m * m * m * (h.powi(4) / 24.0))
            * nalgebra::Vector2::new(0.0, 2.0);
        assert!((lin.a - exp4).norm() < 1e-6, "{} vs {}", lin.a, exp4);
        assert!((lin.b - b).norm() < 1e-6, "{} vs {}", lin.b, b);
    }

    #[test]
    fn the_pendulum_bound_separates_held_from_lost_rest_states() {
        let p = Pendulum::STANDARD;
        let lin = linearise(&p, 1e-6);
        let modes = lin.unstable_modes(&[5.0]);
        assert_eq!(modes.len(), 1, "{modes:?}");
        let limit = modes[0].limit(0);
        // Holding at theta takes m g l sin(theta) = 5: theta = 0.53; the linear bound is near.
        assert!((0.4..0.6).contains(&limit), "{limit}");
        let k = lin.lqr_gain(&[1.0, 0.1], 0.005).unwrap();
        assert!(holds(&p, &k, [0.8 * limit, 0.0], 300));
        // Beyond it even full counter-torque from the first step loses the pendulum.
        let full = SMatrix::<f64, 1, 2>::new(1e6, 0.0);
        assert!(!holds(&p, &full, [1.1 * limit, 0.0], 300));
    }

    #[test]
    fn the_acrobot_lean_mode_is_held_only_in_a_slab_narrower_than_its_goal_box() {
        let lin = linearise(&Acrobot, 1e-6);
        let modes = lin.unstable_modes(&[5.0]);
        assert_eq!(modes.len(), 2, "{modes:?}");
        // Both angles carry weight in the slower mode, the first link's the most.
        let slow = &modes[1];
        assert!(slow.eigenvalue > 1.0 && slow.eigenvalue < modes[0].eigenvalue);
        assert!(slow.limit(0) < 0.3, "{slow:?}");
        assert!(slow.admits(&[0.9 * slow.limit(0), 0.0, 0.0, 0.0]));
        assert!(!slow.admits(&[1.1 * slow.limit(0), 0.0, 0.0, 0.0]));
        assert_eq!(action_bound(&Acrobot), [5.0]);
        // Inside the slab a small lean is held by LQR; a lean beyond it falls.
        let k = lin.lqr_gain(&[1.0, 1.0, 0.0, 0.0], 0.005).unwrap();
        assert!(holds(&Acrobot, &k, [0.01, 0.0, 0.0, 0.0], 200));
        assert!(!holds(
            &Acrobot,
            &k,
            [1.2 * slow.limit(0), 0.0, 0.0, 0.0],
            200
        ));
        assert!(hold_fraction(&Acrobot, &k, 0.3, 50, 1) < 0.5);
    }
}
