//! Fixed-radius neighbour search in kernel-scaled coordinates.
//!
//! The kernels of section 4 are negligible beyond a cut-off (`w < cutoff`, i.e.
//! `|z|^2 > ln(1/cutoff)`), so every local regression needs only the points within that
//! radius. The index is a uniform grid of cell side `>= radius` over the (up to three) scaled
//! dimensions with the widest extent; angle dimensions wrap around, so neighbours across
//! `-pi/pi` are found. Results are sorted by index, so everything built on them is
//! deterministic whatever the thread count.

use lawer_shared::kernel::Kernel;
use rayon::prelude::*;
use std::collections::HashMap;

/// Up to this many dimensions are gridded; the others are filtered by the exact distance.
const GRID_DIMS: usize = 3;

/// One neighbour of a query: its index, kernel weight and scaled difference `z`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Neighbour<const S: usize> {
    /// Index of the data point.
    pub index: u32,
    /// `exp(-|z|^2)`.
    pub weight: f64,
    /// Scaled difference `sqrt(D) (s_j - query)`.
    pub z: [f64; S],
}

/// Neighbour lists of many queries in compressed rows: index and kernel weight only.
///
/// The scaled differences are not kept: at 12 bytes a pair instead of `16 + 8 S` the lists of
/// the puddle worlds (millions of pairs) stream from memory several times faster in the
/// per-iteration V step, and recomputing `z` with [`Kernel::scaled_difference`] gives the
/// same bits the search computed.
#[derive(Clone, Debug, Default)]
pub struct NeighbourLists {
    offsets: Vec<usize>,
    index: Vec<u32>,
    weight: Vec<f64>,
}

impl NeighbourLists {
    /// The neighbours of query `q`: their indices and kernel weights, sorted by index.
    pub fn of(&self, q: usize) -> (&[u32], &[f64]) {
        let range = self.offsets[q]..self.offsets[q + 1];
        (&self.index[range.clone()], &self.weight[range])
    }
    /// Number of queries.
    pub fn len(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }
    /// Whether there are no queries.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
    /// Total number of (query, neighbour) pairs.
    pub fn pairs(&self) -> usize {
        self.index.len()
    }
}

/// A grid over data points for fixed-radius queries.
pub struct GridIndex<'a, const S: usize> {
    kernel: &'a Kernel<f64, S>,
    points: &'a [[f64; S]],
    radius2: f64,
    dims: Vec<usize>,
    origin: Vec<f64>,
    cell: Vec<f64>,
    /// Number of cells along each gridded dimension (for angle dims: cells per turn).
    cells: Vec<i64>,
    wraps: Vec<bool>,
    map: HashMap<Vec<i64>, Vec<u32>>,
}

impl<'a, const S: usize> GridIndex<'a, S> {
    /// Indexes `points` for queries of squared scaled radius `radius2`.
    pub fn new(kernel: &'a Kernel<f64, S>, points: &'a [[f64; S]], radius2: f64) -> Self {
        let radius = radius2.sqrt();
        let mut extent: Vec<(usize, f64, f64)> = (0..S)
            .map(|k| {
                let (lo, hi) = points
                    .iter()
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(lo, hi), p| {
                        (lo.min(p[k]), hi.max(p[k]))
                    });
                let span = if kernel.angle[k] {
                    2.0 * std::f64::consts::PI
                } else {
                    (hi - lo).max(0.0)
                };
                (k, lo, span * kernel.scale[k])
            })
            .collect();
        extent.sort_by(|a, b| b.2.total_cmp(&a.2).then(a.0.cmp(&b.0)));
        let chosen: Vec<(usize, f64, f64)> = extent
            .into_iter()
            .take(GRID_DIMS)
            .filter(|e| e.2 > 2.0 * radius)
            .collect();
        let mut dims = Vec::new();
        let mut origin = Vec::new();
        let mut cell = Vec::new();
        let mut cells = Vec::new();
        let mut wraps = Vec::new();
        for (k, lo, span) in chosen {
            dims.push(k);
            if kernel.angle[k] {
                let n = (span / radius).floor().max(1.0);
                origin.push(-std::f64::consts::PI * kernel.scale[k]);
                cell.push(span / n);
                cells.push(n as i64);
                wraps.push(true);
            } else {
                origin.push(lo * kernel.scale[k]);
                cell.push(radius);
                cells.push((span / radius).floor() as i64 + 1);
                wraps.push(false);
            }
        }
        let mut index = GridIndex {
            kernel,
            points,
            radius2,
            dims,
            origin,
            cell,
            cells,
            wraps,
            map: HashMap::new(),
        };
        let mut map: HashMap<Vec<i64>, Vec<u32>> = HashMap::new();
        for (j, p) in points.iter().enumerate() {
            map.entry(index.cell_of(p)).or_default().push(j as u32);
        }
        index.map = map;
        index
    }

    fn cell_of(&self, p: &[f64; S]) -> Vec<i64> {
        self.dims
            .iter()
            .enumerate()
            .map(|(g, &k)| {
                let c =
                    ((p[k] * self.kernel.scale[k] - self.origin[g]) / self.cell[g]).floor() as i64;
                if self.wraps[g] {
                    c.rem_euclid(self.cells[g])
                } else {
                    c
                }
            })
            .collect()
    }

    /// All points within the radius of `q`, sorted by index.
    pub fn query(&self, q: &[f64; S], out: &mut Vec<Neighbour<S>>) {
        out.clear();
        let centre = self.cell_of(q);
        let g = self.dims.len();
        let mut offset = vec![-1i64; g];
        let mut seen_cells: Vec<Vec<i64>> = Vec::new();
        loop {
            let mut key = Vec::with_capacity(g);
            for d in 0..g {
                let mut c = centre[d] + offset[d];
                if self.wraps[d] {
                    c = c.rem_euclid(self.cells[d]);
                }
                key.push(c);
            }
            if !seen_cells.contains(&key) {
                if let Some(list) = self.map.get(&key) {
                    for &j in list {
                        let z = self.kernel.scaled_difference(&self.points[j as usize], q);
                        let d2 = self.kernel.distance2(&z);
                        if d2 < self.radius2 {
                            out.push(Neighbour {
                                index: j,
                                weight: (-d2).exp(),
                                z,
                            });
                        }
                    }
                }
                seen_cells.push(key);
            }
            // Next offset in {-1, 0, 1}^g.
            let mut d = 0;
            loop {
                if d == g {
                    out.sort_by_key(|n| n.index);
                    return;
                }
                offset[d] += 1;
                if offset[d] <= 1 {
                    break;
                }
                offset[d] = -1;
                d += 1;
            }
        }
    }

    /// Neighbour lists of every query, computed in parallel.
    pub fn lists(&self, queries: &[[f64; S]]) -> NeighbourLists {
        let rows: Vec<Vec<(u32, f64)>> = queries
            .par_iter()
            .map_init(Vec::new, |buf, q| {
                self.query(q, buf);
                buf.iter().map(|n| (n.index, n.weight)).collect()
            })
            .collect();
        let pairs = rows.iter().map(Vec::len).sum();
        let mut offsets = Vec::with_capacity(rows.len() + 1);
        offsets.push(0);
        let mut index = Vec::with_capacity(pairs);
        let mut weight = Vec::with_capacity(pairs);
        for r in rows {
            index.extend(r.iter().map(|n| n.0));
            weight.extend(r.iter().map(|n| n.1));
            offsets.push(index.len());
        }
        NeighbourLists {
            offsets,
            index,
            weight,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};

    #[test]
    fn grid_finds_exactly_the_brute_force_neighbours_across_the_wrap() {
        let kernel = Kernel::from_bandwidth(&[30.0, 3.0], [true, false]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(7);
        let pi = std::f64::consts::PI;
        let points: Vec<[f64; 2]> = (0..2000)
            .map(|_| [rng.gen_range(-pi..pi), rng.gen_range(-8.0..8.0)])
            .collect();
        let r2 = 1000f64.ln();
        let index = GridIndex::new(&kernel, &points, r2);
        let queries = [[pi - 0.01, 0.0], [-pi, 7.9], [0.0, 0.0], [1.0, -8.5]];
        let mut out = Vec::new();
        for q in queries {
            index.query(&q, &mut out);
            let brute: Vec<u32> = (0..points.len() as u32)
                .filter(|&j| {
                    kernel.distance2(&kernel.scaled_difference(&points[j as usize], &q)) < r2
                })
                .collect();
            let got: Vec<u32> = out.iter().map(|n| n.index).collect();
            assert_eq!(got, brute, "query {q:?}");
            assert!(!got.is_empty());
        }
    }

    #[test]
    fn lists_hold_each_querys_indices_and_weights_in_order() {
        let kernel = Kernel::from_bandwidth(&[4.0, 1.0], [true, false]);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(3);
        let pi = std::f64::consts::PI;
        let points: Vec<[f64; 2]> = (0..300)
            .map(|_| [rng.gen_range(-pi..pi), rng.gen_range(-3.0..3.0)])
            .collect();
        let index = GridIndex::new(&kernel, &points, 1000f64.ln());
        let queries = [[0.0, 0.0], [pi - 0.1, 2.9], [-1.0, -3.5]];
        let lists = index.lists(&queries);
        assert_eq!(lists.len(), 3);
        let mut out = Vec::new();
        let mut pairs = 0;
        for (q, query) in queries.iter().enumerate() {
            index.query(query, &mut out);
            let (idx, w) = lists.of(q);
            assert_eq!(
                idx,
                out.iter().map(|n| n.index).collect::<Vec<_>>().as_slice()
            );
            assert_eq!(
                w,
                out.iter().map(|n| n.weight).collect::<Vec<_>>().as_slice()
            );
            // Recomputing z gives the bits the search used for the weight.
            for n in &out {
                let z = kernel.scaled_difference(&points[n.index as usize], query);
                assert_eq!(z, n.z);
            }
            pairs += out.len();
        }
        assert_eq!(lists.pairs(), pairs);
        assert!(pairs > 0);
    }
}
