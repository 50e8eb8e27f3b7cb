//! The Q regressor of the CE-Net baseline: a multilayer perceptron with two hidden layers of
//! ten tanh units and a linear output, trained full-batch with Rprop (iRprop-, Igel &
//! Huesken 2000) on the squared error, as in Riedmiller's neural fitted Q iteration.
//! Inputs and targets are standardised with the training data's mean and std.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Hidden units per layer.
pub const HIDDEN: usize = 10;

/// Settings of the net and its training.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NetConfig {
    /// Full-batch Rprop epochs (the paper's 600).
    pub epochs: usize,
}

impl Default for NetConfig {
    fn default() -> Self {
        NetConfig { epochs: 600 }
    }
}

/// Flat parameter layout: `w1 (H x N), b1 (H), w2 (H x H), b2 (H), w3 (H), b3`.
fn param_count(n: usize) -> usize {
    HIDDEN * n + HIDDEN + HIDDEN * HIDDEN + HIDDEN + HIDDEN + 1
}

/// A trained net over `N` inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct Net<const N: usize> {
    params: Vec<f64>,
    x_mean: [f64; N],
    x_std: [f64; N],
    y_mean: f64,
    y_std: f64,
}

/// Forward pass; with `grad`, adds `d(0.5 e^2)/d params` for target `t` and returns `e`.
fn forward<const N: usize>(p: &[f64], x: &[f64; N], grad: Option<(&mut [f64], f64)>) -> f64 {
    let (w1, rest) = p.split_at(HIDDEN * N);
    let (b1, rest) = rest.split_at(HIDDEN);
    let (w2, rest) = rest.split_at(HIDDEN * HIDDEN);
    let (b2, rest) = rest.split_at(HIDDEN);
    let (w3, b3) = rest.split_at(HIDDEN);
    let mut h1 = [0.0; HIDDEN];
    for j in 0..HIDDEN {
        let mut a = b1[j];
        for i in 0..N {
            a += w1[j * N + i] * x[i];
        }
        h1[j] = a.tanh();
    }
    let mut h2 = [0.0; HIDDEN];
    for j in 0..HIDDEN {
        let mut a = b2[j];
        for i in 0..HIDDEN {
            a += w2[j * HIDDEN + i] * h1[i];
        }
        h2[j] = a.tanh();
    }
    let out = b3[0] + (0..HIDDEN).map(|j| w3[j] * h2[j]).sum::<f64>();
    let Some((g, target)) = grad else {
        return out;
    };
    let e = out - target;
    let (g1, rest) = g.split_at_mut(HIDDEN * N);
    let (gb1, rest) = rest.split_at_mut(HIDDEN);
    let (g2, rest) = rest.split_at_mut(HIDDEN * HIDDEN);
    let (gb2, rest) = rest.split_at_mut(HIDDEN);
    let (g3, gb3) = rest.split_at_mut(HIDDEN);
    gb3[0] += e;
    let mut d2 = [0.0; HIDDEN];
    for j in 0..HIDDEN {
        g3[j] += e * h2[j];
        d2[j] = e * w3[j] * (1.0 - h2[j] * h2[j]);
    }
    let mut d1 = [0.0; HIDDEN];
    for j in 0..HIDDEN {
        gb2[j] += d2[j];
        for i in 0..HIDDEN {
            g2[j * HIDDEN + i] += d2[j] * h1[i];
            d1[i] += d2[j] * w2[j * HIDDEN + i];
        }
    }
    for i in 0..HIDDEN {
        let d = d1[i] * (1.0 - h1[i] * h1[i]);
        gb1[i] += d;
        for k in 0..N {
            g1[i * N + k] += d * x[k];
        }
    }
    e
}

/// Chunks of the batch whose gradients are summed in order (deterministic on any number of
/// threads).
const CHUNK: usize = 512;

impl<const N: usize> Net<N> {
    /// Trains a fresh net (weights uniform in `+-0.5`, from `seed`) on `(x_i, y_i)`.
    pub fn fit(config: &NetConfig, x: &[[f64; N]], y: &[f64], seed: u64) -> Self {
        assert_eq!(x.len(), y.len(), "one target per input");
        assert!(!x.is_empty(), "no data");
        let n = x.len() as f64;
        let x_mean: [f64; N] = std::array::from_fn(|k| x.iter().map(|v| v[k]).sum::<f64>() / n);
        let x_std: [f64; N] = std::array::from_fn(|k| {
            let v = x.iter().map(|v| (v[k] - x_mean[k]).powi(2)).sum::<f64>() / n;
            v.sqrt().max(1e-9)
        });
        let y_mean = y.iter().sum::<f64>() / n;
        let y_std = (y.iter().map(|v| (v - y_mean).powi(2)).sum::<f64>() / n)
            .sqrt()
            .max(1e-9);
        let xs: Vec<[f64; N]> = x
            .iter()
            .map(|v| std::array::from_fn(|k| (v[k] - x_mean[k]) / x_std[k]))
            .collect();
        let ys: Vec<f64> = y.iter().map(|v| (v - y_mean) / y_std).collect();
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        let count = param_count(N);
        let mut params: Vec<f64> = (0..count).map(|_| rng.gen_range(-0.5..0.5)).collect();
        let (eta_plus, eta_minus, step_max, step_min) = (1.2f64, 0.5f64, 50.0f64, 1e-6f64);
        let mut step = vec![0.1f64; count];
        let mut last = vec![0.0; count];
        for _ in 0..config.epochs {
            let parts: Vec<Vec<f64>> = xs
                .par_chunks(CHUNK)
                .zip(ys.par_chunks(CHUNK))
                .map(|(xc, yc)| {
                    let mut g = vec![0.0; count];
                    for (xi, yi) in xc.iter().zip(yc) {
                        forward(&params, xi, Some((&mut g, *yi)));
                    }
                    g
                })
                .collect();
            let mut grad = vec![0.0; count];
            for part in parts {
                for (g, p) in grad.iter_mut().zip(part) {
                    *g += p;
                }
            }
            for i in 0..count {
                let sign = grad[i] * last[i];
                if sign > 0.0 {
                    step[i] = (step[i] * eta_plus).min(step_max);
                } else if sign < 0.0 {
                    step[i] = (step[i] * eta_minus).max(step_min);
                    grad[i] = 0.0; // iRprop-: no step after a sign change
                }
                params[i] -= grad[i].signum() * step[i] * (grad[i] != 0.0) as u8 as f64;
                last[i] = grad[i];
            }
        }
        Net {
            params,
            x_mean,
            x_std,
            y_mean,
            y_std,
        }
    }

    /// The net's output at `x`, in the targets' units.
    pub fn predict(&self, x: &[f64; N]) -> f64 {
        let xs: [f64; N] = std::array::from_fn(|k| (x[k] - self.x_mean[k]) / self.x_std[k]);
        self.y_mean + self.y_std * forward(&self.params, &xs, None)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn gradient_matches_finite_differences() {
        let mut rng = ChaCha8Rng::seed_from_u64(2);
        let p: Vec<f64> = (0..param_count(3))
            .map(|_| rng.gen_range(-0.5..0.5))
            .collect();
        let x = [0.3, -0.7, 1.1];
        let t = 0.4;
        let mut g = vec![0.0; p.len()];
        forward(&p, &x, Some((&mut g, t)));
        for i in [0, 7, 35, 60, p.len() - 1] {
            let h = 1e-6;
            let mut q = p.clone();
            q[i] += h;
            let up = 0.5 * (forward(&q, &x, None) - t).powi(2);
            q[i] -= 2.0 * h;
            let down = 0.5 * (forward(&q, &x, None) - t).powi(2);
            assert!((g[i] - (up - down) / (2.0 * h)).abs() < 1e-6, "param {i}");
        }
    }

    #[test]
    fn rprop_fits_a_smooth_function() {
        let mut rng = ChaCha8Rng::seed_from_u64(5);
        let f = |x: &[f64; 2]| (2.0 * x[0]).sin() * 3.0 + x[1] + 10.0;
        let x: Vec<[f64; 2]> = (0..800)
            .map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)])
            .collect();
        let y: Vec<f64> = x.iter().map(f).collect();
        let net = Net::fit(&NetConfig { epochs: 300 }, &x, &y, 1);
        let rmse = (x
            .iter()
            .map(|v| (net.predict(v) - f(v)).powi(2))
            .sum::<f64>()
            / x.len() as f64)
            .sqrt();
        assert!(rmse < 0.1, "rmse {rmse}");
    }
}
