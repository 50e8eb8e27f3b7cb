//! Local linear-quadratic relabelling (`--algo lawer-guard-lq`, beyond the paper): where the
//! data show that the plant is locally linear and the reward locally quadratic, the support
//! action at a state is replaced by the action of the discounted LQR controller of that
//! local model, and eq. 15 then regresses these actions as it does the data's. It is the
//! step of guided policy search (Levine & Abbeel 2014) with LAWER's policy as the global
//! policy: local controllers from fitted linear dynamics, a global policy by supervised
//! regression of their actions.
//!
//! Why: LAWER's `Q` is a kernel smoother, and near a goal the effect of one step's action is
//! far below its resolution (docs/results.md, "Why the puddle agents rest short of the
//! goal": a newton moves the puddle agent 0.01 in a step, the kernels are 0.04-0.06 wide, and
//! the learned force slope has the wrong sign). The policy copies the data's set point. A
//! local model resolves what the kernel smoother cannot, because the plant and the reward
//! there are smooth and deterministic: a least-squares fit of the next state and the reward
//! on a few hundred neighbours recovers them, and the Riccati recursion plans over many steps
//! of it.
//!
//! At each support state `c` (in the state kernel's scaled coordinates `z = sqrt(D)(s - c)`,
//! angles wrapped, and the action normalised to `u = (a - mid) / half` of its bounds):
//!
//! 1. **Neighbours**: the [`NEIGHBOURS`] transitions with the largest kernel weights
//!    `w_j = exp(-|z_j|^2)` above [`CUTOFF`].
//! 2. **Dynamics**: `z'_j ~ A z_j + B u_j + c0`, weighted least squares (ridge [`RIDGE`]);
//!    in the augmented state `xi = [z; 1]`: `xi' = F xi + G u`.
//! 3. **Reward**: `r_j ~ theta_0 + theta^T x_j + sum_{k<=l} theta_kl x_jk x_jl` with
//!    `x = [z; u]`, the same weights; as a quadratic form `r = [xi; u]^T W [xi; u]`.
//!    Both fits are refitted once without the neighbours whose residual exceeds
//!    [`OUTLIER`] times the weighted RMS residual (a wall's `-5` is not the local model), and
//!    the model is kept only if the kept weight is at least [`KEPT_WEIGHT`] of the total and
//!    the dynamics' RMS residual is at most [`DYNAMICS_TOLERANCE`].
//! 4. **Riccati** (discounted, maximising): from `P = 0`, [`HORIZON`] times,
//!    `Q_xx = W_xx + gamma F^T P F`, `Q_ux = W_ux + gamma G^T P F`, `Q_uu = W_uu + gamma G^T P G`,
//!    `K = Q_uu^-1 Q_ux`, `P = Q_xx - Q_ux^T K`; `Q_uu` must stay negative definite.
//! 5. **Trust**: the model's closed loop `xi_{t+1} = F xi_t + G clip(-K xi_t)` from `z = 0`
//!    must stay within [`REACH`] kernel widths of `c` for [`CHECK_STEPS`] steps: the plan
//!    must not leave the region the model was fitted in.
//! 6. **Relabel**: the support action at `c` becomes `mid + half clip(-K [0; 1])`.
//!
//! Where any test fails the data's action stays, so far from a goal the policy is LAWER's.

use crate::history::Transition;
use lawer_shared::kernel::Kernel;
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;

/// The local models' kernel is the state kernel this many times wider (the FQI's kernel is
/// chosen to resolve `Q`; a model of a smooth plant can use more neighbours).
pub const MODEL_WIDTH: f64 = 2.0;
/// Transitions a local model is fitted to (the heaviest).
pub const NEIGHBOURS: usize = 256;
/// Kernel weights below this are not neighbours.
pub const CUTOFF: f64 = 1e-3;
/// Ridge of both fits, relative to the mean diagonal of their Gram matrices.
pub const RIDGE: f64 = 1e-6;
/// Residuals above this many weighted RMS residuals are outliers for the refit.
pub const OUTLIER: f64 = 3.0;
/// The weight share the refit must keep.
pub const KEPT_WEIGHT: f64 = 0.9;
/// The dynamics' weighted RMS residual after the refit, in kernel widths.
pub const DYNAMICS_TOLERANCE: f64 = 0.05;
/// Riccati iterations (`gamma^HORIZON` of the task's 0.99 is 0.13).
pub const HORIZON: usize = 200;
/// Steps of the model's closed loop checked.
pub const CHECK_STEPS: usize = 100;
/// The closed loop's largest distance from the centre, in kernel widths.
pub const REACH: f64 = 3.0;

/// The action bounds' centre and half range, which normalise actions to `[-1, 1]`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ActionScale<const A: usize> {
    /// Centre of the bounds.
    pub mid: [f64; A],
    /// Half the range.
    pub half: [f64; A],
}

impl<const A: usize> ActionScale<A> {
    /// The scale of the bounds `low..high`.
    pub fn of(low: &[f64; A], high: &[f64; A]) -> Self {
        ActionScale {
            mid: std::array::from_fn(|k| 0.5 * (low[k] + high[k])),
            half: std::array::from_fn(|k| 0.5 * (high[k] - low[k])),
        }
    }
}

/// The fitted local model at one centre: `xi' = F xi + G u`, `r = [xi; u]^T W [xi; u]`.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalModel {
    /// Augmented dynamics, `(S + 1) x (S + 1)`.
    pub f: DMatrix<f64>,
    /// Input matrix, `(S + 1) x A`.
    pub g: DMatrix<f64>,
    /// Reward form over `[xi; u]`, `(S + 1 + A)` square.
    pub w: DMatrix<f64>,
}

/// Weighted ridge least squares: `theta` minimising `sum w_j |y_j - theta^T phi_j|^2 +
/// lambda |theta|^2`, and the weighted RMS residual of every row. `None` if singular.
fn weighted_fit(
    phi: &[DVector<f64>],
    y: &[DVector<f64>],
    w: &[f64],
) -> Option<(DMatrix<f64>, Vec<f64>)> {
    let (p, m) = (phi[0].len(), y[0].len());
    let mut gram = DMatrix::<f64>::zeros(p, p);
    let mut rhs = DMatrix::<f64>::zeros(p, m);
    for ((x, t), &wj) in phi.iter().zip(y).zip(w) {
        gram.ger(wj, x, x, 1.0);
        rhs.ger(wj, x, t, 1.0);
    }
    let lambda = RIDGE * gram.trace() / p as f64;
    for k in 0..p {
        gram[(k, k)] += lambda;
    }
    let theta = gram.cholesky()?.solve(&rhs);
    let residuals = phi
        .iter()
        .zip(y)
        .map(|(x, t)| (t - theta.transpose() * x).norm())
        .collect();
    Some((theta, residuals))
}

/// [`weighted_fit`], then again without the outliers ([`OUTLIER`]); `None` if the refit
/// keeps less than [`KEPT_WEIGHT`] of the weight. Returns `theta` and the refit's weighted
/// RMS residual over the kept neighbours.
fn robust_fit(phi: &[DVector<f64>], y: &[DVector<f64>], w: &[f64]) -> Option<(DMatrix<f64>, f64)> {
    let total: f64 = w.iter().sum();
    let (_, res) = weighted_fit(phi, y, w)?;
    let rms = (res.iter().zip(w).map(|(r, wj)| wj * r * r).sum::<f64>() / total).sqrt();
    let limit = OUTLIER * rms + 1e-12;
    let kept: Vec<f64> = res
        .iter()
        .zip(w)
        .map(|(&r, &wj)| if r <= limit { wj } else { 0.0 })
        .collect();
    let kept_total: f64 = kept.iter().sum();
    if kept_total < KEPT_WEIGHT * total {
        return None;
    }
    let (theta, res) = weighted_fit(phi, y, &kept)?;
    let rms = (res.iter().zip(&kept).map(|(r, wj)| wj * r * r).sum::<f64>() / kept_total).sqrt();
    Some((theta, rms))
}

/// The [`NEIGHBOURS`] heaviest transitions around `centre` above [`CUTOFF`], heaviest first:
/// index and kernel weight.
fn neighbours<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    centre: &[f64; S],
) -> Vec<(usize, f64)> {
    let mut nb: Vec<(usize, f64)> = data
        .iter()
        .enumerate()
        .map(|(j, t)| (j, kernel.weight(&t.s, centre)))
        .filter(|&(_, w)| w > CUTOFF)
        .collect();
    // Heaviest first; equal weights by index, a total order, so the choice is deterministic.
    // Selecting the heaviest before sorting them keeps this linear in the history.
    let order = |a: &(usize, f64), b: &(usize, f64)| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0));
    if nb.len() > NEIGHBOURS {
        nb.select_nth_unstable_by(NEIGHBOURS - 1, order);
        nb.truncate(NEIGHBOURS);
    }
    nb.sort_by(order);
    nb
}

/// Why the data's action stays at a support state.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
#[non_exhaustive]
pub enum Refusal {
    /// Fewer neighbours than three per reward coefficient.
    FewNeighbours,
    /// The dynamics refit dropped too much weight, or its residual is too large.
    NotLinear,
    /// The reward refit dropped too much weight.
    NotQuadratic,
    /// `Q_uu` of the Riccati recursion is not negative definite.
    NotConcave,
    /// The model's closed loop leaves the region it was fitted in.
    LeavesRegion,
}

/// The form of a local dynamics fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Dynamics {
    /// `z' ~ A z + B u + c0` (step 2), the relabelling's model.
    Linear,
    /// `z'` over the reward's features `[1, x, x_k x_l]`, `x = [z; u]`: the quadratic terms
    /// absorb the plant's curvature over the neighbourhood, so the linear part is the
    /// plant's Jacobian at the centre even where the neighbours are not close
    /// ([`crate::catch`]).
    Quadratic,
}

/// Fits the local model at `centre` (steps 1-3).
pub fn fit_model<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    scale: &ActionScale<A>,
    centre: &[f64; S],
) -> Result<LocalModel, Refusal> {
    fit_model_of(
        data,
        kernel,
        scale,
        centre,
        Dynamics::Linear,
        DYNAMICS_TOLERANCE,
    )
}

/// Steps 1-3 with dynamics of the form `dynamics`, whose refit's weighted RMS residual must
/// be at most `tolerance` kernel widths. `F` and `G` are the dynamics' linear part at the
/// centre.
pub fn fit_model_of<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    scale: &ActionScale<A>,
    centre: &[f64; S],
    dynamics: Dynamics,
    tolerance: f64,
) -> Result<LocalModel, Refusal> {
    let n = S + A;
    let nb = neighbours(data, kernel, centre);
    if nb.len() < 3 * (1 + n + n * (n + 1) / 2) {
        return Err(Refusal::FewNeighbours);
    }
    let w: Vec<f64> = nb.iter().map(|&(_, w)| w).collect();
    let x: Vec<DVector<f64>> = nb
        .iter()
        .map(|&(j, _)| {
            let t = &data[j];
            let z = kernel.scaled_difference(&t.s, centre);
            let u = (0..A).map(|k| (t.a[k] - scale.mid[k]) / scale.half[k]);
            DVector::from_iterator(n, z.into_iter().chain(u))
        })
        .collect();
    // Reward features [1, x, x_k x_l (k <= l)].
    let pairs: Vec<(usize, usize)> = (0..n).flat_map(|k| (k..n).map(move |l| (k, l))).collect();
    let psi: Vec<DVector<f64>> = x
        .iter()
        .map(|x| {
            let quad = pairs.iter().map(|&(k, l)| x[k] * x[l]);
            DVector::from_iterator(
                1 + n + pairs.len(),
                std::iter::once(1.0).chain(x.iter().copied()).chain(quad),
            )
        })
        .collect();
    // Dynamics over [1, z, u], or over the reward's features; both begin with [1, z, u].
    let phi: Vec<DVector<f64>> = match dynamics {
        Dynamics::Linear => x
            .iter()
            .map(|x| DVector::from_iterator(n + 1, std::iter::once(1.0).chain(x.iter().copied())))
            .collect(),
        Dynamics::Quadratic => psi.clone(),
    };
    let next: Vec<DVector<f64>> = nb
        .iter()
        .map(|&(j, _)| DVector::from_row_slice(&kernel.scaled_difference(&data[j].next, centre)))
        .collect();
    let fit = robust_fit(&phi, &next, &w);
    let (dyn_theta, dyn_rms) = fit.ok_or(Refusal::NotLinear)?;
    if dyn_rms > tolerance {
        return Err(Refusal::NotLinear);
    }
    let r: Vec<DVector<f64>> = nb
        .iter()
        .map(|&(j, _)| DVector::from_element(1, data[j].r))
        .collect();
    let (rew_theta, _) = robust_fit(&psi, &r, &w).ok_or(Refusal::NotQuadratic)?;
    Ok(assemble::<S, A>(&dyn_theta, &rew_theta, &pairs))
}

/// Builds `F`, `G` and `W` from the fitted coefficients (`[xi; u]` orders `z`, then the
/// constant, then `u`).
fn assemble<const S: usize, const A: usize>(
    dyn_theta: &DMatrix<f64>,
    rew_theta: &DMatrix<f64>,
    pairs: &[(usize, usize)],
) -> LocalModel {
    let n = S + A;
    let mut f = DMatrix::<f64>::zeros(S + 1, S + 1);
    let mut g = DMatrix::<f64>::zeros(S + 1, A);
    for k in 0..S {
        f[(k, S)] = dyn_theta[(0, k)];
        for m in 0..S {
            f[(k, m)] = dyn_theta[(1 + m, k)];
        }
        for a in 0..A {
            g[(k, a)] = dyn_theta[(1 + S + a, k)];
        }
    }
    f[(S, S)] = 1.0;
    // Position of x_m (z then u) in [xi; u].
    let pos = |m: usize| if m < S { m } else { m + 1 };
    let mut w = DMatrix::<f64>::zeros(n + 1, n + 1);
    w[(S, S)] = rew_theta[(0, 0)];
    for m in 0..n {
        let half = 0.5 * rew_theta[(1 + m, 0)];
        w[(pos(m), S)] += half;
        w[(S, pos(m))] += half;
    }
    for (i, &(k, l)) in pairs.iter().enumerate() {
        let c = rew_theta[(1 + n + i, 0)];
        if k == l {
            w[(pos(k), pos(k))] += c;
        } else {
            w[(pos(k), pos(l))] += 0.5 * c;
            w[(pos(l), pos(k))] += 0.5 * c;
        }
    }
    LocalModel { f, g, w }
}

/// Step 4: the gain `K` of the discounted LQR controller `u = -K xi` of `model`; `None` if
/// `Q_uu` stops being negative definite.
pub fn lqr_gain(model: &LocalModel, gamma: f64) -> Option<DMatrix<f64>> {
    let sx = model.f.nrows();
    let a = model.g.ncols();
    let wxx = model.w.view((0, 0), (sx, sx)).into_owned();
    let wux = model.w.view((sx, 0), (a, sx)).into_owned();
    let wuu = model.w.view((sx, sx), (a, a)).into_owned();
    let mut p = DMatrix::<f64>::zeros(sx, sx);
    let mut gain = DMatrix::<f64>::zeros(a, sx);
    for _ in 0..HORIZON {
        let pf = &p * &model.f;
        let qxx = &wxx + gamma * model.f.transpose() * &pf;
        let qux = &wux + gamma * model.g.transpose() * &pf;
        let quu = &wuu + gamma * model.g.transpose() * &p * &model.g;
        let neg = (-quu).cholesky()?;
        gain = -neg.solve(&qux);
        let next = &qxx - qux.transpose() * &gain;
        p = 0.5 * (&next + next.transpose());
    }
    Some(gain)
}

/// Step 5: whether the model's clipped closed loop from the centre stays within [`REACH`].
pub(crate) fn trusted(model: &LocalModel, gain: &DMatrix<f64>) -> bool {
    let sx = model.f.nrows();
    let mut xi = DVector::<f64>::zeros(sx);
    xi[sx - 1] = 1.0;
    for _ in 0..CHECK_STEPS {
        let u = (-(gain * &xi)).map(|v| v.clamp(-1.0, 1.0));
        xi = &model.f * &xi + &model.g * u;
        xi[sx - 1] = 1.0;
        let z2: f64 = xi.iter().take(sx - 1).map(|v| v * v).sum();
        if z2.is_nan() || z2.sqrt() > REACH {
            return false;
        }
    }
    true
}

/// Steps 1-6 at `centre`: the local LQR action, or why the data's action stays.
pub fn local_action<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    scale: &ActionScale<A>,
    gamma: f64,
    centre: &[f64; S],
) -> Result<[f64; A], Refusal> {
    let model = fit_model(data, kernel, scale, centre)?;
    let gain = lqr_gain(&model, gamma).ok_or(Refusal::NotConcave)?;
    if !trusted(&model, &gain) {
        return Err(Refusal::LeavesRegion);
    }
    let u0 = -gain.column(S);
    Ok(std::array::from_fn(|k| {
        scale.mid[k] + scale.half[k] * u0[k].clamp(-1.0, 1.0)
    }))
}

/// The local LQR action at every data state, or why the data's action stays there; the
/// models use `kernel` widened by [`MODEL_WIDTH`].
pub fn relabel<const S: usize, const A: usize>(
    data: &[Transition<S, A>],
    kernel: &Kernel<f64, S>,
    scale: &ActionScale<A>,
    gamma: f64,
) -> Vec<Result<[f64; A], Refusal>> {
    let mut wide = *kernel;
    for s in &mut wide.scale {
        *s /= MODEL_WIDTH;
    }
    data.par_iter()
        .map(|t| local_action(data, &wide, scale, gamma, &t.s))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::puddle::Puddle;
    use lawer_shared::Task;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    /// Transitions of puddle-2d from states drawn in `low..high` (position) and
    /// `-vmax..vmax` (velocity) under uniform random forces.
    fn puddle_data(low: f64, high: f64, vmax: f64, n: usize) -> Vec<Transition<4, 2>> {
        let task = Puddle::<2>;
        let mut rng = ChaCha8Rng::seed_from_u64(7);
        (0..n)
            .map(|_| {
                let s = [
                    rng.gen_range(low..high),
                    rng.gen_range(low..high),
                    rng.gen_range(-vmax..vmax),
                    rng.gen_range(-vmax..vmax),
                ];
                let a = [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
                Transition::of_step(&task, s, a)
            })
            .collect()
    }

    fn kernel() -> Kernel<f64, 4> {
        Kernel::from_bandwidth(&[100.0, 100.0, 10.0, 10.0], [false; 4])
    }

    fn scale() -> ActionScale<2> {
        ActionScale::of(&[-2.0; 2], &[2.0; 2])
    }

    #[test]
    fn a_linear_plant_and_a_quadratic_reward_are_recovered() {
        // Clear of walls and puddles, puddle-2d is a double integrator with a quadratic reward.
        let data = puddle_data(0.6, 0.85, 0.2, 2000);
        let (k, sc) = (kernel(), scale());
        let centre = [0.72, 0.74, 0.05, -0.05];
        let model = fit_model(&data, &k, &sc, &centre).expect("a model");
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        for _ in 0..20 {
            let s: [f64; 4] = std::array::from_fn(|i| centre[i] + rng.gen_range(-0.03..0.03));
            let a = [rng.gen_range(-2.0..2.0), rng.gen_range(-2.0..2.0)];
            let step = Puddle::<2>.step(&s, &a);
            let z = k.scaled_difference(&s, &centre);
            let u = [a[0] / 2.0, a[1] / 2.0];
            let xi = DVector::from_row_slice(&[z[0], z[1], z[2], z[3], 1.0]);
            let ud = DVector::from_row_slice(&u);
            let next = &model.f * &xi + &model.g * &ud;
            let want = k.scaled_difference(&step.next, &centre);
            for i in 0..4 {
                assert!(
                    (next[i] - want[i]).abs() < 1e-4,
                    "{i}: {} {}",
                    next[i],
                    want[i]
                );
            }
            let full = DVector::from_row_slice(&[z[0], z[1], z[2], z[3], 1.0, u[0], u[1]]);
            let r = (full.transpose() * &model.w * &full)[(0, 0)];
            assert!((r - step.reward).abs() < 1e-4, "{r} {}", step.reward);
        }
    }

    /// The discounted return of the scalar plant `x' = x + u` with reward `-x^2 - u^2`
    /// under `u = -k x` from `x = 1`.
    fn scalar_return(k: f64, gamma: f64) -> f64 {
        let (mut x, mut total, mut discount) = (1.0f64, 0.0, 1.0);
        for _ in 0..2000 {
            let u = -k * x;
            total += discount * (-x * x - u * u);
            x += u;
            discount *= gamma;
        }
        total
    }

    #[test]
    fn the_riccati_gain_maximises_the_discounted_return() {
        // xi = [x; 1], no offset; W = diag(-1, 0, -1) over [x, 1, u].
        let model = LocalModel {
            f: DMatrix::from_row_slice(2, 2, &[1.0, 0.0, 0.0, 1.0]),
            g: DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
            w: DMatrix::from_diagonal(&DVector::from_row_slice(&[-1.0, 0.0, -1.0])),
        };
        let gamma = 0.99;
        let gain = lqr_gain(&model, gamma).expect("concave");
        let k = gain[(0, 0)];
        assert!(gain[(0, 1)].abs() < 1e-12, "no offset, no constant action");
        let best = scalar_return(k, gamma);
        for dk in [-0.05, -0.01, 0.01, 0.05] {
            assert!(scalar_return(k + dk, gamma) < best, "{k} {dk}");
        }
        // For gamma -> 1 the gain of this plant is the golden ratio's inverse.
        assert!((k - 0.618).abs() < 0.01, "{k}");
    }

    #[test]
    fn a_convex_reward_in_the_action_is_refused() {
        let model = LocalModel {
            f: DMatrix::identity(2, 2),
            g: DMatrix::from_row_slice(2, 1, &[1.0, 0.0]),
            w: DMatrix::from_diagonal(&DVector::from_row_slice(&[-1.0, 0.0, 1.0])),
        };
        assert!(lqr_gain(&model, 0.99).is_none());
    }

    #[test]
    fn near_the_goal_the_local_controller_pushes_towards_it() {
        let data = puddle_data(0.6, 0.85, 0.2, 2000);
        let centre = [0.75, 0.78, 0.0, 0.0];
        let a = local_action(&data, &kernel(), &scale(), 0.99, &centre).expect("trusted");
        // The goal is at 0.9 on both axes; the random data's mean force is zero.
        assert!(a[0] > 0.2 && a[1] > 0.2, "{a:?}");
        assert!(a[0] > a[1], "the farther axis gets the larger force: {a:?}");
    }

    #[test]
    fn a_plan_that_leaves_the_fitted_region_is_not_trusted() {
        // Around (0.3, 0.3) the model is as good, but its controller heads for the goal 0.85
        // away, far outside the neighbourhood it was fitted in.
        let data = puddle_data(0.2, 0.4, 0.2, 2000);
        let centre = [0.3, 0.3, 0.0, 0.0];
        assert!(fit_model(&data, &kernel(), &scale(), &centre).is_ok());
        assert_eq!(
            local_action(&data, &kernel(), &scale(), 0.99, &centre),
            Err(Refusal::LeavesRegion)
        );
    }

    #[test]
    fn walls_in_the_neighbourhood_are_outliers_or_refusals() {
        // Against the walls at 1 the clipped steps are not the linear model: the fit either
        // drops them or refuses, and never returns a model that predicts them.
        let data = puddle_data(0.9, 1.0, 0.5, 2000);
        let hits = data.iter().filter(|t| t.r < -4.0).count();
        assert!(hits > 100, "{hits}");
        match local_action(&data, &kernel(), &scale(), 0.99, &[0.97, 0.97, 0.3, 0.3]) {
            Ok(a) => assert!(a.iter().all(|f| f.abs() <= 2.0)),
            Err(r) => assert!(
                matches!(
                    r,
                    Refusal::NotLinear | Refusal::NotQuadratic | Refusal::LeavesRegion
                ),
                "{r:?}"
            ),
        }
    }

    #[test]
    fn relabelling_does_not_depend_on_the_thread_count() {
        let data = puddle_data(0.6, 0.9, 0.3, 1500);
        let run = |threads| {
            rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap()
                .install(|| relabel(&data, &kernel(), &scale(), 0.99))
        };
        let one = run(1);
        assert!(one.iter().filter(|a| a.is_ok()).count() > 100);
        assert_eq!(one, run(3));
    }
}
