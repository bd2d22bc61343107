//! # svrl-core
//!
//! The part of svrl that runs on the microcontroller, and that every host tool
//! builds on so that the chip does exactly what the simulator showed.
//!
//! `#![no_std]`, no `alloc`, no heap, no panics on any input:
//!
//! * [`world`] — the paper's point-robot navigation task (f32, `libm`) behind
//!   the small [`world::World`] trait.
//! * [`mountain_car`] — Mountain Car (Moore 1990), the field's standard
//!   sparse-reward goal-reaching task.
//! * [`model`] — the versioned, CRC-checked model file (format 2: world,
//!   names, provenance, f32 or int16 data; format 1 still read), loaded
//!   **zero-copy** from a byte slice (flash) by [`model::Model::from_bytes`];
//!   the writer (feature `alloc`) lives beside the reader so they cannot drift.
//! * [`kernel`] — the RBF decision function `f_k(x) = Σ coef_i·exp(−γ‖x − sv_i‖²) + b`
//!   evaluated over the borrowed bytes, with one portable `exp`.
//! * [`fixed`] — the float-free fixed-point kernel of int16 models.
//! * [`policy`] — action selection: the recommended deploy rule
//!   [`Policy::RECOMMENDED`] (ε-greedy, ε = 0.1), the paper's
//!   ε-random-among-positives rule and a deterministic greedy mode.
//! * [`control`] — the fixed-step `observe → decide → act` loop shared by the
//!   trainer, `firmware-sim` and the firmware, plus the action-sequence hash.
//! * [`rng`] — the portable random number generator and the exact mapping of
//!   its output to floats and indices.
//!
//! Host and chip produce the same trajectories bit for bit: the generator is
//! PCG32 (a named algorithm, same on 32- and 64-bit targets), every float
//! expression is plain IEEE arithmetic in a fixed order (Rust never fuses or
//! reorders float operations), and the transcendental functions are `libm`'s
//! portable software implementations or the polynomial in [`kernel`].
#![cfg_attr(not(feature = "std"), no_std)]
#![warn(missing_docs)]
#![cfg_attr(
    not(test),
    deny(
        clippy::unwrap_used,
        clippy::expect_used,
        clippy::panic,
        clippy::indexing_slicing
    )
)]

#[cfg(feature = "alloc")]
extern crate alloc;

pub mod control;
pub mod fixed;
pub mod kernel;
pub mod model;
pub mod mountain_car;
pub mod policy;
pub mod rng;
pub mod world;

/// The largest number of actions a model may have.
pub const MAX_ACTIONS: usize = 8;
/// The largest observation dimension a model may have.
pub const MAX_DIM: usize = 16;

pub use control::{ActionHash, ControlError, EpisodeSummary, ReplayReport, ReportLine, StepRecord};
pub use kernel::ObservationError;
pub use model::{Model, ModelError, TrainParams};
pub use mountain_car::MountainCar;
pub use policy::{Decision, Policy, PolicyError};
pub use rng::SvrlRng;
pub use world::{Bounds, NavConfig, NavWorld, Observation, StepOutcome, World};

/// The crate README's code blocks, compiled and run as doc tests.
#[cfg(doctest)]
#[doc = include_str!("../README.md")]
struct ReadmeDoctests;
