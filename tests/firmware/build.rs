//! Puts memory.x on the linker search path and copies the snapshot the firmware flies into
//! OUT_DIR: `fixtures/$LAWER_FIXTURE.lawer` and its `.return.txt` (default `pendulum`).
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    std::fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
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
}
