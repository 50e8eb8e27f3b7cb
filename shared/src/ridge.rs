//! Locally weighted ridge regression, the regressor behind eqs. 13, 14 and 15.
//!
//! For a query point, data `(d_j, y_j)` with weights `w_j` are fitted by the affine model
//! `y = b0 + B^T d`, where `d_j` is the scaled difference between data point `j` and the query
//! (so the prediction at the query is the intercept `b0`). The ridge penalises the slopes only
//! (not the intercept) and is proportional to the local weight mass: minimising
//! `sum_j w_j |y_j - b0 - B^T d_j|^2 + kappa (sum_j w_j) |B|^2`. This is the paper's
//! footnote-1 ridge, made invariant to the overall scale of the weights (docs/design.md, prototype
//! findings: an absolute ridge pulls V towards 0 where weights are small).
//!
//! Sums are accumulated with a weighted Welford update (means and centred co-moments), which
//! keeps `f32` accurate, and can be rescaled when the caller changes the weights' reference.

use nalgebra::{RealField, SMatrix, SVector};

/// Accumulator of one local regression with `N` inputs and `O` outputs.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalRidge<T: RealField + Copy, const N: usize, const O: usize> {
    mass: T,
    mean_d: SVector<T, N>,
    mean_y: SVector<T, O>,
    comoment_dd: SMatrix<T, N, N>,
    comoment_dy: SMatrix<T, N, O>,
}

/// The solved local model: `y(d) = intercept + slopes^T d`.
#[derive(Clone, Debug, PartialEq)]
pub struct LocalFit<T: RealField + Copy, const N: usize, const O: usize> {
    /// The prediction at the query (`d = 0`).
    pub intercept: SVector<T, O>,
    /// The slopes `B`.
    pub slopes: SMatrix<T, N, O>,
}

/// The linear smoother of a local fit: `intercept = sum_j coefficient(w_j, d_j) y_j`.
/// This is one row of the hat matrix of eq. 13, which the trainer computes once per FQI run.
#[derive(Clone, Debug, PartialEq)]
pub struct Smoother<T: RealField + Copy, const N: usize> {
    inv_mass: T,
    mean_d: SVector<T, N>,
    g: SVector<T, N>,
}

impl<T: RealField + Copy, const N: usize> Smoother<T, N> {
    /// The hat-matrix coefficient of a data point with weight `w` at scaled difference `d`.
    #[inline]
    pub fn coefficient(&self, w: T, d: &[T; N]) -> T {
        let mut dot = T::zero();
        for k in 0..N {
            dot += self.g[k] * (d[k] - self.mean_d[k]);
        }
        w * self.inv_mass * (T::one() - dot)
    }
}

impl<T: RealField + Copy, const N: usize, const O: usize> Default for LocalRidge<T, N, O> {
    fn default() -> Self {
        Self::new()
    }
}

impl<T: RealField + Copy, const N: usize, const O: usize> LocalRidge<T, N, O> {
    /// An empty accumulator.
    pub fn new() -> Self {
        LocalRidge {
            mass: T::zero(),
            mean_d: SVector::zeros(),
            mean_y: SVector::zeros(),
            comoment_dd: SMatrix::zeros(),
            comoment_dy: SMatrix::zeros(),
        }
    }

    /// An accumulator holding these sums: the weight `mass`, the weighted means of the inputs
    /// and targets and their centred co-moments `sum w (d - mean_d)(d - mean_d)^T` and
    /// `sum w (d - mean_d)(y - mean_y)^T` (what the fixed-point evaluation forms in integers).
    pub fn from_parts(
        mass: T,
        mean_d: [T; N],
        mean_y: [T; O],
        comoment_dd: [[T; N]; N],
        comoment_dy: [[T; O]; N],
    ) -> Self {
        LocalRidge {
            mass,
            mean_d: SVector::from(mean_d),
            mean_y: SVector::from(mean_y),
            comoment_dd: SMatrix::from_fn(|r, c| comoment_dd[r][c]),
            comoment_dy: SMatrix::from_fn(|r, c| comoment_dy[r][c]),
        }
    }

    /// The total weight pushed so far (in the current reference scale).
    pub fn mass(&self) -> T {
        self.mass
    }

    /// The weighted mean of the targets.
    pub fn mean_y(&self) -> SVector<T, O> {
        self.mean_y
    }

    /// Adds one data point with weight `w >= 0`.
    ///
    /// Always inlined: called through a closure with the point passed in memory, the reload
    /// of `d` stalls on store forwarding (a third of the trainer's V step on the puddle
    /// worlds).
    #[inline(always)]
    pub fn push(&mut self, w: T, d: &[T; N], y: &[T; O]) {
        if w <= T::zero() {
            return;
        }
        let new_mass = self.mass + w;
        let f = w / new_mass;
        let c = w * self.mass / new_mass;
        let mut delta_d = [T::zero(); N];
        for k in 0..N {
            delta_d[k] = d[k] - self.mean_d[k];
            self.mean_d[k] += f * delta_d[k];
        }
        let mut delta_y = [T::zero(); O];
        for k in 0..O {
            delta_y[k] = y[k] - self.mean_y[k];
            self.mean_y[k] += f * delta_y[k];
        }
        for r in 0..N {
            let cr = c * delta_d[r];
            for q in 0..N {
                self.comoment_dd[(r, q)] += cr * delta_d[q];
            }
            for q in 0..O {
                self.comoment_dy[(r, q)] += cr * delta_y[q];
            }
        }
        self.mass = new_mass;
    }

    /// Multiplies every weight pushed so far by `factor > 0` (means are unchanged).
    pub fn rescale(&mut self, factor: T) {
        self.mass *= factor;
        self.comoment_dd *= factor;
        self.comoment_dy *= factor;
    }

    /// `(C + kappa I)` where `C` is the weighted covariance of the inputs; `None` if empty.
    fn system(&self, kappa: T) -> Option<nalgebra::Cholesky<T, nalgebra::Const<N>>> {
        if self.mass <= T::zero() {
            return None;
        }
        let mut m = self.comoment_dd / self.mass;
        for k in 0..N {
            m[(k, k)] += kappa;
        }
        nalgebra::Cholesky::new(m)
    }

    /// Solves the local ridge problem with ridge `kappa > 0`. `None` when nothing was pushed.
    /// If the system is not positive definite (only possible through rounding), the slopes
    /// are zero and the intercept is the weighted mean.
    pub fn solve(&self, kappa: T) -> Option<LocalFit<T, N, O>> {
        if self.mass <= T::zero() {
            return None;
        }
        let slopes = match self.system(kappa) {
            Some(chol) => chol.solve(&(self.comoment_dy / self.mass)),
            None => SMatrix::zeros(),
        };
        let intercept = self.mean_y - slopes.transpose() * self.mean_d;
        Some(LocalFit { intercept, slopes })
    }

    /// The hat-matrix row of this fit (independent of the targets). `None` when empty.
    pub fn smoother(&self, kappa: T) -> Option<Smoother<T, N>> {
        if self.mass <= T::zero() {
            return None;
        }
        let g = match self.system(kappa) {
            Some(chol) => chol.solve(&self.mean_d),
            None => SVector::zeros(),
        };
        Some(Smoother {
            inv_mass: T::one() / self.mass,
            mean_d: self.mean_d,
            g,
        })
    }
}

/// Raw weighted sums of one local regression, over points `x_j` in any frame:
/// `sum w`, `sum w x`, `sum w y`, `sum w x x^T`, `sum w x y^T`.
///
/// The same regression as a [`LocalRidge`], for a caller that forms these sums faster than
/// Welford's update allows (the trainer's eq. 14 sums precomputed per-point products in `f64`).
/// [`RawMoments::centred_at`] turns them into means and centred co-moments about a query.
/// Raw sums lose digits when the points sit far from their spread; in `f64`, with points of
/// order one, that costs about one digit. [`LocalRidge`]'s own update stays the one for
/// `f32` (the runtime's eq. 15).
#[derive(Clone, Debug, PartialEq)]
pub struct RawMoments<T: RealField + Copy, const N: usize, const O: usize> {
    /// `sum w`.
    pub w: T,
    /// `sum w x`.
    pub wx: [T; N],
    /// `sum w y`.
    pub wy: [T; O],
    /// `sum w x x^T`.
    pub wxx: [[T; N]; N],
    /// `sum w x y^T`.
    pub wxy: [[T; O]; N],
}

impl<T: RealField + Copy, const N: usize, const O: usize> RawMoments<T, N, O> {
    /// The regression of `y` on `d = x - query` (so the intercept is the prediction at the
    /// query). Empty (nothing to solve) when `sum w <= 0`.
    pub fn centred_at(&self, query: &[T; N]) -> LocalRidge<T, N, O> {
        let mut r = LocalRidge::new();
        if self.w <= T::zero() {
            return r;
        }
        r.mass = self.w;
        let mut mean_x = [T::zero(); N];
        for k in 0..N {
            mean_x[k] = self.wx[k] / self.w;
            r.mean_d[k] = mean_x[k] - query[k];
        }
        for k in 0..O {
            r.mean_y[k] = self.wy[k] / self.w;
        }
        for a in 0..N {
            for b in 0..N {
                r.comoment_dd[(a, b)] = self.wxx[a][b] - self.wx[a] * mean_x[b];
            }
            for b in 0..O {
                r.comoment_dy[(a, b)] = self.wxy[a][b] - self.wx[a] * r.mean_y[b];
            }
        }
        r
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_an_affine_function_and_matches_its_smoother() {
        // y = 2 + 3 d0 - d1, exactly affine: tiny ridge gives the intercept back.
        let pts: [([f64; 2], f64); 6] = [
            ([0.1, 0.2], 0.5),
            ([-0.3, 0.4], 1.0),
            ([0.5, -0.1], 0.2),
            ([0.0, 0.9], 2.0),
            ([-0.7, -0.5], 0.7),
            ([0.2, 0.3], 1.5),
        ];
        let mut r = LocalRidge::<f64, 2, 1>::new();
        for (d, w) in pts {
            r.push(w, &d, &[2.0 + 3.0 * d[0] - d[1]]);
        }
        let fit = r.solve(1e-12).unwrap();
        assert!(
            (fit.intercept[0] - 2.0).abs() < 1e-9,
            "{}",
            fit.intercept[0]
        );
        assert!((fit.slopes[(0, 0)] - 3.0).abs() < 1e-9);
        // The smoother gives the same intercept for any targets, here with a real ridge.
        let fit = r.solve(0.3).unwrap();
        let sm = r.smoother(0.3).unwrap();
        let via_hat: f64 = pts
            .iter()
            .map(|(d, w)| sm.coefficient(*w, d) * (2.0 + 3.0 * d[0] - d[1]))
            .sum();
        assert!((via_hat - fit.intercept[0]).abs() < 1e-12);
        // The hat row sums to one (the fit reproduces constants).
        let s: f64 = pts.iter().map(|(d, w)| sm.coefficient(*w, d)).sum();
        assert!((s - 1.0).abs() < 1e-12);
    }

    #[test]
    fn ridge_is_invariant_to_the_weight_scale_and_rescale_is_exact() {
        let mut a = LocalRidge::<f64, 1, 1>::new();
        let mut b = LocalRidge::<f64, 1, 1>::new();
        for k in 0..10 {
            let d = k as f64 * 0.1 - 0.4;
            let y = (d * 3.0).sin();
            a.push(1.0 + k as f64, &[d], &[y]);
            b.push(1e-30 * (1.0 + k as f64), &[d], &[y]);
        }
        let (fa, fb) = (a.solve(0.1).unwrap(), b.solve(0.1).unwrap());
        assert!((fa.intercept[0] - fb.intercept[0]).abs() < 1e-12);
        b.rescale(1e30);
        assert!((b.mass() - a.mass()).abs() < 1e-9);
        assert!(LocalRidge::<f64, 1, 1>::new().solve(0.1).is_none());
    }

    #[test]
    fn a_large_ridge_shrinks_towards_the_weighted_mean() {
        let mut r = LocalRidge::<f64, 1, 1>::new();
        r.push(1.0, &[1.0], &[1.0]);
        r.push(3.0, &[-1.0], &[-1.0]);
        let fit = r.solve(1e9).unwrap();
        assert!((fit.intercept[0] - (-0.5)).abs() < 1e-6);
    }

    #[test]
    fn raw_sums_give_the_welford_fit_in_any_frame() {
        let pts: [([f64; 2], f64, f64); 5] = [
            ([1.1, 2.2], 0.5, 0.3),
            ([0.7, 2.4], 1.0, 1.2),
            ([1.5, 1.9], 0.2, 2.0),
            ([1.0, 2.9], 2.0, 0.7),
            ([0.3, 1.5], 0.7, 1.5),
        ];
        let query = [1.0, 2.0];
        let mut welford = LocalRidge::<f64, 2, 1>::new();
        let mut raw = RawMoments::<f64, 2, 1> {
            w: 0.0,
            wx: [0.0; 2],
            wy: [0.0; 1],
            wxx: [[0.0; 2]; 2],
            wxy: [[0.0; 1]; 2],
        };
        for (x, y, w) in pts {
            welford.push(w, &[x[0] - query[0], x[1] - query[1]], &[y]);
            raw.w += w;
            raw.wy[0] += w * y;
            for a in 0..2 {
                raw.wx[a] += w * x[a];
                raw.wxy[a][0] += w * x[a] * y;
                for b in 0..2 {
                    raw.wxx[a][b] += w * x[a] * x[b];
                }
            }
        }
        let (fw, fr) = (
            welford.solve(0.05).unwrap(),
            raw.centred_at(&query).solve(0.05).unwrap(),
        );
        assert!((fw.intercept[0] - fr.intercept[0]).abs() < 1e-12);
        assert!((fw.slopes - fr.slopes).norm() < 1e-12);
        raw.w = 0.0;
        assert!(raw.centred_at(&query).solve(0.05).is_none());
    }
}
