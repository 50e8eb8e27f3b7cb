//! `cargo bench -p lawer-runtime`: one f32 policy evaluation at M = 256, 1024 and 4096
//! support points (pendulum dims), as time per evaluation and its ratio to M = 256 measured
//! in the same run, plus the RAM each policy type needs.

use lawer_runtime::Policy;
use lawer_shared::snapshot::{encode, encoded_len, F32s, Payload};
use std::hint::black_box;
use std::time::Instant;

fn snapshot(m: usize) -> Vec<u8> {
    let f = |v: Vec<f32>| -> Vec<u8> { v.into_iter().flat_map(f32::to_le_bytes).collect() };
    let pi = std::f32::consts::PI;
    let states = f((0..m)
        .flat_map(|j| {
            let t = j as f32 / m as f32;
            [-pi + 2.0 * pi * t, 6.0 * (17.0 * t).sin()]
        })
        .collect());
    let actions = f((0..m).map(|j| 4.0 * ((j as f32) * 0.37).sin()).collect());
    let logw = f((0..m).map(|j| ((j % 13) as f32) - 6.0).collect());
    let res = f(vec![0.1; m]);
    let (bw, lo, hi, sig) = (
        f(vec![30.0, 3.0]),
        f(vec![-5.0]),
        f(vec![5.0]),
        f(vec![5.0]),
    );
    let p = Payload {
        task: 1,
        state_dim: 2,
        action_dim: 1,
        angle_mask: 1,
        ridge: 0.01,
        alpha0: 3.0,
        bandwidth: F32s(&bw),
        action_low: F32s(&lo),
        action_high: F32s(&hi),
        sigma_init: F32s(&sig),
        states: F32s(&states),
        actions: F32s(&actions),
        log_weights: F32s(&logw),
        residuals: F32s(&res),
    };
    let mut out = vec![0; encoded_len(&p)];
    encode(&p, &mut out).unwrap();
    out
}

fn time<const M: usize>() -> (f64, usize) {
    let bytes = snapshot(M);
    let mut p = Box::new(Policy::<2, 1, M>::empty());
    p.load_into(&bytes).unwrap();
    let states: Vec<[f32; 2]> = (0..64)
        .map(|i| [i as f32 * 0.1 - 3.0, (i as f32 * 0.7).sin() * 5.0])
        .collect();
    let evals = (2_000_000 / M).max(200);
    // Warm up, then take the best of five runs.
    for s in &states {
        black_box(p.evaluate(black_box(s)).unwrap());
    }
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for i in 0..evals {
            black_box(p.evaluate(black_box(&states[i % states.len()])).unwrap());
        }
        best = best.min(t.elapsed().as_secs_f64() / evals as f64);
    }
    (best, Policy::<2, 1, M>::ram_bytes())
}

fn main() {
    let results = [
        (256, time::<256>()),
        (1024, time::<1024>()),
        (4096, time::<4096>()),
    ];
    let base = results[0].1 .0;
    println!("policy evaluation (f32, S = 2, A = 1), best of 5 runs");
    println!(
        "{:>6} {:>12} {:>14} {:>10} {:>12}",
        "M", "us/eval", "ns/support pt", "vs M=256", "RAM bytes"
    );
    for (m, (t, ram)) in results {
        println!(
            "{m:>6} {:>12.2} {:>14.2} {:>10.2} {ram:>12}",
            t * 1e6,
            t * 1e9 / m as f64,
            t / base
        );
    }
}
