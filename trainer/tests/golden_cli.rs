//! `lawer golden`: the three files for any snapshot, the states given or drawn, and bad input
//! refused with exit status 2 and nothing written.

mod common;
use common::{fixture, lawer, tmpdir};

#[test]
fn golden_writes_json_rust_and_c_for_the_fixture_and_its_fixed_point_copy() {
    for (name, fixed) in [
        ("pendulum.lawer", false),
        ("quantized/pendulum.lawer", true),
    ] {
        let out = tmpdir(&format!("golden-{fixed}"));
        let o = lawer(&[
            "golden",
            &fixture(name),
            "--states",
            "40",
            "--out",
            out.to_str().unwrap(),
            "--json",
        ]);
        assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
        let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
        assert_eq!(summary["states"], 40);
        assert_eq!(summary["fixed_point"], fixed);
        let json: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(out.join("golden.json")).unwrap())
                .unwrap();
        assert_eq!(json["states"].as_array().unwrap().len(), 40);
        assert_eq!(json["mean"].as_array().unwrap().len(), 40);
        assert_eq!(json["content_digest"].as_str().unwrap().len(), 64);
        let rs = std::fs::read_to_string(out.join("golden.rs")).unwrap();
        assert!(
            rs.contains("pub const N: usize = 40;")
                && rs.contains(&format!("FIXED_POINT: bool = {fixed}"))
        );
        let h = std::fs::read_to_string(out.join("golden.h")).unwrap();
        assert!(h.contains("#define LAWER_GOLDEN_COUNT 40"));
    }
}

#[test]
fn golden_takes_given_states_and_drops_those_outside_the_data() {
    let dir = tmpdir("golden-given");
    let states = dir.join("states.csv");
    // The bottom, a swing, and a state far from every support point.
    std::fs::write(&states, "theta,omega\n3.14,0\n1.0,2.0\n0,1000\n").unwrap();
    let out = dir.join("out");
    let o = lawer(&[
        "golden",
        &fixture("pendulum.lawer"),
        "--from",
        states.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let summary: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(
        (
            summary["states"].as_u64(),
            summary["dropped_states"].as_u64()
        ),
        (Some(2), Some(1))
    );
}

#[test]
fn golden_refuses_bad_input_with_status_2_and_writes_nothing() {
    let dir = tmpdir("golden-bad");
    let junk = dir.join("junk.lawer");
    std::fs::write(&junk, b"not a snapshot").unwrap();
    let wrong = dir.join("wrong.csv");
    std::fs::write(&wrong, "1,2,3\n").unwrap();
    let out = dir.join("out");
    for args in [
        vec![
            "golden",
            junk.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        vec![
            "golden",
            &fixture("pendulum.lawer"),
            "--from",
            wrong.to_str().unwrap(),
            "--out",
            out.to_str().unwrap(),
        ],
        vec![
            "golden",
            &fixture("pendulum.lawer"),
            "--states",
            "0",
            "--out",
            out.to_str().unwrap(),
        ],
    ] {
        let o = lawer(&args);
        assert_eq!(
            o.status.code(),
            Some(2),
            "{args:?}: {}",
            String::from_utf8_lossy(&o.stderr)
        );
        assert!(!String::from_utf8_lossy(&o.stderr).trim().is_empty());
    }
    assert!(!out.exists(), "nothing written on bad input");
}

/// The checked-in catch fixtures are what `lawer fixtures --catch-only` makes from the
/// pendulum fixture, and `lawer golden` of each draws a quarter of its states in the catch's
/// box, so the self-test checks the feedback too.
#[test]
fn catch_fixtures_are_reproducible_and_their_golden_states_reach_the_box() {
    let root = std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    let d = tmpdir("catch-fixture");
    std::fs::copy(root.join("pendulum.lawer"), d.join("pendulum.lawer")).unwrap();
    let out = lawer(&["fixtures", "--catch-only", "--dir", d.to_str().unwrap()]);
    assert!(out.status.success(), "{out:?}");
    for name in [
        "pendulum-catch.lawer",
        "pendulum-catch.return.txt",
        "quantized/pendulum-catch.lawer",
        "quantized/pendulum-catch.return.txt",
    ] {
        assert_eq!(
            std::fs::read(d.join(name)).unwrap(),
            std::fs::read(root.join(name)).unwrap(),
            "{name}"
        );
    }
    for name in ["pendulum-catch.lawer", "quantized/pendulum-catch.lawer"] {
        let g = d.join(format!("golden-{}", name.replace('/', "-")));
        let snap = root.join(name);
        let out = lawer(&[
            "golden",
            snap.to_str().unwrap(),
            "--states",
            "256",
            "--out",
            g.to_str().unwrap(),
        ]);
        assert!(out.status.success(), "{out:?}");
        let v: serde_json::Value =
            serde_json::from_slice(&std::fs::read(g.join("golden.json")).unwrap()).unwrap();
        let bytes = std::fs::read(&snap).unwrap();
        let q = lawer_runtime::QuantizedPolicy::<2, 1>::load(&bytes);
        let p = lawer_runtime::Policy::<2, 1>::load(&bytes);
        let in_box = v["states"]
            .as_array()
            .unwrap()
            .iter()
            .filter(|s| {
                let s = [s[0].as_f64().unwrap() as f32, s[1].as_f64().unwrap() as f32];
                match (&q, &p) {
                    (Ok(q), _) => q.catch().unwrap().applies(&s),
                    (_, Ok(p)) => p.catch().unwrap().applies(&s),
                    _ => panic!("{name} loads as neither kind"),
                }
            })
            .count();
        assert!(
            (40..=90).contains(&in_box),
            "{name}: {in_box} of 256 golden states in the box"
        );
    }
}
