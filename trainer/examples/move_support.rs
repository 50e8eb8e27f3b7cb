//! Test tooling for golden self-tests (tests/firmware/selftest.sh): writes a copy of an `f32`
//! snapshot, any shape, with one support point's action moved by a fraction of its range (away
//! from the nearer bound), re-encoded with a valid frame: a different policy that loads.
//!
//! ```sh
//! cargo run -p lawer-trainer --example move_support -- IN OUT [POINT [COMPONENT [FRACTION]]]
//! ```
//! (defaults: point 0, component 0, fraction 1e-3).

use lawer_trainer::policy::LawerPolicy;
use lawer_trainer::tasks::{dispatch_dims, DimsJob};

struct Move {
    bytes: Vec<u8>,
    point: usize,
    component: usize,
    fraction: f64,
}

impl DimsJob for Move {
    type Output = Result<Vec<u8>, String>;
    fn run<const S: usize, const A: usize, const SA: usize>(self) -> Self::Output {
        let mut p = LawerPolicy::<S, A>::from_snapshot(&self.bytes).map_err(|e| e.to_string())?;
        let (lo, hi) = (p.params.action_low, p.params.action_high);
        let k = self.component;
        let point = p
            .support
            .get_mut(self.point)
            .ok_or("no such support point")?;
        let a = point.action.get_mut(k).ok_or("no such action component")?;
        let step = self.fraction * (hi[k] - lo[k]);
        *a += if *a > 0.5 * (lo[k] + hi[k]) {
            -step
        } else {
            step
        };
        p.try_snapshot().map_err(|e| e.to_string())
    }
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    if args.len() < 2 {
        eprintln!("usage: move_support IN OUT [POINT [COMPONENT [FRACTION]]]");
        std::process::exit(2);
    }
    let num = |i: usize, d: f64| args.get(i).map_or(d, |s| s.parse().expect("a number"));
    let bytes = std::fs::read(&args[0]).expect("read IN");
    let (_, s, a) = lawer_trainer::snapshot::shape(&bytes).expect("an f32 snapshot");
    let job = Move {
        bytes,
        point: num(2, 0.0) as usize,
        component: num(3, 0.0) as usize,
        fraction: num(4, 1e-3),
    };
    match dispatch_dims(s, a, job).unwrap_or_else(|_| Err("unsupported dims".into())) {
        Ok(out) => std::fs::write(&args[1], out).expect("write OUT"),
        Err(e) => {
            eprintln!("move_support: {e}");
            std::process::exit(2);
        }
    }
}
