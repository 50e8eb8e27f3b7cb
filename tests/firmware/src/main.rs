//! lawer firmware: a pendulum snapshot in flash (the fixture, or the one `LAWER_FIXTURE`
//! names at build time), validated and evaluated in place by `lawer-runtime`, flies the
//! simulated pendulum (`lawer-shared`'s dynamics) for one episode from the bottom: once with
//! the indexed evaluation, once with the exhaustive reference.
//!
//! Reports over semihosting: both returns, the low-support steps, the footprint figures
//! (stack high-water mark by stack painting, instructions per policy evaluation counted with
//! SysTick under `qemu -icount shift=0`, calibrated against a loop of known length), and
//! exits with success only if the pendulum ends upright, the return matches the host's
//! `lawer run` on the same snapshot within 1e-3 relative, and the exhaustive evaluation's
//! return within 1e-2. It logs the snapshot's content digest (its identity).
//!
//! With the `sweep` feature it then runs the worst-case sweep (`sweep.rs`): the loader's worst
//! case (cells visited, support points read) against over 10,000 states in and far from the
//! data, each evaluation timed on its own, and the largest against the documented instruction
//! bound (`sweep::COSTS`); a failed check fails the firmware. It is test scaffolding, left out
//! of the firmware whose footprint is reported (footprint.sh builds both).
//!
//! With the `quantized` feature it flies the fixed-point copy of the snapshot instead
//! (`fixtures/quantized/`, `QuantizedPolicy`: integer arithmetic per support point, for
//! cores without an FPU) and checks its return against the host's on the same snapshot
//! (1e-3) and the f32 policy's (2%).
//!
//! With the `signed` feature it flies the signed fixture (`fixtures/signed/`) instead, usable
//! only after `Policy::load_signed` verified it against the public key compiled in; it first
//! checks that the unsigned fixture, one signed by another key and one changed after signing
//! are each refused with their own error, and reports the verification's instructions.
#![no_std]
#![no_main]

use core::sync::atomic::{AtomicU32, Ordering};
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m_rt::{entry, exception};
use cortex_m_semihosting::{debug, hprintln};
use lawer_runtime::controller::DEFAULT_SUPPORT_THRESHOLD;
use lawer_runtime::{EvalError, Policy, PolicyOutput};
use lawer_shared::pendulum::Pendulum;
use lawer_shared::{episode, Task};

#[cfg(feature = "sweep")]
mod sweep;

/// The snapshot, in flash (build.rs copies the chosen fixture into OUT_DIR).
static SNAPSHOT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/policy.lawer"));
/// The return the host runtime gets on it (written by `lawer fixtures`).
static HOST_RETURN: &str = include_str!(concat!(env!("OUT_DIR"), "/policy.return.txt"));
/// The paint pattern of the unused stack.
const PAINT: u32 = 0xDEAD_BEEF;
/// How far the indexed evaluation's return may sit from the exhaustive one's, relative.
const INDEX_TOLERANCE: f64 = 1e-2;

static SYSTICK_WRAPS: AtomicU32 = AtomicU32::new(0);

#[exception]
fn SysTick() {
    // Load and store, not fetch_add: ARMv6-M (Cortex-M0) has no atomic read-modify-write,
    // and only this handler writes the counter.
    SYSTICK_WRAPS.store(
        SYSTICK_WRAPS.load(Ordering::Relaxed).wrapping_add(1),
        Ordering::Relaxed,
    );
}

const RELOAD: u32 = 0x00FF_FFFF;

/// SysTick ticks since start (the counter counts down from RELOAD and wraps).
#[inline(never)]
fn ticks() -> u64 {
    loop {
        let before = SYSTICK_WRAPS.load(Ordering::Relaxed);
        let current = cortex_m::peripheral::SYST::get_current();
        if SYSTICK_WRAPS.load(Ordering::Relaxed) == before {
            return before as u64 * (RELOAD as u64 + 1) + (RELOAD - current) as u64;
        }
    }
}

extern "C" {
    static mut __sheap: u32;
    static _stack_start: u32;
}

/// Paints the free stack (from the end of .bss/.data up to a little below the current stack
/// pointer) with `PAINT`.
#[inline(never)]
fn paint_stack() {
    let sp = cortex_m::register::msp::read() as usize;
    let mut p = core::ptr::addr_of_mut!(__sheap) as usize;
    while p < sp - 64 {
        // SAFETY: the region between the end of static data and the live stack is unused RAM.
        unsafe { core::ptr::write_volatile(p as *mut u32, PAINT) };
        p += 4;
    }
}

/// Bytes of stack ever used: from the stack top down to the lowest overwritten paint word.
fn stack_high_water() -> usize {
    let top = core::ptr::addr_of!(_stack_start) as usize;
    let mut p = core::ptr::addr_of_mut!(__sheap) as usize;
    // SAFETY: reads of the painted region, which lies inside RAM.
    while p < top && unsafe { core::ptr::read_volatile(p as *const u32) } == PAINT {
        p += 4;
    }
    top - p
}

/// A loop of exactly `2 * n` instructions (`subs` + `bne` per turn) for calibrating ticks.
#[inline(never)]
fn known_loop(n: u32) {
    // SAFETY: pure register arithmetic.
    unsafe {
        core::arch::asm!(
            "1:",
            "subs {0}, #1",
            "bne 1b",
            inout(reg) n => _,
            options(nomem, nostack)
        );
    }
}

/// Parses `[-]digits[.digits]` (what `lawer fixtures` writes) without pulling in core's
/// general float parser, which would cost kilobytes of flash.
fn parse_return(s: &str) -> Option<f64> {
    let s = s.trim();
    let (neg, digits) = match s.strip_prefix('-') {
        Some(rest) => (true, rest),
        None => (false, s),
    };
    let (int, frac) = digits.split_once('.').unwrap_or((digits, ""));
    if int.is_empty() || int.len() > 15 || frac.len() > 15 {
        return None;
    }
    let mut x = 0.0f64;
    for c in int.bytes() {
        x = x * 10.0 + f64::from(c.checked_sub(b'0').filter(|d| *d < 10)?);
    }
    let mut scale = 0.1;
    for c in frac.bytes() {
        x += scale * f64::from(c.checked_sub(b'0').filter(|d| *d < 10)?);
        scale *= 0.1;
    }
    Some(if neg { -x } else { x })
}

/// `x` with `decimals` digits after the point, formatted with integer arithmetic only (core's
/// float formatting would cost kilobytes of flash).
struct Fixed(f64, u32);

impl core::fmt::Display for Fixed {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        let Fixed(x, decimals) = *self;
        if !x.is_finite() || x.abs() >= 1e15 {
            return f.write_str("nan-or-huge");
        }
        let scale = 10u64.pow(decimals);
        let scaled = (x.abs() * scale as f64 + 0.5) as u64;
        let sign = if x < 0.0 && scaled != 0 { "-" } else { "" };
        if decimals == 0 {
            write!(f, "{sign}{scaled}")
        } else {
            write!(
                f,
                "{sign}{}.{:0width$}",
                scaled / scale,
                scaled % scale,
                width = decimals as usize
            )
        }
    }
}

/// A relative difference in parts per billion, as an integer.
fn ppb(x: f64) -> u64 {
    if x < 1e9 {
        (x * 1e9 + 0.5) as u64
    } else {
        u64::MAX
    }
}

#[entry]
fn main() -> ! {
    paint_stack();
    let mut cp = cortex_m::Peripherals::take().unwrap();
    cp.SYST.set_clock_source(SystClkSource::Core);
    cp.SYST.set_reload(RELOAD);
    cp.SYST.clear_current();
    cp.SYST.enable_interrupt();
    cp.SYST.enable_counter();
    // The counter starts at 0 and reloads on its first tick; wait for that reload, which is
    // not a wrap.
    while cortex_m::peripheral::SYST::get_current() == 0 {}

    // Calibration: ticks of 2,000,000 known instructions.
    let t0 = ticks();
    known_loop(1_000_000);
    let calib_ticks = (ticks() - t0).max(1);
    let instr_per_tick = 2_000_000.0 / calib_ticks as f64;
    hprintln!(
        "lawer-firmware: calibration {} ticks for 2,000,000 instructions",
        calib_ticks
    );

    // The fixed-point firmware flies its own snapshot and exits there.
    #[cfg(feature = "quantized")]
    quantized::fly_fixed_point(instr_per_tick);
    let policy = match load(instr_per_tick) {
        Ok(p) => p,
        Err(e) => {
            hprintln!("lawer-firmware: snapshot rejected: {}", e);
            exit(debug::EXIT_FAILURE)
        }
    };
    let digest = policy.content_digest();
    hprintln!("lawer-firmware: content digest {}", Hex(&digest));
    let task = Pendulum::STANDARD;
    let steps = task.episode_steps();
    let indexed = fly(&task, |s| policy.evaluate(s));
    let exhaustive = fly(&task, |s| policy.evaluate_exhaustive(s));
    let (fl, reference) = match (indexed, exhaustive) {
        (Ok(a), Ok(b)) => (a, b),
        (Err(e), _) | (_, Err(e)) => {
            hprintln!("lawer-firmware: evaluation failed: {}", e);
            exit(debug::EXIT_FAILURE)
        }
    };
    let (total, state, at_goal_run, low_support) =
        (fl.total, fl.state, fl.at_goal_run, fl.low_support);
    let instructions = fl.eval_ticks as f64 * instr_per_tick / steps as f64;
    let exhaustive_instructions = reference.eval_ticks as f64 * instr_per_tick / steps as f64;
    let expected = parse_return(HOST_RETURN).unwrap_or(f64::NAN);
    let rel = libm_abs(total - expected) / libm_abs(expected);
    let upright = at_goal_run >= 25;
    let rel_index = libm_abs(total - reference.total) / libm_abs(reference.total);
    hprintln!(
        "lawer-firmware: return {} (host {}, relative difference {} ppb)",
        Fixed(total, 6),
        Fixed(expected, 6),
        ppb(rel)
    );
    hprintln!(
        "lawer-firmware: low-support steps {}, final state [{}, {}], upright for the last {} steps",
        low_support,
        Fixed(state[0], 4),
        Fixed(state[1], 4),
        at_goal_run
    );
    hprintln!(
        "lawer-firmware: exhaustive evaluation: return {} (indexed differs by {} ppb), instructions per evaluation {}",
        Fixed(reference.total, 6),
        ppb(rel_index),
        Fixed(exhaustive_instructions, 0)
    );
    hprintln!(
        "lawer-firmware: support points {}, policy RAM {} bytes (snapshot read in place from flash), stack high-water {} bytes",
        policy.support_len(),
        Policy::<2, 1>::ram_bytes(),
        stack_high_water()
    );
    hprintln!(
        "lawer-firmware: instructions per policy evaluation {} (SysTick under -icount shift=0, {} instructions per tick; instructions, not cycles)",
        Fixed(instructions, 0),
        Fixed(instr_per_tick, 2)
    );
    let worst_ok = worst_case_sweep(&policy, instr_per_tick);
    let index_ok = rel_index <= INDEX_TOLERANCE;
    if upright && rel <= 1e-3 && index_ok && worst_ok {
        hprintln!("lawer-firmware: PASS");
        exit(debug::EXIT_SUCCESS)
    } else {
        hprintln!(
            "lawer-firmware: FAIL (upright: {}, return within 1e-3 of the host: {}, within 1e-2 of the exhaustive evaluation: {}, worst-case sweep: {})",
            upright,
            rel <= 1e-3,
            index_ok,
            worst_ok
        );
        exit(debug::EXIT_FAILURE)
    }
}

/// The worst-case sweep of the f32 policy over its index's grid (feature `sweep`): `true` if
/// it passed.
#[cfg(feature = "sweep")]
fn worst_case_sweep(policy: &Policy<'_, 2, 1>, instr_per_tick: f64) -> bool {
    let grid = policy.grid();
    let spans = core::array::from_fn(|k| sweep::Span {
        origin: grid.origin[k],
        width: grid.width[k],
        count: grid.count[k],
    });
    sweep::check(
        |budget| policy.worst_case(budget),
        &spans,
        &sweep::F32,
        instr_per_tick,
        |s| {
            policy
                .evaluate_traced(s)
                .map(|(out, trace)| core::hint::black_box((out, trace)).1)
        },
    )
}

/// Without the `sweep` feature there is no sweep to fail.
#[cfg(not(feature = "sweep"))]
fn worst_case_sweep(_: &Policy<'_, 2, 1>, _: f64) -> bool {
    true
}

/// The fixed-point copy of the snapshot, flown instead of the f32 one (feature `quantized`).
#[cfg(feature = "quantized")]
mod quantized {
    #[cfg(feature = "sweep")]
    use super::sweep;
    use super::{
        debug, exit, fly, hprintln, libm_abs, parse_return, ppb, stack_high_water, Fixed, Hex,
        Pendulum, Task, HOST_RETURN,
    };
    use lawer_runtime::QuantizedPolicy;

    /// The fixed-point snapshot, in flash.
    static SNAPSHOT: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/policy-q.lawer"));
    /// The return the host runtime gets on it.
    static HOST_FIXED_RETURN: &str = include_str!(concat!(env!("OUT_DIR"), "/policy-q.return.txt"));
    /// How far its return may sit from the f32 policy's (the host's `lawer run` on the f32
    /// snapshot it came from), relative: 2%.
    const F32_TOLERANCE: f64 = 0.02;

    /// Loads, flies and reports the fixed-point policy, then exits (it never returns): success
    /// only if it ends upright, within 1e-3 of the host's return on the same snapshot and
    /// within 2% of the f32 policy's return.
    pub fn fly_fixed_point(instr_per_tick: f64) {
        let policy = match QuantizedPolicy::<2, 1>::load(SNAPSHOT) {
            Ok(p) => p,
            Err(e) => {
                hprintln!("lawer-firmware: fixed-point snapshot rejected: {}", e);
                exit(debug::EXIT_FAILURE)
            }
        };
        hprintln!(
            "lawer-firmware: fixed-point snapshot, content digest {}",
            Hex(&policy.content_digest())
        );
        let task = Pendulum::STANDARD;
        let steps = task.episode_steps();
        let fl = match fly(&task, |s| policy.evaluate(s)) {
            Ok(f) => f,
            Err(e) => {
                hprintln!("lawer-firmware: evaluation failed: {}", e);
                exit(debug::EXIT_FAILURE)
            }
        };
        let instructions = fl.eval_ticks as f64 * instr_per_tick / steps as f64;
        let host = parse_return(HOST_FIXED_RETURN).unwrap_or(f64::NAN);
        let f32_host = parse_return(HOST_RETURN).unwrap_or(f64::NAN);
        let rel_host = libm_abs(fl.total - host) / libm_abs(host);
        let rel_f32 = libm_abs(fl.total - f32_host) / libm_abs(f32_host);
        let upright = fl.at_goal_run >= 25;
        hprintln!(
            "lawer-firmware: fixed-point return {} (host {}, relative difference {} ppb), f32 policy {} (differs by {} ppb)",
            Fixed(fl.total, 6),
            Fixed(host, 6),
            ppb(rel_host),
            Fixed(f32_host, 6),
            ppb(rel_f32)
        );
        hprintln!(
            "lawer-firmware: upright for the last {} steps, low-support steps {}",
            fl.at_goal_run,
            fl.low_support
        );
        hprintln!(
            "lawer-firmware: support points {}, snapshot {} bytes, policy RAM {} bytes (read in place from flash), stack high-water {} bytes",
            policy.support_len(),
            SNAPSHOT.len(),
            QuantizedPolicy::<2, 1>::ram_bytes(),
            stack_high_water()
        );
        hprintln!(
            "lawer-firmware: instructions per policy evaluation {} (fixed point; SysTick under -icount shift=0)",
            Fixed(instructions, 0)
        );
        let worst_ok = worst_case_sweep(&policy, instr_per_tick);
        if upright && rel_host <= 1e-3 && rel_f32 <= F32_TOLERANCE && worst_ok {
            hprintln!("lawer-firmware: PASS");
            exit(debug::EXIT_SUCCESS)
        }
        hprintln!(
            "lawer-firmware: FAIL (upright: {}, within 1e-3 of the host: {}, within 2% of f32: {}, worst-case sweep: {})",
            upright,
            rel_host <= 1e-3,
            rel_f32 <= F32_TOLERANCE,
            worst_ok
        );
        exit(debug::EXIT_FAILURE);
    }

    /// The worst-case sweep of the fixed-point policy over the grid of its codes (feature
    /// `sweep`): `true` if it passed.
    #[cfg(feature = "sweep")]
    fn worst_case_sweep(policy: &QuantizedPolicy<'_, 2, 1>, instr_per_tick: f64) -> bool {
        // The grid of the codes: code c stands for [origin + (c - 1/2) step, + step), cell i
        // for codes i * per_cell .. (i + 1) * per_cell.
        let q = policy.payload();
        let spans = core::array::from_fn(|k| {
            let at = |a: &lawer_shared::snapshot::F32s<'_>| a.get(k).unwrap_or(0.0);
            let (step, per_cell) = (at(&q.state_step), q.codes_per_cell.get(k).unwrap_or(1));
            sweep::Span {
                origin: at(&q.state_origin) - 0.5 * step,
                width: step * per_cell as f32,
                count: q.cell_count.get(k).unwrap_or(1),
            }
        });
        sweep::check(
            |budget| policy.worst_case(budget),
            &spans,
            &sweep::FIXED,
            instr_per_tick,
            |s| {
                policy
                    .evaluate_traced(s)
                    .map(|(out, trace)| core::hint::black_box((out, trace)).1)
            },
        )
    }

    /// Without the `sweep` feature there is no sweep to fail.
    #[cfg(not(feature = "sweep"))]
    fn worst_case_sweep(_: &QuantizedPolicy<'_, 2, 1>, _: f64) -> bool {
        true
    }
}

/// The policy the firmware flies: the fixture as it is.
#[cfg(not(feature = "signed"))]
fn load(_: f64) -> Result<Policy<'static, 2, 1>, lawer_runtime::SnapshotError> {
    Policy::load(SNAPSHOT)
}

/// The signed fixture, in flash.
#[cfg(feature = "signed")]
static SIGNED: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/signed-pendulum.lawer"));
/// The fixture signed by another key.
#[cfg(feature = "signed")]
static OTHER_KEY: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/signed-other-key.lawer"));
/// The signed fixture with a payload byte changed and the CRC recomputed.
#[cfg(feature = "signed")]
static TAMPERED: &[u8] = include_bytes!(concat!(env!("OUT_DIR"), "/signed-tampered.lawer"));
/// The public key this firmware trusts (fixtures/signed/test-key.pub).
#[cfg(feature = "signed")]
const TRUSTED_KEY: [u8; 32] = include!(concat!(env!("OUT_DIR"), "/public_key.rs"));

/// The policy the firmware flies: the signed fixture, usable only once verified against
/// [`TRUSTED_KEY`]; the three snapshots it must refuse are refused first, each with its error.
#[cfg(feature = "signed")]
fn load(instr_per_tick: f64) -> Result<Policy<'static, 2, 1>, lawer_runtime::SnapshotError> {
    use lawer_runtime::SnapshotError as E;
    let cases: [(&str, &[u8], E); 3] = [
        ("unsigned", SNAPSHOT, E::Unsigned),
        ("signed by another key", OTHER_KEY, E::SignedByOtherKey),
        ("changed after signing", TAMPERED, E::BadSignature),
    ];
    for (what, bytes, expected) in cases {
        match Policy::<2, 1>::load_signed(bytes, &TRUSTED_KEY) {
            Err(e) if e == expected => {
                hprintln!("lawer-firmware: {} snapshot refused: {}", what, e)
            }
            other => {
                hprintln!(
                    "lawer-firmware: FAIL: {} snapshot gave {:?}, expected {:?}",
                    what,
                    other.err(),
                    expected
                );
                exit(debug::EXIT_FAILURE)
            }
        }
    }
    let t = ticks();
    let policy = Policy::load_signed(SIGNED, &TRUSTED_KEY)?;
    let verify = (ticks() - t) as f64 * instr_per_tick;
    let t = ticks();
    let _ = Policy::<2, 1>::load(SNAPSHOT)?;
    let plain = (ticks() - t) as f64 * instr_per_tick;
    hprintln!(
        "lawer-firmware: signed snapshot verified: load_signed {} instructions (load without signature {}; verification {})",
        Fixed(verify, 0),
        Fixed(plain, 0),
        Fixed(verify - plain, 0)
    );
    Ok(policy)
}

/// Bytes as lowercase hex.
struct Hex<'a>(&'a [u8]);

impl core::fmt::Display for Hex<'_> {
    fn fmt(&self, f: &mut core::fmt::Formatter<'_>) -> core::fmt::Result {
        for b in self.0 {
            write!(f, "{b:02x}")?;
        }
        Ok(())
    }
}

/// One episode's figures.
struct Flight {
    total: f64,
    state: [f64; 2],
    at_goal_run: u32,
    low_support: u32,
    eval_ticks: u64,
}

/// Flies one episode from the bottom with `evaluate` as the policy, timing every evaluation.
fn fly(
    task: &Pendulum,
    evaluate: impl Fn(&[f32; 2]) -> Result<PolicyOutput<f32, 1>, EvalError>,
) -> Result<Flight, EvalError> {
    let mut f = Flight {
        total: 0.0,
        state: task.fixed_start(),
        at_goal_run: 0,
        low_support: 0,
        eval_ticks: 0,
    };
    let (mut eval_ticks, mut low_support) = (0u64, 0u32);
    let act = |state: &[f64; 2]| {
        let s32 = [state[0] as f32, state[1] as f32];
        let t = ticks();
        let out = evaluate(&s32)?;
        eval_ticks += ticks() - t;
        if out.kernel_weight < DEFAULT_SUPPORT_THRESHOLD {
            low_support += 1;
        }
        Ok([out.mean[0] as f64])
    };
    let (mut total, mut at_goal_run) = (0.0f64, 0u32);
    let record = |step: &episode::StepRecord<2, 1>| {
        total += step.reward;
        at_goal_run = if task.at_goal(&step.next) {
            at_goal_run + 1
        } else {
            0
        };
    };
    f.state = episode::run(task, task.fixed_start(), task.episode_steps(), act, record)?;
    f.total = total;
    f.at_goal_run = at_goal_run;
    f.low_support = low_support;
    f.eval_ticks = eval_ticks;
    Ok(f)
}

/// Ends the emulation with `code` (semihosting); waits for interrupts should it return.
fn exit(code: debug::ExitStatus) -> ! {
    debug::exit(code);
    loop {
        cortex_m::asm::wfi();
    }
}

fn libm_abs(x: f64) -> f64 {
    if x < 0.0 {
        -x
    } else {
        x
    }
}

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("lawer-firmware: panic: {}", info);
    exit(debug::EXIT_FAILURE)
}
