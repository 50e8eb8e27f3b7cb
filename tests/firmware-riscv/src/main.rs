//! lawer firmware on RISC-V: the fixed-point pendulum fixture (`fixtures/quantized/`, `lawer
//! compact --quantize`) validated and evaluated in place by `lawer-runtime`'s
//! `QuantizedPolicy` on an rv32imac core without an FPU (QEMU `virt`), flying the simulated
//! pendulum (`lawer-shared`'s dynamics, f64 in software) for one episode from the bottom.
//!
//! Reports over semihosting the return against the host's on the same snapshot, and the
//! instructions per policy evaluation (`minstret` under `qemu -icount shift=0`); exits with
//! success only if the return is within 1e-3 relative of the host's and the pendulum ends
//! upright.
#![no_std]
#![no_main]

use core::cell::Cell;
use lawer_runtime::controller::{run_episode, Evaluate, DEFAULT_SUPPORT_THRESHOLD};
use lawer_runtime::{EvalError, PolicyOutput, QuantizedPolicy, Trace};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::Task;
use riscv::register::minstret;
use semihosting::{println, process};

/// The fixed-point fixture, in the image.
static SNAPSHOT: &[u8] = include_bytes!("../../../fixtures/quantized/pendulum.lawer");
/// The return the host runtime gets on it (written by `lawer fixtures`).
static HOST_RETURN: &str = include_str!("../../../fixtures/quantized/pendulum.return.txt");

/// The policy with the instructions its evaluations retired.
struct Counted<'p> {
    policy: &'p QuantizedPolicy<'p, 2, 1>,
    instructions: Cell<u64>,
    evaluations: Cell<u64>,
}

impl Evaluate<2, 1> for Counted<'_> {
    fn evaluate_traced(
        &self,
        state: &[f32; 2],
    ) -> Result<(PolicyOutput<f32, 1>, Trace), EvalError> {
        let t0 = minstret::read();
        let out = self.policy.evaluate_traced(state);
        let spent = minstret::read().wrapping_sub(t0) as u64;
        self.instructions.set(self.instructions.get() + spent);
        self.evaluations.set(self.evaluations.get() + 1);
        out
    }

    fn content_digest(&self) -> [u8; 32] {
        self.policy.content_digest()
    }
}

#[riscv_rt::entry]
fn main() -> ! {
    let t0 = minstret::read();
    let policy = match QuantizedPolicy::<2, 1>::load(SNAPSHOT) {
        Ok(p) => p,
        Err(e) => {
            println!("lawer-firmware-riscv: snapshot rejected: {}", e);
            process::exit(1)
        }
    };
    let load = minstret::read().wrapping_sub(t0);
    let counted = Counted {
        policy: &policy,
        instructions: Cell::new(0),
        evaluations: Cell::new(0),
    };
    let task = Pendulum::STANDARD;
    let episode = match run_episode(
        &counted,
        &task,
        task.fixed_start(),
        task.episode_steps(),
        DEFAULT_SUPPORT_THRESHOLD,
    ) {
        Ok(e) => e,
        Err(e) => {
            println!("lawer-firmware-riscv: evaluation failed: {}", e);
            process::exit(1)
        }
    };
    let host: f64 = HOST_RETURN.trim().parse().unwrap_or(f64::NAN);
    let rel = libm_abs(episode.total_return - host) / libm_abs(host);
    let per_eval = counted.instructions.get() / counted.evaluations.get().max(1);
    println!(
        "lawer-firmware-riscv: fixed-point return {:.6} (host {:.6}, relative difference {} ppb), upright for the last {} steps",
        episode.total_return,
        host,
        (rel * 1e9 + 0.5) as u64,
        episode.steps_at_goal_at_end
    );
    println!(
        "lawer-firmware-riscv: support points {}, snapshot {} bytes, policy RAM {} bytes, instructions to load {}, per policy evaluation {} (minstret under -icount shift=0)",
        policy.support_len(),
        SNAPSHOT.len(),
        core::mem::size_of::<QuantizedPolicy<'_, 2, 1>>(),
        load,
        per_eval
    );
    if rel <= 1e-3 && episode.steps_at_goal_at_end >= 25 {
        println!("lawer-firmware-riscv: PASS");
        process::exit(0)
    }
    println!("lawer-firmware-riscv: FAIL");
    process::exit(1)
}

fn libm_abs(x: f64) -> f64 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

#[panic_handler]
fn panic(_: &core::panic::PanicInfo) -> ! {
    println!("lawer-firmware-riscv: FAIL: panic");
    process::exit(1)
}
