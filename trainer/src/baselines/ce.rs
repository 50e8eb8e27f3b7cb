//! Cross-entropy maximisation over actions (paper section 5, the CE baselines): `n_CE`
//! samples, the `e_CE` best kept, `k_CE` rounds, starting from uniform samples in the bounds.

use rand::Rng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Distribution, StandardNormal};

/// Settings of the cross-entropy search.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct CrossEntropy {
    /// Samples per round `n_CE`.
    pub samples: usize,
    /// Elite samples refitted per round `e_CE`.
    pub elite: usize,
    /// Rounds `k_CE` (the first draws uniformly in the bounds).
    pub rounds: usize,
}

impl CrossEntropy {
    /// The paper's settings: `n_CE = 10 / 25 / 64` for 1- / 2- / 3-D actions,
    /// `e_CE = 0.3 n_CE` (rounded up), `k_CE = 3`.
    pub fn paper(action_dims: usize) -> Self {
        let samples = match action_dims {
            0 | 1 => 10,
            2 => 25,
            _ => 64,
        };
        CrossEntropy {
            samples,
            elite: (samples * 3).div_ceil(10),
            rounds: 3,
        }
    }

    /// The best action found for `f` within `[low, high]` and its value.
    pub fn maximise<const A: usize>(
        &self,
        low: &[f64; A],
        high: &[f64; A],
        rng: &mut ChaCha8Rng,
        f: impl Fn(&[f64; A]) -> f64,
    ) -> ([f64; A], f64) {
        let mut best = (
            std::array::from_fn(|k| 0.5 * (low[k] + high[k])),
            f64::NEG_INFINITY,
        );
        let mut mean = [0.0; A];
        let mut std = [0.0; A];
        let mut scored: Vec<(f64, [f64; A])> = Vec::with_capacity(self.samples);
        for round in 0..self.rounds {
            scored.clear();
            for _ in 0..self.samples {
                let a: [f64; A] = std::array::from_fn(|k| {
                    if round == 0 {
                        rng.gen_range(low[k]..=high[k])
                    } else {
                        let z: f64 = StandardNormal.sample(rng);
                        (mean[k] + std[k] * z).clamp(low[k], high[k])
                    }
                });
                scored.push((f(&a), a));
            }
            scored.sort_by(|x, y| y.0.total_cmp(&x.0));
            if scored[0].0 > best.1 {
                best = (scored[0].1, scored[0].0);
            }
            let elite = &scored[..self.elite.clamp(1, scored.len())];
            for k in 0..A {
                let m = elite.iter().map(|(_, a)| a[k]).sum::<f64>() / elite.len() as f64;
                let v =
                    elite.iter().map(|(_, a)| (a[k] - m).powi(2)).sum::<f64>() / elite.len() as f64;
                mean[k] = m;
                std[k] = v.sqrt().max(1e-3 * (high[k] - low[k]));
            }
        }
        best
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;

    #[test]
    fn paper_settings() {
        assert_eq!(
            CrossEntropy::paper(1),
            CrossEntropy {
                samples: 10,
                elite: 3,
                rounds: 3
            }
        );
        assert_eq!(CrossEntropy::paper(2).elite, 8);
        assert_eq!(CrossEntropy::paper(3).samples, 64);
    }

    #[test]
    fn finds_the_maximum_of_a_smooth_function_within_the_bounds() {
        let mut rng = ChaCha8Rng::seed_from_u64(1);
        let ce = CrossEntropy::paper(2);
        let f = |a: &[f64; 2]| -(a[0] - 0.7).powi(2) - (a[1] + 0.2).powi(2);
        let (a, v) = ce.maximise(&[-1.0, -1.0], &[1.0, 1.0], &mut rng, f);
        assert!(
            (a[0] - 0.7).abs() < 0.15 && (a[1] + 0.2).abs() < 0.15,
            "{a:?}"
        );
        assert_eq!(v, f(&a));
        // A maximum outside the bounds is found on the boundary.
        let (a, _) = ce.maximise(&[-1.0, -1.0], &[1.0, 1.0], &mut rng, |a| a[0] + a[1]);
        assert!(
            a[0] > 0.8 && a[1] > 0.8 && a[0] <= 1.0 && a[1] <= 1.0,
            "{a:?}"
        );
    }
}
