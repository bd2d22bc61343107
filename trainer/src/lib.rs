//! svrl-trainer: everything that runs on the host to turn trials into a
//! deployable model.
//!
//! * [`svm`] — C-SVC with the RBF kernel trained by SMO (LIBSVM's algorithm),
//!   with precomputed kernel matrices for repeated fits on the same points.
#![warn(missing_docs)]

pub mod svm;
pub mod io;
pub mod params;
pub mod record;
