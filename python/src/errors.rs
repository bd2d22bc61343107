//! Rust errors as the package's exceptions. The classes are defined in
//! Python (`svrl/_errors.py`: each a subclass of `svrl.SvrlError` and of
//! the built-in exception it is a kind of, e.g. `ModelError` of
//! `ValueError`), so that one `except` catches them by either; messages
//! are the command line's.

use pyo3::exceptions::{
    PyFileExistsError, PyFileNotFoundError, PyIsADirectoryError, PyNotADirectoryError, PyOSError,
    PyPermissionError,
};
use pyo3::prelude::*;
use pyo3::types::PyType;

/// The package's exception classes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Kind {
    /// `svrl.ModelError` (`ValueError`): a model file svrl-core refuses.
    Model,
    /// `svrl.ObservationError` (`ValueError`): an observation of the wrong
    /// shape, NaN, infinite, or beyond what a model takes.
    Observation,
    /// `svrl.ParameterError` (`ValueError`): a learning parameter unknown,
    /// of the wrong type or out of range.
    Parameter,
    /// `svrl.EnvError` (`ValueError`): an environment svrl cannot learn in,
    /// or one that returned something unusable.
    Env,
    /// `svrl.LearnError` (`RuntimeError`): learning failed.
    Learn,
    /// `svrl.ExportError` (`ValueError`): a model that cannot be exported.
    Export,
    /// `svrl.QuantizeError` (`ValueError`): a model that cannot be quantized.
    Quantize,
}

impl Kind {
    fn class_name(self) -> &'static str {
        match self {
            Self::Model => "ModelError",
            Self::Observation => "ObservationError",
            Self::Parameter => "ParameterError",
            Self::Env => "EnvError",
            Self::Learn => "LearnError",
            Self::Export => "ExportError",
            Self::Quantize => "QuantizeError",
        }
    }
}

/// An exception of class `kind` with message `msg`.
pub fn error(kind: Kind, msg: impl Into<String>) -> PyErr {
    let msg = msg.into();
    Python::attach(|py| {
        let class = py
            .import("svrl._errors")
            .and_then(|m| m.getattr(kind.class_name()))
            .and_then(|c| c.cast_into::<PyType>().map_err(PyErr::from));
        match class {
            Ok(class) => PyErr::from_type(class, msg),
            Err(e) => e,
        }
    })
}

/// An I/O failure as the `OSError` subclass of its kind, with `msg` (the
/// command line's message, naming the file).
pub fn os_error(e: &std::io::Error, msg: String) -> PyErr {
    use std::io::ErrorKind as K;
    match e.kind() {
        K::NotFound => PyFileNotFoundError::new_err(msg),
        K::PermissionDenied => PyPermissionError::new_err(msg),
        K::AlreadyExists => PyFileExistsError::new_err(msg),
        K::IsADirectory => PyIsADirectoryError::new_err(msg),
        K::NotADirectory => PyNotADirectoryError::new_err(msg),
        _ => PyOSError::new_err(msg),
    }
}

/// An error and its sources on one line, as the command line prints it.
pub fn line(e: &anyhow::Error) -> String {
    svrl_io::error_line(e.as_ref())
}
