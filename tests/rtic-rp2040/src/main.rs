//! Reference integration of lawer on a Cortex-M0+ board, the RP2040 (Raspberry Pi Pico), in
//! RTIC 2, with the fixed-point policy docs/firmware.md recommends for cores without an FPU:
//! the snapshot (`lawer compact --quantize`) lives in flash, is validated once in `init`,
//! checked against its golden vectors (`lawer golden`, `lawer_runtime::selftest`) and held as
//! a local (`'static`) resource of a control task that runs at 20 Hz (the pendulum's step,
//! 50 ms) on the RP2040 TIMER monotonic. The M0+ has no DWT cycle counter: each evaluation is
//! timed with SysTick, free-running at the 125 MHz core clock (24 bits, so up to 134 ms).
//! Logs go out over defmt-rtt (`probe-rs run` prints them).
//!
//! The plant is `lawer-board-plant`'s simulated pendulum behind a sensor read and an
//! actuator write: on a rig, `sensor()` becomes the encoder read and `actuate()` the motor
//! driver's PWM duty, and nothing else changes.
//!
//! Build inputs (`build.sh` makes them): `LAWER_BOARD_SNAPSHOT` (a 2x1 fixed-point pendulum
//! snapshot, default the fixture), `LAWER_BOARD_GOLDEN` (its `golden.rs`) and
//! `LAWER_BOARD_RETURN` (the host's return on it, `lawer run`).
#![no_std]
#![no_main]

use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use defmt_rtt as _;
use lawer_board_plant::SimulatedPendulum;
use lawer_runtime::{selftest, QuantizedPolicy};
use panic_probe as _;
use rp2040_hal::{self as hal, pac};
use rtic_monotonics::fugit::ExtU64;
use rtic_monotonics::rp2040::prelude::*;

include!(env!("LAWER_BOARD_GOLDEN"));

rp2040_timer_monotonic!(Mono);

/// The second-stage boot loader for the Pico's W25Q080 flash.
#[link_section = ".boot2"]
#[used]
static BOOT2: [u8; 256] = rp2040_boot2::BOOT_LOADER_W25Q080;

/// The Pico's crystal.
const XOSC_HZ: u32 = 12_000_000;
/// The snapshot, in flash.
static SNAPSHOT: &[u8] = include_bytes!(env!("LAWER_BOARD_SNAPSHOT"));
/// The host's return on it.
static HOST_RETURN: &str = include_str!(env!("LAWER_BOARD_RETURN"));

/// Cycles since `start` on SysTick counting down from its 24-bit reload.
fn elapsed(start: u32) -> u32 {
    start.wrapping_sub(SYST::get_current()) & 0x00ff_ffff
}

#[rtic::app(device = rp2040_hal::pac, dispatchers = [SW0_IRQ])]
mod app {
    use super::*;

    #[shared]
    struct Shared {}

    #[local]
    struct Local {
        policy: QuantizedPolicy<'static, 2, 1>,
    }

    #[init]
    fn init(cx: init::Context) -> (Shared, Local) {
        // SAFETY: before anything takes a critical section. rp2040-hal's critical sections
        // take hardware spinlock 31, which survives a soft or debugger reset: one held at the
        // reset would deadlock the first log or spawn (rp2040-hal's `sio` docs).
        unsafe { hal::sio::spinlock_reset() };
        let mut device: pac::Peripherals = cx.device;
        let mut watchdog = hal::Watchdog::new(device.WATCHDOG);
        // The core at 125 MHz; the watchdog's tick drives the TIMER at 1 MHz.
        if hal::clocks::init_clocks_and_plls(
            XOSC_HZ,
            device.XOSC,
            device.CLOCKS,
            device.PLL_SYS,
            device.PLL_USB,
            &mut device.RESETS,
            &mut watchdog,
        )
        .is_err()
        {
            defmt::panic!("the clocks did not start");
        }
        Mono::start(device.TIMER, &device.RESETS);
        let mut syst = cx.core.SYST;
        syst.set_clock_source(SystClkSource::Core);
        syst.set_reload(0x00ff_ffff);
        syst.clear_current();
        syst.enable_counter();
        let policy = match QuantizedPolicy::<2, 1>::load(SNAPSHOT) {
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
        let period = u64::from(SimulatedPendulum::period_ms()).millis();
        let mut plant = SimulatedPendulum::new();
        let mut next = Mono::now();
        while !plant.finished() {
            let c0 = SYST::get_current();
            let out = cx.local.policy.evaluate(&plant.sensor());
            plant.timed(elapsed(c0));
            match out {
                Ok(o) => plant.actuate(o.mean[0]),
                Err(e) => defmt::panic!("evaluation failed: {}", e),
            }
            next += period;
            Mono::delay_until(next).await;
        }
        let r = plant.report(HOST_RETURN);
        defmt::info!(
            "{} steps, return {} (host {}), upright for the last {} steps, worst evaluation {} cycles (SysTick)",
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
