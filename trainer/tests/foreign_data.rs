//! `lawer fit` on logs that lawer's own code did not make (scripts/foreign/pendulum.py: its
//! own pendulum, integrator and behaviour policies, renamed and reordered columns), fitted as
//! a custom system with no task knowledge and flown on the built-in pendulum; and `lawer run`
//! from many starts, which judges them.

mod common;

use common::{fixture, lawer, tmpdir};
use serde_json::Value;
use std::path::Path;
use std::process::Command;

fn json(out: &std::process::Output) -> Value {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).expect("one JSON object")
}

/// Writes the foreign log `name` at `scale` of its episodes into `dir`.
fn foreign(dir: &Path, name: &str, scale: &str) {
    let script = format!(
        "{}/../scripts/foreign/pendulum.py",
        env!("CARGO_MANIFEST_DIR")
    );
    let out = Command::new("python3")
        .args([
            &script,
            dir.to_str().unwrap(),
            "--only",
            name,
            "--scale",
            scale,
        ])
        .output()
        .expect("python3 runs the foreign generator");
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

#[test]
fn a_foreign_log_fits_and_its_offline_estimate_is_near_the_plant() {
    let dir = tmpdir("foreign-good");
    foreign(&dir, "good", "1");
    let out = dir.join("fit");
    let p = |f: &str| dir.join(f).to_str().unwrap().to_string();
    let fit = json(&lawer(&[
        "fit",
        "--data",
        &p("good.csv"),
        "--state-dims",
        "2",
        "--angle-dims",
        "0",
        "--action-bounds=-5:5",
        "--state",
        "theta,omega",
        "--action",
        "u",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    // 100 episodes of 150 steps, recovered from the order of the rows.
    assert_eq!(fit["transitions"], 15000);
    assert_eq!(fit["episodes"], 100);
    let e = &fit["offline_estimate"];
    assert_eq!(
        (e["starts"].as_u64(), e["horizon"].as_u64()),
        (Some(100), Some(150))
    );
    let (value, lo, hi) = (
        e["value"].as_f64().unwrap(),
        e["interval"][0].as_f64().unwrap(),
        e["interval"][1].as_f64().unwrap(),
    );
    assert!(lo <= hi && lo.is_finite() && hi.is_finite(), "{e}");
    // The plant from the log's own starts: the runtime flies the written snapshot.
    let truth = json(&lawer(&[
        "run",
        out.join("policy.lawer").to_str().unwrap(),
        "--task",
        "pendulum",
        "--any-task",
        "--starts",
        &p("good.starts.csv"),
        "--json",
    ]));
    assert_eq!(truth["starts"], 100);
    let truth = truth["mean_return"].as_f64().unwrap();
    // The fitted policy swings up from random starts (the behaviour's own mean is near
    // -108; random torques return about -700), and the estimate is within 15% of it.
    assert!(truth > -200.0, "the plant returns {truth}");
    assert!(
        (value - truth).abs() < 0.15 * truth.abs(),
        "estimate {value} [{lo}, {hi}], plant {truth}"
    );
    // Without the estimate, the report says so.
    let report: Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["offline_estimate"], fit["offline_estimate"]);
}

#[test]
fn run_flies_a_snapshot_from_a_file_of_starts_or_from_random_ones() {
    let dir = tmpdir("run-starts");
    let snapshot = fixture("pendulum.lawer");
    let one = json(&lawer(&["run", &snapshot, "--task", "pendulum", "--json"]));
    // The fixed start (the bottom, theta = -pi after wrapping) and a start near upright.
    let starts = dir.join("starts.csv");
    std::fs::write(&starts, "theta,omega\n-3.141592653589793,0\n0.1,0\n").unwrap();
    let two = json(&lawer(&[
        "run",
        &snapshot,
        "--task",
        "pendulum",
        "--starts",
        starts.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(two["starts"], 2);
    assert_eq!(
        two["returns"][0], one["return"],
        "the same episode as a plain run"
    );
    let near_up = two["returns"][1].as_f64().unwrap();
    assert!(near_up > one["return"].as_f64().unwrap(), "{two}");
    let random = |seed: &str| {
        json(&lawer(&[
            "run",
            &snapshot,
            "--task",
            "pendulum",
            "--random-starts",
            "12",
            "--seed",
            seed,
            "--json",
        ]))
    };
    let (a, b, c) = (random("1"), random("1"), random("2"));
    assert_eq!(a["returns"], b["returns"], "seeded");
    assert_ne!(a["returns"], c["returns"]);
    let r: Vec<f64> = a["returns"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    let mean = r.iter().sum::<f64>() / 12.0;
    assert!((a["mean_return"].as_f64().unwrap() - mean).abs() < 1e-9);
    assert_eq!(
        a["worst_return"].as_f64().unwrap(),
        r.iter().copied().fold(f64::INFINITY, f64::min)
    );
    // A start with the wrong number of values, or a line that is not numbers, exits 2.
    for (name, text) in [
        ("three.csv", "1,2,3\n"),
        ("word.csv", "0,0\nzero,0\n"),
        ("empty.csv", "a,b\n"),
    ] {
        let f = dir.join(name);
        std::fs::write(&f, text).unwrap();
        let out = lawer(&[
            "run",
            &snapshot,
            "--task",
            "pendulum",
            "--starts",
            f.to_str().unwrap(),
        ]);
        assert_eq!(
            out.status.code(),
            Some(2),
            "{name}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
}
