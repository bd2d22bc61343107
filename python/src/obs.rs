//! Observations from Python: a NumPy array of shape `(dim,)` (one
//! observation) or `(n, dim)` (a batch), of dtype float32 (read in place)
//! or float64 (rounded to f32, as `float32(x)` rounds), or anything
//! `numpy.asarray` turns into one (lists, tuples, integer arrays).

use numpy::{PyArrayDyn, PyArrayMethods, PyUntypedArrayMethods};
use pyo3::prelude::*;

use crate::errors::{Kind, error};

/// Observations read from Python, row-major, f32.
#[derive(Debug, Clone, PartialEq)]
pub struct Rows {
    /// `n · dim` values.
    pub values: Vec<f32>,
    /// Number of observations.
    pub n: usize,
    /// Whether they came as a batch (shape `(n, dim)`), not one (`(dim,)`).
    pub batch: bool,
}

impl Rows {
    /// Observation `i`.
    pub fn row(&self, i: usize, dim: usize) -> &[f32] {
        self.values.get(i * dim..(i + 1) * dim).unwrap_or(&[])
    }
}

fn shape_error(shape: &[usize], dim: usize) -> PyErr {
    let shape = match shape {
        [n] => format!("({n},)"),
        s => format!(
            "({})",
            s.iter()
                .map(usize::to_string)
                .collect::<Vec<_>>()
                .join(", ")
        ),
    };
    error(
        Kind::Observation,
        format!(
            "an observation of shape {shape} for a model of dimension {dim}: \
             give one of shape ({dim},) or a batch of shape (n, {dim})"
        ),
    )
}

/// `(n, batch)` for an array of shape `shape`, if it holds observations of
/// dimension `dim`.
fn layout(shape: &[usize], dim: usize) -> PyResult<(usize, bool)> {
    match *shape {
        [d] if d == dim => Ok((1, false)),
        [n, d] if d == dim => Ok((n, true)),
        _ => Err(shape_error(shape, dim)),
    }
}

/// Reads `obj` as observations of dimension `dim`.
pub fn read(obj: &Bound<'_, PyAny>, dim: usize) -> PyResult<Rows> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f32>>() {
        let (n, batch) = layout(a.shape(), dim)?;
        let ro = a.readonly();
        let view = ro.as_array();
        // `as_slice` is C order only; any other layout is read in
        // logical (row-major) order.
        let values = match view.as_slice() {
            Some(s) => s.to_vec(),
            None => view.iter().copied().collect(),
        };
        return Ok(Rows { values, n, batch });
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        let (n, batch) = layout(a.shape(), dim)?;
        let ro = a.readonly();
        let values = ro.as_array().iter().map(|&x| x as f32).collect();
        return Ok(Rows { values, n, batch });
    }
    let np = obj.py().import("numpy")?;
    let converted = np
        .call_method1("asarray", (obj, np.getattr("float64")?))
        .map_err(|e| {
            error(
                Kind::Observation,
                format!("the observation is not an array of numbers: {e}"),
            )
        })?;
    match converted.cast::<PyArrayDyn<f64>>() {
        Ok(_) => read(&converted, dim),
        Err(_) => Err(error(
            Kind::Observation,
            "the observation is not an array of numbers",
        )),
    }
}

/// An observation a Gymnasium environment returned, as the adapter sends
/// it (`[float(v) for v in obs]`): its components as f64, any length.
pub fn env_values(obj: &Bound<'_, PyAny>) -> PyResult<Vec<f64>> {
    if let Ok(a) = obj.cast::<PyArrayDyn<f32>>() {
        let ro = a.readonly();
        return Ok(ro.as_array().iter().map(|&x| f64::from(x)).collect());
    }
    if let Ok(a) = obj.cast::<PyArrayDyn<f64>>() {
        let ro = a.readonly();
        return Ok(ro.as_array().iter().copied().collect());
    }
    let mut out = Vec::new();
    for v in obj.try_iter()? {
        out.push(v?.extract::<f64>()?);
    }
    Ok(out)
}
