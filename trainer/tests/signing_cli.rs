//! `lawer keygen`, `sign`, `verify` and `inspect` on signed snapshots; reading a snapshot
//! stops at the format's maximum size.

use std::path::PathBuf;
use std::process::Output;

mod common;
use common::{lawer, tmpdir};

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

fn bad(out: &Output, needle: &str) {
    assert_eq!(out.status.code(), Some(2), "{out:?}");
    let err = stderr(out);
    assert_eq!(err.trim_end().lines().count(), 1, "{err}");
    assert!(err.contains(needle), "{err} should mention {needle}");
}

const FIXTURE: &str = concat!(env!("CARGO_MANIFEST_DIR"), "/../fixtures/pendulum.lawer");

#[test]
fn keygen_sign_verify_and_each_rejection() {
    let d = tmpdir("flow");
    let p = |n: &str| d.join(n).to_str().unwrap().to_string();
    let (key, other, signed) = (p("k"), p("other"), p("signed.lawer"));
    assert!(lawer(&["keygen", "--out", &key]).status.success());
    assert!(lawer(&["keygen", "--out", &other]).status.success());
    // A key is never overwritten.
    let before = std::fs::read(&key).unwrap();
    bad(&lawer(&["keygen", "--out", &key]), "never overwritten");
    assert_eq!(std::fs::read(&key).unwrap(), before);
    #[cfg(unix)]
    {
        use std::os::unix::fs::PermissionsExt;
        let mode = std::fs::metadata(&key).unwrap().permissions().mode();
        assert_eq!(mode & 0o777, 0o600);
    }
    let out = lawer(&["sign", FIXTURE, "--key", &key, "--out", &signed]);
    assert!(out.status.success(), "{out:?}");
    let ok = lawer(&[
        "verify",
        &signed,
        "--public-key",
        &format!("{key}.pub"),
        "--json",
    ]);
    assert!(ok.status.success(), "{ok:?}");
    let v: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    assert_eq!(v["verified"], true);
    // inspect prints the same digest for the signed and the unsigned snapshot, and the signer.
    let info = |f: &str| -> serde_json::Value {
        serde_json::from_slice(&lawer(&["inspect", f, "--json"]).stdout).unwrap()
    };
    let (a, b) = (info(FIXTURE), info(&signed));
    assert_eq!(a["content_digest"], b["content_digest"]);
    assert_eq!(a["content_digest"], v["content_digest"]);
    assert_eq!(a["content_digest"].as_str().unwrap().len(), 64);
    assert!(a["claimed_signer"].is_null());
    assert_eq!(b["signature_verified"], false);
    let pub_hex = std::fs::read_to_string(format!("{key}.pub")).unwrap();
    assert_eq!(b["claimed_signer"], pub_hex.trim());
    // The three rejections, each with its own reason.
    let other_pub = format!("{other}.pub");
    bad(
        &lawer(&["verify", FIXTURE, "--public-key", &other_pub]),
        "not signed",
    );
    bad(
        &lawer(&["verify", &signed, "--public-key", &other_pub]),
        "another key",
    );
    let mut bytes = std::fs::read(&signed).unwrap();
    let n = bytes.len();
    bytes[n - 1] ^= 1;
    let tampered = p("tampered.lawer");
    std::fs::write(&tampered, &bytes).unwrap();
    bad(
        &lawer(&["verify", &tampered, "--public-key", &format!("{key}.pub")]),
        "changed after signing",
    );
    bad(
        &lawer(&["sign", FIXTURE, "--key", &p("missing")]),
        "cannot read",
    );
    std::fs::write(p("junk"), "not a key\n").unwrap();
    bad(
        &lawer(&["sign", FIXTURE, "--key", &p("junk")]),
        "not a lawer key file",
    );
}

#[test]
fn reading_stops_at_the_format_maximum() {
    let d = tmpdir("huge");
    // A sparse file of 17 MiB: refused without being read whole.
    let huge = d.join("huge.lawer");
    std::fs::File::create(&huge)
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    for cmd in ["inspect", "upgrade"] {
        bad(&lawer(&[cmd, huge.to_str().unwrap()]), "maximum");
    }
    bad(
        &lawer(&["run", huge.to_str().unwrap(), "--task", "pendulum"]),
        "maximum",
    );
    // A device that never ends: the answer comes after 16 MiB, not never.
    if std::path::Path::new("/dev/urandom").exists() {
        let t = std::time::Instant::now();
        bad(&lawer(&["inspect", "/dev/urandom"]), "maximum");
        assert!(t.elapsed().as_secs() < 30, "{:?}", t.elapsed());
    }
}

/// The checked-in signed fixtures are what `lawer fixtures` makes from the fixture (Ed25519
/// is deterministic), and they verify as the firmware expects.
#[test]
fn signed_fixtures_are_reproducible() {
    let d = tmpdir("fixtures");
    std::fs::copy(FIXTURE, d.join("pendulum.lawer")).unwrap();
    let out = lawer(&["fixtures", "--signed-only", "--dir", d.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    let checked_in = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures/signed");
    for name in [
        "pendulum.lawer",
        "other-key.lawer",
        "tampered.lawer",
        "test-key.pub",
    ] {
        assert_eq!(
            std::fs::read(d.join("signed").join(name)).unwrap(),
            std::fs::read(checked_in.join(name)).unwrap(),
            "{name}"
        );
    }
    let key = checked_in.join("test-key.pub");
    let verify = |f: &str| {
        lawer(&[
            "verify",
            checked_in.join(f).to_str().unwrap(),
            "--public-key",
            key.to_str().unwrap(),
        ])
    };
    assert!(verify("pendulum.lawer").status.success());
    bad(&verify("other-key.lawer"), "another key");
    bad(&verify("tampered.lawer"), "changed after signing");
}
