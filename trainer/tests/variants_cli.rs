//! `lawer train --algo`: the variants beyond the paper, on the command line.

mod common;
use common::{lawer, tmpdir};
use std::path::Path;

/// `lawer train pendulum` with 20 FQI iterations and `extra`, into `dir`: the JSON report.
fn train(dir: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec!["train", "pendulum", "--iterations", "20", "--json", "--out"];
    args.push(dir.to_str().unwrap());
    args.extend_from_slice(extra);
    let out = lawer(&args);
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    serde_json::from_slice(&out.stdout).unwrap()
}

#[test]
fn the_guard_holds_a_policy_whose_return_never_falls() {
    let dir = tmpdir("guard");
    let report = train(
        &dir,
        &["--algo", "lawer-guard", "--seed", "3", "--cycles", "4"],
    );
    assert_eq!(report["algorithm"], "lawer-guard");
    assert_eq!(
        report["export"], "last",
        "the guard exports the policy it holds"
    );
    let cycles = report["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 4);
    assert_eq!(
        cycles[0]["accepted"], true,
        "the first policy is always taken"
    );
    let returns: Vec<f64> = cycles
        .iter()
        .map(|c| c["return"].as_f64().unwrap())
        .collect();
    for (i, w) in returns.windows(2).enumerate() {
        assert!(w[1] >= w[0], "collection {} fell: {returns:?}", i + 2);
        let accepted = cycles[i + 1]["accepted"].as_bool().unwrap();
        assert!(
            accepted || w[1] == w[0],
            "a rejected policy changed the return"
        );
        assert!(cycles[i + 1]["mean_from_starts"].as_f64().is_some());
    }
    // The export is the held policy, judged from every start.
    let last = *returns.last().unwrap();
    let fixed = report["returns_from_starts"]["fixed"].as_f64().unwrap();
    assert!((fixed - last).abs() <= 1e-9 * last.abs(), "{fixed} {last}");
    assert_eq!(
        report["returns_from_starts"]["others"]
            .as_array()
            .unwrap()
            .len(),
        8
    );
    // The snapshot's identity names the variant.
    let inspect = lawer(&["inspect", dir.join("policy.lawer").to_str().unwrap()]);
    assert!(String::from_utf8_lossy(&inspect.stdout).contains("algo=lawer-guard"));
}

#[test]
fn an_unknown_algorithm_exits_2_naming_the_known_ones() {
    let out = lawer(&["train", "pendulum", "--algo", "dqn"]);
    assert_eq!(out.status.code(), Some(2));
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        err.contains("unknown algorithm") && err.contains("lawer-guard"),
        "{err}"
    );
}

#[test]
fn a_robust_export_keeps_the_collection_best_over_every_start() {
    let dir = tmpdir("robust");
    let report = train(
        &dir,
        &["--export", "robust", "--seed", "2", "--cycles", "3"],
    );
    assert_eq!(report["algorithm"], "lawer");
    assert_eq!(report["export"], "robust");
    let cycles = report["cycles"].as_array().unwrap();
    let means: Vec<f64> = cycles
        .iter()
        .map(|c| c["mean_from_starts"].as_f64().unwrap())
        .collect();
    let best = means.iter().copied().fold(f64::NEG_INFINITY, f64::max);
    let exported = report["exported_cycle"].as_u64().unwrap() as usize;
    assert_eq!(means[exported - 1], best, "{means:?}, exported {exported}");
    let mean = report["returns_from_starts"]["mean"].as_f64().unwrap();
    assert!((mean - best).abs() <= 1e-9 * best.abs(), "{mean} {best}");
    // The paper's LAWER has no acceptance test to report.
    assert!(cycles.iter().all(|c| c.get("accepted").is_none()));
}

#[test]
fn the_local_lqr_variant_reports_its_relabelling_and_names_itself() {
    let dir = tmpdir("guard-lq");
    let report = train(
        &dir,
        &["--algo", "lawer-guard-lq", "--seed", "10", "--cycles", "3"],
    );
    assert_eq!(report["algorithm"], "lawer-guard-lq");
    assert_eq!(report["export"], "last");
    let cycles = report["cycles"].as_array().unwrap();
    let relabelled: Vec<u64> = cycles
        .iter()
        .map(|c| c["relabelled"].as_u64().expect("every collection counts"))
        .collect();
    // Near the upright the pendulum is locally linear: some support points get a local action.
    assert!(relabelled.iter().any(|&n| n > 0), "{relabelled:?}");
    assert!(cycles.iter().all(|c| c["local"].is_boolean()));
    let returns: Vec<f64> = cycles
        .iter()
        .map(|c| c["return"].as_f64().unwrap())
        .collect();
    assert!(returns.windows(2).all(|w| w[1] >= w[0]), "{returns:?}");
    let inspect = lawer(&["inspect", dir.join("policy.lawer").to_str().unwrap()]);
    let text = String::from_utf8_lossy(&inspect.stdout);
    assert!(
        text.contains("algo=lawer-guard-lq") && text.contains("local="),
        "{text}"
    );
    // Without --json the learning curve says how many actions were relabelled.
    let out = lawer(&[
        "train",
        "pendulum",
        "--iterations",
        "20",
        "--algo",
        "lawer-guard-lq",
        "--seed",
        "10",
        "--cycles",
        "1",
        "--out",
        dir.join("text").to_str().unwrap(),
    ]);
    assert!(out.status.success());
    assert!(String::from_utf8_lossy(&out.stdout).contains("local LQR actions"));
}

#[test]
fn the_catch_variant_exports_a_snapshot_whose_catch_the_runtime_reads() {
    let dir = tmpdir("guard-catch");
    let report = train(
        &dir,
        &[
            "--algo",
            "lawer-guard-catch",
            "--seed",
            "3",
            "--cycles",
            "3",
        ],
    );
    assert_eq!(report["algorithm"], "lawer-guard-catch");
    let cycles = report["cycles"].as_array().unwrap();
    assert!(
        cycles.iter().all(|c| c["caught"].is_boolean()),
        "{cycles:?}"
    );
    let returns: Vec<f64> = cycles
        .iter()
        .map(|c| c["return"].as_f64().unwrap())
        .collect();
    assert!(returns.windows(2).all(|w| w[1] >= w[0]), "{returns:?}");
    let held = cycles.last().unwrap()["caught"].as_bool().unwrap();
    let policy = dir.join("policy.lawer");
    let inspect = lawer(&["inspect", "--json", policy.to_str().unwrap()]);
    assert!(inspect.status.success());
    let summary: serde_json::Value = serde_json::from_slice(&inspect.stdout).unwrap();
    // The snapshot has a catch exactly when the held policy does, with a radius per dim.
    assert_eq!(!summary["catch"].is_null(), held, "{summary}");
    if held {
        assert_eq!(summary["catch"]["radius"].as_array().unwrap().len(), 2);
    }
    // The runtime's f32 closed loop on the exported bytes returns what the trainer's f64
    // evaluation reported.
    let run = lawer(&[
        "run",
        "--task",
        "pendulum",
        "--json",
        policy.to_str().unwrap(),
    ]);
    assert!(
        run.status.success(),
        "{}",
        String::from_utf8_lossy(&run.stderr)
    );
    let run: serde_json::Value = serde_json::from_slice(&run.stdout).unwrap();
    let (got, want) = (run["return"].as_f64().unwrap(), *returns.last().unwrap());
    assert!((got - want).abs() <= 0.01 * want.abs(), "{got} {want}");
}
