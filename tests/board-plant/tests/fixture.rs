//! The plant and its report on the host: the pendulum fixture flown through the runtime, as
//! the board integrations fly it, gives the host's return and passes; a policy that does not
//! swing up fails.

use lawer_board_plant::SimulatedPendulum;
use lawer_runtime::{Policy, QuantizedPolicy};

fn fixture(path: &str) -> Vec<u8> {
    std::fs::read(format!("{}/../../{path}", env!("CARGO_MANIFEST_DIR"))).expect("fixture")
}

fn return_file(path: &str) -> String {
    String::from_utf8(fixture(path)).expect("utf-8")
}

/// One episode with `act` as the controller.
fn fly(mut act: impl FnMut(&[f32; 2]) -> f32) -> SimulatedPendulum {
    let mut plant = SimulatedPendulum::new();
    while !plant.finished() {
        let a = act(&plant.sensor());
        plant.actuate(a);
    }
    plant
}

#[test]
fn the_f32_fixture_flies_to_the_host_return() {
    let bytes = fixture("fixtures/pendulum.lawer");
    let policy = Policy::<2, 1>::load(&bytes).unwrap();
    let plant = fly(|s| policy.evaluate(s).unwrap().mean[0]);
    let r = plant.report(&return_file("fixtures/pendulum.return.txt"));
    assert_eq!(r.steps, 150);
    assert!(r.relative <= 1e-6, "{r:?}");
    assert!(r.pass, "{r:?}");
}

#[test]
fn the_fixed_point_fixture_flies_to_its_host_return() {
    let bytes = fixture("fixtures/quantized/pendulum.lawer");
    let policy = QuantizedPolicy::<2, 1>::load(&bytes).unwrap();
    let plant = fly(|s| policy.evaluate(s).unwrap().mean[0]);
    let r = plant.report(&return_file("fixtures/quantized/pendulum.return.txt"));
    assert!(r.pass, "{r:?}");
}

#[test]
fn a_policy_that_does_not_swing_up_fails() {
    let plant = fly(|_| 0.0);
    let r = plant.report(&return_file("fixtures/pendulum.return.txt"));
    assert!(!r.pass && r.upright == 0, "{r:?}");
    // and the right return against an unreadable host figure fails too
    let bytes = fixture("fixtures/pendulum.lawer");
    let policy = Policy::<2, 1>::load(&bytes).unwrap();
    let plant = fly(|s| policy.evaluate(s).unwrap().mean[0]);
    assert!(!plant.report("not a number").pass);
}

#[test]
fn timing_books_the_slowest_evaluation() {
    let mut plant = SimulatedPendulum::new();
    for c in [5, 90, 12] {
        plant.timed(c);
    }
    assert_eq!(plant.report("-1").worst_cycles, 90);
    assert_eq!(SimulatedPendulum::period_ms(), 50);
}
