//! Tile coding of the 4-D observation (Sutton & Barto, *Reinforcement
//! Learning: An Introduction*, 2nd ed., §9.5.4), used by the
//! [`tile_sarsa`](super::tile_sarsa) baseline, and the uniform grid that
//! [`qlearn_grid`](super::qlearn_grid) uses ([`Grid`]).
//!
//! A [`TileCoder`] lays `n_tilings` uniform grids of `tiles` tiles per
//! dimension over the observation box; tiling `t` is shifted by
//! `t · disp_i · w_i / n_tilings` in dimension `i`, with the asymmetric
//! displacement vector `disp = (1, 3, 5, 7, …)` (the first odd integers,
//! S&B §9.5.4 after Miller & Glanz 1996), `w_i` the tile width. Distances
//! are clipped to their range and get one extra tile per dimension so the
//! shifted grids still cover the whole range; angles are periodic and wrap
//! around (like `tileswrap` of Sutton's tile-coding software), so θ = π and
//! θ = −π + 0 share tiles. Every observation activates exactly one tile per
//! tiling; features are indexed densely, tiling by tiling, without hashing.

/// One dimension of the observation box.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct Dim {
    /// Lower end of the range.
    pub lo: f32,
    /// Upper end of the range.
    pub hi: f32,
    /// The dimension is an angle, periodic with period `hi − lo`.
    pub wrap: bool,
}

/// The observation box of the navigation task: `d1 ∈ [0, d_max]`,
/// `θ1 ∈ (−π, π]`, `d2 ∈ [0, d_max]`, `θ2 ∈ (−π, π]`.
pub fn nav_dims(d_max: f32) -> [Dim; 4] {
    use core::f32::consts::PI;
    let dist = Dim {
        lo: 0.0,
        hi: d_max,
        wrap: false,
    };
    let angle = Dim {
        lo: -PI,
        hi: PI,
        wrap: true,
    };
    [dist, angle, dist, angle]
}

/// The observation box of `task` for the baselines' grids: for the
/// navigation task [`nav_dims`]`(d_max)`; for any other task the ranges
/// the world declares (`None` if it declares none for some component).
pub fn task_dims(task: &crate::task::TaskInfo, d_max: f32) -> Option<Vec<Dim>> {
    if task.world == svrl_core::model::NAVIGATION {
        return Some(nav_dims(d_max).to_vec());
    }
    (0..task.dim())
        .map(|i| {
            let b = task.bounds.get(i).copied().flatten()?;
            Some(Dim {
                lo: b.low,
                hi: b.high,
                wrap: b.periodic,
            })
        })
        .collect()
}

/// Position of `x` in units of `cells` per range: in `[0, cells]` for a
/// clipped dimension, in `[0, cells)` for a periodic one.
fn scaled(dim: &Dim, x: f32, cells: usize) -> f64 {
    let lo = f64::from(dim.lo);
    let span = f64::from(dim.hi) - lo;
    let u = (f64::from(x) - lo) / span;
    let u = if dim.wrap {
        u.rem_euclid(1.0)
    } else {
        u.clamp(0.0, 1.0)
    };
    u * cells as f64
}

/// A uniform grid of `bins` cells per dimension (values outside a clipped
/// range fall into the end cells; periodic dimensions wrap).
#[derive(Debug, Clone, PartialEq)]
pub struct Grid {
    dims: Vec<Dim>,
    bins: usize,
}

impl Grid {
    /// A grid over `dims` with `bins ≥ 1` cells per dimension.
    pub fn new(dims: &[Dim], bins: usize) -> Self {
        Self {
            dims: dims.to_vec(),
            bins: bins.max(1),
        }
    }

    /// Number of cells (`bins^dims`).
    pub fn len(&self) -> usize {
        self.bins.pow(self.dims.len() as u32)
    }

    /// Whether the grid has no cell (never: `bins ≥ 1`).
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell of `x`, in `0..len()` (mixed radix, first dimension slowest).
    pub fn index(&self, x: &[f32]) -> usize {
        let mut idx = 0;
        for (dim, &v) in self.dims.iter().zip(x) {
            let u = scaled(dim, v, self.bins);
            // `u` may be `bins` exactly at the upper end (or by rounding).
            let cell = (u as usize).min(self.bins - 1);
            idx = idx * self.bins + cell;
        }
        idx
    }
}

/// Tile coding over a box of dimensions.
#[derive(Debug, Clone, PartialEq)]
pub struct TileCoder {
    dims: Vec<Dim>,
    tiles: usize,
    n_tilings: usize,
    /// Tiles per dimension in one tiling (`tiles + 1` clipped, `tiles` periodic).
    extent: Vec<usize>,
    per_tiling: usize,
}

impl TileCoder {
    /// `n_tilings ≥ 1` tilings of `tiles ≥ 1` tiles per dimension over `dims`.
    pub fn new(dims: &[Dim], tiles: usize, n_tilings: usize) -> Self {
        let tiles = tiles.max(1);
        let n_tilings = n_tilings.max(1);
        let extent: Vec<usize> = dims
            .iter()
            .map(|d| if d.wrap { tiles } else { tiles + 1 })
            .collect();
        let per_tiling = extent.iter().product();
        Self {
            dims: dims.to_vec(),
            tiles,
            n_tilings,
            extent,
            per_tiling,
        }
    }

    /// Number of tilings (= active features per observation).
    pub fn n_tilings(&self) -> usize {
        self.n_tilings
    }

    /// Total number of features (tiles over all tilings).
    pub fn n_features(&self) -> usize {
        self.per_tiling * self.n_tilings
    }

    /// The active tile of each tiling for observation `x`, written to `out`
    /// (cleared first); each index is in `0..n_features()`, tiling `t`'s in
    /// `t·n_features()/n_tilings() .. (t+1)·n_features()/n_tilings()`.
    pub fn active(&self, x: &[f32], out: &mut Vec<usize>) {
        out.clear();
        let n = self.n_tilings as f64;
        for t in 0..self.n_tilings {
            let mut idx = 0;
            for (i, ((dim, &v), &extent)) in self.dims.iter().zip(x).zip(&self.extent).enumerate() {
                let disp = (2 * i + 1) as f64;
                // Offset in tile widths, reduced to [0, 1).
                let offset = (t as f64 * disp / n).fract();
                let u = scaled(dim, v, self.tiles) + offset;
                let cell = if dim.wrap {
                    (u as usize) % extent
                } else {
                    (u as usize).min(extent - 1)
                };
                idx = idx * extent + cell;
            }
            out.push(t * self.per_tiling + idx);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::SeedableRng;
    use svrl_core::SvrlRng;
    use svrl_core::rng::uniform_f32;

    #[test]
    fn tile_indices_are_in_range_one_per_tiling() {
        let coder = TileCoder::new(&nav_dims(5.7), 6, 8);
        assert_eq!(coder.n_features(), 8 * 7 * 6 * 7 * 6);
        let mut rng = SvrlRng::seed_from_u64(3);
        let mut out = Vec::new();
        let per = coder.n_features() / coder.n_tilings();
        let pi = core::f32::consts::PI;
        // Random points, including outside the distance range, plus the corners.
        let mut points: Vec<[f32; 4]> = (0..5000)
            .map(|_| {
                [
                    uniform_f32(&mut rng, -1.0, 7.0),
                    uniform_f32(&mut rng, -pi, pi),
                    uniform_f32(&mut rng, -1.0, 7.0),
                    uniform_f32(&mut rng, -pi, pi),
                ]
            })
            .collect();
        points.push([0.0, -pi, 0.0, -pi]);
        points.push([5.7, pi, 5.7, pi]);
        for x in points {
            coder.active(&x, &mut out);
            assert_eq!(out.len(), 8);
            for (t, &i) in out.iter().enumerate() {
                assert!(
                    (t * per..(t + 1) * per).contains(&i),
                    "{x:?} tiling {t}: {i}"
                );
            }
        }
    }

    #[test]
    fn tilings_are_offset_and_angles_wrap() {
        let coder = TileCoder::new(&nav_dims(5.7), 6, 8);
        let pi = core::f32::consts::PI;
        let (mut a, mut b) = (Vec::new(), Vec::new());
        // π and just above −π are the same direction: same tiles.
        coder.active(&[1.0, pi, 1.0, 0.5], &mut a);
        coder.active(&[1.0, -pi + 1e-6, 1.0, 0.5], &mut b);
        assert_eq!(a, b);
        // A small move changes some tilings' tiles but not all.
        coder.active(&[1.0, 0.3, 1.0, 0.5], &mut a);
        coder.active(&[1.1, 0.3, 1.0, 0.5], &mut b);
        let same = a.iter().zip(&b).filter(|(x, y)| x == y).count();
        assert!(0 < same && same < 8, "{same}");
    }

    #[test]
    fn grid_cells_cover_the_box() {
        let grid = Grid::new(&nav_dims(5.7), 6);
        assert_eq!(grid.len(), 1296);
        let pi = core::f32::consts::PI;
        assert_eq!(grid.index(&[0.0, -pi, 0.0, -pi]), 0);
        assert_eq!(grid.index(&[5.7, pi - 1e-6, 9.0, pi - 1e-6]), 1295);
        // d1 = 1.0 is cell 1, θ = 0 is cell 3: 1·216 + 3·36 + 0·6 + 3.
        assert_eq!(grid.index(&[1.0, 0.0, 0.0, 0.0]), 327);
    }
}
