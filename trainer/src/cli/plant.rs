//! The plant flags `lawer train` and `lawer experiment` share: a noisy plant and the
//! held-out reporting starts ([`crate::plant`], [`crate::starts::held_out_starts`]).

use super::plumbing;
use crate::plant::PlantNoise;

/// `--plant-noise`, `--start-jitter`, `--held-out`.
#[derive(clap::Args, Debug, Clone, Copy)]
pub struct PlantArgs {
    /// A noisy plant: Gaussian noise on the applied action with this standard deviation, as
    /// a fraction of the action bound (e.g. 0.02), deterministic per seed.
    #[arg(long, value_parser = plumbing::non_negative)]
    pub plant_noise: Option<f64>,
    /// Start jitter: the standard deviation (radians) of every start's angles (default 0.05
    /// with --plant-noise, else none).
    #[arg(long, value_parser = plumbing::non_negative)]
    pub start_jitter: Option<f64>,
    /// Held-out starts per collection: the held policy's mean return from that many random
    /// starts of a stream of their own, for reporting only (counted as report steps).
    #[arg(long)]
    pub held_out: Option<usize>,
}

impl PlantArgs {
    /// The start jitter these flags ask for (0.05 rad by default with plant noise).
    pub fn jitter(&self) -> Option<f64> {
        self.start_jitter
            .or(self.plant_noise.filter(|n| *n > 0.0).map(|_| 0.05))
    }

    /// The noise of a run with `seed`, if any.
    pub fn noise(&self, seed: u64) -> Option<PlantNoise> {
        let (torque, start_jitter) = (
            self.plant_noise.unwrap_or(0.0),
            self.jitter().unwrap_or(0.0),
        );
        (torque > 0.0 || start_jitter > 0.0).then_some(PlantNoise {
            torque,
            start_jitter,
            seed,
        })
    }
}
