//! Puts memory.x where the linker looks and rebuilds when the snapshot inputs change.
use std::{env, fs, path::PathBuf};

fn main() {
    let out = PathBuf::from(env::var_os("OUT_DIR").expect("cargo sets OUT_DIR"));
    fs::copy("memory.x", out.join("memory.x")).expect("memory.x is in the crate root");
    println!("cargo:rustc-link-search={}", out.display());
    println!("cargo:rerun-if-changed=memory.x");
    for v in [
        "LAWER_BOARD_SNAPSHOT",
        "LAWER_BOARD_GOLDEN",
        "LAWER_BOARD_RETURN",
    ] {
        println!("cargo:rerun-if-env-changed={v}");
    }
}
