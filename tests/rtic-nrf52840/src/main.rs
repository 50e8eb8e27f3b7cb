//! Reference integration of lawer on a Cortex-M4F board, the nRF52840 (nRF52840-DK, Feather
//! nRF52840, ...), in RTIC 2: the `f32` policy snapshot lives in flash, is validated once in
//! `init`, checked against its golden vectors (`lawer golden`, `lawer_runtime::selftest`) and
//! held as a local (`'static`) resource of a control task that runs at 20 Hz (the pendulum's
//! step, 50 ms) on the TIMER0 monotonic. Each evaluation is timed with the DWT cycle counter
//! (64 MHz core clock). Logs go out over defmt-rtt (`probe-rs run` prints them).
//!
//! The plant is `lawer-board-plant`'s simulated pendulum behind a sensor read and an
//! actuator write: on a rig, `sensor()` becomes the encoder read and `actuate()` the motor
//! driver's PWM duty, and nothing else changes.
//!
//! Build inputs (`build.sh` makes them): `LAWER_BOARD_SNAPSHOT` (a 2x1 `f32` pendulum
//! snapshot, default the fixture), `LAWER_BOARD_GOLDEN` (its `golden.rs`) and
//! `LAWER_BOARD_RETURN` (the host's return on it, `lawer run`).
#![no_std]
#![no_main]

use cortex_m::peripheral::DWT;
use defmt_rtt as _;
use lawer_board_plant::SimulatedPendulum;
use lawer_runtime::{selftest, Policy};
use panic_probe as _;
use rtic_monotonics::fugit::ExtU32;
use rtic_monotonics::nrf::timer::prelude::*;

include!(env!("LAWER_BOARD_GOLDEN"));

nrf_timer0_monotonic!(Mono, 1_000_000);

/// The snapshot, in flash.
static SNAPSHOT: &[u8] = include_bytes!(env!("LAWER_BOARD_SNAPSHOT"));
/// The host's return on it.
static HOST_RETURN: &str = include_str!(env!("LAWER_BOARD_RETURN"));

/// `APPROTECT.DISABLE` (POWER block, 0x4000_0558): on nRF52840 build code Fxx (revision 3)
/// the debug port is locked at every reset unless the firmware writes `SwDisable` here (and
/// UICR.APPROTECT holds `HwDisabled`, docs/boards.md); on older revisions the register does
/// nothing. Without it, `probe-rs run` loses the defmt log after the first reset.
const APPROTECT_DISABLE: *mut u32 = 0x4000_0558 as *mut u32;
/// `SwDisable`.
const SW_DISABLE: u32 = 0x5A;

fn keep_debug_port_open() {
    // SAFETY: a documented write-only register of the nRF52840, written once at start.
    unsafe { core::ptr::write_volatile(APPROTECT_DISABLE, SW_DISABLE) };
}

#[rtic::app(device = nrf52840_pac, dispatchers = [SWI0_EGU0])]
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
        keep_debug_port_open();
        // The 32 MHz crystal: TIMER0's 20 Hz and the DWT's 64 MHz then have its tolerance
        // (tens of ppm), not the internal RC oscillator's.
        let clock = &cx.device.CLOCK;
        clock.tasks_hfclkstart.write(|w| unsafe { w.bits(1) });
        while clock.events_hfclkstarted.read().bits() == 0 {}
        let mut core = cx.core;
        core.DCB.enable_trace();
        core.DWT.enable_cycle_counter();
        Mono::start(cx.device.TIMER0);
        let policy = match Policy::<2, 1>::load(SNAPSHOT) {
            Ok(p) => p,
            Err(e) => defmt::panic!("snapshot rejected: {}", e),
        };
        match selftest(&policy, &golden::GOLDEN) {
            Ok(s) => defmt::info!("self-test passed: {}", s),
            Err(e) => defmt::panic!("self-test failed: {}", e),
        }
        control::spawn().ok();
        (Shared {}, Local { policy })
    }

    #[idle]
    fn idle(_: idle::Context) -> ! {
        loop {
            cortex_m::asm::wfi();
        }
    }

    /// The control loop: sensor, one evaluation, actuator, every 50 ms on the monotonic's
    /// deadlines; one episode, then its report.
    #[task(local = [policy], priority = 1)]
    async fn control(cx: control::Context) {
        let period = SimulatedPendulum::period_ms().millis();
        let mut plant = SimulatedPendulum::new();
        let mut next = Mono::now();
        while !plant.finished() {
            let c0 = DWT::cycle_count();
            let out = cx.local.policy.evaluate(&plant.sensor());
            plant.timed(DWT::cycle_count().wrapping_sub(c0));
            match out {
                Ok(o) => plant.actuate(o.mean[0]),
                Err(e) => defmt::panic!("evaluation failed: {}", e),
            }
            next += period;
            Mono::delay_until(next).await;
        }
        let r = plant.report(HOST_RETURN);
        defmt::info!(
            "{} steps, return {} (host {}), upright for the last {} steps, worst evaluation {} cycles",
            r.steps,
            r.total,
            r.host,
            r.upright,
            r.worst_cycles
        );
        if r.pass {
            defmt::info!("PASS");
        } else {
            defmt::error!("FAIL");
        }
    }
}
