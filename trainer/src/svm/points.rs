//! [`Points`]: the training and evaluation points of the solver, `n` points
//! of one dimension, row-major, every coordinate checked finite.

use super::error::SvmError;

/// `n` points of dimension `dim`, stored row-major. Every coordinate is
/// finite: the constructors check it.
#[derive(Debug, Clone, PartialEq)]
pub struct Points {
    dim: usize,
    data: Vec<f64>,
}

impl Points {
    /// Points of dimension `dim` from a row-major buffer of `n·dim`
    /// coordinates.
    ///
    /// ```
    /// use svrl_trainer::svm::Points;
    /// let p = Points::new(2, vec![0.0, 1.0, 2.0, 3.0])?;
    /// assert_eq!((p.len(), p.dim()), (2, 2));
    /// assert_eq!(p.row(1), &[2.0, 3.0]);
    /// # Ok::<(), svrl_trainer::svm::SvmError>(())
    /// ```
    pub fn new(dim: usize, data: Vec<f64>) -> Result<Points, SvmError> {
        if dim == 0 {
            return Err(SvmError::ZeroDimension);
        }
        if !data.len().is_multiple_of(dim) {
            return Err(SvmError::RaggedData {
                len: data.len(),
                dim,
            });
        }
        check_finite(&data, dim, 0)?;
        Ok(Points { dim, data })
    }

    /// An empty set of points of dimension `dim`, to [`push`](Self::push) to.
    pub fn empty(dim: usize) -> Result<Points, SvmError> {
        Points::new(dim, Vec::new())
    }

    /// Points from rows; all rows must have the same (non-zero) length. An
    /// empty slice has no dimension and is rejected as
    /// [`SvmError::EmptyTrainingSet`].
    pub fn from_rows<R: AsRef<[f64]>>(rows: &[R]) -> Result<Points, SvmError> {
        let dim = rows
            .first()
            .map(|r| r.as_ref().len())
            .ok_or(SvmError::EmptyTrainingSet)?;
        if dim == 0 {
            return Err(SvmError::ZeroDimension);
        }
        let mut data = Vec::with_capacity(dim * rows.len());
        for (index, r) in rows.iter().enumerate() {
            let r = r.as_ref();
            if r.len() != dim {
                return Err(SvmError::DimensionMismatch {
                    index,
                    expected: dim,
                    found: r.len(),
                });
            }
            data.extend_from_slice(r);
        }
        check_finite(&data, dim, 0)?;
        Ok(Points { dim, data })
    }

    /// Append one point.
    pub fn push(&mut self, x: &[f64]) -> Result<(), SvmError> {
        if x.len() != self.dim {
            return Err(SvmError::DimensionMismatch {
                index: self.len(),
                expected: self.dim,
                found: x.len(),
            });
        }
        check_finite(x, self.dim, self.len())?;
        self.data.extend_from_slice(x);
        Ok(())
    }

    /// Append all points of `other` (same dimension).
    pub fn extend(&mut self, other: &Points) -> Result<(), SvmError> {
        if other.dim != self.dim {
            return Err(SvmError::DimensionMismatch {
                index: self.len(),
                expected: self.dim,
                found: other.dim,
            });
        }
        self.data.extend_from_slice(&other.data);
        Ok(())
    }

    /// Number of points.
    pub fn len(&self) -> usize {
        self.data.len() / self.dim
    }

    /// True when there are no points.
    pub fn is_empty(&self) -> bool {
        self.data.is_empty()
    }

    /// Dimension of every point.
    pub fn dim(&self) -> usize {
        self.dim
    }

    /// Point `i`. Panics if `i >= len()`, like slice indexing.
    pub fn row(&self, i: usize) -> &[f64] {
        &self.data[i * self.dim..(i + 1) * self.dim]
    }

    /// The row-major coordinate buffer.
    pub fn as_flat(&self) -> &[f64] {
        &self.data
    }

    /// Iterate over the points.
    pub fn rows(&self) -> std::slice::ChunksExact<'_, f64> {
        self.data.chunks_exact(self.dim)
    }

    /// The points with the given indices, in that order. Panics on an index
    /// out of range.
    pub fn select(&self, indices: &[usize]) -> Points {
        let mut data = Vec::with_capacity(indices.len() * self.dim);
        for &i in indices {
            data.extend_from_slice(self.row(i));
        }
        Points {
            dim: self.dim,
            data,
        }
    }
}

fn check_finite(data: &[f64], dim: usize, first_index: usize) -> Result<(), SvmError> {
    match data.iter().position(|v| !v.is_finite()) {
        None => Ok(()),
        Some(p) => Err(SvmError::NonFinitePoint {
            index: first_index + p / dim,
            coord: p % dim,
            value: data[p],
        }),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn points_constructors_check_their_input() {
        assert!(matches!(
            Points::new(0, vec![]),
            Err(SvmError::ZeroDimension)
        ));
        assert!(matches!(
            Points::new(3, vec![1.0; 4]),
            Err(SvmError::RaggedData { len: 4, dim: 3 })
        ));
        assert!(matches!(
            Points::new(2, vec![0.0, 1.0, f64::NAN, 0.0]),
            Err(SvmError::NonFinitePoint {
                index: 1,
                coord: 0,
                ..
            })
        ));
        assert!(matches!(
            Points::from_rows(&[vec![0.0, 1.0], vec![1.0]]),
            Err(SvmError::DimensionMismatch {
                index: 1,
                expected: 2,
                found: 1
            })
        ));
        assert!(matches!(
            Points::from_rows::<Vec<f64>>(&[]),
            Err(SvmError::EmptyTrainingSet)
        ));
        let mut p = Points::empty(2).unwrap();
        assert!(p.is_empty());
        p.push(&[1.0, 2.0]).unwrap();
        assert!(matches!(
            p.push(&[f64::INFINITY, 0.0]),
            Err(SvmError::NonFinitePoint {
                index: 1,
                coord: 0,
                ..
            })
        ));
        assert!(p.push(&[1.0]).is_err());
        assert_eq!(p.len(), 1);
    }
}
