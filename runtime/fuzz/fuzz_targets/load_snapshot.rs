//! Fuzz the snapshot loader: any bytes either load or give an error, never a panic; a loaded
//! policy evaluates to finite, in-bounds actions.
#![no_main]

use lawer_runtime::Policy;
use libfuzzer_sys::fuzz_target;

fuzz_target!(|data: &[u8]| {
    if let Ok(p) = Policy::<2, 1, 256>::load(data) {
        if let Ok(out) = p.evaluate(&[0.5, -1.0]) {
            let (lo, hi) = (p.params().action_low[0], p.params().action_high[0]);
            assert!(out.mean[0] >= lo && out.mean[0] <= hi);
        }
    }
});
