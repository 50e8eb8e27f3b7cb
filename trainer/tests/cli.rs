//! The `lawer` command line: contract outputs, and exit status 2 with a one-line message on
//! bad input.

use std::path::{Path, PathBuf};
use std::process::Output;

mod common;
use common::{fixture, lawer, tmpdir};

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

/// The snapshot in `dir`, decoded, without the settings string (which names the data file):
/// what two fits of the same data in different files must agree on.
fn policy_without_identity(dir: &Path) -> String {
    let bytes = std::fs::read(dir.join("policy.lawer")).unwrap();
    let mut p = lawer_shared::snapshot::parse(&bytes).unwrap();
    p.identity.settings = "";
    format!("{p:?}")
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
    // The exported policy from the fixed start (the same episode as final_return) and from
    // the 8 other fixed starts.
    let starts = &report["returns_from_starts"];
    assert_eq!(starts["fixed"], report["final_return"]);
    let others: Vec<f64> = starts["others"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_f64().unwrap())
        .collect();
    assert_eq!(others.len(), 8);
    let worst = others
        .iter()
        .copied()
        .fold(starts["fixed"].as_f64().unwrap(), f64::min);
    assert_eq!(starts["worst"].as_f64(), Some(worst));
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
    assert_eq!(info["format_version"], 2);
    let m = info["support_points"].as_u64().unwrap();
    assert!(m > 1000);
    // The index covers every point, and an evaluation reads a fraction of them.
    let index = &info["index"];
    let occupied = index["occupied_cells"].as_u64().unwrap();
    let mean = index["points_per_occupied_cell_mean"].as_f64().unwrap();
    assert!((occupied as f64 * mean - m as f64).abs() < 0.5, "{index}");
    assert!(index["points_per_cell_max"].as_u64().unwrap() as f64 >= mean);
    assert!(index["points_read_per_evaluation_mean"].as_f64().unwrap() < m as f64 / 2.0);
    assert!(info["policy_ram_bytes"].as_u64().unwrap() < 1024);
    assert!(info["identity"]["trainer"]
        .as_str()
        .unwrap()
        .starts_with("lawer "));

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
fn train_takes_given_or_selected_kernels() {
    let dir = tmpdir("kernels");
    let base = ["train", "pendulum", "--cycles", "1", "--iterations", "5"];
    let given = dir.join("given");
    let mut args = base.to_vec();
    args.extend([
        "--bandwidth",
        "20,2,1",
        "--json",
        "--out",
        given.to_str().unwrap(),
    ]);
    let report = json(&lawer(&args));
    assert_eq!(report["bandwidth"]["source"], "given");
    assert_eq!(report["bandwidth"]["state"], serde_json::json!([20.0, 2.0]));
    assert_eq!(report["bandwidth"]["action"], serde_json::json!([1.0]));
    let snap = given.join("policy.lawer");
    // The snapshot keeps sqrt(D) in f32.
    let stored_kernel = |snap: &Path| -> Vec<f64> {
        let inspect = json(&lawer(&["inspect", snap.to_str().unwrap(), "--json"]));
        serde_json::from_value(inspect["bandwidth"].clone()).unwrap()
    };
    let close = |a: &[f64], b: &[f64]| {
        a.len() == b.len() && a.iter().zip(b).all(|(x, y)| (x - y).abs() <= 1e-6 * y)
    };
    assert!(close(&stored_kernel(&snap), &[20.0, 2.0]));

    // Chosen on 400 exploring transitions (the history cap) before training.
    let auto = dir.join("auto");
    let mut args = base.to_vec();
    args.extend(["--max-transitions", "400", "--bandwidth", "auto", "--json"]);
    args.extend(["--out", auto.to_str().unwrap()]);
    let report = json(&lawer(&args));
    let bw = &report["bandwidth"];
    assert_eq!(bw["source"], "selected");
    assert!(bw["loo_error"].as_f64().unwrap() > 0.0);
    let state: Vec<f64> = serde_json::from_value(bw["state"].clone()).unwrap();
    assert!(state.len() == 2 && state.iter().all(|d| *d > 0.0) && state != [30.0, 3.0]);
    let snap = auto.join("policy.lawer");
    assert!(close(&stored_kernel(&snap), &state), "{state:?}");

    let bad = dir.join("bad");
    for (value, needle) in [("1,2", "needs 3 values"), ("x", "not a finite number")] {
        let mut args = base.to_vec();
        args.extend(["--bandwidth", value, "--out", bad.to_str().unwrap()]);
        assert_bad_input(&lawer(&args), needle);
    }
    assert!(!bad.join("policy.lawer").exists());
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
fn compact_quantize_writes_a_fixed_point_snapshot_that_run_flies() {
    let dir = tmpdir("quantize");
    let fixture = &fixture("pendulum.lawer");
    let out = dir.join("q.lawer");
    let c = json(&lawer(&[
        "compact",
        fixture,
        "--budget",
        "512",
        "--quantize",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(c["quantized"], true);
    let (f32_ret, q_ret) = (
        c["runtime_f32_return"].as_f64().unwrap(),
        c["runtime_quantized_return"].as_f64().unwrap(),
    );
    assert!((q_ret - f32_ret).abs() <= 0.02 * f32_ret.abs(), "{c}");
    let size = std::fs::metadata(&out).unwrap().len();
    assert!(
        size < std::fs::metadata(fixture).unwrap().len() * 6 / 10,
        "{size}"
    );
    let info = json(&lawer(&["inspect", out.to_str().unwrap(), "--json"]));
    assert_eq!(info["support_points"], 512);
    assert!(info["format"].as_str().unwrap().contains("fixed-point"));
    let run = json(&lawer(&[
        "run",
        out.to_str().unwrap(),
        "--task",
        "pendulum",
        "--json",
    ]));
    assert_eq!(run["return"].as_f64().unwrap(), q_ret);
    // A fixed-point snapshot is not an f32 one: compact refuses it with exit 2.
    assert_bad_input(
        &lawer(&["compact", out.to_str().unwrap(), "--budget", "64"]),
        "fixed-point",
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
    // The same policy, value for value; only the identity (how it was made) differs.
    let (refit, trained) = (
        std::fs::read(fitted.join("policy.lawer")).unwrap(),
        std::fs::read(dir.join("policy.lawer")).unwrap(),
    );
    let (refit, mut trained) = (
        lawer_shared::snapshot::parse(&refit).unwrap(),
        lawer_shared::snapshot::parse(&trained).unwrap(),
    );
    assert!(
        refit.identity.settings.starts_with("fit data="),
        "{:?}",
        refit.identity
    );
    assert!(
        trained.identity.settings.contains("seed=3"),
        "{:?}",
        trained.identity
    );
    trained.identity = refit.identity;
    assert_eq!(
        refit, trained,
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
    let h = "s0,s1,a0,r,next_s0,next_s1,terminal\n";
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

/// A 1-D integrator `s' = s + 0.2 a`, `r = -s^2`, states and actions spread evenly.
fn integrator_csv(path: &Path) {
    integrator_rows(path, |_| false);
}

/// [`integrator_csv`], row `i` terminal where `terminal(i)`.
fn integrator_rows(path: &Path, terminal: fn(usize) -> bool) {
    let mut text = String::from("s0,a0,reward,next_s0,done\n");
    let mut x: u64 = 12345;
    for i in 0..3000 {
        let mut uniform = || {
            x = x
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (x >> 11) as f64 / (1u64 << 53) as f64
        };
        let s = -1.5 + 3.0 * uniform();
        let a = -1.0 + 2.0 * uniform();
        let done = u8::from(terminal(i));
        text.push_str(&format!(
            "{s:?} {a:?} {:?} {:?} {done}\n",
            -s * s,
            s + 0.2 * a
        ));
    }
    std::fs::write(path, text).unwrap();
}

/// The states of an integrator file's rows, in order.
fn integrator_states(path: &Path) -> Vec<f64> {
    std::fs::read_to_string(path)
        .unwrap()
        .lines()
        .skip(1)
        .map(|l| l.split_whitespace().next().unwrap().parse().unwrap())
        .collect()
}

/// `lawer fit` of an integrator file as a custom 1-D system into `out`, with `extra`
/// arguments; its JSON report.
fn fit_integrator(csv: &Path, out: &Path, extra: &[&str]) -> serde_json::Value {
    let mut args = vec![
        "fit",
        "--data",
        csv.to_str().unwrap(),
        "--state-dims",
        "1",
        "--action-bounds",
        "-1:1",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ];
    args.extend_from_slice(extra);
    json(&lawer(&args))
}

/// `--horizon` gives independent rows an estimate: rollouts of that many steps in the data's
/// model from the rows' states, checked against the integrator itself flown by the runtime
/// from the same states. Every row is kept: thinned to the default 4 per cell (80 rows) the
/// wider kernels' curvature bias on the quadratic reward makes it -3.14 against -2.12
/// (docs/batch.md, the offline estimate).
#[test]
fn a_given_horizon_estimates_independent_rows() {
    let dir = tmpdir("custom-horizon");
    let csv = dir.join("integrator.txt");
    integrator_csv(&csv);
    let out = dir.join("fit");
    let fit = fit_integrator(
        &csv,
        &out,
        &[
            "--gamma",
            "0.9",
            "--iterations",
            "30",
            "--horizon",
            "20",
            "--per-cell",
            "0",
        ],
    );
    assert!(fit["offline_estimate_withheld"].is_null());
    assert!(fit["offline_choice"]["withheld"].is_null());
    let e = &fit["offline_estimate"];
    assert_eq!(
        (e["horizon"].as_u64(), e["starts"].as_u64()),
        (Some(20), Some(100))
    );
    // The estimate's starts: 100 of the 3,000 rows (each its own episode), evenly spaced.
    let rows: Vec<f32> = integrator_states(&csv).iter().map(|&s| s as f32).collect();
    let bytes = std::fs::read(out.join("policy.lawer")).unwrap();
    let policy = lawer_runtime::Policy::<1, 1>::load(&bytes).unwrap();
    let truth = (0..100)
        .map(|k| {
            let mut s = rows[k * rows.len() / 100];
            let mut total = 0.0f64;
            for _ in 0..20 {
                total -= f64::from(s * s);
                s += 0.2 * policy.evaluate(&[s]).unwrap().mean[0];
            }
            total
        })
        .sum::<f64>()
        / 100.0;
    let value = e["value"].as_f64().unwrap();
    assert!(truth < -1.0, "the starts spread over [-1.5, 1.5]: {truth}");
    assert!(
        (value - truth).abs() < 0.1 * truth.abs(),
        "estimate {value} against the integrator's {truth}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// Rows that each end their episode (a contextual bandit, every row terminal) are one step
/// long and that step is the whole return: the estimate is given, the mean reward at the
/// rows' states.
#[test]
fn terminal_rows_are_estimated_one_step_deep() {
    let dir = tmpdir("custom-terminal");
    let csv = dir.join("integrator.txt");
    integrator_rows(&csv, |_| true);
    let out = dir.join("fit");
    let fit = fit_integrator(&csv, &out, &["--per-cell", "0"]);
    assert!(fit["offline_estimate_withheld"].is_null());
    assert!(fit["offline_choice"]["withheld"].is_null());
    let e = &fit["offline_estimate"];
    assert_eq!(e["horizon"].as_u64(), Some(1));
    let rows = integrator_states(&csv);
    let truth = (0..100)
        .map(|k| -rows[k * rows.len() / 100].powi(2))
        .sum::<f64>()
        / 100.0;
    let value = e["value"].as_f64().unwrap();
    assert!(
        (value - truth).abs() < 0.05 * truth.abs(),
        "estimate {value} against the rows' mean reward {truth}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

/// The default thinning keeps a crowded cell's terminal rows at the file's share, and at least
/// one: 20 of 3,000 rows end their episode, in a dozen of the cells, each a crowded cell of
/// about 150 rows (a share of 0.03 of its 4). Before, a seed kept 0 or 1 of the 20; now each
/// cell with one keeps one, and the kept share stays at most the floor's quarter.
#[test]
fn thinning_keeps_the_terminal_rows() {
    let dir = tmpdir("custom-ends");
    let csv = dir.join("integrator.txt");
    integrator_rows(&csv, |i| i % 150 == 0);
    for seed in ["0", "1", "2"] {
        let fit = fit_integrator(&csv, &dir.join(seed), &["--seed", seed]);
        let kept = fit["transitions_kept"].as_u64().unwrap();
        let ends = fit["terminal_rows_kept"].as_u64().unwrap();
        assert!(kept < 100, "{fit}");
        assert_eq!(fit["terminal_rows"].as_u64(), Some(20));
        assert!((10..=20).contains(&ends), "seed {seed}: {ends} of 20 kept");
        assert!(4 * ends <= kept, "seed {seed}: {ends} of {kept}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn fit_learns_a_custom_system_from_its_dims_alone() {
    let dir = tmpdir("custom");
    let csv = dir.join("integrator.txt");
    integrator_csv(&csv);
    let out = dir.join("fit");
    let fit = fit_integrator(&csv, &out, &["--gamma", "0.9", "--iterations", "30"]);
    assert_eq!(fit["task"], "custom");
    assert_eq!(fit["return"], serde_json::Value::Null, "no plant to run on");
    let bw = &fit["bandwidth"];
    assert_eq!(bw["source"], "selected");
    assert!(bw["state"][0].as_f64().unwrap() > 0.0 && bw["action"][0].as_f64().unwrap() > 0.0);
    assert!(bw["candidates"].as_array().unwrap().len() > 10);
    let report: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("report.json")).unwrap()).unwrap();
    assert_eq!(report["bandwidth"]["state"], bw["state"]);
    // Independent rows are episodes of one step: no estimate, no choice, and the report
    // says why rather than giving a one-step return.
    assert!(
        fit["offline_estimate"].is_null(),
        "{}",
        fit["offline_estimate"]
    );
    let why = fit["offline_estimate_withheld"]
        .as_str()
        .unwrap_or_default();
    assert!(why.contains("one step"), "{why}");
    assert_eq!(fit["offline_choice"]["withheld"], why);
    assert_eq!(fit["offline_choice"]["exported"], true);

    let snapshot = out.join("policy.lawer");
    let info = json(&lawer(&["inspect", snapshot.to_str().unwrap(), "--json"]));
    assert_eq!(info["task"], "custom");
    assert_eq!(
        (info["state_dim"].as_u64(), info["action_dim"].as_u64()),
        (Some(1), Some(1))
    );

    // The runtime closes the loop on the integrator: the learned policy drives it to 0.
    let bytes = std::fs::read(&snapshot).unwrap();
    let policy = lawer_runtime::Policy::<1, 1>::load(&bytes).unwrap();
    for start in [1.2f32, -1.2] {
        let mut s = start;
        for _ in 0..40 {
            let a = policy.evaluate(&[s]).unwrap().mean[0];
            assert!((-1.0..=1.0).contains(&a));
            s += 0.2 * a;
        }
        assert!(s.abs() < 0.15, "from {start} the integrator ends at {s}");
    }

    let small = json(&lawer(&[
        "compact",
        snapshot.to_str().unwrap(),
        "--budget",
        "50",
        "--json",
    ]));
    assert_eq!(small["support_points"], 50);
    assert_eq!(small["return"], serde_json::Value::Null);

    let c = csv.to_str().unwrap();
    let fit_with = |extra: &[&str]| {
        let mut args = vec!["fit", "--data", c, "--out", out.to_str().unwrap()];
        args.extend_from_slice(extra);
        lawer(&args)
    };
    for (extra, needle) in [
        (
            &["--state-dims", "7", "--action-bounds", "-1:1"][..],
            "not supported",
        ),
        (
            &["--state-dims", "1", "--action-bounds", "1:-1"],
            "LOW < HIGH",
        ),
        (&["--state-dims", "1", "--action-bounds", "-1"], "LOW:HIGH"),
        (
            &[
                "--state-dims",
                "1",
                "--action-bounds",
                "-1:1",
                "--angle-dims",
                "1",
            ],
            "--angle-dims",
        ),
        (
            &[
                "--state-dims",
                "1",
                "--action-bounds",
                "-1:1",
                "--bandwidth",
                "1,2,3",
            ],
            "needs 2 values",
        ),
        (
            &[
                "--state-dims",
                "1",
                "--action-bounds",
                "-1:1",
                "--bandwidth",
                "1,-2",
            ],
            "positive",
        ),
        (
            &[
                "--state-dims",
                "1",
                "--action-bounds",
                "-1:1",
                "--gamma",
                "1.5",
            ],
            "--gamma",
        ),
        (
            &["--state-dims", "1", "--action-bounds", "-0.5:0.5"],
            "outside the bounds",
        ),
        (
            &["--state-dims", "2", "--action-bounds", "-1:1"],
            "line 1: the header does not name the expected columns: expected s0,s1,a0",
        ),
        (&[], "give --task"),
    ] {
        assert_bad_input(&fit_with(extra), needle);
    }
    assert_eq!(
        fit_with(&["--task", "pendulum", "--state-dims", "1"])
            .status
            .code(),
        Some(2),
        "--task fixes the dims"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn sample_writes_exploring_data_that_fit_accepts() {
    let dir = tmpdir("sample");
    let csv = dir.join("x.csv");
    let c = csv.to_str().unwrap();
    let out = lawer(&[
        "sample",
        "pendulum",
        "--episodes",
        "3",
        "--seed",
        "2",
        "--out",
        c,
    ]);
    assert!(out.status.success(), "{out:?}");
    let first = std::fs::read(&csv).unwrap();
    let check = json(&lawer(&[
        "fit", "--data", c, "--task", "pendulum", "--check", "--json",
    ]));
    assert_eq!(check["transitions"], 3 * 150);
    // Deterministic for a seed; another seed gives other data.
    lawer(&[
        "sample",
        "pendulum",
        "--episodes",
        "3",
        "--seed",
        "2",
        "--out",
        c,
    ]);
    assert_eq!(std::fs::read(&csv).unwrap(), first);
    lawer(&[
        "sample",
        "pendulum",
        "--episodes",
        "3",
        "--seed",
        "3",
        "--out",
        c,
    ]);
    assert_ne!(std::fs::read(&csv).unwrap(), first);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn experiment_resumes_shards_and_reports() {
    let dir = tmpdir("experiment");
    let d = dir.to_str().unwrap();
    // `extra` may replace the algorithms or the cycles of the base run.
    let run = |extra: &[&str]| {
        let mut args = vec![
            "experiment",
            "pendulum",
            "--trials",
            "2",
            "--iterations",
            "5",
        ];
        args.extend_from_slice(&["--out", d, "--json"]);
        if !extra.contains(&"--algo") {
            args.extend_from_slice(&["--algo", "lawer,ce-lwr"]);
        }
        if !extra.contains(&"--cycles") {
            args.extend_from_slice(&["--cycles", "2"]);
        }
        args.extend_from_slice(extra);
        lawer(&args)
    };
    let a = json(&run(&["--shard", "0/2"]));
    let b = json(&run(&["--shard", "1/2"]));
    assert_eq!(
        (a["planned"].as_u64(), a["ran"].as_u64()),
        (Some(2), Some(2))
    );
    assert_eq!(
        (b["planned"].as_u64(), b["ran"].as_u64()),
        (Some(2), Some(2))
    );
    // Everything is on disk now: a rerun (after a kill, say) skips every trial.
    let all = json(&run(&[]));
    assert_eq!(
        (all["planned"].as_u64(), all["skipped"].as_u64()),
        (Some(4), Some(4))
    );
    let trial: serde_json::Value =
        serde_json::from_slice(&std::fs::read(dir.join("pendulum/ce-lwr/trial-2.json")).unwrap())
            .unwrap();
    assert_eq!(trial["curve"].as_array().unwrap().len(), 2);
    assert_eq!(
        trial["trajectory"]["actions"].as_array().unwrap().len(),
        150
    );
    assert!(trial["smoothness"].as_f64().unwrap() >= 0.0);
    // A temporary file left by a killed run is not a result.
    std::fs::write(dir.join("pendulum/lawer/.trial-9.json.1.tmp"), "{").unwrap();

    assert_bad_input(&run(&["--cycles", "3"]), "other settings");
    assert_bad_input(&run(&["--algo", "dqn"]), "unknown algorithm");
    assert_bad_input(&run(&["--shard", "2/2"]), "--shard");
    assert_bad_input(&run(&["--max-transitions", "0"]), "--max-transitions");
    // The history cap is one of the settings a result was run with.
    assert_bad_input(&run(&["--max-transitions", "200"]), "other settings");
    let capped_dir = tmpdir("experiment-capped");
    let capped = capped_dir.to_str().unwrap();
    json(&lawer(&[
        "experiment",
        "pendulum",
        "--algo",
        "lawer",
        "--trials",
        "1",
        "--cycles",
        "2",
        "--iterations",
        "5",
        "--max-transitions",
        "200",
        "--out",
        capped,
        "--json",
    ]));
    let read = |p: PathBuf| -> serde_json::Value {
        serde_json::from_slice(&std::fs::read(p).unwrap()).unwrap()
    };
    let with_cap = read(capped_dir.join("pendulum/lawer/trial-1.json"));
    let without = read(dir.join("pendulum/lawer/trial-1.json"));
    assert_eq!(with_cap["settings"]["max_transitions"], 200);
    assert!(without["settings"].get("max_transitions").is_none());
    assert_ne!(
        with_cap["curve"], without["curve"],
        "200 transitions learn differently"
    );

    let report_dir = dir.join("report");
    let rep = json(&lawer(&[
        "report",
        d,
        "--out",
        report_dir.to_str().unwrap(),
        "--json",
    ]));
    assert_eq!(rep["trials"], 4);
    let summary = std::fs::read_to_string(report_dir.join("summary.csv")).unwrap();
    assert_eq!(summary.lines().count(), 3, "{summary}");
    assert!(summary
        .lines()
        .nth(1)
        .unwrap()
        .starts_with("pendulum,ce-lwr,2,2,"));
    let svg = std::fs::read_to_string(report_dir.join("curves-pendulum.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("lawer"));
    if rep["files"]["png"] == true {
        let png = std::fs::read(report_dir.join("curves-pendulum.png")).unwrap();
        assert_eq!(&png[1..4], b"PNG");
    }
    let md = std::fs::read_to_string(report_dir.join("report.md")).unwrap();
    assert!(md.contains("| pendulum | lawer | 2 | 2 |"), "{md}");
    // LAWER trials record their kernels (the paper's here); the CE baselines have none.
    assert!(
        md.contains("| pendulum | lawer | 2 | 30.000, 3.000, 2.000 |"),
        "{md}"
    );
    assert!(!md.contains("| pendulum | ce-lwr | 2 | 30"), "{md}");
    let empty = dir.join("empty");
    std::fs::create_dir_all(&empty).unwrap();
    assert_bad_input(
        &lawer(&["report", empty.to_str().unwrap()]),
        "no trial results",
    );
    let _ = std::fs::remove_dir_all(&dir);
    let _ = std::fs::remove_dir_all(&capped_dir);
}

/// The header decides which column is which: the saved training data with its columns
/// shuffled (and renamed through --state/--action) fits the same policy; a header naming
/// other columns exits 2 with the columns expected and found.
#[test]
fn fit_reads_columns_by_name() {
    let dir = tmpdir("columns");
    let data = dir.join("data.csv");
    let out = lawer(&[
        "sample",
        "pendulum",
        "--out",
        data.to_str().unwrap(),
        "--episodes",
        "6",
        "--json",
    ]);
    assert!(out.status.success(), "{out:?}");
    let text = std::fs::read_to_string(&data).unwrap();
    let mut lines = text.lines();
    let header: Vec<&str> = lines.next().unwrap().split(',').collect();
    assert_eq!(
        header,
        ["s0", "s1", "a0", "r", "next_s0", "next_s1", "terminal"]
    );
    // omega, theta, torque, ... in another order and under other names.
    let order = [6, 4, 3, 2, 1, 5, 0];
    let names = [
        "done",
        "next_theta",
        "reward",
        "torque",
        "omega",
        "next_omega",
        "theta",
    ];
    let mut shuffled = names.join(",") + "\n";
    for line in lines {
        let v: Vec<&str> = line.split(',').collect();
        shuffled += &(order.iter().map(|&i| v[i]).collect::<Vec<_>>().join(",") + "\n");
    }
    let renamed = dir.join("renamed.csv");
    std::fs::write(&renamed, shuffled).unwrap();
    let fit = |file: &Path, extra: &[&str], out: &Path| {
        let mut args = vec![
            "fit",
            "--data",
            file.to_str().unwrap(),
            "--task",
            "pendulum",
            "--iterations",
            "10",
            "--bandwidth",
            "paper",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        lawer(&args)
    };
    let (a, b) = (dir.join("a"), dir.join("b"));
    json(&fit(&data, &[], &a));
    json(&fit(
        &renamed,
        &["--state", "theta,omega", "--action", "torque"],
        &b,
    ));
    assert_eq!(
        policy_without_identity(&a),
        policy_without_identity(&b),
        "the same policy from either column order"
    );
    // The renamed file without the names: refused, naming what was expected and found.
    assert_bad_input(
        &fit(&renamed, &[], &dir.join("c")),
        "expected s0,s1,a0,r|reward,next_s0,next_s1,terminal|done (any order), found done,next_theta",
    );
    assert_bad_input(
        &fit(&renamed, &["--state", "theta"], &dir.join("c")),
        "--state names 1 columns",
    );
}

/// An `.npz` written by numpy (`np.savez` and `np.savez_compressed`, fixtures/batch) fits the
/// same policy as the CSV it was made from; an archive without an array, with a wrong shape,
/// truncated, or given CSV column names exits 2 saying what is wrong.
#[test]
fn fit_reads_numpy_archives() {
    let dir = tmpdir("npz");
    let fixtures = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/batch");
    let fit = |file: &Path, extra: &[&str], out: &Path| {
        let mut args = vec![
            "fit",
            "--data",
            file.to_str().unwrap(),
            "--task",
            "pendulum",
            "--iterations",
            "10",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ];
        args.extend_from_slice(extra);
        lawer(&args)
    };
    let csv = json(&fit(
        &fixtures.join("pendulum-600.csv"),
        &[],
        &dir.join("csv"),
    ));
    assert_eq!(csv["transitions"], 600);
    for name in ["pendulum-600.npz", "pendulum-600-compressed.npz"] {
        let out = dir.join(name);
        let npz = json(&fit(&fixtures.join(name), &[], &out));
        assert_eq!(npz["transitions"], 600, "{name}");
        assert_eq!(npz["transitions_kept"], csv["transitions_kept"], "{name}");
        assert_eq!(npz["return"], csv["return"], "{name}");
        assert_eq!(
            policy_without_identity(&out),
            policy_without_identity(&dir.join("csv")),
            "{name}"
        );
    }
    let bad = dir.join("bad");
    assert_bad_input(
        &fit(&fixtures.join("no-terminals.npz"), &[], &bad),
        "no terminals array: expected observations,actions,rewards,next_observations,terminals",
    );
    assert_bad_input(
        &fit(&fixtures.join("bad-shape.npz"), &[], &bad),
        "actions has shape [10, 2], expected (N, 1)",
    );
    let bytes = std::fs::read(fixtures.join("pendulum-600.npz")).unwrap();
    let truncated = dir.join("truncated.npz");
    std::fs::write(&truncated, &bytes[..bytes.len() / 2]).unwrap();
    assert_bad_input(
        &fit(&truncated, &[], &bad),
        "truncated.npz: not a zip archive",
    );
    assert_bad_input(
        &fit(
            &fixtures.join("pendulum-600.npz"),
            &["--state", "theta,omega"],
            &bad,
        ),
        "--state and --action name CSV columns",
    );
}

/// Batch thinning (the local forgetting of section 4.1 applied to the file): a cap per cell
/// bounds what the fit keeps, `--per-cell 0` keeps every transition, and the report and the
/// snapshot's settings say which.
#[test]
fn fit_thins_dense_data_by_a_cap_per_cell() {
    let dir = tmpdir("thin");
    let data = Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures/batch/pendulum-600.csv");
    let fit_with = |per_cell: &str, out: &str, extra: &[&str]| {
        let out = dir.join(out);
        let mut args = vec![
            "fit",
            "--data",
            data.to_str().unwrap(),
            "--task",
            "pendulum",
        ];
        args.extend(["--iterations", "5", "--per-cell", per_cell]);
        args.extend(extra);
        args.extend(["--out", out.to_str().unwrap(), "--json"]);
        json(&lawer(&args))
    };
    let fit = |per_cell: &str, out: &str| fit_with(per_cell, out, &[]);
    let all = fit("0", "all");
    assert_eq!(
        (all["transitions"].clone(), all["transitions_kept"].clone()),
        (600.into(), 600.into())
    );
    assert!(all["thinning"].is_null());
    let one = fit("1", "one");
    let cells = one["thinning"]["cells"].as_u64().unwrap();
    assert_eq!(
        one["transitions_kept"].as_u64(),
        Some(cells),
        "one per visited cell"
    );
    assert!(cells < 600);
    let two = fit("2", "two");
    let kept = two["transitions_kept"].as_u64().unwrap();
    assert!(kept > cells && kept <= 2 * cells, "{kept} vs {cells} cells");
    assert_eq!(two["support_points"].as_u64(), Some(kept));
    let snapshot = std::fs::read(dir.join("two/policy.lawer")).unwrap();
    let settings = lawer_shared::snapshot::parse(&snapshot)
        .unwrap()
        .identity
        .settings
        .to_string();
    assert!(
        settings.contains("cell=0.5 per-cell=2 seed=0 strata=true"),
        "{settings}"
    );
    // `auto`: everything within the default budget; over a tiny one, the largest
    // power-of-two cap whose estimate fits (or one per cell when nothing fits).
    let auto = fit("auto", "auto");
    assert_eq!(auto["transitions_kept"], 600);
    assert_eq!(auto["thinning"]["rule"], "budget");
    assert!(auto["thinning"]["per_cell"].is_null());
    let need = auto["thinning"]["fqi_memory_all"].as_u64().unwrap();
    assert!(need > 0 && need <= auto["thinning"]["fqi_memory_budget"].as_u64().unwrap());
    // Kernels ten times wider than the paper's: many more neighbours per transition.
    let wide = ["--fqi-memory", "1", "--bandwidth", "0.3,0.03,0.2"];
    let tight = fit_with("auto", "tight", &wide);
    let t = &tight["thinning"];
    let wide = t["fqi_memory_all"].as_u64().unwrap();
    assert!(wide > 1 << 20, "the test needs data over 1 MiB: {wide}");
    let cap = t["per_cell"].as_u64().unwrap();
    assert!(cap.is_power_of_two(), "{t}");
    assert!(
        cap == 1 || t["fqi_memory_kept"].as_u64().unwrap() <= 1 << 20,
        "{t}"
    );
    assert!(tight["transitions_kept"].as_u64().unwrap() < 600);
}

#[test]
fn run_reports_what_each_evaluation_reads_of_the_index_along_the_episode() {
    let reads = |name: &str| {
        let run = json(&lawer(&[
            "run",
            &fixture(name),
            "--task",
            "pendulum",
            "--json",
        ]));
        let per = |key: &str| {
            run[key]
                .as_f64()
                .unwrap_or_else(|| panic!("no {key}: {run}"))
        };
        let (cells, points, within) = (
            per("cells_per_evaluation"),
            per("points_read_per_evaluation"),
            per("within_cutoff_per_evaluation"),
        );
        assert!(cells >= 1.0 && points >= within && within > 0.0, "{run}");
        assert_eq!(run["nearest_cell_evaluations"], 0, "{run}");
        points
    };
    let (small, large) = (
        reads("budgets/pendulum-m256.lawer"),
        reads("budgets/pendulum-m4096.lawer"),
    );
    // The index visits a fraction of the support, and sixteen times the points in the same
    // region put several times as many inside the cut-off.
    assert!(small < 256.0 && large < 4096.0 / 2.0, "{small} {large}");
    assert!(large > 4.0 * small, "{small} {large}");
    // Fixed-point snapshots report the same figures.
    reads("quantized/pendulum.lawer");
    let human = lawer(&["run", &fixture("pendulum.lawer"), "--task", "pendulum"]);
    assert!(human.status.success());
    assert!(String::from_utf8_lossy(&human.stdout).contains("support points read"));
}

/// A reader that is gone before the output comes (`lawer inspect F | head -c 0`): a quiet
/// exit with status 141, as a `SIGPIPE` would give, and nothing on stderr, not a panic.
#[test]
fn a_closed_standard_output_ends_the_program_quietly() {
    let fixture = fixture("pendulum.lawer");
    for args in [
        vec!["inspect", &fixture],
        vec!["inspect", &fixture, "--json"],
    ] {
        let (reader, writer) = std::io::pipe().unwrap();
        drop(reader);
        let child = std::process::Command::new(env!("CARGO_BIN_EXE_lawer"))
            .args(&args)
            .stdout(writer)
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        let out = child.wait_with_output().unwrap();
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(141), "{args:?}: {err}");
        assert!(err.is_empty(), "{args:?}: {err}");
    }
}
