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

/// Writes the foreign log `name` at `scale` of its episodes into `dir`; returns the
/// behaviour's mean return on the generator's own plant, as the generator reports it.
fn foreign(dir: &Path, name: &str, scale: &str) -> f64 {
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
    let said = String::from_utf8_lossy(&out.stdout);
    let tail = said
        .split("behaviour's mean return ")
        .nth(1)
        .unwrap_or_else(|| panic!("the generator names the behaviour's return: {said}"));
    tail.split_whitespace().next().unwrap().parse().unwrap()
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
    // The default export of a custom fit is chosen offline: here the confirmation rates the
    // best-scored candidate below the FQI run's policy, which is exported, and the estimate
    // is that policy's.
    let c = &fit["offline_choice"];
    assert_eq!(c["exported"], false, "{c}");
    let (before, after) = ratings(c);
    assert!(after <= before, "{c}");
    assert_eq!(value, before);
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

/// `lawer fit` of the foreign log `name` in `dir` as a custom system at thinning seed `seed`,
/// `--choose CHOOSE` (`None`: the default): the report and the built-in pendulum's mean
/// return from the log's own starts, flown by the runtime.
fn foreign_fit(dir: &Path, name: &str, choose: Option<&str>, seed: &str) -> (Value, f64) {
    let out = dir.join(format!("fit-{name}-{}-{seed}", choose.unwrap_or("default")));
    let (data, starts) = (
        dir.join(format!("{name}.csv")),
        dir.join(format!("{name}.starts.csv")),
    );
    let mut args = vec![
        "fit",
        "--data",
        data.to_str().unwrap(),
        "--state-dims",
        "2",
        "--angle-dims",
        "0",
        "--action-bounds=-5:5",
        "--state",
        "theta,omega",
        "--action",
        "u",
        "--seed",
        seed,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    if let Some(choose) = choose {
        args.extend(["--choose", choose]);
    }
    let fit = json(&lawer(&args));
    let snapshot = out.join("policy.lawer");
    let flown = json(&lawer(&[
        "run",
        snapshot.to_str().unwrap(),
        "--task",
        "pendulum",
        "--any-task",
        "--starts",
        starts.to_str().unwrap(),
        "--json",
    ]));
    (fit, flown["mean_return"].as_f64().unwrap())
}

/// `offline_choice`'s two confirming ratings.
fn ratings(c: &Value) -> (f64, f64) {
    let r = |k: usize| c["confirmation"][k].as_f64().unwrap();
    (r(0), r(1))
}

#[test]
fn choosing_the_export_offline_gains_where_the_data_answer_and_abstains_where_not() {
    let dir = tmpdir("foreign-choice");
    foreign(&dir, "mediocre", "0.5");
    let behaviour = foreign(&dir, "expert", "1");
    // Narrow noise around a mediocre controller (30 episodes): a candidate of the same fit
    // is rated better by both models, on steps the data answer, and flies better.
    let (fitted, plain) = foreign_fit(&dir, "mediocre", Some("fitted"), "0");
    assert!(
        fitted["offline_choice"].is_null(),
        "{}",
        fitted["offline_choice"]
    );
    let (chosen, offline) = foreign_fit(&dir, "mediocre", Some("offline"), "0");
    let c = &chosen["offline_choice"];
    assert_eq!(c["exported"], true, "{c}");
    assert!(
        (c["kappa"].as_f64(), c["beta"].as_f64()) != (Some(1.0), Some(1.0)),
        "{c}"
    );
    let (before, after) = ratings(c);
    assert!(
        after > before && c["unanswered"].as_f64().unwrap() <= 0.5,
        "{c}"
    );
    // The report's estimate is the exported policy's, from the same model and starts.
    assert_eq!(fitted["offline_estimate"]["value"].as_f64(), Some(before));
    assert_eq!(chosen["offline_estimate"]["value"].as_f64(), Some(after));
    assert!(
        offline > plain + 5.0,
        "plant: chosen {offline}, fitted {plain}"
    );
    // 20 expert swing-ups: the FQI run's greedy policy spins past the top; the ladder's
    // behaviour end (kappa <= 1/4) is rated better on steps the data answer and flies the
    // expert's own return. A custom fit chooses so by default.
    let (fitted, plain) = foreign_fit(&dir, "expert", Some("fitted"), "1");
    let (chosen, offline) = foreign_fit(&dir, "expert", None, "1");
    let c = &chosen["offline_choice"];
    assert_eq!(c["exported"], true, "{c}");
    assert!(c["kappa"].as_f64().unwrap() <= 0.25, "{c}");
    assert!(c["unanswered"].as_f64().unwrap() <= 0.5, "{c}");
    assert!(
        offline > plain + 100.0 && (offline - behaviour).abs() < 0.05 * behaviour.abs(),
        "plant: chosen {offline}, fitted {plain}, the expert {behaviour}"
    );
    let (before, after) = ratings(c);
    assert_eq!(fitted["offline_estimate"]["value"].as_f64(), Some(before));
    assert!(after > before, "{c}");
}
