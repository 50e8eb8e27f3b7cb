//! The checked-in fixtures (`lawer fixtures` regenerates them): the runtime's f32 evaluation
//! against the trainer's f64 golden vectors, and loop-in-simulation from many starts.

use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::Policy;
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;

const PENDULUM: &[u8] = include_bytes!("../../fixtures/pendulum.lawer");
const GOLDEN: &str = include_str!("../../fixtures/pendulum.golden.json");

/// Tolerance of the f32 runtime against the f64 trainer: `1e-4` of the action range for the
/// mean, `1e-4` relative (plus `1e-2` absolute) for the std and the kernel weight, at every
/// golden state with a support point within the kernel cut-off (`sum_j w_j >= e^-cutoff`;
/// beyond it the runtime answers from the nearest cells by design, and its kernel weight
/// must say so).
const TOL: f64 = 1e-4;

fn policy() -> Policy<'static, 2, 1> {
    Policy::load(PENDULUM).expect("fixture loads")
}

#[test]
fn runtime_matches_the_golden_vectors() {
    let g: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let p = policy();
    let states = g["states"].as_array().unwrap();
    assert!(states.len() >= 50);
    let range = 10.0;
    let (mut worst_mean, mut worst_std, mut worst_w) = (0.0f64, 0.0f64, 0.0f64);
    let far = (-f64::from(p.cutoff())).exp();
    let mut checked = 0;
    for (i, s) in states.iter().enumerate() {
        let s = [s[0].as_f64().unwrap(), s[1].as_f64().unwrap()];
        let out = p.evaluate(&[s[0] as f32, s[1] as f32]).unwrap();
        let mean = g["mean"][i].as_f64().unwrap();
        let std = g["std"][i].as_f64().unwrap();
        let w = g["kernel_weight"][i].as_f64().unwrap();
        if w < far {
            assert!(f64::from(out.kernel_weight) < far, "{s:?}: {out:?}");
            continue;
        }
        checked += 1;
        worst_mean = worst_mean.max((out.mean[0] as f64 - mean).abs() / range);
        worst_std = worst_std.max((out.std[0] as f64 - std).abs() / (std.abs() + 1e-2));
        worst_w = worst_w.max((out.kernel_weight as f64 - w).abs() / (w.abs() + 1e-2));
    }
    assert!(
        checked >= 90,
        "only {checked} golden states within the cut-off"
    );
    assert!(
        worst_mean < TOL,
        "mean differs by {worst_mean} of the range"
    );
    assert!(worst_std < TOL, "std differs by {worst_std} relative");
    assert!(worst_w < TOL, "kernel weight differs by {worst_w} relative");
}

#[test]
fn runtime_reproduces_the_recorded_return() {
    let g: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let task = Pendulum::STANDARD;
    let ep = run_episode(
        &policy(),
        &task,
        task.fixed_start(),
        150,
        DEFAULT_SUPPORT_THRESHOLD,
    )
    .unwrap();
    let recorded = g["runtime_return"].as_f64().unwrap();
    assert!(
        (ep.total_return - recorded).abs() < 1e-6 * recorded.abs(),
        "{} vs {recorded}",
        ep.total_return
    );
    let full = g["full_return"].as_f64().unwrap();
    assert!(
        (ep.total_return - full).abs() <= 0.02 * full.abs(),
        "compact {} vs full {full}",
        ep.total_return
    );
}

/// The same trained policy compacted to each budget (`fixtures/budgets/`, `lawer fixtures`)
/// flies within 4% of the uncompacted policy's return: compaction may coarsen the policy, not
/// break it, at any M, up to nearly the whole support (4096 of 6,181 points).
#[test]
fn every_budget_flies_near_the_full_policy() {
    let g: serde_json::Value = serde_json::from_str(GOLDEN).unwrap();
    let full = g["full_return"].as_f64().unwrap();
    let task = Pendulum::STANDARD;
    let budgets: [(usize, &[u8]); 3] = [
        (
            256,
            include_bytes!("../../fixtures/budgets/pendulum-m256.lawer"),
        ),
        (
            1024,
            include_bytes!("../../fixtures/budgets/pendulum-m1024.lawer"),
        ),
        (
            4096,
            include_bytes!("../../fixtures/budgets/pendulum-m4096.lawer"),
        ),
    ];
    for (m, bytes) in budgets {
        let p = Policy::<2, 1>::load(bytes).expect("budget fixture loads");
        assert_eq!(p.support_len(), m);
        let ep = run_episode(
            &p,
            &task,
            task.fixed_start(),
            150,
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .unwrap();
        eprintln!("M = {m}: return {} (full {full})", ep.total_return);
        assert!(
            (ep.total_return - full).abs() <= 0.04 * full.abs(),
            "M = {m}: compact {} vs full {full}",
            ep.total_return
        );
    }
}

#[test]
fn the_fixture_swings_up_from_twenty_starts_around_the_circle() {
    let task = Pendulum::STANDARD;
    let p = policy();
    let mut upright = 0;
    let mut failures = Vec::new();
    for k in 0..20 {
        let theta = -std::f64::consts::PI + 2.0 * std::f64::consts::PI * k as f64 / 20.0;
        let ep = run_episode(&p, &task, [theta, 0.0], 150, DEFAULT_SUPPORT_THRESHOLD).unwrap();
        // Upright over the last 25 steps: |theta| < 0.1 at each of them.
        if ep.steps_at_goal_at_end >= 25 {
            upright += 1;
        } else {
            failures.push((theta, ep.final_state));
        }
    }
    eprintln!("{upright}/20 starts end upright");
    assert!(
        upright >= 18,
        "only {upright}/20 upright; failed: {failures:?}"
    );
}

/// The indexed evaluation agrees with the exhaustive one (every support point, libm `exp`)
/// wherever a support point is within the cut-off, and far from the data it still gives an
/// action within the bounds, with a kernel weight below `e^-cutoff`.
#[test]
fn indexed_evaluation_matches_the_exhaustive_one() {
    let p = policy();
    let far = (-p.cutoff()).exp();
    let (mut worst, mut near, mut off) = (0.0f32, 0, 0);
    for i in 0..80 {
        for j in 0..60 {
            let s = [-3.3 + i as f32 * 0.083, -15.0 + j as f32 * 0.5];
            let (a, trace) = p.evaluate_traced(&s).unwrap();
            let b = p.evaluate_exhaustive(&s).unwrap();
            assert!(a.mean[0] >= -5.0 && a.mean[0] <= 5.0 && a.std[0].is_finite());
            if trace.nearest {
                assert!(a.kernel_weight < far, "{s:?}: {a:?}");
                off += 1;
            } else if b.kernel_weight > 0.5 {
                worst = worst.max((a.mean[0] - b.mean[0]).abs() / 10.0);
                near += 1;
            }
        }
    }
    eprintln!("{near} states in the data, {off} beyond the cut-off; worst mean difference {worst:e} of the range");
    assert!(near > 500 && off > 0);
    assert!(
        worst < 1e-4,
        "indexed and exhaustive means differ by {worst} of the range"
    );
}
