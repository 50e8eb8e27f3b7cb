//! `lawer-guard-lq` in the loop: on puddle-2d the guard alone rests short of the goal, and the
//! local LQR candidates ([`lawer_trainer::lq`]) bring the agent to it; the runtime flies the
//! exported snapshot to the same place.

use lawer_runtime::controller::{run_episode, DEFAULT_SUPPORT_THRESHOLD};
use lawer_shared::puddle::Puddle;
use lawer_shared::Task;
use lawer_trainer::bandwidth::select_for_task;
use lawer_trainer::collect::evaluation_episode;
use lawer_trainer::experiment::succeeded;
use lawer_trainer::flight::load_runtime;
use lawer_trainer::params::{TrainParams, Variant};
use lawer_trainer::problem::Problem;
use lawer_trainer::train::{train_on, TrainOutcome};

/// The protocol of docs/stable.md's puddle-2d rows (kernels chosen from exploring data,
/// 5 collections, L = 50) for one seed.
fn puddle_2d(seed: u64, variant: Variant) -> TrainOutcome<4, 2> {
    let (task, settings) = (Puddle::<2>, Puddle::<2>::SETTINGS);
    let mut params = TrainParams::new(seed, 5, settings.max_transitions);
    params.variant = variant;
    params.export = variant.default_export();
    params.iterations = Some(50);
    let mut problem = Problem::of(&task, &settings);
    let sel =
        select_for_task::<_, 4, 2, 6>(&task, &settings, &params.lawer, seed, &params.forgetting);
    problem.state_bandwidth = sel.state;
    problem.action_bandwidth = sel.action;
    train_on::<_, 4, 2, 6>(&task, &settings, &problem, &params, |_| {})
}

fn distance_to_goal(s: &[f64; 4]) -> f64 {
    let g = lawer_shared::puddle::GOAL;
    ((s[0] - g).powi(2) + (s[1] - g).powi(2)).sqrt()
}

#[test]
fn local_controllers_bring_the_puddle_agent_to_the_goal_the_guard_misses() {
    let task = Puddle::<2>;
    let seed = 6;
    // The two trainings are independent: run them side by side (each is deterministic
    // whatever the thread count), which keeps the test's wall time near one training's.
    let (guard, lq) = std::thread::scope(|scope| {
        let guard = scope.spawn(|| puddle_2d(seed, Variant::Guard));
        let lq = puddle_2d(seed, Variant::GuardLq);
        (guard.join().unwrap(), lq)
    });
    let end = |out: &TrainOutcome<4, 2>| -> Vec<[f64; 4]> {
        evaluation_episode(&task, &out.policy)
            .iter()
            .map(|t| t.next)
            .collect()
    };
    let (miss, hit) = (end(&guard), end(&lq));
    let (d_miss, d_hit) = (
        distance_to_goal(miss.last().unwrap()),
        distance_to_goal(hit.last().unwrap()),
    );
    assert!(
        !succeeded(&task, &miss),
        "the guard alone ends {d_miss:.3} away"
    );
    assert!(
        succeeded(&task, &hit),
        "lawer-guard-lq ends {d_hit:.3} away"
    );
    assert!(d_hit < 0.5 * d_miss, "{d_hit} against {d_miss}");
    // The held policy is a local one, and the guard's promise still holds: the return
    // never falls from one collection to the next.
    let last = lq.cycles.last().unwrap();
    assert_eq!(last.local, Some(true));
    assert!(last.relabelled.is_some_and(|n| n > 0));
    for w in lq.cycles.windows(2) {
        assert!(w[1].return_ >= w[0].return_, "{:?}", lq.cycles);
    }
    assert!(guard.cycles.iter().all(|c| c.local.is_none()));

    // The runtime flies the exported snapshot to the goal too.
    let bytes = lq.policy.to_snapshot();
    let rt = load_runtime::<4, 2>(&bytes).unwrap();
    let ep = run_episode(
        &rt,
        &task,
        task.fixed_start(),
        task.episode_steps(),
        DEFAULT_SUPPORT_THRESHOLD,
    )
    .unwrap();
    let d_rt = distance_to_goal(&ep.final_state);
    assert!(d_rt < 0.1, "the runtime ends {d_rt:.3} away");
    assert!(ep.steps_at_goal_at_end >= 5, "{ep:?}");
}
