//! Puts the target's memory map (memory-mps2.x, memory-microbit.x) on the linker search path as memory.x and copies the snapshot the firmware flies into
//! OUT_DIR: `fixtures/$LAWER_FIXTURE.lawer` and its `.return.txt` (default `pendulum`), and
//! with feature `quantized` the fixed-point copy `fixtures/quantized/NAME.lawer` and its return.
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    // The Cortex-M0 runs on QEMU's micro:bit (nRF51: 256 KiB flash, 16 KiB RAM); the others
    // on the MPS2 boards. Copied as OUT_DIR/memory.x, which cortex-m-rt's link.x includes
    // (no memory.x in the crate root: the linker would find that one first).
    let target = std::env::var("TARGET").unwrap_or_default();
    let memory = if target.starts_with("thumbv6m") {
        "memory-microbit.x"
    } else {
        "memory-mps2.x"
    };
    std::fs::copy(memory, out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory-mps2.x");
    println!("cargo:rerun-if-changed=memory-microbit.x");
    println!("cargo:rerun-if-env-changed=LAWER_FIXTURE");
    let name = std::env::var("LAWER_FIXTURE").unwrap_or_else(|_| "pendulum".into());
    for (from, to) in [
        (".lawer", "policy.lawer"),
        (".return.txt", "policy.return.txt"),
    ] {
        let src = format!("../../fixtures/{name}{from}");
        std::fs::copy(&src, out.join(to)).unwrap_or_else(|e| panic!("{src}: {e}"));
        println!("cargo:rerun-if-changed={src}");
    }
    // The fixed-point fixture of the same policy (feature `quantized`).
    let base = name.rsplit('/').next().unwrap_or(&name);
    for (from, to) in [
        (".lawer", "policy-q.lawer"),
        (".return.txt", "policy-q.return.txt"),
    ] {
        let src = format!("../../fixtures/quantized/{base}{from}");
        if std::env::var_os("CARGO_FEATURE_QUANTIZED").is_some() {
            std::fs::copy(&src, out.join(to)).unwrap_or_else(|e| panic!("{src}: {e}"));
        } else {
            std::fs::write(out.join(to), b"").unwrap();
        }
        println!("cargo:rerun-if-changed={src}");
    }
    // The signed fixtures and the public key the `signed` firmware trusts, as a Rust array.
    for f in ["pendulum.lawer", "other-key.lawer", "tampered.lawer"] {
        let src = format!("../../fixtures/signed/{f}");
        std::fs::copy(&src, out.join(format!("signed-{f}")))
            .unwrap_or_else(|e| panic!("{src}: {e}"));
        println!("cargo:rerun-if-changed={src}");
    }
    let key = "../../fixtures/signed/test-key.pub";
    println!("cargo:rerun-if-changed={key}");
    let hex = std::fs::read_to_string(key).unwrap_or_else(|e| panic!("{key}: {e}"));
    let hex = hex.trim();
    assert_eq!(hex.len(), 64, "{key}: 64 hex digits");
    let bytes: Vec<String> = (0..32)
        .map(|i| format!("0x{}", &hex[2 * i..2 * i + 2]))
        .collect();
    std::fs::write(out.join("public_key.rs"), format!("[{}]", bytes.join(", "))).unwrap();
    selftest_inputs(&out);
}

/// The self-test firmware's snapshot and golden module (feature `selftest`), from the paths in
/// LAWER_SELFTEST_SNAPSHOT and LAWER_SELFTEST_GOLDEN.
fn selftest_inputs(out: &std::path::Path) {
    println!("cargo:rerun-if-env-changed=LAWER_SELFTEST_SNAPSHOT");
    println!("cargo:rerun-if-env-changed=LAWER_SELFTEST_GOLDEN");
    if std::env::var_os("CARGO_FEATURE_SELFTEST").is_none() {
        return;
    }
    for (var, to) in [
        ("LAWER_SELFTEST_SNAPSHOT", "selftest.lawer"),
        ("LAWER_SELFTEST_GOLDEN", "golden.rs"),
    ] {
        let src = std::env::var(var).unwrap_or_else(|_| {
            panic!("feature selftest: set {var} (the snapshot, and its `lawer golden` golden.rs)")
        });
        std::fs::copy(&src, out.join(to)).unwrap_or_else(|e| panic!("{var}={src}: {e}"));
        println!("cargo:rerun-if-changed={src}");
    }
}
