//! How the sample model compares observations: points in the metric's
//! units ([`Point`]), the task's [`Geometry`] (units from the declared
//! ranges, which components are periodic) and the squared distance on
//! points that weighs periodic components and takes them on the circle.

use svrl_core::MAX_DIM;

/// A node's coordinates: the observation in the metric's units, zero past
/// the dimension.
pub type Point = [f64; MAX_DIM];

/// Wraps a difference of a component with period `p` into [−p/2, p/2].
#[inline]
pub(super) fn wrap(d: f64, p: f64) -> f64 {
    let half = 0.5 * p;
    if d > half {
        d - p
    } else if d < -half {
        d + p
    } else {
        d
    }
}

/// A squared distance on points: per component a weight and, for a
/// periodic component, its period (0: not periodic), in the points' units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Metric {
    pub(super) dim: usize,
    weight: Point,
    pub(super) period: Point,
}

impl Metric {
    #[inline]
    pub(super) fn dist2(&self, a: &Point, b: &Point) -> f64 {
        let mut s = 0.0;
        for i in 0..self.dim {
            let mut d = a[i] - b[i];
            if self.period[i] > 0.0 {
                d = wrap(d, self.period[i]);
            }
            d *= self.weight[i];
            s += d * d;
        }
        s
    }
}

/// How the observations of a task are compared: the unit of each
/// component and which components are periodic. Derived from the world's
/// declared bounds ([`Geometry::of`]).
#[derive(Debug, Clone, PartialEq)]
pub struct Geometry {
    /// Per component: the multiplier that puts an observation into the
    /// metric's units (1 for raw units).
    pub scale: Vec<f64>,
    /// Per component: its period in raw units, if it is periodic.
    pub period: Vec<Option<f64>>,
}

impl Geometry {
    /// The geometry of a task with these declared bounds (`None`: not
    /// declared) and `dim` components. With `normalize`, each component
    /// with finite bounds is measured in units of its range `high − low`,
    /// so that one set of widths suits every task; otherwise (and for a
    /// component without bounds) in raw units. A periodic component is
    /// compared on the circle of period `high − low`; a period that is 2π
    /// to f32 precision is taken as exactly 2π (angles).
    pub fn of(bounds: &[Option<svrl_core::world::Bounds>], dim: usize, normalize: bool) -> Self {
        let mut scale = vec![1.0; dim];
        let mut period = vec![None; dim];
        for (i, b) in bounds.iter().take(dim).enumerate() {
            let Some(b) = b else { continue };
            let range = f64::from(b.high) - f64::from(b.low);
            if !(range.is_finite() && range > 0.0) {
                continue;
            }
            if normalize {
                // The f32 the model file records, so that the learner's
                // points are the chip's.
                scale[i] = f64::from((1.0 / range) as f32);
            }
            if b.periodic {
                let tau = std::f64::consts::TAU;
                period[i] = Some(if (range - tau).abs() < 1e-6 {
                    tau
                } else {
                    range
                });
            }
        }
        Self { scale, period }
    }

    /// Observation dimension.
    pub fn dim(&self) -> usize {
        self.scale.len()
    }

    /// `x` in the metric's units.
    pub fn point(&self, x: &[f32]) -> Point {
        let mut p = [0.0; MAX_DIM];
        for ((p, &x), &u) in p.iter_mut().zip(x).zip(&self.scale) {
            // In f32, as the model evaluates it (exact for a scale of 1).
            *p = f64::from(x * u as f32);
        }
        p
    }

    /// Whether every component is in raw units.
    pub fn is_raw(&self) -> bool {
        self.scale.iter().all(|&u| u == 1.0)
    }

    /// The metric that weighs periodic components by `periodic_weight`
    /// (and compares them on the circle if `wrap`), the others by 1.
    pub(super) fn metric(&self, wrap: bool, periodic_weight: f64) -> Metric {
        let mut m = Metric {
            dim: self.dim(),
            weight: [1.0; MAX_DIM],
            period: [0.0; MAX_DIM],
        };
        for (i, p) in self.period.iter().enumerate() {
            if let Some(p) = p {
                m.weight[i] = periodic_weight;
                if wrap {
                    m.period[i] = p * self.scale[i];
                }
            }
        }
        m
    }
}
