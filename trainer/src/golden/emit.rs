//! The golden vectors as files: JSON (any tool), a Rust module of
//! [`lawer_runtime::selftest::Golden`] (`include!` it in firmware) and a C header for
//! `lawer_selftest` (`lawer.h`).

use super::{GoldenSet, Output};
use serde_json::json;
use std::fmt::Write;

/// Lower-case hex of `bytes`.
fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// The JSON form: `snapshot` names the file the vectors were made from.
pub fn to_json(g: &GoldenSet, snapshot: &str) -> serde_json::Value {
    json!({
        "snapshot": snapshot,
        "content_digest": hex(&g.digest),
        "fixed_point": g.fixed_point,
        "state_dim": g.dims.0,
        "action_dim": g.dims.1,
        "action_range": g.action_range,
        "tolerance": {
            "mean_fraction_of_range": g.tolerance.mean,
            "std_relative": g.tolerance.std,
            "kernel_weight_relative": g.tolerance.kernel_weight,
        },
        "states": g.states,
        "mean": g.outputs.iter().map(|o| &o.0).collect::<Vec<_>>(),
        "std": g.outputs.iter().map(|o| &o.1).collect::<Vec<_>>(),
        "kernel_weight": g.outputs.iter().map(|o| o.2).collect::<Vec<_>>(),
        "dropped_states": g.dropped,
    })
}

/// An `f32` as a Rust literal that reads back to the same value (`{:e}` is exact and
/// shortest).
fn rs(x: f32) -> String {
    format!("{x:e}")
}

/// An `f32` as a C `float` literal that reads back to the same value (9 significant digits).
fn c(x: f32) -> String {
    format!("{x:.8e}f")
}

fn list(values: &[f32], f: fn(f32) -> String) -> String {
    values.iter().map(|&x| f(x)).collect::<Vec<_>>().join(", ")
}

/// The Rust module: `S`, `A`, `STATES`, `EXPECTED` and `GOLDEN`, for
/// `lawer_runtime::selftest(&policy, &GOLDEN)`.
pub fn to_rust(g: &GoldenSet, snapshot: &str) -> String {
    let (s, a) = g.dims;
    let n = g.states.len();
    let mut out = String::new();
    let _ = writeln!(
        out,
        "// Golden vectors of {snapshot} (content digest {}), written by `lawer golden`.\n\
         // `include!` this file; it needs `lawer-runtime` in scope as `lawer_runtime`.\n\
         #[allow(clippy::all)]\n\
         pub mod golden {{\n\
         use lawer_runtime::selftest::{{Expected, Golden, Tolerance}};\n\
         /// State dims of the snapshot.\npub const S: usize = {s};\n\
         /// Action dims of the snapshot.\npub const A: usize = {a};\n\
         /// Golden states.\npub const N: usize = {n};\n\
         /// Whether the snapshot is fixed point (`QuantizedPolicy`).\npub const FIXED_POINT: bool = {};",
        hex(&g.digest),
        g.fixed_point
    );
    let _ = writeln!(out, "/// The states.\npub static STATES: [[f32; S]; N] = [");
    for st in &g.states {
        let _ = writeln!(out, "    [{}],", list(st, rs));
    }
    let _ = writeln!(
        out,
        "];\n/// The host's outputs.\npub static EXPECTED: [Expected<A>; N] = ["
    );
    for (m, sd, w) in &g.outputs {
        let _ = writeln!(
            out,
            "    Expected {{ mean: [{}], std: [{}], kernel_weight: {} }},",
            list(m, rs),
            list(sd, rs),
            rs(*w)
        );
    }
    let t = &g.tolerance;
    let digest: Vec<String> = g.digest.iter().map(|b| format!("0x{b:02x}")).collect();
    let _ = writeln!(
        out,
        "];\n/// The golden vectors.\npub static GOLDEN: Golden<'static, S, A> = Golden {{\n    \
         digest: [{}],\n    fixed_point: FIXED_POINT,\n    \
         tolerance: Tolerance {{ mean: {}, std: {}, kernel_weight: {} }},\n    \
         action_range: [{}],\n    states: &STATES,\n    expected: &EXPECTED,\n}};\n}}",
        digest.join(", "),
        rs(t.mean),
        rs(t.std),
        rs(t.kernel_weight),
        list(&g.action_range, rs)
    );
    out
}

/// The C header: arrays for `lawer_selftest` (`lawer.h`), row-major.
pub fn to_c(g: &GoldenSet, snapshot: &str) -> String {
    let (s, a) = g.dims;
    let n = g.states.len();
    let flat =
        |f: &dyn Fn(&Output) -> Vec<f32>| -> Vec<f32> { g.outputs.iter().flat_map(f).collect() };
    let states: Vec<f32> = g.states.iter().flatten().copied().collect();
    let digest: Vec<String> = g.digest.iter().map(|b| format!("0x{b:02x}")).collect();
    let t = &g.tolerance;
    let mut out = String::new();
    let _ = writeln!(
        out,
        "/* Golden vectors of {snapshot} (content digest {}), written by `lawer golden`. */\n\
         #ifndef LAWER_GOLDEN_H\n#define LAWER_GOLDEN_H\n#include <stdint.h>\n\
         #define LAWER_GOLDEN_STATE_DIM {s}\n#define LAWER_GOLDEN_ACTION_DIM {a}\n\
         #define LAWER_GOLDEN_COUNT {n}\n#define LAWER_GOLDEN_FIXED_POINT {}\n\
         static const uint8_t lawer_golden_digest[32] = {{{}}};\n\
         /* tolerance: mean (fraction of the action range), std (relative), kernel weight (relative) */\n\
         static const float lawer_golden_tolerance[3] = {{{}, {}, {}}};\n\
         static const float lawer_golden_action_range[{a}] = {{{}}};\n\
         static const float lawer_golden_states[{}] = {{{}}};\n\
         static const float lawer_golden_mean[{}] = {{{}}};\n\
         static const float lawer_golden_std[{}] = {{{}}};\n\
         static const float lawer_golden_kernel_weight[{n}] = {{{}}};\n\
         /* const lawer_golden_t g = LAWER_GOLDEN_INIT; (lawer.h) */\n\
         #define LAWER_GOLDEN_INIT {{ lawer_golden_digest, LAWER_GOLDEN_COUNT, LAWER_GOLDEN_STATE_DIM, \
         LAWER_GOLDEN_ACTION_DIM, lawer_golden_states, lawer_golden_mean, lawer_golden_std, \
         lawer_golden_kernel_weight, lawer_golden_action_range, lawer_golden_tolerance }}\n#endif",
        hex(&g.digest),
        u8::from(g.fixed_point),
        digest.join(", "),
        c(t.mean),
        c(t.std),
        c(t.kernel_weight),
        list(&g.action_range, c),
        n * s,
        list(&states, c),
        n * a,
        list(&flat(&|o| o.0.clone()), c),
        n * a,
        list(&flat(&|o| o.1.clone()), c),
        list(&g.outputs.iter().map(|o| o.2).collect::<Vec<_>>(), c),
    );
    out
}
