//! Train -> export -> runtime, on the host: the f32 runtime flies what the f64 trainer learned.

use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::settings::{TaskSettings, DEFAULT_MAX_TRANSITIONS};
use lawer_shared::{Task, TaskId};
use lawer_trainer::flight::load_runtime;
use lawer_trainer::params::{Export, TrainParams, Variant};
use lawer_trainer::tasks::{dispatch, TaskJob};
use lawer_trainer::train::{evaluate, train};
use rand::{Rng, SeedableRng};

fn config(seed: u64, cycles: usize, iterations: Option<usize>) -> TrainParams {
    let mut p = TrainParams::new(seed, cycles, DEFAULT_MAX_TRANSITIONS);
    p.iterations = iterations;
    p.export = Export::Last;
    p
}

const SETTINGS: TaskSettings<2, 1> = Pendulum::SETTINGS;

#[test]
fn lawer_learns_the_pendulum_and_the_runtime_flies_it() {
    let task = Pendulum::STANDARD;
    let out = train::<_, 2, 1, 3>(&task, &SETTINGS, &config(1, 6, None), |_| {});
    let first = out.cycles[0].return_;
    let last = out.cycles.last().unwrap().return_;
    // Random torques from the bottom score about -370; a swing-up that holds scores > -250.
    assert!(
        last > -250.0,
        "no swing-up after 6 collections: {:?}",
        out.cycles
    );
    assert!(last > first + 50.0, "no improvement: {first} -> {last}");
    assert!((evaluate(&task, &out.policy) - last).abs() < 1e-9);

    let bytes = out.policy.to_snapshot();
    let rt = load_runtime::<2, 1>(&bytes).unwrap();
    assert_eq!(rt.support_len(), out.policy.support.len());
    let ep = run_episode(
        &rt,
        &task,
        task.fixed_start(),
        150,
        DEFAULT_SUPPORT_THRESHOLD,
    )
    .unwrap();
    assert!(
        (ep.total_return - last).abs() <= 0.01 * last.abs(),
        "runtime {} vs trainer {last}",
        ep.total_return
    );
    assert!(task.at_goal(&ep.final_state), "{:?}", ep.final_state);
    assert_eq!(ep.low_support_steps, 0, "the swing-up stays in the data");

    // f32 runtime against the f64 trainer on states along and around the data.
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
    let mut worst = 0.0f64;
    for _ in 0..300 {
        let p = &out.policy.support[rng.gen_range(0..out.policy.support.len())];
        let s = [
            p.state[0] + rng.gen_range(-0.05..0.05),
            p.state[1] + rng.gen_range(-0.3..0.3),
        ];
        let a = out.policy.evaluate(&s);
        let b = rt.evaluate(&s.map(|x| x as f32)).unwrap();
        worst = worst.max((a.mean[0] - b.mean[0] as f64).abs());
        assert!((a.std[0] - b.std[0] as f64).abs() < 1e-2 * (1.0 + a.std[0]));
        assert!((a.kernel_weight - b.kernel_weight as f64).abs() < 1e-3 * (1.0 + a.kernel_weight));
    }
    assert!(worst < 1e-2, "f32 and f64 means differ by {worst}");
}

#[test]
fn the_same_seed_gives_the_same_snapshot_whatever_the_thread_count() {
    let task = Pendulum::STANDARD;
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| train::<_, 2, 1, 3>(&task, &SETTINGS, &config(7, 3, Some(30)), |_| {}))
            .policy
            .to_snapshot()
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
    let other_seed = train::<_, 2, 1, 3>(&task, &SETTINGS, &config(8, 3, Some(30)), |_| {});
    assert_ne!(one, other_seed.policy.to_snapshot());
}

#[test]
fn the_guard_is_deterministic_whatever_the_thread_count() {
    let task = Pendulum::STANDARD;
    let mut guarded = config(7, 3, Some(30));
    guarded.variant = Variant::Guard;
    let run = |threads: usize| {
        let out = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| train::<_, 2, 1, 3>(&task, &SETTINGS, &guarded, |_| {}));
        let kappas: Vec<_> = out.cycles.iter().map(|c| c.kappa).collect();
        (out.policy.to_snapshot(), kappas)
    };
    let one = run(1);
    assert_eq!(one, run(2));
    assert_eq!(one, run(3));
}

struct SmokeJob;

impl TaskJob for SmokeJob {
    type Output = (usize, f64, f64);
    // Returns (support points, runtime return, largest f32-vs-f64 mean difference relative to
    // the action range over the support states).
    fn run<T: Task<S, A>, const S: usize, const A: usize, const SA: usize>(
        self,
        task: &T,
        settings: &TaskSettings<S, A>,
    ) -> Self::Output {
        let out = train::<T, S, A, SA>(task, settings, &config(1, 1, Some(5)), |_| {});
        let bytes = out.policy.to_snapshot();
        let rt = load_runtime::<S, A>(&bytes).unwrap();
        assert_eq!(rt.task(), task.id());
        let ep = run_episode(
            &rt,
            task,
            task.fixed_start(),
            task.episode_steps(),
            DEFAULT_SUPPORT_THRESHOLD,
        )
        .unwrap();
        let mut worst = 0.0f64;
        for p in out.policy.support.iter().step_by(97) {
            let a = out.policy.evaluate(&p.state);
            let b = rt.evaluate(&p.state.map(|x| x as f32)).unwrap();
            for k in 0..A {
                let range = task.action_high()[k] - task.action_low()[k];
                worst = worst.max((a.mean[k] - b.mean[k] as f64).abs() / range);
            }
        }
        (rt.support_len(), ep.total_return, worst)
    }
}

#[test]
fn every_task_trains_exports_and_runs() {
    for id in TaskId::ALL {
        let (support, runtime_return, worst) =
            dispatch(id, SmokeJob).ok().expect("a built-in task");
        assert!(support > 0, "{id:?}");
        assert!(runtime_return.is_finite() && runtime_return < 0.0, "{id:?}");
        // Returns of an untrained policy on a chaotic plant (acrobot) amplify rounding, so
        // parity is checked on the actions themselves.
        assert!(
            worst < 1e-3,
            "{id:?}: f32 vs f64 mean differ by {worst} of the range"
        );
    }
}
