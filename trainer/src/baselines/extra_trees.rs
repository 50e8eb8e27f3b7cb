//! Extremely randomised trees (Geurts, Ernst & Wehenkel 2006), the Q regressor of
//! tree-based FQI (Ernst et al. 2005) and of the CE-Tree baseline: `M` trees, each split
//! the best of `K` random cuts (one per input, uniform between the node's min and max),
//! nodes with fewer than `n_min` samples (or constant outputs) are leaves.

use rand::seq::SliceRandom;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Settings of the ensemble.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ExtraTreesConfig {
    /// Trees `M`.
    pub trees: usize,
    /// Random cuts tried per node `K` (`None`: the number of inputs).
    pub k: Option<usize>,
    /// Smallest node that is split `n_min`.
    pub n_min: usize,
}

impl Default for ExtraTreesConfig {
    /// The paper's: `M = 20`, `K` = number of inputs, `n_min = 2`.
    fn default() -> Self {
        ExtraTreesConfig {
            trees: 20,
            k: None,
            n_min: 2,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq)]
enum Node {
    Leaf(f64),
    Split {
        input: usize,
        cut: f64,
        left: u32,
        right: u32,
    },
}

/// One tree in a flat node list (root first).
#[derive(Clone, Debug, PartialEq)]
struct Tree {
    nodes: Vec<Node>,
}

impl Tree {
    fn predict<const N: usize>(&self, x: &[f64; N]) -> f64 {
        let mut i = 0;
        loop {
            match self.nodes[i] {
                Node::Leaf(v) => return v,
                Node::Split {
                    input,
                    cut,
                    left,
                    right,
                } => i = if x[input] < cut { left } else { right } as usize,
            }
        }
    }
}

/// A fitted ensemble over `N` inputs.
#[derive(Clone, Debug, PartialEq)]
pub struct ExtraTrees<const N: usize> {
    trees: Vec<Tree>,
}

fn mean(ix: &[u32], y: &[f64]) -> f64 {
    ix.iter().map(|&i| y[i as usize]).sum::<f64>() / ix.len() as f64
}

/// Sum of squares about the mean (the node's variance times its size).
fn sse(ix: &[u32], y: &[f64]) -> f64 {
    let m = mean(ix, y);
    ix.iter().map(|&i| (y[i as usize] - m).powi(2)).sum()
}

fn grow<const N: usize>(
    config: &ExtraTreesConfig,
    x: &[[f64; N]],
    y: &[f64],
    rng: &mut ChaCha8Rng,
) -> Tree {
    let k = config.k.unwrap_or(N).clamp(1, N);
    let mut nodes = vec![Node::Leaf(0.0)];
    let mut order: Vec<u32> = (0..x.len() as u32).collect();
    // (node, start, end) ranges of `order` still to grow.
    let mut stack = vec![(0usize, 0usize, order.len())];
    let mut inputs: Vec<usize> = (0..N).collect();
    while let Some((node, lo, hi)) = stack.pop() {
        let ix = &order[lo..hi];
        let leaf = Node::Leaf(mean(ix, y));
        let y0 = y[ix[0] as usize];
        if ix.len() < config.n_min.max(2) || ix.iter().all(|&i| y[i as usize] == y0) {
            nodes[node] = leaf;
            continue;
        }
        inputs.shuffle(rng);
        let mut best: Option<(f64, usize, f64)> = None;
        let mut tried = 0;
        for &d in inputs.iter() {
            if tried == k {
                break;
            }
            let (mn, mx) = ix
                .iter()
                .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &i| {
                    let v = x[i as usize][d];
                    (a.min(v), b.max(v))
                });
            if mx <= mn {
                continue; // constant in this node: not a candidate
            }
            tried += 1;
            let cut = rng.gen_range(mn..mx);
            let (l, r): (Vec<u32>, Vec<u32>) = ix.iter().partition(|&&i| x[i as usize][d] < cut);
            if l.is_empty() || r.is_empty() {
                continue;
            }
            let score = sse(&l, y) + sse(&r, y);
            if best.is_none_or(|(s, _, _)| score < s) {
                best = Some((score, d, cut));
            }
        }
        let Some((_, d, cut)) = best else {
            nodes[node] = leaf;
            continue;
        };
        let slice = &mut order[lo..hi];
        slice.sort_by_key(|&i| x[i as usize][d] >= cut);
        let mid = lo + slice.iter().filter(|&&i| x[i as usize][d] < cut).count();
        let (left, right) = (nodes.len(), nodes.len() + 1);
        nodes.push(Node::Leaf(0.0));
        nodes.push(Node::Leaf(0.0));
        nodes[node] = Node::Split {
            input: d,
            cut,
            left: left as u32,
            right: right as u32,
        };
        stack.push((right, mid, hi));
        stack.push((left, lo, mid));
    }
    Tree { nodes }
}

impl<const N: usize> ExtraTrees<N> {
    /// Grows the ensemble on `(x_i, y_i)`; tree `t` draws from its own stream of `seed`, so
    /// the result does not depend on the thread count.
    pub fn fit(config: &ExtraTreesConfig, x: &[[f64; N]], y: &[f64], seed: u64) -> Self {
        assert_eq!(x.len(), y.len(), "one target per input");
        assert!(!x.is_empty(), "no data");
        let trees = (0..config.trees.max(1))
            .into_par_iter()
            .map(|t| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed ^ ((t as u64 + 1) << 40));
                grow(config, x, y, &mut rng)
            })
            .collect();
        ExtraTrees { trees }
    }

    /// The ensemble mean at `x`.
    pub fn predict(&self, x: &[f64; N]) -> f64 {
        self.trees.iter().map(|t| t.predict(x)).sum::<f64>() / self.trees.len() as f64
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fits_a_smooth_function_and_interpolates_between_samples() {
        let mut rng = ChaCha8Rng::seed_from_u64(4);
        let f = |x: &[f64; 2]| (3.0 * x[0]).sin() + x[1] * x[1];
        let x: Vec<[f64; 2]> = (0..2000)
            .map(|_| [rng.gen_range(-1.0..1.0), rng.gen_range(-1.0..1.0)])
            .collect();
        let y: Vec<f64> = x.iter().map(f).collect();
        let et = ExtraTrees::fit(&ExtraTreesConfig::default(), &x, &y, 9);
        // Fully grown trees reproduce the training data exactly.
        assert!((et.predict(&x[17]) - y[17]).abs() < 1e-12);
        let test: Vec<[f64; 2]> = (0..500)
            .map(|_| [rng.gen_range(-0.9..0.9), rng.gen_range(-0.9..0.9)])
            .collect();
        let rmse = (test
            .iter()
            .map(|x| (et.predict(x) - f(x)).powi(2))
            .sum::<f64>()
            / test.len() as f64)
            .sqrt();
        assert!(rmse < 0.08, "rmse {rmse}");
        assert_eq!(et, ExtraTrees::fit(&ExtraTreesConfig::default(), &x, &y, 9));
    }
}
