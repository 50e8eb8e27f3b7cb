//! Exact-model planning on the acrobot ([`lawer_lab::planner`], docs/acrobot.md): whether a
//! controller that knows the plant meets the success criterion at all.
//!
//! ```text
//! cargo run --release -p lawer-lab --example plan -- swing [--seeds N] [OPTIONS]
//! cargo run --release -p lawer-lab --example plan -- hold RADIUS [OPTIONS]
//! ```
//!
//! `swing` plans from the hanging start with seeds 1..=N and prints, per seed, the return,
//! the largest angle deviation over the episode's last tenth and whether the criterion is met.
//! `hold` plans from 20 rest starts with both angles in `[-RADIUS, RADIUS]` and counts the
//! starts held over the last tenth. OPTIONS (defaults: the configuration of docs/acrobot.md):
//! `--horizon 50 --samples 1024 --iterations 8 --spread 1 --block 3 --penalty 30 --weight 20
//! --margin 10 --catch 0.3` (`--catch 0`: no LQR feedback).

use anyhow::{bail, Context};
use lawer_lab::planner::{plan, Catch, Cem, Plan};
use lawer_lab::upright::linearise;
use lawer_shared::acrobot::Acrobot;
use lawer_shared::Task;
use lawer_trainer::experiment::succeeded;
use std::collections::BTreeMap;

/// The upright LQR weighting of the catch (docs/acrobot.md's second).
const WEIGHTING: ([f64; 4], f64) = ([1.0, 1.0, 0.1, 0.1], 0.005);

fn main() -> anyhow::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let (mode, rest) = args.split_first().context("swing or hold")?;
    let mut positional = Vec::new();
    let mut options = BTreeMap::new();
    let mut it = rest.iter();
    while let Some(a) = it.next() {
        if let Some(key) = a.strip_prefix("--") {
            let value: f64 = it.next().context("a value")?.parse()?;
            options.insert(key.to_string(), value);
        } else {
            positional.push(a.parse::<f64>()?);
        }
    }
    let mut get = |key: &str, default: f64| options.remove(key).unwrap_or(default);
    let samples = get("samples", 1024.0) as usize;
    let cem = Cem {
        horizon: get("horizon", 50.0) as usize,
        samples,
        elites: (samples / 10).max(1),
        iterations: get("iterations", 8.0) as usize,
        spread: get("spread", 1.0),
        block: get("block", 3.0) as usize,
        hold_penalty: get("penalty", 30.0),
        hold_weight: get("weight", 20.0),
        margin: get("margin", 10.0) as usize,
    };
    let radius = get("catch", 0.3);
    let seeds = get("seeds", 10.0) as u64;
    if let Some(key) = options.keys().next() {
        bail!("unknown option --{key}");
    }
    let task = Acrobot;
    let catch = if radius > 0.0 {
        let k = linearise(&task, 1e-6)
            .lqr_gain(&WEIGHTING.0, WEIGHTING.1)
            .context("an LQR gain")?;
        Some(Catch {
            gain: [std::array::from_fn(|j| k[(0, j)])],
            radius,
        })
    } else {
        None
    };
    println!("{cem:?}, catch radius {radius}");
    match (mode.as_str(), positional.as_slice()) {
        ("swing", []) => {
            let mut met = 0;
            for seed in 1..=seeds {
                let t0 = std::time::Instant::now();
                let p = plan(&task, task.fixed_start(), &cem, catch.as_ref(), seed);
                let (dev, ok) = judge(&task, &p);
                met += usize::from(ok);
                println!(
                    "seed {seed}: return {:.2}, largest deviation over the last tenth {dev:.3} rad, criterion {}, {:.1} s",
                    p.ret,
                    if ok { "met" } else { "missed" },
                    t0.elapsed().as_secs_f64()
                );
            }
            println!("met on {met} of {seeds} seeds");
        }
        ("hold", [r]) => {
            let count = 20;
            let mut held = 0;
            for i in 0..count {
                let start = [r * halton(i + 1, 2), r * halton(i + 1, 3), 0.0, 0.0];
                let p = plan(&task, start, &cem, catch.as_ref(), i as u64 + 1);
                held += usize::from(judge(&task, &p).1);
            }
            println!("radius {r}: {held} of {count} rest starts held over the last tenth");
        }
        _ => bail!("usage: plan swing [OPTIONS] | plan hold RADIUS [OPTIONS]"),
    }
    Ok(())
}

/// The largest angle deviation over the last tenth of the episode's states, and whether the
/// trainer's success criterion holds (the final state after the last action is not judged,
/// as in an experiment's trajectory).
fn judge(task: &Acrobot, p: &Plan<4, 1>) -> (f64, bool) {
    let states = &p.states[..task.episode_steps()];
    let dev = states[states.len() - states.len() / 10..]
        .iter()
        .map(|s| s[0].abs().max(s[1].abs()))
        .fold(0.0f64, f64::max);
    (dev, succeeded(task, states))
}

/// The `i`-th point of the base-`b` van der Corput sequence, mapped to `[-1, 1]`.
fn halton(mut i: usize, b: usize) -> f64 {
    let (mut f, mut x) = (1.0, 0.0);
    while i > 0 {
        f /= b as f64;
        x += f * (i % b) as f64;
        i /= b;
    }
    2.0 * x - 1.0
}
