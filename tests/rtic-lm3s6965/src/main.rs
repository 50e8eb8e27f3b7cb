//! Reference integration of lawer in an RTIC 2 application (QEMU `lm3s6965evb`, Cortex-M3,
//! soft float): the policy snapshot lives in flash, is validated once in `init`, checked
//! against its golden vectors (`lawer golden`, `lawer_runtime::selftest`) and held as a
//! local (`'static`) resource of a control task that runs at a fixed 20 Hz (the pendulum's
//! step, 50 ms) on the SysTick monotonic, closing the loop over the simulated pendulum.
//! Each evaluation is timed with the DWT cycle counter (on a real board; QEMU does not model
//! it and reads 0, which the report says).
//!
//! Build inputs (`run.sh` makes them): `LAWER_RTIC_SNAPSHOT` (the snapshot, default the
//! pendulum fixture), `LAWER_RTIC_GOLDEN` (its `golden.rs`) and `LAWER_RTIC_RETURN` (the
//! host's return on it, `lawer run`). Exits with success only if the self-test passes and
//! the return is the host's within 1e-6 relative.
#![no_std]
#![no_main]

use cortex_m::peripheral::DWT;
use cortex_m_semihosting::{debug, hprintln};
use lawer_runtime::{selftest, Policy};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use rtic_monotonics::systick::prelude::*;

include!(env!("LAWER_RTIC_GOLDEN"));

systick_monotonic!(Mono, 1_000);

/// The snapshot, in flash.
static SNAPSHOT: &[u8] = include_bytes!(env!("LAWER_RTIC_SNAPSHOT"));
/// The host's return on it.
static HOST_RETURN: &str = include_str!(env!("LAWER_RTIC_RETURN"));
/// The control period: the pendulum's time step.
const PERIOD_MS: u32 = 50;

/// Ends the QEMU run (semihosting); on a board without a debugger, sleeps.
fn exit(ok: bool) -> ! {
    debug::exit(if ok {
        debug::EXIT_SUCCESS
    } else {
        debug::EXIT_FAILURE
    });
    loop {
        cortex_m::asm::wfi();
    }
}

#[rtic::app(device = lm3s6965, dispatchers = [GPIOA])]
mod app {
    use super::*;

    #[shared]
    struct Shared {}

    #[local]
    struct Local {
        policy: Policy<'static, 2, 1>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut core = cx.core;
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
        Mono::start(core.SYST, 12_000_000);
        let policy = match Policy::<2, 1>::load(SNAPSHOT) {
            Ok(p) => p,
            Err(e) => {
                hprintln!("lawer-rtic: snapshot rejected: {}", e);
                exit(false)
            }
        };
        match selftest(&policy, &golden::GOLDEN) {
            Ok(s) => hprintln!(
                "lawer-rtic: self-test of {} golden states passed (worst mean error {} of the range)",
                s.states,
                s.worst_mean
            ),
            Err(e) => {
                hprintln!("lawer-rtic: self-test FAIL: {}", e);
                exit(false)
            }
        }
        if control::spawn().is_err() {
            exit(false)
        }
        (Shared {}, Local { policy })
    }

    #[idle]
    fn idle(_: idle::Context) -> ! {
        loop {
            cortex_m::asm::wfi();
        }
    }

    /// The control loop: one evaluation every PERIOD_MS, on the monotonic's deadlines.
    #[task(local = [policy], priority = 1)]
    async fn control(cx: control::Context) {
        let task = Pendulum::STANDARD;
        let mut s = task.fixed_start();
        let (mut total, mut worst_cycles, mut upright) = (0.0, 0u32, 0usize);
        let mut next = Mono::now();
        for _ in 0..task.episode_steps() {
            let state = [s[0] as f32, s[1] as f32];
            let c0 = DWT::cycle_count();
            let out = cx.local.policy.evaluate(&state);
            worst_cycles = worst_cycles.max(DWT::cycle_count().wrapping_sub(c0));
            let a = match out {
                Ok(o) => [f64::from(o.mean[0])],
                Err(_) => exit(false),
            };
            let step = task.step(&s, &a);
            total += step.reward;
            s = step.next;
            upright = if task.at_goal(&s) { upright + 1 } else { 0 };
            next += PERIOD_MS.millis();
            Mono::delay_until(next).await;
        }
        let host: f64 = HOST_RETURN.trim().parse().unwrap_or(f64::NAN);
        let rel = ((total - host) / host).abs();
        hprintln!(
            "lawer-rtic: {} steps at {} ms, return {} (host {}, relative difference {}), upright for the last {} steps",
            task.episode_steps(),
            PERIOD_MS,
            total,
            host,
            rel,
            upright
        );
        match worst_cycles {
            0 => hprintln!("lawer-rtic: DWT cycle counter reads 0 (QEMU does not model it; on a board it times each evaluation)"),
            c => hprintln!("lawer-rtic: worst evaluation {} cycles (DWT)", c),
        }
        let ok = rel <= 1e-6 && upright >= 25;
        hprintln!("lawer-rtic: {}", if ok { "PASS" } else { "FAIL" });
        exit(ok)
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hprintln!("lawer-rtic: FAIL: panic");
    exit(false)
}
