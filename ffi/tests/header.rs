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
            // The codes only: sizes and the version are checked below.
            if !(name == "OK" || name.starts_with("E_")) {
                return None;
            }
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

/// The `#define LAWER_<name>` values of the header's 64-bit branch (the first definition).
fn header_define(name: &str) -> String {
    let h =
        std::fs::read_to_string(concat!(env!("CARGO_MANIFEST_DIR"), "/include/lawer.h")).unwrap();
    let prefix = format!("#define LAWER_{name} ");
    h.lines()
        .find_map(|l| l.strip_prefix(&prefix))
        .unwrap_or_else(|| panic!("no LAWER_{name} in lawer.h"))
        .trim()
        .to_string()
}

#[test]
fn the_storage_macros_and_the_version_match_the_library() {
    assert_eq!(
        std::mem::size_of::<usize>(),
        8,
        "the first branch is the 64-bit one"
    );
    assert_eq!(
        header_define("STORAGE_SIZE").parse::<usize>().unwrap(),
        lawer_ffi::lawer_storage_size()
    );
    assert_eq!(
        header_define("STORAGE_ALIGN").parse::<usize>().unwrap(),
        lawer_ffi::lawer_storage_align()
    );
    let version = unsafe { std::ffi::CStr::from_ptr(lawer_ffi::lawer_version().cast()) };
    assert_eq!(
        header_define("VERSION"),
        format!("\"{}\"", version.to_str().unwrap())
    );
    assert_eq!(version.to_str().unwrap(), env!("CARGO_PKG_VERSION"));
}

/// `lawer.h` compiles as strict C99, C11 and C++17 (`-pedantic -Werror`), its storage type
/// included and of the stated size. The C++ check is skipped, with a note, where no C++ compiler is installed (CI
/// installs one).
#[test]
fn the_header_compiles_as_c99_c11_and_cpp17() {
    let dir = std::env::temp_dir().join(format!("lawer-header-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let src = dir.join("use.c");
    std::fs::write(
        &src,
        "#include \"lawer.h\"\nstatic lawer_storage_t policy;\n\
         typedef char storage_is_the_size[sizeof(lawer_storage_t) == LAWER_STORAGE_SIZE ? 1 : -1];\n\
         int main(void) { lawer_info_t info; lawer_golden_t g; storage_is_the_size t; \
         (void)info; (void)g; (void)t; \
         return lawer_load(&policy, sizeof policy, (const uint8_t *)0, 0) == LAWER_OK; }\n",
    )
    .unwrap();
    let include = concat!(env!("CARGO_MANIFEST_DIR"), "/include");
    let compile = |compiler: &str, std: &str, lang: &str| {
        std::process::Command::new(compiler)
            .args([
                std,
                "-pedantic",
                "-Wall",
                "-Wextra",
                "-Werror",
                "-fsyntax-only",
                "-x",
                lang,
            ])
            .arg("-I")
            .arg(include)
            .arg(&src)
            .output()
    };
    for std in ["-std=c99", "-std=c11"] {
        let out = compile("cc", std, "c").expect("a C compiler (cc)");
        assert!(
            out.status.success(),
            "{std}: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    match compile("c++", "-std=c++17", "c++") {
        Ok(out) => assert!(
            out.status.success(),
            "C++17: {}",
            String::from_utf8_lossy(&out.stderr)
        ),
        Err(_) => println!("no C++ compiler (c++): the C++17 check is skipped"),
    }
    let _ = std::fs::remove_dir_all(&dir);
}
