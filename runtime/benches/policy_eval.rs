//! `cargo bench -p lawer-runtime`: one f32 policy evaluation of the pendulum fixtures at
//! M = 256, 1024 and 4096 support points (`fixtures/budgets/pendulum-mM.lawer`, written by `lawer
//! fixtures`), the indexed evaluation beside the exhaustive one (every support point, libm
//! `exp`: the format-1 runtime's algorithm) in the same run, with their ratio. The states are
//! the snapshot's own support states, where a controller spends its time.

use lawer_runtime::Policy;
use std::hint::black_box;
use std::time::Instant;

fn best_of_five(evals: usize, mut f: impl FnMut(usize)) -> f64 {
    for i in 0..evals.min(64) {
        f(i);
    }
    let mut best = f64::INFINITY;
    for _ in 0..5 {
        let t = Instant::now();
        for i in 0..evals {
            f(i);
        }
        best = best.min(t.elapsed().as_secs_f64() / evals as f64);
    }
    best
}

fn main() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../fixtures");
    println!("policy evaluation (f32, pendulum, S = 2, A = 1), best of 5 runs");
    println!(
        "{:>6} {:>16} {:>16} {:>8} {:>14} {:>10}",
        "M", "exhaustive us", "indexed us", "ratio", "points read", "RAM bytes"
    );
    for m in [256, 1024, 4096] {
        let path = dir.join(format!("budgets/pendulum-m{m}.lawer"));
        let bytes = std::fs::read(&path)
            .unwrap_or_else(|e| panic!("{}: {e} (run `lawer fixtures`)", path.display()));
        let p = Policy::<2, 1>::load(&bytes).expect("fixture loads");
        let states: Vec<[f32; 2]> = (0..p.support_len())
            .filter_map(|j| p.support_point(j).map(|s| s.state))
            .collect();
        let n = states.len();
        let read: usize = states
            .iter()
            .map(|s| p.evaluate_traced(s).map(|(_, t)| t.points).unwrap_or(0))
            .sum();
        let exhaustive = best_of_five((400_000 / m).max(100), |i| {
            black_box(p.evaluate_exhaustive(black_box(&states[i % n])).unwrap());
        });
        let indexed = best_of_five((4_000_000 / m).max(1000), |i| {
            black_box(p.evaluate(black_box(&states[i % n])).unwrap());
        });
        println!(
            "{m:>6} {:>16.2} {:>16.2} {:>8.1} {:>14.1} {:>10}",
            exhaustive * 1e6,
            indexed * 1e6,
            exhaustive / indexed,
            read as f64 / n as f64,
            Policy::<2, 1>::ram_bytes()
        );
    }
}
