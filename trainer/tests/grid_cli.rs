//! A grid run as shards on two "machines" (two folders) and merged by `lawer report`: the
//! recorded grid names the missing trial and its shard, `--complete` refuses, duplicates
//! are refused, and the merged report equals the one of the same grid run in one folder.

mod common;
use common::{lawer, tmpdir};
use std::path::Path;
use std::process::Output;

fn ok(out: Output) -> String {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    String::from_utf8(out.stdout).unwrap()
}

fn bad(out: Output) -> String {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    String::from_utf8(out.stderr).unwrap()
}

/// `lawer experiment pendulum` of 2 algorithms x 2 trials, 2 collections, into `dir`.
fn experiment(dir: &Path, extra: &[&str]) -> Output {
    let mut args = vec![
        "experiment",
        "pendulum",
        "--algo",
        "lawer,ce-lwr",
        "--trials",
        "2",
        "--cycles",
        "2",
        "--iterations",
        "5",
        "--json",
        "--out",
    ];
    args.push(dir.to_str().unwrap());
    args.extend_from_slice(extra);
    lawer(&args)
}

fn report(dirs: &[&Path], extra: &[&str]) -> Output {
    let mut args = vec!["report"];
    args.extend(dirs.iter().map(|d| d.to_str().unwrap()));
    args.extend_from_slice(extra);
    lawer(&args)
}

#[test]
fn shards_on_two_machines_merge_into_the_one_folder_report() {
    let (a, b, one) = (tmpdir("grid-a"), tmpdir("grid-b"), tmpdir("grid-one"));
    // The plan: lawer 1, lawer 2, ce-lwr 1, ce-lwr 2 -> shards 0, 1, 2, 0 of 3.
    let plan = ok(experiment(&a, &["--shard", "0/3", "--plan-only"]));
    let plan: serde_json::Value = serde_json::from_str(&plan).unwrap();
    assert_eq!(plan["trials"].as_array().unwrap().len(), 4);
    assert_eq!(plan["trials"][3]["shard"], 0);
    assert!(
        !a.join("pendulum/lawer").exists(),
        "--plan-only ran a trial"
    );
    ok(experiment(&a, &["--shard", "0/3"]));
    ok(experiment(&b, &["--shard", "1/3"]));
    // Shard 2 (ce-lwr trial 1) has not run: named with its shard, and --complete refuses.
    let partial: serde_json::Value =
        serde_json::from_str(&ok(report(&[&a, &b], &["--json"]))).unwrap();
    assert_eq!(
        (partial["trials"].as_u64(), partial["planned"].as_u64()),
        (Some(3), Some(4))
    );
    let missing = partial["missing"].as_array().unwrap();
    assert_eq!(missing.len(), 1);
    assert_eq!(
        (
            &missing[0]["algorithm"],
            &missing[0]["trial"],
            &missing[0]["shard"]
        ),
        (&"ce-lwr".into(), &1.into(), &2.into())
    );
    let md = std::fs::read_to_string(a.join("report/report.md")).unwrap();
    assert!(md.contains("- pendulum ce-lwr trial 1 (shard 2/3)"), "{md}");
    let e = bad(report(&[&a, &b], &["--complete"]));
    assert!(e.contains("pendulum ce-lwr trial 1 (shard 2/3)"), "{e}");
    assert_eq!(e.lines().count(), 1, "{e}");
    // The command the report gives runs exactly that shard.
    let command: Vec<&str> = missing[0]["command"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    let mut rerun = command.clone();
    rerun.push("--json");
    let ran: serde_json::Value = serde_json::from_str(&ok(lawer(&rerun))).unwrap();
    assert_eq!(ran["ran"], 1);
    assert!(a.join("pendulum/ce-lwr/trial-1.json").exists());
    let merged = tmpdir("grid-merged-report");
    let m = merged.to_str().unwrap();
    let done = ok(report(
        &[&a, &b],
        &["--complete", "--no-timings", "--out", m],
    ));
    assert!(done.contains("4 planned trials: nothing missing"), "{done}");

    // The same grid in one folder, one call: the same report, byte for byte.
    ok(experiment(&one, &[]));
    let single = tmpdir("grid-single-report");
    let s = single.to_str().unwrap();
    ok(report(&[&one], &["--no-timings", "--out", s]));
    for file in [
        "summary.csv",
        "curves.csv",
        "report.md",
        "curves-pendulum.svg",
    ] {
        assert_eq!(
            std::fs::read(merged.join(file)).unwrap(),
            std::fs::read(single.join(file)).unwrap(),
            "{file}"
        );
    }
    // The trial copied to the other machine's folder too: refused, naming both files.
    std::fs::create_dir_all(b.join("pendulum/ce-lwr")).unwrap();
    std::fs::copy(
        a.join("pendulum/ce-lwr/trial-1.json"),
        b.join("pendulum/ce-lwr/trial-1.json"),
    )
    .unwrap();
    let e = bad(report(&[&a, &b], &[]));
    assert!(e.contains("ce-lwr trial 1 is there twice"), "{e}");
    // A folder run with other settings cannot be merged in.
    let other = tmpdir("grid-other");
    ok(experiment(
        &other,
        &["--max-transitions", "500", "--shard", "1/3"],
    ));
    let e = bad(report(&[&a, &other], &[]));
    assert!(e.contains("mixed settings on pendulum"), "{e}");
    // A folder holds one set of settings per task: a second grid with others is refused
    // before anything runs, and so is an algorithm named twice.
    let e = bad(experiment(
        &one,
        &["--max-transitions", "500", "--plan-only"],
    ));
    assert!(e.contains("with other settings"), "{e}");
    let e = bad(lawer(&[
        "experiment",
        "pendulum",
        "--algo",
        "lawer,lawer-tau4",
        "--out",
        one.to_str().unwrap(),
    ]));
    assert!(e.contains("--algo names lawer twice"), "{e}");
    // Another algorithm's run with other settings is refused too (the folder's lawer and
    // ce-lwr trials have 2 collections), before it records or runs anything.
    let e = bad(lawer(&[
        "experiment",
        "pendulum",
        "--algo",
        "lawer-auto",
        "--trials",
        "1",
        "--cycles",
        "3",
        "--out",
        one.to_str().unwrap(),
    ]));
    assert!(e.contains("was run with other settings"), "{e}");
    assert!(!one.join("pendulum/lawer-auto").exists());
    for d in [a, b, one, merged, single, other] {
        let _ = std::fs::remove_dir_all(d);
    }
}
