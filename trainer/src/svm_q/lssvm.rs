//! Fixed-size least-squares SVM regression (Suykens et al., *Least Squares
//! Support Vector Machines*, 2002, §6.3: the primal problem on a fixed
//! support set), one model per action on one shared support set.
//!
//! For support vectors `c_1 … c_M`, features `φ(x) = (K(x, c_1), …,
//! K(x, c_M), 1)` with the RBF kernel `K(x, c) = exp(−γ‖x − c‖²)`, and
//! targets `z_i` at training points `x_i`, each action's coefficients are
//!
//! ```text
//! θ = argmin Σ_i (φ(x_i)ᵀθ − z_i)² + λ Σ_{m ≤ M} θ_m²      (the bias is not penalised)
//! ```
//!
//! so `f(x) = Σ_m θ_m K(x, c_m) + θ_{M+1}`: the deployed format's support
//! vectors, coefficients and bias. All actions share the points and the
//! support set, so they share the normal matrix `G = ΦᵀΦ + λI'`: one
//! Cholesky factorisation gives every action's solution, and the least
//! squares errors of the actions, which the greedy rule compares, come
//! from the same projection.
//!
//! Points and support vectors only grow. `Φ` is kept by column (one per
//! support vector) and `ΦᵀΦ` is updated for what is new: new points add
//! their outer products, a new support vector its row and column. Every
//! update is a fixed sequence of f64 operations given the sequence of
//! additions, so the model is a function of that sequence.
//!
//! Agreement with scikit-learn's `Ridge` on the same features is tested
//! against a committed fixture (`trainer/tests/svm_q.rs`, `trainer/fixtures/lssvm/`).

use nalgebra::{DMatrix, DVector};

use super::values::Point;
use crate::svm::rbf;

/// A rejected or failed least-squares fit.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum LsSvmError {
    /// There are no training points.
    #[error("no training points")]
    Empty,
    /// A target vector does not have one entry per training point.
    #[error("{found} targets for {expected} training points")]
    Targets {
        /// Training points.
        expected: usize,
        /// Targets given.
        found: usize,
    },
    /// A target is NaN or infinite.
    #[error("target {index} is not finite ({value})")]
    NonFinite {
        /// Its index.
        index: usize,
        /// Its value.
        value: f64,
    },
    /// The normal matrix is not positive definite (λ too small for the
    /// support set).
    #[error("the normal matrix is not positive definite: raise the ridge λ")]
    NotPositiveDefinite,
}

/// The training points, the support set and `ΦᵀΦ`.
#[derive(Debug, Clone)]
pub struct LsSvm {
    dim: usize,
    gamma: f64,
    lambda: f64,
    points: Vec<Point>,
    centers: Vec<Point>,
    /// `cols[m][i] = K(x_i, c_m)`.
    cols: Vec<Vec<f64>>,
    /// `ΦᵀΦ` over the `M + 1` features (bias last), row-major, `M + 1`
    /// square; rebuilt in a larger buffer when the support set grows.
    gram: Vec<f64>,
}

/// One action's fitted function.
#[derive(Debug, Clone, PartialEq)]
pub struct LsFit {
    /// Coefficient per support vector.
    pub coefs: Vec<f64>,
    /// Bias.
    pub bias: f64,
}

impl LsSvm {
    /// An empty problem on points of `dim` components with kernel
    /// parameter `gamma` and ridge `lambda`.
    pub fn new(dim: usize, gamma: f64, lambda: f64) -> Self {
        Self {
            dim,
            gamma,
            lambda,
            points: Vec::new(),
            centers: Vec::new(),
            cols: Vec::new(),
            gram: vec![0.0],
        }
    }

    /// Training points so far.
    pub fn n_points(&self) -> usize {
        self.points.len()
    }

    /// The support vectors.
    pub fn centers(&self) -> &[Point] {
        &self.centers
    }

    fn m1(&self) -> usize {
        self.centers.len() + 1
    }

    /// Appends training points: their features and outer products.
    pub fn add_points(&mut self, xs: &[Point]) {
        let m1 = self.m1();
        let d = self.dim;
        let mut phi = vec![0.0; m1];
        for x in xs {
            for (m, c) in self.centers.iter().enumerate() {
                phi[m] = rbf(&x[..d], &c[..d], self.gamma);
                self.cols[m].push(phi[m]);
            }
            phi[m1 - 1] = 1.0;
            for a in 0..m1 {
                let pa = phi[a];
                if pa == 0.0 {
                    continue;
                }
                let row = &mut self.gram[a * m1..(a + 1) * m1];
                for (g, &pb) in row.iter_mut().zip(&phi) {
                    *g += pa * pb;
                }
            }
            self.points.push(*x);
        }
    }

    /// Appends support vectors: their feature columns over every point,
    /// and their rows and columns of `ΦᵀΦ`.
    pub fn add_centers(&mut self, cs: &[Point]) {
        let d = self.dim;
        if cs.is_empty() {
            return;
        }
        let old = self.m1();
        let m1 = old + cs.len();
        // Re-layout ΦᵀΦ with the bias moved to the end.
        let mut g = vec![0.0; m1 * m1];
        let map = |i: usize| if i == old - 1 { m1 - 1 } else { i };
        for i in 0..old {
            for j in 0..old {
                g[map(i) * m1 + map(j)] = self.gram[i * old + j];
            }
        }
        for c in cs {
            let col: Vec<f64> = self
                .points
                .iter()
                .map(|x| rbf(&x[..d], &c[..d], self.gamma))
                .collect();
            let m = self.centers.len();
            self.centers.push(*c);
            self.cols.push(col);
            let new = &self.cols[m];
            for (j, other) in self.cols.iter().enumerate() {
                let v: f64 = new.iter().zip(other).map(|(a, b)| a * b).sum();
                g[m * m1 + j] = v;
                g[j * m1 + m] = v;
            }
            let s: f64 = new.iter().sum();
            g[m * m1 + m1 - 1] = s;
            g[(m1 - 1) * m1 + m] = s;
        }
        self.gram = g;
    }

    /// Solves for every target vector (one entry per training point).
    pub fn fit(&self, targets: &[Vec<f64>]) -> Result<Vec<LsFit>, LsSvmError> {
        let n = self.points.len();
        if n == 0 {
            return Err(LsSvmError::Empty);
        }
        let m1 = self.m1();
        let mut g = DMatrix::from_row_slice(m1, m1, &self.gram);
        for m in 0..m1 - 1 {
            g[(m, m)] += self.lambda;
        }
        let chol = g.cholesky().ok_or(LsSvmError::NotPositiveDefinite)?;
        targets
            .iter()
            .map(|z| {
                if z.len() != n {
                    return Err(LsSvmError::Targets {
                        expected: n,
                        found: z.len(),
                    });
                }
                if let Some((index, &value)) = z.iter().enumerate().find(|(_, v)| !v.is_finite()) {
                    return Err(LsSvmError::NonFinite { index, value });
                }
                let mut rhs = DVector::zeros(m1);
                for (m, col) in self.cols.iter().enumerate() {
                    rhs[m] = col.iter().zip(z).map(|(a, b)| a * b).sum();
                }
                rhs[m1 - 1] = z.iter().sum();
                let theta = chol.solve(&rhs);
                Ok(LsFit {
                    coefs: theta.as_slice()[..m1 - 1].to_vec(),
                    bias: theta[m1 - 1],
                })
            })
            .collect()
    }
}

impl LsFit {
    /// `f(x)` in f64 for support vectors `centers` and kernel `gamma`.
    pub fn eval(&self, centers: &[Point], dim: usize, gamma: f64, x: &Point) -> f64 {
        self.coefs
            .iter()
            .zip(centers)
            .map(|(c, s)| c * rbf(&x[..dim], &s[..dim], gamma))
            .sum::<f64>()
            + self.bias
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn pts(n: usize, off: f64) -> Vec<Point> {
        (0..n)
            .map(|i| {
                let t = i as f64 * 0.37 + off;
                let mut p = [0.0; svrl_core::MAX_DIM];
                p[..4].copy_from_slice(&[
                    t.sin(),
                    (2.0 * t).cos(),
                    0.5 * t.sin() * t.cos(),
                    (0.3 * t).sin(),
                ]);
                p
            })
            .collect()
    }

    #[test]
    fn grown_problem_equals_the_normal_equations_of_the_whole() {
        let (x1, x2) = (pts(40, 0.0), pts(25, 100.0));
        let (c1, c2) = (pts(5, 7.0), pts(3, 50.0));
        let mut a = LsSvm::new(4, 1.5, 1e-3);
        a.add_points(&x1);
        a.add_centers(&c1);
        a.add_points(&x2);
        a.add_centers(&c2);
        let z: Vec<f64> = (0..65).map(|i| (i as f64 * 0.1).sin() * 3.0).collect();
        let fa = &a.fit(std::slice::from_ref(&z)).unwrap()[0];
        // Reference: the dense least-squares problem built from scratch.
        let xs: Vec<Point> = x1.iter().chain(&x2).copied().collect();
        let cs: Vec<Point> = c1.iter().chain(&c2).copied().collect();
        let m1 = cs.len() + 1;
        let phi = DMatrix::from_fn(xs.len(), m1, |i, m| {
            if m < cs.len() {
                rbf(&xs[i][..4], &cs[m][..4], 1.5)
            } else {
                1.0
            }
        });
        let mut g = phi.transpose() * &phi;
        for m in 0..m1 - 1 {
            g[(m, m)] += 1e-3;
        }
        let theta = g
            .lu()
            .solve(&(phi.transpose() * DVector::from_vec(z)))
            .unwrap();
        for m in 0..cs.len() {
            assert!((fa.coefs[m] - theta[m]).abs() < 1e-6 * theta[m].abs().max(1.0));
        }
        assert!((fa.bias - theta[m1 - 1]).abs() < 1e-6);
    }

    #[test]
    fn bad_targets_are_errors() {
        let mut a = LsSvm::new(4, 1.0, 1e-3);
        assert_eq!(a.fit(&[vec![]]), Err(LsSvmError::Empty));
        a.add_points(&pts(10, 0.0));
        a.add_centers(&pts(2, 3.0));
        assert!(matches!(
            a.fit(&[vec![0.0; 9]]),
            Err(LsSvmError::Targets { .. })
        ));
        let mut z = vec![0.0; 10];
        z[4] = f64::NAN;
        assert!(matches!(
            a.fit(&[z]),
            Err(LsSvmError::NonFinite { index: 4, .. })
        ));
    }
}
