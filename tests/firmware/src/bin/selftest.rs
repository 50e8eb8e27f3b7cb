//! Golden self-test of any snapshot on target: the snapshot `LAWER_SELFTEST_SNAPSHOT` names and
//! the golden vectors `lawer golden` wrote for it (`LAWER_SELFTEST_GOLDEN`, its `golden.rs`),
//! both compiled in at build time; any shape (the module's `S` and `A`), `f32` or fixed point
//! (its `FIXED_POINT`). Loads the snapshot in place, runs `lawer_runtime::selftest` and reports
//! over semihosting: PASS and the worst errors (exit 0), or the failure (exit 1).
//!
//! ```sh
//! lawer golden my.lawer --out my-golden
//! LAWER_SELFTEST_SNAPSHOT=$PWD/my.lawer LAWER_SELFTEST_GOLDEN=$PWD/my-golden/golden.rs \
//!   cargo run --release --features selftest --bin selftest            # Cortex-M4F
//! # a fixed-point snapshot on a Cortex-M3: add --target thumbv7m-none-eabi
//! ```
#![no_std]
#![no_main]

use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use lawer_runtime::controller::Evaluate;
use lawer_runtime::selftest::Summary;
use lawer_runtime::{selftest, Policy, QuantizedPolicy, SnapshotError};

include!(concat!(env!("OUT_DIR"), "/golden.rs"));

/// The snapshot, in flash.
static SNAPSHOT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/selftest.lawer"));

fn check<P: Evaluate<{ golden::S }, { golden::A }>>(policy: &P) -> ! {
    match selftest(policy, &golden::GOLDEN) {
        Ok(Summary {
            states,
            worst_mean,
            worst_std,
            worst_kernel_weight,
        }) => {
            hprintln!(
                "lawer-selftest: {} states, worst mean error {} of the range, std {} relative, kernel weight {} relative",
                states,
                worst_mean,
                worst_std,
                worst_kernel_weight
            );
            hprintln!("lawer-selftest: PASS");
            exit(debug::EXIT_SUCCESS)
        }
        Err(e) => {
            hprintln!("lawer-selftest: FAIL: {}", e);
            exit(debug::EXIT_FAILURE)
        }
    }
}

/// Ends the QEMU run with `code` (semihosting); on a board without a debugger, sleeps.
fn exit(code: debug::ExitStatus) -> ! {
    debug::exit(code);
    loop {
        cortex_m::asm::wfi();
    }
}

fn rejected(e: SnapshotError) -> ! {
    hprintln!("lawer-selftest: FAIL: snapshot rejected: {}", e);
    exit(debug::EXIT_FAILURE)
}

#[entry]
fn main() -> ! {
    hprintln!(
        "lawer-selftest: {}x{} {} snapshot of {} bytes, {} golden states",
        golden::S,
        golden::A,
        if golden::FIXED_POINT {
            "fixed-point"
        } else {
            "f32"
        },
        SNAPSHOT.len(),
        golden::N
    );
    if golden::FIXED_POINT {
        match QuantizedPolicy::<{ golden::S }, { golden::A }>::load(SNAPSHOT) {
            Ok(p) => check(&p),
            Err(e) => rejected(e),
        }
    } else {
        match Policy::<{ golden::S }, { golden::A }>::load(SNAPSHOT) {
            Ok(p) => check(&p),
            Err(e) => rejected(e),
        }
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hprintln!("lawer-selftest: FAIL: panic");
    exit(debug::EXIT_FAILURE)
}
