//! What every command-line test file needs: the `lawer` binary and a fresh folder.
#![allow(dead_code)]

use std::path::PathBuf;
use std::process::{Command, Output};

/// Runs the `lawer` binary with `args`.
pub fn lawer(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_lawer"))
        .args(args)
        .output()
        .expect("run lawer")
}

/// The path of the checked-in fixture `name` (relative to `fixtures/`).
pub fn fixture(name: &str) -> String {
    format!("{}/../fixtures/{name}", env!("CARGO_MANIFEST_DIR"))
}

/// An empty folder of its own for the test `name` of this test binary.
pub fn tmpdir(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("lawer-test-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}
