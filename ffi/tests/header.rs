//! `include/lawer.h` defines exactly the codes of `codes::CODES` (names and values), every
//! message is NUL-terminated, and every error the runtime's loader can return has a named code.

use lawer_ffi::codes::{snapshot_code, CODES, E_UNNAMED};
use lawer_runtime::SnapshotError as S;
use std::collections::BTreeMap;

#[test]
fn the_header_matches_the_rust_codes() {
    let h =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/include/lawer.h")).unwrap();
    let header: BTreeMap<String, i32> = h
        .lines()
        .filter_map(|l| l.strip_prefix("#define LAWER_"))
        .filter_map(|l| {
            let mut w = l.split_whitespace();
            let name = w.next()?.to_string();
            let v = w
                .next()?
                .trim_matches(|c| c == '(' || c == ')')
                .parse()
                .ok()?;
            Some((name, v))
        })
        .collect();
    let rust: BTreeMap<String, i32> = CODES
        .iter()
        .map(|c| (c.name.to_string(), c.value))
        .collect();
    assert_eq!(header, rust);
    for c in CODES {
        assert!(
            c.message.ends_with('\0') && c.message.len() > 1,
            "{}",
            c.name
        );
        assert_eq!(c.message.matches('\0').count(), 1, "{}", c.name);
    }
    let values: std::collections::BTreeSet<i32> = CODES.iter().map(|c| c.value).collect();
    assert_eq!(values.len(), CODES.len(), "codes are distinct");
}

#[test]
fn every_loader_error_has_a_named_code() {
    let all = [
        S::Truncated {
            expected: 1,
            actual: 0,
        },
        S::BadMagic,
        S::UnknownVersion(1),
        S::UnsupportedFlags(2),
        S::TooLarge { len: 1 },
        S::TrailingBytes { extra: 1 },
        S::BadCrc {
            stored: 0,
            computed: 1,
        },
        S::Decode,
        S::UnknownTask(9),
        S::BadDimension {
            field: "state_dim",
            value: 0,
        },
        S::BadArrayLength {
            field: "x",
            expected: 1,
            found: 0,
        },
        S::NonFinite { field: "x" },
        S::NonPositive { field: "x" },
        S::InvalidBounds,
        S::DimensionMismatch {
            expected: (1, 1),
            found: (2, 1),
        },
        S::BadGrid { field: "x" },
        S::CellTableBounds,
        S::CellTableUnordered { cell: 1 },
        S::PointInWrongCell { point: 1 },
        S::IdentityTooLong,
        S::Unsigned,
        S::SignedByOtherKey,
        S::BadSignature,
        S::BadScale { field: "x" },
        S::CodeOutOfRange { point: 1 },
    ];
    let mut codes = std::collections::BTreeSet::new();
    for e in all {
        let c = snapshot_code(e);
        assert_ne!(c, E_UNNAMED, "{e:?}");
        assert!(CODES.iter().any(|k| k.value == c), "{e:?} -> {c}");
        codes.insert(c);
    }
    // Each error its own code (DimensionMismatch, which the shape-from-the-snapshot API never
    // meets, is reported as the unsupported shape it would be).
    assert_eq!(codes.len(), all.len());
}
