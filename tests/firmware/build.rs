//! Puts memory.x on the linker search path and rebuilds when the fixture changes.
use std::path::PathBuf;

fn main() {
    let out = PathBuf::from(std::env::var_os("OUT_DIR").unwrap());
    std::fs::copy("memory.x", out.join("memory.x")).unwrap();
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    println!("cargo:rerun-if-changed=../../fixtures/pendulum.lawer");
    println!("cargo:rerun-if-changed=../../fixtures/pendulum.return.txt");
}
