//! Why LAWER's puddle agents come to rest short of the goal (docs/results.md, "Why the
//! puddle agents rest short of the goal").
//!
//! Trains one trial of LAWER with chosen kernels as `lawer experiment PUDDLE --algo
//! lawer-auto --cycles 5 --iterations 50 [--max-transitions CAP]` does, finds where its
//! exploration-free episode comes to rest, and measures there:
//!
//! 1. the policy's mean force at rest along the position axis the agent is furthest short on,
//!    through the rest point (where it changes sign is the policy's own set point);
//! 2. the slopes of the learned `V_L` and `Q_L` at the rest point (local linear fits, with the
//!    state kernel and the eq. 13 weights, of the FQI run's values at the data), the share of
//!    wall hits among its neighbours, the spread of the advantages among them against the
//!    part of it the force explains; the same at rest from the rest point to the wall beyond
//!    the goal, for the FQI run and for three counterfactual refits of the same data (the
//!    walls' -5 taken out of every wall hit, or of those within 0.3 of the rest point only;
//!    the Bellman targets used as `Q` without eq. 13's smoothing); and `V_L` at the rest
//!    point after 1 to 100 FQI iterations;
//! 3. by simulation: the slope of the policy's own `Q^pi` in the force (one step of `+-0.5`,
//!    then the policy's mean), the policy's `V^pi` along the velocity at the rest point (and
//!    the slope a linear fit under the velocity kernel's weights gives it), and the exploring
//!    policy's 50-step value at rest along the approach axis, beside the learned `V_L` there;
//! 4. the slope the optimal controller's Q has at that distance from the goal: the LQR of one
//!    free axis (`p' = p + v' dt`, `v' = v + f dt`, reward `-e^2 - 0.01 f^2`, gamma).
//!
//! ```text
//! cargo run --release -p lawer-trainer --example rest_point -- [puddle-2d|puddle-3d] [SEED] [CAP] [DV]
//! ```
//!
//! `CAP` is the history cap (default: the task's), `DV` replaces the chosen velocity entries
//! of `D` (to see what a narrower velocity kernel changes).

use lawer_shared::kernel::Kernel;
use lawer_shared::puddle::{leaves_area, Puddle, DT, GOAL, WALL_PENALTY};
use lawer_shared::ridge::LocalRidge;
use lawer_shared::settings::TaskSettings;
use lawer_shared::Task;
use lawer_trainer::bandwidth::select_for_task;
use lawer_trainer::collect::evaluation_episode;
use lawer_trainer::fqi::{fitted_q_iteration, FittedQ, Rewards};
use lawer_trainer::history::Transition;
use lawer_trainer::lawer::sparse::SparseLawer;
use lawer_trainer::lawer::{run_fqi, Queries};
use lawer_trainer::params::{Export, Forgetting, LawerParams, TrainParams, Variant};
use lawer_trainer::policy::LawerPolicy;
use lawer_trainer::problem::Problem;
use lawer_trainer::train::train_on;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;

/// Kernel weights below this do not count as neighbours (LAWER's cut-off).
const CUTOFF: f64 = 1e-3;
/// Rollouts of the exploring policy per start.
const ROLLOUTS: usize = 400;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let world = args.first().map_or("puddle-2d", String::as_str);
    let seed: u64 = arg(&args, 1, "SEED", |&n: &u64| n > 0).unwrap_or(9);
    let cap: Option<usize> = arg(&args, 2, "CAP", |&n: &usize| n > 0);
    let dv: Option<f64> = arg(&args, 3, "DV", |&d: &f64| d.is_finite() && d > 0.0);
    match world {
        "puddle-2d" => {
            diagnose::<_, 2, 4, 2, 6>(&Puddle::<2>, &Puddle::<2>::SETTINGS, seed, cap, dv)
        }
        "puddle-3d" => {
            diagnose::<_, 3, 6, 3, 9>(&Puddle::<3>, &Puddle::<3>::SETTINGS, seed, cap, dv)
        }
        other => fail(&format!("unknown world '{other}' (puddle-2d or puddle-3d)")),
    }
}

/// The optional positional argument `i`, which must parse and pass `valid`.
fn arg<V: std::str::FromStr>(
    args: &[String],
    i: usize,
    name: &str,
    valid: impl Fn(&V) -> bool,
) -> Option<V> {
    let text = args.get(i)?;
    match text.parse::<V>() {
        Ok(v) if valid(&v) => Some(v),
        _ => fail(&format!("{name} must be a positive number, got '{text}'")),
    }
}

fn fail(message: &str) -> ! {
    eprintln!("rest_point: {message}");
    std::process::exit(2);
}

fn diagnose<T: Task<S, A>, const K: usize, const S: usize, const A: usize, const SA: usize>(
    task: &T,
    settings: &TaskSettings<S, A>,
    seed: u64,
    cap: Option<usize>,
    dv: Option<f64>,
) {
    let mut forgetting = Forgetting::with_cap(settings.max_transitions);
    if let Some(n) = cap {
        forgetting.max_total = n;
    }
    let config = TrainParams {
        seed,
        cycles: 5,
        lawer: LawerParams::default(),
        forgetting,
        iterations: Some(50),
        export: Export::Best,
        variant: Variant::Paper,
        ..TrainParams::new(seed, 5, forgetting.max_total)
    };
    let sel = select_for_task::<T, S, A, SA>(task, settings, &config.lawer, seed, &forgetting);
    let mut problem = Problem::of(task, settings);
    problem.state_bandwidth = sel.state;
    problem.action_bandwidth = sel.action;
    if let Some(d) = dv {
        problem.state_bandwidth[K..].fill(d);
    }
    let out = train_on::<T, S, A, SA>(task, settings, &problem, &config, |_| {});
    let ep = evaluation_episode(task, &out.policy);
    let Some(end) = ep.last().map(|t| t.next) else {
        return;
    };
    let rest: [f64; S] = std::array::from_fn(|k| if k < K { end[k] } else { 0.0 });
    let dist = (0..K).map(|k| (end[k] - GOAL).powi(2)).sum::<f64>().sqrt();
    println!(
        "{} seed {seed}, history cap {}: D {:.1?}, D_A {:.3?}",
        task.id().name(),
        forgetting.max_total,
        problem.state_bandwidth,
        problem.action_bandwidth
    );
    println!(
        "kept collection {} (return {:.2}); the episode ends at {:.3?}, {dist:.3} from the goal",
        out.exported_cycle, out.exported_return, end
    );
    // The axis the agent is furthest short on is the one probed below.
    let axis = (0..K)
        .max_by(|&a, &b| (GOAL - end[a]).total_cmp(&(GOAL - end[b])))
        .unwrap_or(0);

    println!(
        "\n1. policy mean force at rest along axis {axis} (the rest point's other coordinates)"
    );
    for i in 0..=8 {
        let c = end[axis] - 0.16 + 0.04 * i as f64;
        if !(0.0..=1.0).contains(&c) {
            continue;
        }
        let mut s = rest;
        s[axis] = c;
        let o = out.policy.evaluate(&s);
        println!("   at {c:.2}: force {:+.3}", o.mean[axis]);
    }

    let data: Vec<Transition<S, A>> = out.exported_data.transitions().copied().collect();
    let sk = Kernel::from_bandwidth(&problem.state_bandwidth, problem.angle_mask);
    let ak = Kernel::from_bandwidth(&problem.action_bandwidth, [false; A]);
    let (fqi, _) = run_fqi::<S, A, SA>(&config.lawer, task.gamma(), &data, (&sk, &ak), 50);
    let local_reward = {
        let (mut sw, mut sr) = (0.0, 0.0);
        for t in &data {
            let w = (-sk.distance2(&sk.scaled_difference(&t.s, &rest))).exp();
            sw += w;
            sr += w * t.r;
        }
        sr / sw
    };
    let fits = local_fits::<S, A, SA>(&data, &fqi.q, &fqi.v, &rest, &sk, &ak);
    let (dv_dp, dv_dv) = (fits.v_slopes[axis], fits.v_slopes[K + axis]);
    println!(
        "\n2. learned values at the rest point ({} transitions)",
        data.len()
    );
    println!(
        "   V_L {:.3}: dV/dp {dv_dp:+.3}, dV/dv {dv_dv:+.3} (axis {axis})",
        fits.v_intercept
    );
    println!(
        "   Q_L: dQ/df {:+.4} per N on axis {axis}; implied by V_L, gamma (dt^2 dV/dp + dt dV/dv): {:+.4}",
        fits.q_force_slopes[axis],
        task.gamma() * (DT * DT * dv_dp + DT * dv_dv)
    );
    println!(
        "   {} neighbours, {:.1}% of their kernel weight on wall hits",
        fits.neighbours,
        100.0 * fits.wall_hits
    );
    println!(
        "   advantages of the {} neighbours: sd {:.4}; force sd {:.3}, explaining sd {:.4}",
        fits.neighbours,
        fits.advantage_sd,
        fits.force_sd[axis],
        (fits.q_force_slopes[axis] * fits.force_sd[axis]).abs()
    );
    // The same at rest along the probed axis, from the rest point to the wall beyond the goal.
    println!("   at rest along axis {axis}, from the rest point past the goal:");
    let profile = |data: &[Transition<S, A>], q: &[f64], v: &[f64]| {
        for i in 0..=8 {
            let c = end[axis] + (1.0 - end[axis]) * i as f64 / 8.0;
            let mut s = rest;
            s[axis] = c;
            let f = local_fits::<S, A, SA>(data, q, v, &s, &sk, &ak);
            println!(
                "     at {c:.3}: {} neighbours ({:.1}% wall hits), V_L {:.3}, dQ/df {:+.4}, advantages sd {:.4}",
                f.neighbours,
                100.0 * f.wall_hits,
                f.v_intercept,
                f.q_force_slopes[axis],
                f.advantage_sd
            );
        }
    };
    profile(&data, &fqi.q, &fqi.v);
    // Counterfactual refits of the same data (to see what the walls and eq. 13's smoothing do
    // to the learned values; none of them is the task or LAWER).
    let without_walls = |within: f64| -> Vec<Transition<S, A>> {
        data.iter()
            .map(|t| {
                let mut t = *t;
                let off = (0..K).map(|k| (t.s[k] - rest[k]).powi(2)).sum::<f64>();
                if off < within * within && leaves_area(&t.s[..K], &t.s[K..], &t.a) {
                    t.r -= WALL_PENALTY;
                }
                t
            })
            .collect()
    };
    for (what, within) in [
        ("every wall hit's -5 taken out", f64::INFINITY),
        (
            "the -5 taken out of wall hits within 0.3 of the rest point only",
            0.3,
        ),
    ] {
        let refit = without_walls(within);
        let changed = refit.iter().zip(&data).filter(|(a, b)| a.r != b.r).count();
        let (f, _) = run_fqi::<S, A, SA>(&config.lawer, task.gamma(), &refit, (&sk, &ak), 50);
        println!("   refitted with {what} ({changed} transitions):");
        profile(&refit, &f.q, &f.v);
    }
    {
        // Q_{k+1}(i) = r_i + gamma V_k(s'_i) itself, instead of eq. 13's smoother.
        struct Targets<const S: usize>(SparseLawer<S>);
        impl<const S: usize> FittedQ for Targets<S> {
            fn queries(&self) -> usize {
                self.0.queries()
            }
            fn fit(&mut self, _iteration: usize, targets: &[f64]) {
                self.0.set_q(targets.to_vec());
            }
            fn values(&mut self, iteration: usize, v: &[f64]) -> Vec<f64> {
                self.0.values(iteration, v)
            }
        }
        let queries = Queries::of(&data);
        let mut lawer = Targets(SparseLawer::new::<A, SA>(
            config.lawer,
            task.gamma(),
            &data,
            &queries,
            &sk,
            &ak,
        ));
        let rewards = Rewards::of(&data);
        let bellman = rewards.bellman(&queries.next, task.gamma());
        fitted_q_iteration(&bellman, &mut lawer, 50, true);
        let f = lawer.0.outcome();
        println!(
            "   refitted with the Bellman targets as Q (eq. 13 not smoothing them), walls kept:"
        );
        profile(&data, &f.q, &f.v);
    }
    println!(
        "   V_L at the rest point after L iterations (the reward there is {local_reward:.4} a step):"
    );
    for l in [1, 2, 5, 10, 25, 50, 100] {
        let (f, _) = run_fqi::<S, A, SA>(&config.lawer, task.gamma(), &data, (&sk, &ak), l);
        let v = local_fits::<S, A, SA>(&data, &f.q, &f.v, &rest, &sk, &ak).v_intercept;
        let still = local_reward * (1.0 - task.gamma().powi(l as i32)) / (1.0 - task.gamma());
        println!("     L {l:3}: {v:.3} (sitting still: {still:.3})");
    }

    println!("\n3. the policy by simulation");
    let mut plus = [0.0; A];
    plus[axis] = 0.5;
    let mut minus = [0.0; A];
    minus[axis] = -0.5;
    println!(
        "   dQ^pi/df at rest: {:+.4} per N (one step of +-0.5 N, then the mean policy, 200 steps)",
        q_pi(task, &out.policy, &rest, &plus, 200) - q_pi(task, &out.policy, &rest, &minus, 200)
    );
    // V^pi (the mean policy, 50 steps) along the velocity of the probed axis, and the slope a
    // linear fit with the chosen velocity kernel's weights gives it.
    {
        let (mut sw, mut sv, mut sy, mut svv, mut svy) = (0.0, 0.0, 0.0, 0.0, 0.0);
        let mut line = String::new();
        for i in -16..=16 {
            let v = 0.05 * i as f64;
            let mut s = rest;
            s[K + axis] = v;
            let val = q_pi(task, &out.policy, &s, &out.policy.mean(&s), 50);
            if i % 4 == 0 {
                line.push_str(&format!(" {v:+.1}: {val:.2}"));
            }
            let w = (-problem.state_bandwidth[K + axis] * v * v).exp();
            sw += w;
            sv += w * v;
            sy += w * val;
            svv += w * v * v;
            svy += w * v * val;
        }
        let slope = (svy / sw - sv / sw * sy / sw) / (svv / sw - (sv / sw).powi(2));
        println!("   V^pi (mean policy, 50 steps) at the rest point by velocity:{line}");
        println!(
            "   its slope in v at 0 {:+.3}; the kernel-weighted linear fit's {slope:+.3}",
            {
                let mut a = rest;
                a[K + axis] = 0.01;
                let mut b = rest;
                b[K + axis] = -0.01;
                (q_pi(task, &out.policy, &a, &out.policy.mean(&a), 50)
                    - q_pi(task, &out.policy, &b, &out.policy.mean(&b), 50))
                    / 0.02
            }
        );
    }
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    for i in 0..=4 {
        let c = end[axis] + (GOAL + 0.04 - end[axis]) * i as f64 / 4.0;
        let mut s = rest;
        s[axis] = c;
        let mc = (0..ROLLOUTS)
            .map(|_| discounted_return(task, &s, 50, |_, x| out.policy.sample(x, &mut rng)))
            .sum::<f64>()
            / ROLLOUTS as f64;
        let learned = local_fits::<S, A, SA>(&data, &fqi.q, &fqi.v, &s, &sk, &ak).v_intercept;
        println!(
            "   at {c:.2}: exploring policy's 50-step value {mc:.3}, learned V_L {learned:.3}"
        );
    }

    let (gain, slope) = lqr_slope(task.gamma(), GOAL - end[axis]);
    println!(
        "\n4. optimal (LQR, one free axis): force {:+.3} N at rest {:.3} short, dQ*/df {:+.4} per N",
        gain * (GOAL - end[axis]),
        GOAL - end[axis],
        slope
    );
}

/// The local linear fits at one state.
struct Fits<const S: usize, const A: usize> {
    v_intercept: f64,
    v_slopes: [f64; S],
    q_force_slopes: [f64; A],
    neighbours: usize,
    wall_hits: f64,
    advantage_sd: f64,
    force_sd: [f64; A],
}

/// Local linear fits at `at` of the FQI's `V` (on the state, kernel weights) and `Q` (on state
/// and force, the eq. 13 weights around force 0), slopes in raw units; and the spread of the
/// advantages `Q - V` and of the forces among the neighbours.
fn local_fits<const S: usize, const A: usize, const SA: usize>(
    data: &[Transition<S, A>],
    q: &[f64],
    v: &[f64],
    at: &[f64; S],
    sk: &Kernel<f64, S>,
    ak: &Kernel<f64, A>,
) -> Fits<S, A> {
    let mut rv = LocalRidge::<f64, S, 1>::new();
    let mut rq = LocalRidge::<f64, SA, 1>::new();
    // Weighted first and second moments of the advantage and of each force component.
    let (mut mass, mut m_adv, mut m2_adv) = (0.0, 0.0, 0.0);
    let (mut m_f, mut m2_f) = ([0.0; A], [0.0; A]);
    let mut neighbours = 0;
    let mut hits = 0.0;
    for (i, t) in data.iter().enumerate() {
        let z = sk.scaled_difference(&t.s, at);
        let w = (-sk.distance2(&z)).exp();
        if w < CUTOFF {
            continue;
        }
        neighbours += 1;
        let za = ak.scaled_difference(&t.a, &[0.0; A]);
        let wa = (-ak.distance2(&za)).exp();
        let d: [f64; SA] = std::array::from_fn(|k| if k < S { z[k] } else { za[k - S] });
        rv.push(w, &z, &[v[i]]);
        rq.push(w * wa, &d, &[q[i]]);
        let a = q[i] - v[i];
        if leaves_area(&t.s[..S / 2], &t.s[S / 2..], &t.a) {
            hits += w;
        }
        mass += w;
        m_adv += w * a;
        m2_adv += w * a * a;
        for k in 0..A {
            m_f[k] += w * t.a[k];
            m2_f[k] += w * t.a[k] * t.a[k];
        }
    }
    let fv = rv.solve(1e-2);
    let fq = rq.solve(1e-2);
    let v_slopes =
        std::array::from_fn(|k| fv.as_ref().map_or(0.0, |f| f.slopes[(k, 0)] * sk.scale[k]));
    let q_force_slopes = std::array::from_fn(|k| {
        fq.as_ref()
            .map_or(0.0, |f| f.slopes[(S + k, 0)] * ak.scale[k])
    });
    let sd = |m: f64, m2: f64| (m2 / mass - (m / mass).powi(2)).max(0.0).sqrt();
    let advantage_sd = sd(m_adv, m2_adv);
    let force_sd = std::array::from_fn(|k| sd(m_f[k], m2_f[k]));
    Fits {
        v_intercept: fv.map_or(f64::NAN, |f| f.intercept[0]),
        v_slopes,
        q_force_slopes,
        neighbours,
        wall_hits: hits / mass,
        advantage_sd,
        force_sd,
    }
}

/// The discounted return of `steps` steps from `s`, choosing each action with
/// `act(step, state)`.
fn discounted_return<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    s: &[f64; S],
    steps: usize,
    mut act: impl FnMut(usize, &[f64; S]) -> [f64; A],
) -> f64 {
    let mut s = *s;
    let (mut ret, mut disc) = (0.0, 1.0);
    for k in 0..steps {
        let st = task.step(&s, &act(k, &s));
        ret += disc * st.reward;
        disc *= task.gamma();
        s = st.next;
    }
    ret
}

/// One step of force `a` from `s`, then the policy's mean: a sample of `Q^pi(s, a)`.
fn q_pi<T: Task<S, A>, const S: usize, const A: usize>(
    task: &T,
    policy: &LawerPolicy<S, A>,
    s: &[f64; S],
    a: &[f64; A],
    steps: usize,
) -> f64 {
    discounted_return(
        task,
        s,
        steps,
        |k, x| if k == 0 { *a } else { policy.mean(x) },
    )
}

/// The discounted LQR of one free axis: its position gain, and the optimal Q's slope in the
/// force at force 0, at rest `short` before the goal.
fn lqr_slope(gamma: f64, short: f64) -> (f64, f64) {
    let (b0, b1, r) = (DT * DT, DT, 0.01);
    let a = [[1.0, DT], [0.0, 1.0]];
    let mut p = [[0.0f64; 2]; 2];
    let mut gain = [0.0; 2];
    let mut h = r;
    for _ in 0..20_000 {
        let pb = [p[0][0] * b0 + p[0][1] * b1, p[1][0] * b0 + p[1][1] * b1];
        h = r + gamma * (b0 * pb[0] + b1 * pb[1]);
        let bpa = [
            pb[0] * a[0][0] + pb[1] * a[1][0],
            pb[0] * a[0][1] + pb[1] * a[1][1],
        ];
        gain = [gamma * bpa[0] / h, gamma * bpa[1] / h];
        let cl = [
            [a[0][0] - b0 * gain[0], a[0][1] - b0 * gain[1]],
            [a[1][0] - b1 * gain[0], a[1][1] - b1 * gain[1]],
        ];
        let mut next = [[0.0; 2]; 2];
        for i in 0..2 {
            for j in 0..2 {
                let mut acc = 0.0;
                for k in 0..2 {
                    for l in 0..2 {
                        acc += cl[k][i] * p[k][l] * cl[l][j];
                    }
                }
                let q = if i == 0 && j == 0 { 1.0 } else { 0.0 };
                next[i][j] = q + r * gain[i] * gain[j] + gamma * acc;
            }
        }
        p = next;
    }
    // f* = -K x with x = (-short, 0); dQ/df at f = 0 is 2 h f*.
    (gain[0], 2.0 * h * gain[0] * short)
}
