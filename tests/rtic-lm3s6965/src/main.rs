//! Reference integration of lawer in an RTIC 2 application (QEMU `lm3s6965evb`, Cortex-M3,
//! soft float): the policy snapshot lives in flash, is validated once in `init`, checked
//! against its golden vectors (`lawer golden`, `lawer_runtime::selftest`) and held as a
//! local (`'static`) resource of a control task that runs at a fixed 20 Hz (the pendulum's
//! step, 50 ms) on the SysTick monotonic. Each evaluation is timed with the DWT cycle counter
//! (on a real board; QEMU does not model it and reads 0, which the report says).
//!
//! With the default feature `pendulum` the task closes the loop over the simulated pendulum
//! (`lawer-board-plant`: a sensor read and an actuator write) and the snapshot must be a 2x1
//! pendulum policy. Without it, any snapshot's shape (the golden module's `S` and `A`) is
//! taken and the task evaluates the golden states as its sensor readings, one per period: the
//! integration for a plant this repository does not simulate. Feature `fixed-point` holds a
//! `QuantizedPolicy` (a snapshot from `lawer compact --quantize`) instead of an `f32` one.
//!
//! Build inputs (`run.sh` makes them): `LAWER_RTIC_SNAPSHOT` (the snapshot),
//! `LAWER_RTIC_GOLDEN` (its `golden.rs`) and, with `pendulum`, `LAWER_RTIC_RETURN` (the
//! host's return on it, `lawer run`). Exits with success only if the self-test passes, every
//! evaluation succeeds and, with `pendulum`, the return is the host's within 1e-6 relative
//! and the pendulum ends upright.
#![no_std]
#![no_main]

use cortex_m::peripheral::DWT;
use cortex_m_semihosting::{debug, hprintln};
use lawer_runtime::selftest;
use rtic_monotonics::systick::prelude::*;

include!(env!("LAWER_RTIC_GOLDEN"));

systick_monotonic!(Mono, 1_000);

/// The snapshot, in flash.
static SNAPSHOT: &[u8] = include_bytes!(env!("LAWER_RTIC_SNAPSHOT"));
/// The control period: the pendulum's time step.
const PERIOD_MS: u32 = 50;
/// Periods flown without a plant (one golden state each).
#[cfg(not(feature = "pendulum"))]
const REPLAY_PERIODS: usize = 40;

/// The shape the application holds: the pendulum's, or the golden module's.
#[cfg(feature = "pendulum")]
const S: usize = 2;
#[cfg(feature = "pendulum")]
const A: usize = 1;
#[cfg(not(feature = "pendulum"))]
const S: usize = golden::S;
#[cfg(not(feature = "pendulum"))]
const A: usize = golden::A;

/// The policy type the snapshot loads as.
#[cfg(not(feature = "fixed-point"))]
type Held = lawer_runtime::Policy<'static, S, A>;
#[cfg(feature = "fixed-point")]
type Held = lawer_runtime::QuantizedPolicy<'static, S, A>;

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

/// One evaluation, timed with the DWT cycle counter; the first action component.
fn evaluate_timed(policy: &Held, state: &[f32; S], worst: &mut u32) -> [f32; A] {
    let c0 = DWT::cycle_count();
    let out = policy.evaluate(state);
    *worst = (*worst).max(DWT::cycle_count().wrapping_sub(c0));
    match out {
        Ok(o) => o.mean,
        Err(e) => {
            hprintln!("lawer-rtic: evaluation failed: {}", e);
            exit(false)
        }
    }
}

fn report_cycles(worst: u32) {
    match worst {
        0 => hprintln!("lawer-rtic: DWT cycle counter reads 0 (QEMU does not model it; on a board it times each evaluation)"),
        c => hprintln!("lawer-rtic: worst evaluation {} cycles (DWT)", c),
    }
}

#[rtic::app(device = lm3s6965, dispatchers = [GPIOA])]
mod app {
    use super::*;

    #[shared]
    struct Shared {}

    #[local]
    struct Local {
        policy: Held,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        let mut core = cx.core;
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
        Mono::start(core.SYST, 12_000_000);
        let policy = match Held::load(SNAPSHOT) {
            Ok(p) => p,
            Err(e) => {
                hprintln!("lawer-rtic: snapshot rejected: {}", e);
                exit(false)
            }
        };
        hprintln!(
            "lawer-rtic: {}x{} {} policy, {} support points, {} bytes in flash",
            S,
            A,
            if cfg!(feature = "fixed-point") {
                "fixed-point"
            } else {
                "f32"
            },
            policy.support_len(),
            SNAPSHOT.len()
        );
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

    /// The control task: one evaluation every PERIOD_MS on the monotonic's deadlines.
    #[task(local = [policy], priority = 1)]
    async fn control(cx: control::Context) {
        exit(fly(cx.local.policy).await)
    }
}

/// The control loop over the simulated pendulum: sensor, one evaluation, actuator, every
/// PERIOD_MS on the monotonic's deadlines.
#[cfg(feature = "pendulum")]
async fn fly(policy: &Held) -> bool {
    let mut plant = lawer_board_plant::SimulatedPendulum::new();
    let mut worst = 0;
    let mut next = Mono::now();
    while !plant.finished() {
        let a = evaluate_timed(policy, &plant.sensor(), &mut worst);
        plant.actuate(a[0]);
        next += PERIOD_MS.millis();
        Mono::delay_until(next).await;
    }
    plant.timed(worst);
    let r = plant.report(include_str!(env!("LAWER_RTIC_RETURN")));
    hprintln!(
        "lawer-rtic: {} steps at {} ms, return {} (host {}, relative difference {}), upright for the last {} steps",
        r.steps,
        PERIOD_MS,
        r.total,
        r.host,
        r.relative,
        r.upright
    );
    report_cycles(r.worst_cycles);
    hprintln!("lawer-rtic: {}", if r.pass { "PASS" } else { "FAIL" });
    r.pass
}

/// Without a simulated plant: the golden states are the sensor readings, one per
/// PERIOD_MS; what is written to the actuator is printed at the end.
#[cfg(not(feature = "pendulum"))]
async fn fly(policy: &Held) -> bool {
    let states = golden::GOLDEN.states;
    let mut worst = 0;
    let mut last = [0.0; A];
    let mut next = Mono::now();
    for k in 0..REPLAY_PERIODS {
        let Some(state) = states.get(k % states.len().max(1)) else {
            exit(false)
        };
        last = evaluate_timed(policy, state, &mut worst);
        next += PERIOD_MS.millis();
        Mono::delay_until(next).await;
    }
    hprintln!(
        "lawer-rtic: {} periods at {} ms over the golden states, last action {:?}",
        REPLAY_PERIODS,
        PERIOD_MS,
        last
    );
    report_cycles(worst);
    hprintln!("lawer-rtic: PASS");
    true
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    hprintln!("lawer-rtic: FAIL: panic");
    exit(false)
}
