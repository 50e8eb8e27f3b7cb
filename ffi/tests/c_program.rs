//! Compiles `tests/c/fly.c` with the system C compiler against the staticlib and
//! `include/lawer.h`, runs it on the pendulum fixture and checks its actions against the Rust
//! runtime bit for bit.

use lawer_runtime::Policy;
use std::io::Write;
use std::path::PathBuf;
use std::process::{Command, Stdio};

#[test]
fn a_c_program_flies_the_fixture_like_the_rust_runtime() {
    let manifest = PathBuf::from(env!("CARGO_MANIFEST_DIR"));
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
    let out = std::env::temp_dir().join(format!("lawer-fly-{}", std::process::id()));
    let cc = std::env::var("CC").unwrap_or_else(|_| "cc".into());
    let status = Command::new(&cc)
        .args(["-std=c11", "-Wall", "-Werror", "-O2", "-I"])
        .arg(manifest.join("include"))
        .arg(manifest.join("tests/c/fly.c"))
        .arg(&lib)
        .args(["-lpthread", "-ldl", "-lm", "-o"])
        .arg(&out)
        .status()
        .expect("run the C compiler");
    assert!(status.success(), "C compile failed");

    let fixture = manifest.join("../fixtures/pendulum.lawer");
    let bytes = std::fs::read(&fixture).unwrap();
    let states: Vec<[f32; 2]> = (0..200)
        .map(|i| [-3.1 + 0.031 * i as f32, ((i * 7) % 23) as f32 * 0.5 - 5.5])
        .collect();
    let mut child = Command::new(&out)
        .arg(&fixture)
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .spawn()
        .unwrap();
    {
        let mut stdin = child.stdin.take().unwrap();
        for s in &states {
            writeln!(stdin, "{:.9e} {:.9e}", s[0], s[1]).unwrap();
        }
    }
    let output = child.wait_with_output().unwrap();
    let _ = std::fs::remove_file(&out);
    assert!(output.status.success(), "C program failed: {output:?}");
    let text = String::from_utf8(output.stdout).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), states.len());

    let rust = Policy::<2, 1>::load(&bytes).unwrap();
    for (s, line) in states.iter().zip(lines) {
        let v: Vec<f32> = line.split(' ').map(|x| x.parse().unwrap()).collect();
        let r = rust.evaluate(s).unwrap();
        assert_eq!(v[0], r.mean[0], "mean at {s:?}");
        assert_eq!(v[1], r.std[0], "std at {s:?}");
        assert_eq!(v[2], r.kernel_weight, "weight at {s:?}");
    }
}
