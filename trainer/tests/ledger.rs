//! The interaction ledger (issue 37): every plant step a learner takes is counted by use,
//! the paper's LAWER touches the plant only in its collections and its one evaluation
//! episode per collection, reporting never changes learning, `lawer-safe` costs the paper's
//! steps, and the simulator-only variants' resets are counted.

use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use lawer_trainer::params::{TrainParams, Variant};
use lawer_trainer::plant::{PlantNoise, PlantSteps};
use lawer_trainer::train::{train, TrainOutcome};

fn run(variant: Variant, cycles: usize, tweak: impl Fn(&mut TrainParams)) -> TrainOutcome<2, 1> {
    let (task, settings) = (Pendulum::STANDARD, Pendulum::SETTINGS);
    let mut params = TrainParams::new(3, cycles, settings.max_transitions);
    params.variant = variant;
    params.export = variant.default_export();
    params.iterations = Some(5);
    tweak(&mut params);
    train::<_, 2, 1, 3>(&task, &settings, &params, |_| {})
}

/// The steps of one collection of the paper's LAWER on the pendulum: its episodes, then one
/// exploration-free episode.
fn paper_collection() -> PlantSteps {
    let (task, settings) = (Pendulum::STANDARD, Pendulum::SETTINGS);
    let (fixed, random) = settings.episodes_per_cycle;
    let steps = task.episode_steps() as u64;
    PlantSteps {
        data: (fixed + random) as u64 * steps,
        evaluation: steps,
        ..PlantSteps::default()
    }
}

#[test]
fn the_paper_s_lawer_touches_the_plant_only_in_its_collections_and_one_evaluation() {
    let out = run(Variant::Paper, 3, |_| {});
    for c in &out.cycles {
        assert_eq!(c.plant, paper_collection(), "collection {}", c.cycle);
    }
    let total = out
        .cycles
        .iter()
        .fold(PlantSteps::default(), |a, c| a.plus(&c.plant));
    assert_eq!(out.plant, total);
    assert_eq!(out.plant.resets, 0);
}

#[test]
fn held_out_reporting_is_counted_apart_and_never_changes_learning() {
    let plain = run(Variant::Paper, 2, |_| {});
    let reported = run(Variant::Paper, 2, |p| p.held_out = 4);
    let steps = Pendulum::STANDARD.episode_steps() as u64;
    for (a, b) in plain.cycles.iter().zip(&reported.cycles) {
        assert_eq!(a.return_.to_bits(), b.return_.to_bits());
        assert_eq!(b.plant.report, 4 * steps);
        assert_eq!(b.plant.learning(), a.plant.learning());
        assert!(b.held_out.is_some_and(f64::is_finite) && a.held_out.is_none());
    }
    assert_eq!(plain.policy.support, reported.policy.support);
}

#[test]
fn lawer_safe_costs_the_paper_s_plant_steps_and_no_reset() {
    for variant in [Variant::SafeCatch, Variant::SafeLq, Variant::Safe] {
        let out = run(variant, 2, |_| {});
        for c in &out.cycles {
            assert_eq!(c.plant, paper_collection(), "{variant:?} {}", c.cycle);
            let choice = c.offline.as_ref().expect("the offline scores are reported");
            assert_eq!(choice.scores.len(), choice.candidates.len());
            assert_eq!(choice.local.len(), choice.candidates.len());
            // The local models are fitted to the history: no plant step, but reported.
            assert_eq!(c.relabelled.is_some(), variant != Variant::Safe);
            // The catch is fitted to the history near the upright: no probe, no reset.
            assert_eq!(choice.catch.len(), choice.candidates.len());
            assert_eq!(c.caught.is_some(), variant == Variant::SafeCatch);
        }
        assert_eq!(
            out.cycles[0].accepted,
            Some(true),
            "the first offer is taken"
        );
    }
    let out = run(Variant::Safe, 2, |_| {});
    // Diagnosis runs the candidates on the plant, as reporting only.
    let diagnosed = run(Variant::Safe, 2, |p| p.diagnose = true);
    let steps = Pendulum::STANDARD.episode_steps() as u64;
    for (a, b) in out.cycles.iter().zip(&diagnosed.cycles) {
        let n = b.offline.as_ref().unwrap().candidates.len() as u64;
        assert_eq!(b.plant.report, n * steps);
        assert_eq!(a.return_.to_bits(), b.return_.to_bits());
        assert!(b.diagnosis.as_ref().unwrap().regret >= 0.0);
    }
}

#[test]
fn the_catch_s_probes_and_restarts_are_counted_as_resets() {
    let out = run(Variant::GuardCatch, 1, |_| {});
    let c = &out.cycles[0];
    assert_eq!(c.plant.probes, lawer_trainer::catch::PROBES as u64);
    assert!(c.plant.resets >= c.plant.probes, "{:?}", c.plant);
    assert!(c.plant.evaluation > paper_collection().evaluation);
}

#[test]
fn a_noisy_plant_is_deterministic_per_seed_and_differs_from_the_noise_free_one() {
    let noise = |p: &mut TrainParams| {
        p.noise = Some(PlantNoise {
            torque: 0.02,
            start_jitter: 0.05,
            seed: 11,
        })
    };
    let (a, b) = (run(Variant::Paper, 2, noise), run(Variant::Paper, 2, noise));
    let clean = run(Variant::Paper, 2, |_| {});
    let curve = |o: &TrainOutcome<2, 1>| -> Vec<u64> {
        o.cycles.iter().map(|c| c.return_.to_bits()).collect()
    };
    assert_eq!(curve(&a), curve(&b));
    assert_ne!(curve(&a), curve(&clean));
    assert_eq!(a.plant, clean.plant, "noise changes no count");
}
