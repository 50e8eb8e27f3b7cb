//! The plant as a learner touches it. Every call of a task's dynamics during training goes
//! through a [`View`] of one [`Plant`], which counts the step in the plant's ledger under
//! what it was for ([`Use`]), and, with [`PlantNoise`], perturbs it as a physical plant
//! would: Gaussian noise on the applied action and jitter on the start.
//!
//! The ledger is what a result cost on a real plant: steps that enter the history (`data`),
//! exploration-free episodes that judge a policy (`evaluation`), steps that learn about the
//! plant without entering the history (`probes`: a catch's probes, the episodes that choose
//! kernels), steps spent only on reporting (`report`: held-out starts, diagnostics; they never
//! influence learning), and `resets`: the plant set to a state that is not a task start (a
//! physical acrobot cannot be put upright with chosen velocities).
//!
//! The noise is a hash of the noise seed and the bits of the state and action: the same seed
//! gives the same run whatever the thread count, and runs of one policy from one start see
//! the same noise (with start jitter, every episode starts elsewhere).

use lawer_shared::angle::wrap;
use lawer_shared::task::Step;
use lawer_shared::{Task, TaskId};
use serde::{Deserialize, Serialize};
use std::sync::atomic::{AtomicU64, Ordering};

/// What a plant step was spent on.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Use {
    /// A step whose transition enters the history.
    Data,
    /// An exploration-free episode that judges a policy.
    Evaluation,
    /// A step that learns about the plant without entering the history.
    Probe,
    /// A step spent on reporting only.
    Report,
}

impl Use {
    fn slot(self) -> usize {
        match self {
            Use::Data => 0,
            Use::Evaluation => 1,
            Use::Probe => 2,
            Use::Report => 3,
        }
    }
}

/// Plant steps by use, and resets.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
pub struct PlantSteps {
    /// Steps whose transitions entered the history.
    pub data: u64,
    /// Steps of exploration-free episodes that judged a policy.
    pub evaluation: u64,
    /// Steps that learnt about the plant without entering the history.
    pub probes: u64,
    /// Steps spent on reporting only (held-out starts, diagnostics).
    pub report: u64,
    /// Times the plant was set to a state other than a task start.
    pub resets: u64,
}

impl PlantSteps {
    /// The steps learning cost: data, evaluation and probes (not the reporting).
    pub fn learning(&self) -> u64 {
        self.data + self.evaluation + self.probes
    }

    /// The sum of two ledgers' steps.
    pub fn plus(&self, other: &PlantSteps) -> PlantSteps {
        PlantSteps {
            data: self.data + other.data,
            evaluation: self.evaluation + other.evaluation,
            probes: self.probes + other.probes,
            report: self.report + other.report,
            resets: self.resets + other.resets,
        }
    }

    /// The steps taken since `earlier`, a reading of the same ledger.
    pub fn since(&self, earlier: &PlantSteps) -> PlantSteps {
        PlantSteps {
            data: self.data - earlier.data,
            evaluation: self.evaluation - earlier.evaluation,
            probes: self.probes - earlier.probes,
            report: self.report - earlier.report,
            resets: self.resets - earlier.resets,
        }
    }
}

/// A noisy plant (`--plant-noise`): the applied action is `clip(a + torque * bound * n)`
/// with `n ~ N(0, 1)` per action dim and `bound` that dim's largest absolute bound, and every
/// start's angle dims are moved by `N(0, start_jitter^2)` (radians; tasks without angles are
/// not jittered). The transition records the commanded action, as a controller would.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct PlantNoise {
    /// Standard deviation of the action noise, as a fraction of the action bound.
    pub torque: f64,
    /// Standard deviation of the start's angles, in radians.
    pub start_jitter: f64,
    /// Seed of the noise (the run's seed unless told otherwise).
    pub seed: u64,
}

/// SplitMix64's finaliser: a bijection of `u64` that mixes every bit.
fn mix(mut z: u64) -> u64 {
    z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
    z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
    z ^ (z >> 31)
}

/// A hash of `seed` and the bits of `values`.
fn hash(seed: u64, values: impl Iterator<Item = f64>) -> u64 {
    values.fold(mix(seed ^ 0x6A09_E667_F3BC_C908), |h, v| {
        mix(h ^ v.to_bits())
    })
}

/// A standard normal sample from the hash `h` and the stream `k` (Box-Muller).
fn normal(h: u64, k: u64) -> f64 {
    let a = mix(h ^ mix(2 * k + 1));
    let b = mix(a ^ 0x9E37_79B9_7F4A_7C15);
    let unit = |x: u64| ((x >> 11) as f64 + 0.5) / (1u64 << 53) as f64;
    (-2.0 * unit(a).ln()).sqrt() * (std::f64::consts::TAU * unit(b)).cos()
}

/// A task's plant with its ledger and noise.
pub struct Plant<'a, T> {
    task: &'a T,
    noise: Option<PlantNoise>,
    counts: [AtomicU64; 5],
}

impl<'a, T> Plant<'a, T> {
    /// The plant of `task`, noise-free when `noise` is `None`.
    pub fn new(task: &'a T, noise: Option<PlantNoise>) -> Self {
        Plant {
            task,
            noise,
            counts: Default::default(),
        }
    }

    /// The task behind the plant, for what needs no plant step (bounds, starts, dims).
    pub fn task(&self) -> &'a T {
        self.task
    }

    /// The noise, if any.
    pub fn noise(&self) -> Option<PlantNoise> {
        self.noise
    }

    /// The plant seen for `use_`: its steps are counted there.
    pub fn view(&self, use_: Use) -> View<'_, 'a, T> {
        View { plant: self, use_ }
    }

    /// Counts `n` resets (the plant set to states other than a task start).
    pub fn note_resets(&self, n: u64) {
        self.counts[4].fetch_add(n, Ordering::Relaxed);
    }

    /// The ledger so far.
    pub fn steps(&self) -> PlantSteps {
        let c = |k: usize| self.counts[k].load(Ordering::Relaxed);
        PlantSteps {
            data: c(0),
            evaluation: c(1),
            probes: c(2),
            report: c(3),
            resets: c(4),
        }
    }
}

/// The plant seen for one [`Use`]: a [`Task`] whose steps are counted and perturbed.
pub struct View<'p, 'a, T> {
    plant: &'p Plant<'a, T>,
    use_: Use,
}

impl<T> View<'_, '_, T> {
    /// A start of an episode at `base` (a task start): with start jitter, moved by a
    /// deterministic draw for `salt` (distinct per episode).
    pub fn start<const S: usize, const A: usize>(&self, base: [f64; S], salt: u64) -> [f64; S]
    where
        T: Task<S, A>,
    {
        let Some(noise) = self.plant.noise.filter(|n| n.start_jitter > 0.0) else {
            return base;
        };
        let h = hash(noise.seed ^ mix(salt ^ 0x5A17), base.iter().copied());
        let mask = self.plant.task.angle_mask();
        std::array::from_fn(|k| match mask[k] {
            true => wrap(base[k] + noise.start_jitter * normal(h, k as u64)),
            false => base[k],
        })
    }
}

impl<T: Task<S, A>, const S: usize, const A: usize> Task<S, A> for View<'_, '_, T> {
    fn id(&self) -> TaskId {
        self.plant.task.id()
    }
    fn angle_mask(&self) -> [bool; S] {
        self.plant.task.angle_mask()
    }
    fn action_low(&self) -> [f64; A] {
        self.plant.task.action_low()
    }
    fn action_high(&self) -> [f64; A] {
        self.plant.task.action_high()
    }
    fn episode_steps(&self) -> usize {
        self.plant.task.episode_steps()
    }
    fn gamma(&self) -> f64 {
        self.plant.task.gamma()
    }
    fn fixed_start(&self) -> [f64; S] {
        self.plant.task.fixed_start()
    }
    fn random_start(&self, uniform: &[f64; S]) -> [f64; S] {
        self.plant.task.random_start(uniform)
    }
    fn step(&self, s: &[f64; S], a: &[f64; A]) -> Step<S> {
        self.plant.counts[self.use_.slot()].fetch_add(1, Ordering::Relaxed);
        let task = self.plant.task;
        match self.plant.noise.filter(|n| n.torque > 0.0) {
            None => task.step(s, a),
            Some(noise) => {
                let h = hash(noise.seed, s.iter().chain(a.iter()).copied());
                let (lo, hi) = (task.action_low(), task.action_high());
                let applied: [f64; A] = std::array::from_fn(|k| {
                    let bound = lo[k].abs().max(hi[k].abs());
                    a[k] + noise.torque * bound * normal(h, k as u64)
                });
                task.step(s, &task.clip_action(&applied))
            }
        }
    }
    fn at_goal(&self, s: &[f64; S]) -> bool {
        self.plant.task.at_goal(s)
    }
    fn set_point(&self) -> Option<[f64; S]> {
        self.plant.task.set_point()
    }
    fn forbidden(&self, s: &[f64; S]) -> bool {
        self.plant.task.forbidden(s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use lawer_shared::pendulum::Pendulum;

    #[test]
    fn steps_are_counted_by_use_and_noise_is_deterministic_and_unbiased() {
        let task = Pendulum::STANDARD;
        let plant = Plant::new(&task, None);
        let s = [0.3, -0.1];
        assert_eq!(
            plant.view(Use::Data).step(&s, &[1.0]),
            task.step(&s, &[1.0])
        );
        plant.view(Use::Report).step(&s, &[1.0]);
        plant.view(Use::Report).step(&s, &[1.0]);
        plant.note_resets(3);
        let got = plant.steps();
        assert_eq!(
            (got.data, got.evaluation, got.probes, got.report),
            (1, 0, 0, 2)
        );
        assert_eq!((got.resets, got.learning()), (3, 1));

        let noise = PlantNoise {
            torque: 0.02,
            start_jitter: 0.05,
            seed: 7,
        };
        let noisy = Plant::new(&task, Some(noise));
        let v = noisy.view(Use::Data);
        assert_eq!(v.step(&s, &[1.0]), v.step(&s, &[1.0]), "deterministic");
        assert_ne!(v.step(&s, &[1.0]), task.step(&s, &[1.0]), "perturbed");
        // The jitter's sample moments over many salts.
        let draws: Vec<f64> = (0..4000)
            .map(|salt| v.start::<2, 1>(task.fixed_start(), salt)[0])
            .map(|x| lawer_shared::angle::wrap(x - task.fixed_start()[0]))
            .collect();
        let mean = draws.iter().sum::<f64>() / draws.len() as f64;
        let sd = (draws.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / 4000.0).sqrt();
        assert!(mean.abs() < 0.005, "mean {mean}");
        assert!((sd - 0.05).abs() < 0.004, "sd {sd}");
        assert_eq!(v.start::<2, 1>([0.0, 0.0], 1)[1], 0.0, "velocities stay");
    }
}
