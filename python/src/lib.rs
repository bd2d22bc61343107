//! svrl-python: the compiled part of the Python package `svrl`
//! (`svrl._svrl`), over the Rust crates and nothing else — models are
//! loaded, checked and run by svrl-core, learned by svrl-trainer's loops
//! and written by svrl-io, exactly as the command line does.
//!
//! * `model`: `Model` — a model file loaded zero-copy and checked, its
//!   decisions (single observations and batches, NumPy in and out), its
//!   properties, `save`.
//! * `obs`: NumPy arrays, lists and scalars read as f32 observations.
//! * `world`: a Gymnasium environment (through `svrl.gym.Simulator`) as
//!   an svrl-core `World`, read exactly as `trainer learn --env-cmd` reads
//!   the adapter's replies.
//! * `run`: `learn` and `evaluate` in that world, through the same
//!   parameter resolution, learning loops and scoring as `trainer learn`
//!   and `trainer evaluate`.
//! * `deploy`: `export_c` and `quantize`, the library calls of `trainer
//!   export` and `trainer quantize`.
//! * `errors`: Rust errors as the package's exception classes
//!   (`svrl/_errors.py`), with the command line's messages.
//!
//! Everything is behind the feature `python` (maturin enables it), so the
//! workspace builds and tests without Python. No entry point panics (the
//! crates it calls return errors); the GIL is released only around Rust
//! work that calls no Python (a world attaches again for each step).
#![warn(missing_docs)]
// No panic may reach Python (PyO3 would raise it as a PanicException):
// the same wall as svrl-core's.
#![deny(
    clippy::unwrap_used,
    clippy::expect_used,
    clippy::panic,
    clippy::indexing_slicing
)]

#[cfg(feature = "python")]
pub mod deploy;
#[cfg(feature = "python")]
pub mod errors;
#[cfg(feature = "python")]
pub mod model;
#[cfg(feature = "python")]
pub mod obs;
#[cfg(feature = "python")]
pub mod run;
#[cfg(feature = "python")]
pub mod world;

#[cfg(feature = "python")]
use pyo3::prelude::*;

/// The module `svrl._svrl`.
#[cfg(feature = "python")]
#[pymodule]
fn _svrl(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<model::PyModel>()?;
    m.add_function(wrap_pyfunction!(run::learn, m)?)?;
    m.add_function(wrap_pyfunction!(run::evaluate, m)?)?;
    m.add_function(wrap_pyfunction!(deploy::export_c, m)?)?;
    m.add_function(wrap_pyfunction!(deploy::quantize, m)?)?;
    m.add_function(wrap_pyfunction!(model::decision_time, m)?)?;
    m.add(
        "RECOMMENDED_EPSILON",
        svrl_core::Policy::RECOMMENDED_EPSILON,
    )?;
    m.add("FORMAT_VERSION", svrl_core::model::FORMAT_VERSION)?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
