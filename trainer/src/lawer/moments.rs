//! Eq. 14's weighted sums from per-point products, for state kernels without angles.
//!
//! Eq. 14 at query `s_q` is the ridge regression of `Q_{k+1}(j)` on `[1, z_j]` with weights
//! `c_j = w_j(s_q) u_j`, where `z_j = sqrt(D) (s_j - s_q)`. When no state component is an angle,
//! `z_j = y_j - y_q` with `y = sqrt(D) s`, so the regression needs only the sums
//! `sum c`, `sum c y`, `sum c y y^T`, `sum c Q`, `sum c y Q` over the neighbours
//! ([`RawMoments`], centred at `y_q` afterwards). Those are kernel-weighted sums of the
//! per-point products `u_j [1, y_j, y_j y_j^T, Q_j, y_j Q_j]`, formed once per FQI iteration
//! ([`MomentFeatures::products`]); each (query, neighbour) pair then costs one multiply-add
//! per product and no division ([`MomentFeatures::value`]), where
//! [`super::awr_value`] makes a Welford update with two divisions. The two agree to
//! rounding (test below); angle tasks (pendulum, acrobot) keep `awr_value`, since a wrapped
//! difference is not a difference of per-point coordinates.
//!
//! The coordinates `y` are centred on the data's mean, so the raw sums lose at most about
//! one digit (the neighbourhoods are a few kernel widths across).

use super::ValueBound;
use crate::params::LawerParams;
use lawer_shared::kernel::Kernel;
use lawer_shared::ridge::RawMoments;

/// Products per point for `S` state dimensions: `1 + S + S(S+1)/2 + 1 + S`.
pub const fn width(s: usize) -> usize {
    2 + 2 * s + s * (s + 1) / 2
}

/// The scaled, centred coordinates of an FQI run's data points and queries.
#[derive(Clone, Debug)]
pub struct MomentFeatures<const S: usize> {
    points: Vec<[f64; S]>,
    queries: Vec<[f64; S]>,
}

impl<const S: usize> MomentFeatures<S> {
    /// The coordinates `sqrt(D) (s - mean)` of `points` and `queries`; `None` when a state
    /// component is an angle or `S` is above 6 (then eq. 14 takes the Welford path).
    pub fn new(kernel: &Kernel<f64, S>, points: &[[f64; S]], queries: &[[f64; S]]) -> Option<Self> {
        if S == 0 || S > 6 || kernel.angle.iter().any(|&a| a) || points.is_empty() {
            return None;
        }
        let mut mean = [0.0; S];
        for p in points {
            for k in 0..S {
                mean[k] += p[k];
            }
        }
        for m in &mut mean {
            *m /= points.len() as f64;
        }
        let scaled = |s: &[f64; S]| kernel.scaled_difference(s, &mean);
        Some(MomentFeatures {
            points: points.iter().map(scaled).collect(),
            queries: queries.iter().map(scaled).collect(),
        })
    }

    /// The per-point products `u_j [1, y_j, upper(y_j y_j^T), Q_j, Q_j y_j]`, `width(S)` per
    /// point, for the relative weights `u` and Q-values `q` of the data points.
    pub fn products(&self, u: &[f64], q: &[f64]) -> Vec<f64> {
        let k = width(S);
        let mut out = vec![0.0; self.points.len() * k];
        for ((row, y), (&u, &q)) in out
            .chunks_exact_mut(k)
            .zip(&self.points)
            .zip(u.iter().zip(q))
        {
            let mut at = 0;
            let mut put = |v: f64| {
                row[at] = v;
                at += 1;
            };
            put(u);
            for a in 0..S {
                put(u * y[a]);
            }
            for a in 0..S {
                for b in a..S {
                    put(u * y[a] * y[b]);
                }
            }
            put(u * q);
            for a in 0..S {
                put(u * q * y[a]);
            }
        }
        out
    }

    /// Eq. 14 at query `query` from its neighbour list (indices and kernel weights), the
    /// [`MomentFeatures::products`] of this iteration and the data's Q-values `q`: the same
    /// value as [`super::awr_value`] up to rounding. `None` without weight.
    pub fn value(
        &self,
        params: &LawerParams,
        products: &[f64],
        q: &[f64],
        query: usize,
        (index, weight): (&[u32], &[f64]),
    ) -> Option<f64> {
        let pairs = index.iter().zip(weight);
        let b = ValueBound::new(params.bound_weight);
        let (sums, bound) = match width(S) {
            5 => unpack::<S, 5>(weighted_sums(products, q, pairs, b)),
            9 => unpack::<S, 9>(weighted_sums(products, q, pairs, b)),
            14 => unpack::<S, 14>(weighted_sums(products, q, pairs, b)),
            20 => unpack::<S, 20>(weighted_sums(products, q, pairs, b)),
            27 => unpack::<S, 27>(weighted_sums(products, q, pairs, b)),
            _ => unpack::<S, 35>(weighted_sums(products, q, pairs, b)),
        };
        let fit = sums
            .centred_at(self.queries.get(query)?)
            .solve(params.ridge_v)?;
        Some(bound.apply(fit.intercept[0]))
    }
}

/// `sum_j w_j products_j` over the pairs, and eq. 14's bound over them.
/// `K` is a constant so that the sums stay in registers.
#[inline]
fn weighted_sums<'a, const K: usize>(
    products: &[f64],
    q: &[f64],
    pairs: impl Iterator<Item = (&'a u32, &'a f64)>,
    mut bound: ValueBound,
) -> ([f64; K], ValueBound) {
    let mut acc = [0.0; K];
    for (&j, &w) in pairs {
        let j = j as usize;
        let Some(row) = products.get(j * K..(j + 1) * K) else {
            continue;
        };
        for (a, p) in acc.iter_mut().zip(row) {
            *a += w * p;
        }
        if let Some(&qj) = q.get(j) {
            bound.see(w, qj);
        }
    }
    (acc, bound)
}

/// The flat sums of [`MomentFeatures::products`]' layout as [`RawMoments`].
fn unpack<const S: usize, const K: usize>(
    (acc, bound): ([f64; K], ValueBound),
) -> (RawMoments<f64, S, 1>, ValueBound) {
    let mut m = RawMoments {
        w: acc[0],
        wx: [0.0; S],
        wy: [0.0; 1],
        wxx: [[0.0; S]; S],
        wxy: [[0.0; 1]; S],
    };
    let mut at = 1;
    for a in 0..S {
        m.wx[a] = acc[at];
        at += 1;
    }
    for a in 0..S {
        for b in a..S {
            m.wxx[a][b] = acc[at];
            m.wxx[b][a] = acc[at];
            at += 1;
        }
    }
    m.wy[0] = acc[at];
    at += 1;
    for a in 0..S {
        m.wxy[a][0] = acc[at];
        at += 1;
    }
    (m, bound)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::lawer::awr_value;
    use crate::params::LawerParams;

    #[test]
    fn the_layout_width_matches_the_products() {
        for (s, k) in [(1, 5), (2, 9), (3, 14), (4, 20), (5, 27), (6, 35)] {
            assert_eq!(width(s), k);
        }
    }

    fn check<const S: usize>(seed: u64) {
        use rand::{Rng, SeedableRng};
        let mut rng = rand::rngs::StdRng::seed_from_u64(seed);
        let n = 300;
        let points: Vec<[f64; S]> = (0..n)
            .map(|_| std::array::from_fn(|_| rng.gen_range(0.0..1.0)))
            .collect();
        let queries: Vec<[f64; S]> = (0..10)
            .map(|_| std::array::from_fn(|_| rng.gen_range(0.0..1.0)))
            .collect();
        let u: Vec<f64> = (0..n).map(|_| rng.gen_range(0.0..1.0)).collect();
        let q: Vec<f64> = (0..n).map(|_| rng.gen_range(-5.0..0.0)).collect();
        let kernel = Kernel::from_bandwidth(&[6.0; S], [false; S]);
        let features = MomentFeatures::new(&kernel, &points, &queries).unwrap();
        let params = LawerParams::default();
        let products = features.products(&u, &q);
        for (z, query) in queries.iter().enumerate() {
            let (index, weight): (Vec<u32>, Vec<f64>) = (0..n as u32)
                .map(|j| (j, kernel.weight(&points[j as usize], query)))
                .filter(|&(_, w)| w >= 1e-3)
                .unzip();
            let fast = features
                .value(&params, &products, &q, z, (&index, &weight))
                .unwrap();
            let reference = awr_value::<S>(
                &params,
                index.iter().zip(&weight).map(|(&j, &w)| {
                    let j = j as usize;
                    (w, u[j], kernel.scaled_difference(&points[j], query), q[j])
                }),
            )
            .unwrap();
            assert!(
                (fast - reference).abs() < 1e-11 * (1.0 + reference.abs()),
                "S {S}: {fast} against {reference}"
            );
        }
        assert!(features
            .value(&params, &products, &q, 0, (&[], &[]))
            .is_none());
    }

    #[test]
    fn the_sums_give_the_welford_value_of_eq_14() {
        check::<2>(1);
        check::<4>(2);
        check::<6>(3);
    }

    #[test]
    fn angle_kernels_keep_the_welford_path() {
        let kernel = Kernel::from_bandwidth(&[1.0, 1.0], [true, false]);
        assert!(MomentFeatures::new(&kernel, &[[0.0, 0.0]], &[[0.0, 0.0]]).is_none());
    }
}
