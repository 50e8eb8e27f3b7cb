//! Golden self-tests of a snapshot no built-in task made: a `lawer fit` 4x2 custom policy (a
//! point mass on a plane, random actions) gets 256 golden states (`lawer golden`'s code), and
//! `lawer_runtime::selftest` passes on it, f32 and fixed point, and fails when one support
//! action is moved by 1e-3 of its range.

use lawer_runtime::selftest::{check_values, selftest, SelftestError, Tolerance};
use lawer_runtime::{Policy, QuantizedPolicy};
use lawer_trainer::cli::{convert_snapshot, fit_arrays, golden_vectors, parse_fit_args};
use lawer_trainer::golden::States;
use lawer_trainer::npz::Array;
use lawer_trainer::policy::LawerPolicy;
use rand::{Rng, SeedableRng};

/// A point mass (x, y, vx, vy) pushed by two forces in [-1, 1] from random starts with random
/// actions, as arrays under the d3rlpy names.
fn point_mass(episodes: usize, steps: usize) -> Vec<Array> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(11);
    let (mut obs, mut act, mut rew, mut next) = (vec![], vec![], vec![], vec![]);
    let dt = 0.1;
    for _ in 0..episodes {
        let mut s = [
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-1.0..1.0),
            rng.gen_range(-0.5..0.5),
            rng.gen_range(-0.5..0.5),
        ];
        for _ in 0..steps {
            let f: [f64; 2] = [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)];
            let (vx, vy) = (0.98 * s[2] + dt * f[0], 0.98 * s[3] + dt * f[1]);
            let n = [s[0] + dt * vx, s[1] + dt * vy, vx, vy];
            rew.push(-(s[0] * s[0] + s[1] * s[1]) - 0.1 * (s[2] * s[2] + s[3] * s[3]));
            obs.extend(s);
            act.extend(f);
            next.extend(n);
            s = n;
        }
    }
    let n = rew.len();
    let array = |name: &str, shape: Vec<usize>, data: Vec<f64>| Array {
        name: name.into(),
        shape,
        data,
    };
    vec![
        array("observations", vec![n, 4], obs),
        array("actions", vec![n, 2], act),
        array("rewards", vec![n], rew),
        array("next_observations", vec![n, 4], next),
        array("terminals", vec![n], vec![0.0; n]),
    ]
}

/// The custom 4x2 snapshot compacted to 512 support points, and its fixed-point copy.
fn snapshots() -> (Vec<u8>, Vec<u8>) {
    let argv =
        "--data point-mass --state-dims 4 --action-bounds=-1:1,-1:1 --iterations 20 --no-estimate";
    let args = parse_fit_args(argv.split(' ').map(String::from)).unwrap();
    let fitted = fit_arrays(&args, point_mass(30, 50)).unwrap();
    let f32 = convert_snapshot(&fitted.snapshot, Some(512), false).unwrap();
    let fixed = convert_snapshot(&fitted.snapshot, Some(512), true).unwrap();
    (f32, fixed)
}

#[test]
fn a_custom_snapshot_passes_its_own_golden_self_test_f32_and_fixed_point() {
    let (f32, fixed) = snapshots();
    let set = golden_vectors(&f32, &States::Drawn { n: 256, seed: 0 }).unwrap();
    assert_eq!((set.states.len(), set.dims), (256, (4, 2)));
    let parts = set.runtime_parts::<4, 2>().unwrap();
    let golden = set.as_runtime(&parts);
    let policy = Policy::<4, 2>::load(&f32).unwrap();
    let summary = selftest(&policy, &golden).unwrap();
    println!("f32 against f64: {summary:?}");
    assert_eq!(summary.states, 256);
    within_a_fifth_of_the_tolerance(&summary);

    let set = golden_vectors(&fixed, &States::Drawn { n: 256, seed: 0 }).unwrap();
    assert!(set.fixed_point);
    let parts = set.runtime_parts::<4, 2>().unwrap();
    let q = QuantizedPolicy::<4, 2>::load(&fixed).unwrap();
    let summary = selftest(&q, &set.as_runtime(&parts)).unwrap();
    assert_eq!(summary.states, 256);
    // One golden set does not pass for another snapshot.
    let err = selftest(&policy, &set.as_runtime(&parts)).unwrap_err();
    assert!(
        matches!(err, SelftestError::OtherSnapshot { .. }),
        "{err:?}"
    );
}

/// The documented tolerance holds with a factor 5 to spare.
fn within_a_fifth_of_the_tolerance(summary: &lawer_runtime::selftest::Summary) {
    let t = Tolerance::F32;
    assert!(summary.worst_mean < t.mean / 5.0, "{summary:?}");
    assert!(summary.worst_std < t.std / 5.0, "{summary:?}");
    assert!(
        summary.worst_kernel_weight < t.kernel_weight / 5.0,
        "{summary:?}"
    );
}

#[test]
fn the_pendulum_fixture_passes_its_golden_self_test() {
    let bytes = include_bytes!("../../fixtures/pendulum.lawer");
    let set = golden_vectors(bytes, &States::Drawn { n: 256, seed: 3 }).unwrap();
    let parts = set.runtime_parts::<2, 1>().unwrap();
    let policy = Policy::<2, 1>::load(bytes).unwrap();
    let summary = selftest(&policy, &set.as_runtime(&parts)).unwrap();
    println!("pendulum fixture, f32 against f64: {summary:?}");
    within_a_fifth_of_the_tolerance(&summary);
}

#[test]
fn moving_one_support_action_by_a_thousandth_of_its_range_fails_the_self_test() {
    let (f32, _) = snapshots();
    let set = golden_vectors(&f32, &States::Drawn { n: 256, seed: 0 }).unwrap();
    let parts = set.runtime_parts::<4, 2>().unwrap();
    let golden = set.as_runtime(&parts);
    let original = LawerPolicy::<4, 2>::from_snapshot(&f32).unwrap();
    assert_eq!(
        original.to_snapshot(),
        f32,
        "the snapshot reads back to the same bytes"
    );
    let m = original.support.len();
    let (mut caught_by_values, mut tried) = (0, 0);
    for j in (0..m).step_by(7) {
        for k in 0..2 {
            let mut moved = original.clone();
            let a = &mut moved.support[j].action[k];
            // Away from the bound it would pass.
            *a += if *a > 0.0 { -2e-3 } else { 2e-3 };
            let bytes = moved.to_snapshot();
            let p = Policy::<4, 2>::load(&bytes).unwrap();
            let err = selftest(&p, &golden).unwrap_err();
            assert!(
                matches!(err, SelftestError::OtherSnapshot { .. }),
                "{err:?}"
            );
            tried += 1;
            caught_by_values += usize::from(check_values(&p, &golden).is_err());
        }
    }
    println!("the arithmetic check alone catches {caught_by_values} of {tried} moved actions");
    // The digest catches every one; the values catch those whose support point weighs at a
    // golden state (most, with 256 states near the support).
    assert!(
        2 * caught_by_values > tried,
        "{caught_by_values} of {tried}"
    );
}
