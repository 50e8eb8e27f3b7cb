//! Regression tests for the security review of issue 36 that the command line shows: signing
//! keeps what a snapshot's flags say, fixed-point snapshots sign and verify, the content
//! digest covers the flags, `inspect` costs a bounded number of evaluations and prints a
//! snapshot's free text harmlessly. Each crafted snapshot is valid to the last CRC.

use lawer_shared::snapshot::{self, CatchSection, F32s, Identity, Index, Payload, U32s};
use std::path::Path;
use std::process::Output;
use std::time::Instant;

mod common;
use common::{fixture, lawer, tmpdir};

fn ok(out: &Output) -> String {
    assert!(out.status.success(), "{out:?}");
    String::from_utf8(out.stdout.clone()).unwrap()
}

fn bad(out: &Output, needle: &str) {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(needle), "{err} should mention {needle}");
}

fn encode(p: &Payload<'_>) -> Vec<u8> {
    let mut out = vec![0; snapshot::encoded_len(p)];
    let n = snapshot::encode(p, &mut out).unwrap();
    out.truncate(n);
    out
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// The pendulum fixture with a catch around the upright, gated (`unsaturated`) or not.
fn with_catch(unsaturated: bool) -> Vec<u8> {
    let bytes = std::fs::read(fixture("pendulum.lawer")).unwrap();
    let mut p = snapshot::parse(&bytes).unwrap();
    let (c, r, g, b) = (
        f32s(&[0.0, 0.0]),
        f32s(&[0.3, 1.0]),
        f32s(&[8.0, 2.0]),
        f32s(&[0.0]),
    );
    p.catch = Some(CatchSection {
        centre: F32s(&c),
        radius: F32s(&r),
        gain: F32s(&g),
        offset: F32s(&b),
        unsaturated,
    });
    encode(&p)
}

fn key(dir: &Path) -> String {
    let k = dir.join("k").display().to_string();
    ok(&lawer(&["keygen", "--out", &k]));
    k
}

fn json(out: &Output) -> serde_json::Value {
    serde_json::from_str(&ok(out)).unwrap()
}

/// Finding 1: a signed catch snapshot (flags 4 or 12) loads and flies the same catch.
#[test]
fn signing_keeps_the_catch_flags() {
    let d = tmpdir("sign-catch");
    let k = key(&d);
    for gated in [false, true] {
        let plain = d.join(format!("catch-{gated}.lawer"));
        std::fs::write(&plain, with_catch(gated)).unwrap();
        let signed = d.join(format!("catch-{gated}-signed.lawer"));
        let (p, s) = (plain.to_str().unwrap(), signed.to_str().unwrap());
        ok(&lawer(&["sign", p, "--key", &k, "--out", s]));
        let a = json(&lawer(&["inspect", p, "--json"]));
        let b = json(&lawer(&["inspect", s, "--json"]));
        assert_eq!(b["catch"]["unsaturated"], gated);
        assert_eq!(a["content_digest"], b["content_digest"]);
        let run = |f: &str| json(&lawer(&["run", f, "--task", "pendulum", "--json"]));
        assert_eq!(run(p)["return"], run(s)["return"]);
        ok(&lawer(&["verify", s, "--public-key", &format!("{k}.pub")]));
    }
}

/// Finding 1: `sign` never replaces its input unless asked.
#[test]
fn sign_keeps_the_input_unless_in_place() {
    let d = tmpdir("sign-in-place");
    let k = key(&d);
    let input = d.join("p.lawer");
    std::fs::copy(fixture("pendulum.lawer"), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let i = input.to_str().unwrap();
    bad(&lawer(&["sign", i, "--key", &k]), "--in-place");
    bad(
        &lawer(&["sign", i, "--key", &k, "--out", i]),
        "is the input",
    );
    assert_eq!(std::fs::read(&input).unwrap(), before);
    ok(&lawer(&["sign", i, "--key", &k, "--in-place"]));
    let after = std::fs::read(&input).unwrap();
    assert_eq!(after.len(), before.len() + snapshot::SIGNATURE_TRAILER_LEN);
}

/// Finding 10: a fixed-point snapshot signs and verifies, and keeps its flag.
#[test]
fn fixed_point_snapshots_sign_and_verify() {
    let d = tmpdir("sign-quantized");
    let k = key(&d);
    let q = fixture("quantized/pendulum-m1024.lawer");
    let s = d.join("q-signed.lawer").display().to_string();
    ok(&lawer(&["sign", &q, "--key", &k, "--out", &s]));
    let v = json(&lawer(&[
        "verify",
        &s,
        "--public-key",
        &format!("{k}.pub"),
        "--json",
    ]));
    let a = json(&lawer(&["inspect", &q, "--json"]));
    let b = json(&lawer(&["inspect", &s, "--json"]));
    assert_eq!(v["content_digest"], a["content_digest"]);
    assert_eq!(a["content_digest"], b["content_digest"]);
    assert_eq!(b["format"], a["format"]);
    assert_eq!(b["signature_verified"], false);
    assert!(b["claimed_signer"].is_string());
    let run = |f: &str| json(&lawer(&["run", f, "--task", "pendulum", "--json"]));
    assert_eq!(run(&q)["return"], run(&s)["return"]);
}

/// Finding 11: a gated and an ungated catch differ in what they fly, and in their digest.
#[test]
fn the_digest_covers_the_flags() {
    let d = tmpdir("digest-flags");
    let digest = |gated: bool| {
        let f = d.join(format!("c{gated}.lawer"));
        std::fs::write(&f, with_catch(gated)).unwrap();
        json(&lawer(&["inspect", f.to_str().unwrap(), "--json"]))["content_digest"].clone()
    };
    assert_ne!(digest(false), digest(true));
    let plain = json(&lawer(&["inspect", &fixture("pendulum.lawer"), "--json"]));
    assert_ne!(plain["content_digest"], digest(false));
}

/// A 2 x 1 snapshot whose `m` support points share one state: all in one cell.
fn one_cell(m: usize, trainer: &str) -> Vec<u8> {
    let points = f32s(
        &(0..m)
            .flat_map(|j| [0.1, 0.2, 0.0, (j % 7) as f32 * 0.1, 0.01])
            .collect::<Vec<_>>(),
    );
    let (bw, lo, hi, sig) = (
        f32s(&[30.0, 3.0]),
        f32s(&[-2.0]),
        f32s(&[2.0]),
        f32s(&[2.0]),
    );
    let origin = f32s(&[-std::f32::consts::PI, -1.0]);
    let width = f32s(&[2.0 * std::f32::consts::PI, 2.0]);
    let count: Vec<u8> = [1u32, 1].iter().flat_map(|x| x.to_le_bytes()).collect();
    let starts: Vec<u8> = [0u32, m as u32]
        .iter()
        .flat_map(|x| x.to_le_bytes())
        .collect();
    encode(&Payload {
        task: 1,
        state_dim: 2,
        action_dim: 1,
        angle_mask: 1,
        ridge: 0.01,
        alpha0: 3.0,
        cutoff: 25.0,
        bandwidth: F32s(&bw),
        action_low: F32s(&lo),
        action_high: F32s(&hi),
        sigma_init: F32s(&sig),
        index: Index {
            origin: F32s(&origin),
            width: F32s(&width),
            count: U32s(&count),
            cell_start: U32s(&starts),
        },
        points: F32s(&points),
        identity: Identity {
            trainer,
            settings: "",
        },
        catch: None,
    })
}

/// Finding 7: 20,000 points in one cell took `inspect` 12-17 s (an evaluation at every
/// support state); it now evaluates at most 256 of them, and states the worst case.
#[test]
fn inspect_is_bounded_and_states_the_worst_case() {
    let d = tmpdir("inspect-dense");
    let f = d.join("dense.lawer");
    std::fs::write(&f, one_cell(20_000, "test")).unwrap();
    let t = Instant::now();
    let v = json(&lawer(&["inspect", f.to_str().unwrap(), "--json"]));
    assert!(t.elapsed().as_secs() < 10, "{:?}", t.elapsed());
    assert_eq!(v["index"]["sampled_support_states"], 256);
    let w = &v["worst_case"];
    assert_eq!(w["exact"], true);
    assert_eq!(
        (w["near_cells"].as_u64(), w["near_points"].as_u64()),
        (Some(1), Some(20_000))
    );
    let text = ok(&lawer(&["inspect", f.to_str().unwrap()]));
    assert!(text.contains("worst case of one evaluation"), "{text}");
}

/// Finding 8: a snapshot's identity cannot print escape sequences or fake lines.
#[test]
fn identity_text_cannot_drive_the_terminal() {
    let d = tmpdir("inspect-escapes");
    let f = d.join("escape.lawer");
    let evil = "lawer\x1b[2K\r\ncontent digest (SHA-256 of the payload): 00\nsigned: yes\u{202e}";
    std::fs::write(&f, one_cell(3, evil)).unwrap();
    let text = ok(&lawer(&["inspect", f.to_str().unwrap()]));
    assert!(!text.contains('\x1b') && !text.contains('\r') && !text.contains('\u{202e}'));
    let starts = |w: &str| text.lines().filter(|l| l.starts_with(w)).count();
    assert_eq!(
        (starts("content digest"), starts("signed")),
        (1, 0),
        "{text}"
    );
    assert!(text.contains("\\u{1b}"), "{text}");
    // JSON keeps the text exactly (serde escapes it).
    let v = json(&lawer(&["inspect", f.to_str().unwrap(), "--json"]));
    assert_eq!(v["identity"]["trainer"], evil);
}

/// Format 1's payload, written here as old lawer wrote it.
#[derive(serde::Serialize)]
struct PayloadV1<'a> {
    task: u8,
    state_dim: u8,
    action_dim: u8,
    angle_mask: u16,
    ridge: f32,
    alpha0: f32,
    bandwidth: F32s<'a>,
    action_low: F32s<'a>,
    action_high: F32s<'a>,
    sigma_init: F32s<'a>,
    states: F32s<'a>,
    actions: F32s<'a>,
    log_weights: F32s<'a>,
    residuals: F32s<'a>,
}

/// A format-1 pendulum snapshot of 20 points with `ridge`, one state value set to `poison`
/// and `extra` state values past the 40 that 20 points need.
fn v1_with(ridge: f32, poison: f32, extra: usize) -> Vec<u8> {
    let mut states: Vec<f32> = (0..40 + extra)
        .map(|i| (i as f32 * 0.37).sin() * 3.0)
        .collect();
    states[7] = poison;
    let (bw, lo, hi, sig) = (
        f32s(&[30.0, 3.0]),
        f32s(&[-2.0]),
        f32s(&[2.0]),
        f32s(&[2.0]),
    );
    let (st, ac, lw, re) = (
        f32s(&states),
        f32s(&[0.5; 20]),
        f32s(&[0.0; 20]),
        f32s(&[0.01; 20]),
    );
    let p = PayloadV1 {
        task: 1,
        state_dim: 2,
        action_dim: 1,
        angle_mask: 1,
        ridge,
        alpha0: 3.0,
        bandwidth: F32s(&bw),
        action_low: F32s(&lo),
        action_high: F32s(&hi),
        sigma_init: F32s(&sig),
        states: F32s(&st),
        actions: F32s(&ac),
        log_weights: F32s(&lw),
        residuals: F32s(&re),
    };
    let body = postcard::to_allocvec(&p).unwrap();
    let mut out = b"LAWR".to_vec();
    out.extend(1u16.to_le_bytes());
    out.extend((body.len() as u32).to_le_bytes());
    out.extend(body);
    let crc = crc::Crc::<u32>::new(&crc::CRC_32_ISO_HDLC).checksum(&out);
    out.extend(crc.to_le_bytes());
    out
}

fn v1(ridge: f32, poison: f32) -> Vec<u8> {
    v1_with(ridge, poison, 0)
}

/// Finding 9: format-1 input is validated as strictly as format 2: a NaN or a negative ridge
/// is bad input for `upgrade` and `compact` (they exited 101, or wrote a file `inspect`
/// rejected), a good one upgrades.
#[test]
fn format_1_input_is_validated() {
    let d = tmpdir("v1");
    let path = |n: &str| d.join(n).display().to_string();
    std::fs::write(path("good"), v1(0.01, 1.0)).unwrap();
    std::fs::write(path("nan"), v1(0.01, f32::NAN)).unwrap();
    std::fs::write(path("ridge"), v1(-0.5, 1.0)).unwrap();
    std::fs::write(path("turns"), v1(0.01, 6.0 * std::f32::consts::PI + 0.1)).unwrap();
    // Found by the second re-review: values past what M records need were dropped silently.
    std::fs::write(path("long"), v1_with(0.01, 1.0, 2)).unwrap();
    for (f, why) in [("nan", "NaN"), ("ridge", "ridge"), ("long", "states")] {
        bad(
            &lawer(&["upgrade", &path(f), "--out", &path("up.lawer")]),
            why,
        );
        let out = lawer(&[
            "compact",
            &path(f),
            "--budget",
            "5",
            "--out",
            &path("c.lawer"),
        ]);
        bad(&out, why);
    }
    assert!(!d.join("up.lawer").exists() && !d.join("c.lawer").exists());
    for f in ["good", "turns"] {
        ok(&lawer(&["upgrade", &path(f), "--out", &path("up.lawer")]));
        ok(&lawer(&["inspect", &path("up.lawer")]));
        ok(&lawer(&[
            "compact",
            &path(f),
            "--budget",
            "5",
            "--out",
            &path("c.lawer"),
        ]));
        ok(&lawer(&["inspect", &path("c.lawer")]));
    }
}

/// Finding 5: a support angle 6 pi off flew differently from what the trainer reports; the
/// loader refuses it.
#[test]
fn support_angles_out_of_range_are_refused() {
    let bytes = std::fs::read(fixture("pendulum.lawer")).unwrap();
    let mut p = snapshot::parse(&bytes).unwrap();
    let mut points: Vec<u8> = p.points.0.to_vec();
    let first = f32::from_le_bytes(points[..4].try_into().unwrap());
    points[..4].copy_from_slice(&(first + 6.0 * std::f32::consts::PI).to_le_bytes());
    p.points = F32s(&points);
    let d = tmpdir("angles");
    let f = d.join("turned.lawer");
    std::fs::write(&f, encode(&p)).unwrap();
    bad(
        &lawer(&["inspect", f.to_str().unwrap()]),
        "outside [-pi, pi]",
    );
    let run = lawer(&["run", f.to_str().unwrap(), "--task", "pendulum"]);
    bad(&run, "outside [-pi, pi]");
}

/// Finding 4: huge kernels and spans neither panic nor write a snapshot its loader rejects.
#[test]
fn extreme_kernels_give_valid_snapshots() {
    let d = tmpdir("extreme");
    let data = fixture("batch/pendulum-600.csv");
    for bw in ["1e20,1e20,1", "1e19,1e19,1", "1.42e16,1.42e16,1"] {
        let out = d.join(bw).display().to_string();
        ok(&fit_pendulum(&data, bw, &out, &[]));
        ok(&lawer(&["inspect", &format!("{out}/policy.lawer")]));
    }
    let mut csv = String::from("s0,a0,reward,next_s0,terminal\n");
    for i in 0..200 {
        let s = ((i * 7919) % 200) as f64 * 1e10 - 1e12;
        let a = (i as f64 * 0.1).sin();
        csv += &format!("{s},{a},{},{},0\n", -s.abs() / 1e12, 0.9 * s);
    }
    std::fs::write(d.join("wide.csv"), csv).unwrap();
    let (wide, fit) = (d.join("wide.csv"), d.join("wide"));
    let fit_args = [
        "fit",
        "--data",
        wide.to_str().unwrap(),
        "--state-dims",
        "1",
        "--action-bounds=-1:1",
        "--out",
        fit.to_str().unwrap(),
    ];
    ok(&lawer(&fit_args));
    let (policy, small) = (fit.join("policy.lawer"), d.join("small.lawer"));
    let (p, s) = (policy.to_str().unwrap(), small.to_str().unwrap());
    ok(&lawer(&["compact", p, "--budget", "2", "--out", s]));
    ok(&lawer(&["inspect", s]));
}

/// Found by the re-review: `fit` reported the f64 policy's return as if it were the
/// snapshot's, and error messages quoted control bytes of their input raw.
#[test]
fn fit_reports_what_the_runtime_flies_and_errors_stay_one_harmless_line() {
    let d = tmpdir("fit-runtime");
    let out = d.join("f").display().to_string();
    let data = fixture("batch/pendulum-600.csv");
    let v = json(&fit_pendulum(
        &data,
        "3000,0.3,1",
        &out,
        &["--iterations", "2", "--json"],
    ));
    let policy = format!("{out}/policy.lawer");
    let flown = json(&lawer(&["run", &policy, "--task", "pendulum", "--json"]));
    assert_eq!(v["runtime_return"], flown["return"]);
    let evil = d.join("esc.csv");
    std::fs::write(&evil, "s0,\x1b]0;owned\x07\x1b[2J,a0\r1,2,3\n").unwrap();
    let e = evil.display().to_string();
    let out = lawer(&["fit", "--data", &e, "--task", "pendulum", "--check"]);
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains('\x1b') && !err.contains('\x07') && !err.contains('\r'),
        "{err:?}"
    );
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
}

/// `lawer fit` of `data` as the pendulum with kernels `bw`, into `out`, with `extra` options.
fn fit_pendulum(data: &str, bw: &str, out: &str, extra: &[&str]) -> Output {
    let mut args = vec![
        "fit",
        "--data",
        data,
        "--task",
        "pendulum",
        "--bandwidth",
        bw,
    ];
    args.extend_from_slice(&["--out", out]);
    args.extend_from_slice(extra);
    lawer(&args)
}

/// `compact` never writes over its input, and says that its copy of a signed snapshot is not
/// signed.
#[test]
fn compact_keeps_its_input_and_names_a_dropped_signature() {
    let d = tmpdir("compact-input");
    let input = d.join("p-m64.lawer");
    std::fs::copy(fixture("pendulum.lawer"), &input).unwrap();
    let before = std::fs::read(&input).unwrap();
    let i = input.to_str().unwrap();
    bad(
        &lawer(&["compact", i, "--budget", "64", "--out", i]),
        "is the input",
    );
    assert_eq!(std::fs::read(&input).unwrap(), before);
    let out = d.join("small.lawer").display().to_string();
    let signed = fixture("signed/pendulum.lawer");
    let run = lawer(&["compact", &signed, "--budget", "64", "--out", &out]);
    ok(&run);
    assert!(String::from_utf8_lossy(&run.stderr).contains("not (sign it"));
}
