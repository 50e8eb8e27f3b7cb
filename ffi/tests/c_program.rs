//! Compiles the C programs in `tests/c/` with the system C compiler against the staticlib and
//! `include/lawer.h`: `fly.c` flies the pendulum fixture (its actions are checked against the
//! Rust runtime bit for bit), `api.c` exercises every error code of the header (misuse from
//! C, and one prepared snapshot per snapshot error made here).

use lawer_runtime::{Policy, PolicyOutput, QuantizedPolicy};
use lawer_shared::quant::{self, QuantPayload};
use lawer_shared::snapshot::{self, encode, encoded_len, F32s, Payload, U32s, HEADER_LEN};
use std::collections::BTreeSet;
use std::io::Write;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};

fn manifest() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// Compiles `tests/c/NAME.c` against the staticlib built beside this test binary.
fn compile(name: &str) -> PathBuf {
    // The test binary is target/<profile>/deps/c_program-*; cargo builds the staticlib
    // (liblawer_ffi-<hash>.a) beside it. Take the newest.
    let exe = std::env::current_exe().unwrap();
    let deps = exe.parent().unwrap();
    let lib = std::fs::read_dir(deps)
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| {
            let n = e.file_name().to_string_lossy().into_owned();
            n.starts_with("liblawer_ffi") && n.ends_with(".a")
        })
        .max_by_key(|e| e.metadata().and_then(|m| m.modified()).ok())
        .map(|e| e.path())
        .expect("staticlib liblawer_ffi-*.a built beside the test");
    // One executable per call: tests compiling the same program run in parallel.
    static CALLS: std::sync::atomic::AtomicUsize = std::sync::atomic::AtomicUsize::new(0);
    let call = CALLS.fetch_add(1, std::sync::atomic::Ordering::Relaxed);
    let out = std::env::temp_dir().join(format!("lawer-{name}-{}-{call}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args(["-std=c11", "-Wall", "-Wextra", "-Werror", "-O2", "-I"])
        .arg(manifest().join("include"))
        .arg(manifest().join(format!("tests/c/{name}.c")))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&out)
        .status()
        .expect("run the C compiler");
    assert!(status.success(), "C compile of {name}.c failed");
    out
}

fn run(exe: &Path, args: &[&Path], stdin: &str) -> String {
    let mut child = Command::new(exe)
        .args(args)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .unwrap();
    child
        .stdin
        .take()
        .unwrap()
        .write_all(stdin.as_bytes())
        .unwrap();
    let output = child.wait_with_output().unwrap();
    let _ = std::fs::remove_file(exe);
    assert!(output.status.success(), "C program failed: {output:?}");
    String::from_utf8(output.stdout).unwrap()
}

/// `fly.c` on `fixture` (relative to the repository) at 200 states prints exactly what
/// `rust` (the runtime on the same bytes) computes.
fn c_flies_like_rust(fixture: &str, rust: impl Fn(&[u8], &[f32; 2]) -> PolicyOutput<f32, 1>) {
    let exe = compile("fly");
    let fixture = manifest().join("..").join(fixture);
    let bytes = std::fs::read(&fixture).unwrap();
    let states: Vec<[f32; 2]> = (0..200)
        .map(|i| [-3.1 + 0.031 * i as f32, ((i * 7) % 23) as f32 * 0.5 - 5.5])
        .collect();
    let input: String = states
        .iter()
        .map(|s| format!("{:.9e} {:.9e}\n", s[0], s[1]))
        .collect();
    let text = run(&exe, &[&fixture], &input);
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), states.len());
    for (s, line) in states.iter().zip(lines) {
        let v: Vec<f32> = line
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let r = rust(&bytes, s);
        assert_eq!(v, [r.mean[0], r.std[0], r.kernel_weight], "at {s:?}");
    }
}

#[test]
fn a_c_program_flies_the_fixture_like_the_rust_runtime() {
    c_flies_like_rust("fixtures/pendulum.lawer", |b, s| {
        Policy::<2, 1>::load(b).unwrap().evaluate(s).unwrap()
    });
}

#[test]
fn a_c_program_flies_the_fixed_point_fixture_like_the_rust_runtime() {
    c_flies_like_rust("fixtures/quantized/pendulum.lawer", |b, s| {
        QuantizedPolicy::<2, 1>::load(b)
            .unwrap()
            .evaluate(s)
            .unwrap()
    });
}

/// The codes `lawer.h` defines that the full build (every feature) can return: without
/// `E_UNSUPPORTED_KIND` and `E_NO_VERIFIER`, which only a library built without a kind or
/// the verifier returns (the C firmware's minimal build exercises both: tests/firmware-c).
fn header_codes() -> BTreeSet<i32> {
    let h = std::fs::read_to_string(manifest().join("include/lawer.h")).unwrap();
    h.lines()
        .filter_map(|l| l.strip_prefix("#define LAWER_"))
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            let name = w.next()?;
            let full_build = name == "OK"
                || (name.starts_with("E_")
                    && !matches!(name, "E_UNSUPPORTED_KIND" | "E_NO_VERIFIER"));
            let v = w.next()?;
            full_build
                .then(|| v.trim_matches(|c| c == '(' || c == ')').parse().ok())
                .flatten()
        })
        .collect()
}

fn f32s(v: &[f32]) -> Vec<u8> {
    v.iter().flat_map(|x| x.to_le_bytes()).collect()
}

fn encoded(p: &Payload<'_>) -> Vec<u8> {
    let mut out = vec![0; encoded_len(p)];
    let n = encode(p, &mut out).unwrap();
    out.truncate(n);
    out
}

/// `payload` framed with a valid header and CRC.
fn reframe(payload: &[u8], flags: u16) -> Vec<u8> {
    let mut out = vec![0; HEADER_LEN + payload.len() + snapshot::TRAILER_LEN];
    out[HEADER_LEN..HEADER_LEN + payload.len()].copy_from_slice(payload);
    let n = snapshot::seal(&mut out, payload.len(), flags).unwrap();
    out.truncate(n);
    out
}

/// One snapshot per snapshot error code (and one of a shape the C API does not cover),
/// each with the code `lawer_load` (or, "signed", `lawer_load_signed`) must give.
fn cases(fixture: &[u8]) -> Vec<(i32, Vec<u8>, &'static str)> {
    let p = snapshot::parse(fixture).unwrap();
    let body = snapshot::frame(fixture).unwrap().payload;
    let mut v: Vec<(i32, Vec<u8>, &'static str)> = Vec::new();
    let mut push = |code, bytes, mode| v.push((code, bytes, mode));
    push(0, fixture.to_vec(), "plain");
    push(-10, fixture[..20].to_vec(), "plain");
    let mut b = fixture.to_vec();
    b[0] = b'X';
    push(-11, b, "plain");
    let mut b = fixture.to_vec();
    b[4] = 1;
    push(-12, b, "plain");
    let mut b = fixture.to_vec();
    b.push(0);
    push(-13, b, "plain");
    let mut b = fixture.to_vec();
    let mid = b.len() / 2;
    b[mid] ^= 4;
    push(-14, b, "plain");
    push(-15, reframe(&body[..body.len() - 1], 0), "plain");
    macro_rules! with {
        ($q:ident => $($change:expr);+) => {{
            let mut $q = p;
            $($change;)+
            encoded(&$q)
        }};
    }
    push(-16, with!(q => q.task = 99), "plain");
    push(-17, with!(q => q.state_dim = 0), "plain");
    let short = &p.bandwidth.0[..4];
    push(-18, with!(q => q.bandwidth = F32s(short)), "plain");
    push(-19, with!(q => q.ridge = f32::NAN), "plain");
    push(-20, with!(q => q.ridge = 0.0), "plain");
    let (low, high) = (p.action_low, p.action_high);
    push(
        -21,
        with!(q => q.action_low = high; q.action_high = low),
        "plain",
    );
    push(-24, reframe(body, 8), "plain");
    push(-25, vec![0; snapshot::MAX_SNAPSHOT_LEN + 1], "plain");
    let zero = [0u8; 4];
    let mut count = p.index.count.0.to_vec();
    count[..4].copy_from_slice(&zero);
    push(-26, with!(q => q.index.count = U32s(&count)), "plain");
    let mut starts = p.index.cell_start.0.to_vec();
    let n = starts.len();
    let m = p.support_len() as u32 + 1;
    starts[n - 4..].copy_from_slice(&m.to_le_bytes());
    push(-27, with!(q => q.index.cell_start = U32s(&starts)), "plain");
    let mut starts = p.index.cell_start.0.to_vec();
    starts[4..8].copy_from_slice(&(p.support_len() as u32).to_le_bytes());
    push(-28, with!(q => q.index.cell_start = U32s(&starts)), "plain");
    let mut points = p.points.0.to_vec();
    points[4..8].copy_from_slice(&1000.0f32.to_le_bytes());
    push(-30, with!(q => q.points = F32s(&points)), "plain");
    let long = "x".repeat(2000);
    push(-31, with!(q => q.identity.settings = &long), "plain");
    let signed = manifest().join("../fixtures/signed");
    let read = |f: &str| std::fs::read(signed.join(f)).unwrap();
    push(0, read("pendulum.lawer"), "signed");
    push(-32, fixture.to_vec(), "signed");
    push(-33, read("other-key.lawer"), "signed");
    push(-34, read("tampered.lawer"), "signed");
    // A valid custom snapshot of 7 state dims: beyond the shapes the C API covers.
    let (bw, lo, hi, sg) = (f32s(&[1.0; 7]), f32s(&[-1.0]), f32s(&[1.0]), f32s(&[0.5]));
    let pts = f32s(&[0.5; 10]);
    let (origin, width) = (f32s(&[0.0; 7]), f32s(&[1.0; 7]));
    let count7: Vec<u8> = (0..7).flat_map(|_| 1u32.to_le_bytes()).collect();
    let starts7: Vec<u8> = [0u32, 1].iter().flat_map(|x| x.to_le_bytes()).collect();
    let seven = Payload {
        task: 0,
        state_dim: 7,
        action_dim: 1,
        angle_mask: 0,
        bandwidth: F32s(&bw),
        action_low: F32s(&lo),
        action_high: F32s(&hi),
        sigma_init: F32s(&sg),
        points: F32s(&pts),
        index: snapshot::Index {
            origin: F32s(&origin),
            width: F32s(&width),
            count: U32s(&count7),
            cell_start: U32s(&starts7),
        },
        ..p
    };
    let seven = encoded(&seven);
    assert!(
        snapshot::parse(&seven).is_ok(),
        "the 7-dim snapshot is valid"
    );
    push(-8, seven, "plain");
    // Fixed-point snapshots: the fixture, a bad scale, a code past the grid.
    let fixed = std::fs::read(manifest().join("../fixtures/quantized/pendulum.lawer")).unwrap();
    push(0, fixed.clone(), "plain");
    let qbody = snapshot::frame(&fixed).unwrap().payload;
    let q = quant::decode(qbody).unwrap();
    let bad = QuantPayload {
        log_weight_step: 0,
        ..q
    };
    let mut out = vec![0; quant::encoded_len(&bad)];
    let n = quant::encode(&bad, &mut out).unwrap();
    out.truncate(n);
    push(-35, out, "plain");
    let mut b = qbody.to_vec();
    let at = q.points.0.as_ptr() as usize - qbody.as_ptr() as usize;
    b[at + 2..at + 4].copy_from_slice(&65_535u16.to_le_bytes());
    push(-36, reframe(&b, snapshot::FLAG_QUANTIZED), "plain");
    v
}

#[test]
fn a_c_program_sees_every_error_code_of_the_header() {
    let exe = compile("api");
    let fixture_path = manifest().join("../fixtures/pendulum.lawer");
    let fixture = std::fs::read(&fixture_path).unwrap();
    let dir = std::env::temp_dir().join(format!("lawer-api-cases-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let mut input = String::new();
    for (k, (code, bytes, mode)) in cases(&fixture).into_iter().enumerate() {
        let path = dir.join(format!("case{k}.lawer"));
        std::fs::write(&path, bytes).unwrap();
        input += &format!("{code} {} {mode}\n", path.display());
    }
    let key = manifest().join("../fixtures/signed/test-key.pub");
    let out = run(&exe, &[&fixture_path, &key], &input);
    let _ = std::fs::remove_dir_all(&dir);
    let seen: BTreeSet<i32> = out
        .lines()
        .filter_map(|l| l.strip_prefix("ok ")?.parse().ok())
        .collect();
    let defined = header_codes();
    let missing: Vec<_> = defined.difference(&seen).collect();
    assert!(
        missing.is_empty(),
        "codes of lawer.h never exercised: {missing:?}"
    );
    assert!(
        seen.is_subset(&defined),
        "codes outside the header: {seen:?}"
    );
}
