//! The `lawer` command line: contract outputs, and exit status 2 with a one-line message on
//! bad input.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn lawer(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lawer"))
        .args(args)
        .output()
        .expect("run lawer")
}

fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lawer-cli-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn assert_bad_input(out: &Output, needle: &str) {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "one line: {err}");
    assert!(err.contains(needle), "{err} should mention {needle}");
    assert!(!err.contains("panicked"));
}

fn json(out: &Output) -> serde_json::Value {
    assert!(out.status.success(), "{out:?}");
    let text = String::from_utf8(out.stdout.clone()).unwrap();
    assert_eq!(
        text.trim_end().lines().count(),
        1,
        "exactly one JSON object: {text}"
    );
    serde_json::from_str(&text).unwrap()
}

fn train_small(dir: &Path) -> serde_json::Value {
    let d = dir.to_str().unwrap();
    json(&lawer(&[
        "train",
        "pendulum",
        "--seed",
        "3",
        "--cycles",
        "2",
        "--iterations",
        "20",
        "--out",
        d,
        "--json",
    ]))
}

#[test]
fn train_inspect_run_follow_the_contract() {
    let dir = tmpdir("contract");
    let report = train_small(&dir);
    for key in [
        "task",
        "algorithm",
        "seed",
        "cycles",
        "final_return",
        "train_seconds",
        "snapshot_bytes",
    ] {
        assert!(report.get(key).is_some(), "report lacks {key}: {report}");
    }
    assert_eq!(report["task"], "pendulum");
    let cycles = report["cycles"].as_array().unwrap();
    assert_eq!(cycles.len(), 2);
    for key in ["cycle", "transitions", "return", "seconds"] {
        assert!(cycles[1].get(key).is_some(), "cycle lacks {key}");
    }
    let on_disk: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("report.json")).unwrap()).unwrap();
    assert_eq!(on_disk["final_return"], report["final_return"]);
    let snap = dir.join("policy.lawer");
    let bytes = std::fs::read(&snap).unwrap();
    assert_eq!(
        bytes.len() as u64,
        report["snapshot_bytes"].as_u64().unwrap()
    );

    let s = snap.to_str().unwrap();
    let info = json(&lawer(&["inspect", s, "--json"]));
    assert_eq!(info["task"], "pendulum");
    assert_eq!(info["state_dim"], 2);
    assert_eq!(info["action_dim"], 1);
    assert_eq!(info["bytes"].as_u64().unwrap(), bytes.len() as u64);
    assert_eq!(info["format_version"], 1);
    assert!(info["support_points"].as_u64().unwrap() > 1000);

    let run = json(&lawer(&["run", s, "--task", "pendulum", "--json"]));
    for key in [
        "task",
        "steps",
        "return",
        "low_support_steps",
        "final_state",
    ] {
        assert!(run.get(key).is_some(), "run lacks {key}: {run}");
    }
    assert_eq!(run["steps"], 150);
    let (a, b) = (
        run["return"].as_f64().unwrap(),
        report["final_return"].as_f64().unwrap(),
    );
    assert!(
        (a - b).abs() <= 0.01 * b.abs(),
        "runtime {a} vs trainer {b}"
    );
    let short = json(&lawer(&[
        "run", s, "--task", "pendulum", "--steps", "10", "--json",
    ]));
    assert_eq!(short["steps"], 10);
    // Human output too.
    let human = lawer(&["inspect", s]);
    assert!(human.status.success());
    assert!(String::from_utf8_lossy(&human.stdout).contains("support points"));

    // Bad snapshots: truncated, bit-flipped, random, empty.
    let cases: Vec<(&str, Vec<u8>, &str)> = vec![
        ("trunc", bytes[..100].to_vec(), "truncated"),
        (
            "flip",
            {
                let mut b = bytes.clone();
                b[bytes.len() / 3] ^= 0x04;
                b
            },
            "checksum",
        ),
        (
            "random",
            (0..500u32)
                .map(|i| (i.wrapping_mul(2654435761) >> 13) as u8)
                .collect(),
            "magic",
        ),
        ("empty", Vec::new(), "truncated"),
    ];
    for (name, b, needle) in cases {
        let p = dir.join(format!("{name}.lawer"));
        std::fs::write(&p, b).unwrap();
        let p = p.to_str().unwrap();
        assert_bad_input(&lawer(&["inspect", p]), needle);
        assert_bad_input(&lawer(&["run", p, "--task", "pendulum"]), needle);
    }
    // A pendulum snapshot cannot fly the acrobot.
    assert_bad_input(&lawer(&["run", s, "--task", "acrobot"]), "dims");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_arguments_exit_2() {
    assert_bad_input(&lawer(&["train", "cartpole"]), "unknown task");
    assert_bad_input(
        &lawer(&["run", "x.lawer", "--task", "nope"]),
        "unknown task",
    );
    assert_bad_input(
        &lawer(&["inspect", "/nonexistent/policy.lawer"]),
        "cannot read",
    );
    assert_bad_input(&lawer(&["train", "pendulum", "--tau=-1"]), "tau");
    assert_eq!(
        lawer(&["train"]).status.code(),
        Some(2),
        "clap usage errors exit 2"
    );
}

#[test]
fn a_failed_train_leaves_existing_files_alone() {
    let dir = tmpdir("keep");
    std::fs::write(dir.join("report.json"), b"{\"old\": true}").unwrap();
    let d = dir.to_str().unwrap();
    let out = lawer(&["train", "pendulum", "--cycles", "0", "--out", d]);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(
        std::fs::read(dir.join("report.json")).unwrap(),
        b"{\"old\": true}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bench_checks_agreement_and_reports_the_ratio() {
    let b = json(&lawer(&[
        "bench",
        "--transitions",
        "600",
        "--iterations",
        "2",
        "--json",
    ]));
    assert_eq!(b["agree"], true, "{b}");
    assert!(b["speed_ratio"].as_f64().unwrap() > 0.0);
    assert_eq!(b["transitions"], 600);
}

#[test]
fn compact_shrinks_a_snapshot_within_its_budget() {
    let dir = tmpdir("compact");
    train_small(&dir);
    let snap = dir.join("policy.lawer");
    let out = dir.join("small.lawer");
    let c = json(&lawer(&[
        "compact",
        snap.to_str().unwrap(),
        "--budget",
        "64",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(c["support_points"], 64);
    let info = json(&lawer(&["inspect", out.to_str().unwrap(), "--json"]));
    assert_eq!(info["support_points"], 64);
    assert_eq!(
        info["bytes"].as_u64().unwrap(),
        std::fs::metadata(&out).unwrap().len()
    );
    assert_bad_input(
        &lawer(&["compact", snap.to_str().unwrap(), "--budget", "0"]),
        "budget",
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fit_refits_saved_training_data_and_reports_bad_files_by_line_and_column() {
    let dir = tmpdir("fit");
    let d = dir.to_str().unwrap();
    let csv = dir.join("data.csv");
    let report = json(&lawer(&[
        "train",
        "pendulum",
        "--seed",
        "3",
        "--cycles",
        "3",
        "--iterations",
        "40",
        "--out",
        d,
        "--save-data",
        csv.to_str().unwrap(),
        "--json",
    ]));
    let fitted = dir.join("fit");
    let fit = json(&lawer(&[
        "fit",
        "--data",
        csv.to_str().unwrap(),
        "--task",
        "pendulum",
        "--iterations",
        "40",
        "--out",
        fitted.to_str().unwrap(),
        "--json",
    ]));
    let (a, b) = (
        fit["return"].as_f64().unwrap(),
        report["final_return"].as_f64().unwrap(),
    );
    assert!((a - b).abs() <= 0.02 * b.abs(), "refit {a} vs trained {b}");
    assert_eq!(
        std::fs::read(fitted.join("policy.lawer")).unwrap(),
        std::fs::read(dir.join("policy.lawer")).unwrap(),
        "refitting the exported policy's data reproduces its snapshot"
    );

    let check = json(&lawer(&[
        "fit",
        "--data",
        csv.to_str().unwrap(),
        "--task",
        "pendulum",
        "--check",
        "--json",
    ]));
    assert_eq!(check["valid"], true);
    assert!(check["transitions"].as_u64().unwrap() > 1000);

    let bad = dir.join("bad.csv");
    let h = "s0,s1,a0,r,n0,n1,terminal\n";
    for (text, needle) in [
        (format!("{h}1,2,3\n"), "line 2: 3 columns"),
        (format!("{h}1,2,x,4,5,6,0\n"), "line 2, column 3"),
        (format!("{h}1,2,inf,4,5,6,0\n"), "not finite"),
        (format!("{h}1,2,9,4,5,6,0\n"), "outside the bounds"),
        (String::new(), "no transitions"),
    ] {
        std::fs::write(&bad, text).unwrap();
        assert_bad_input(
            &lawer(&[
                "fit",
                "--data",
                bad.to_str().unwrap(),
                "--task",
                "pendulum",
                "--out",
                d,
            ]),
            needle,
        );
    }
    assert_bad_input(
        &lawer(&["fit", "--data", "/nonexistent.csv", "--task", "pendulum"]),
        "cannot read",
    );
    let _ = std::fs::remove_dir_all(&dir);
}
