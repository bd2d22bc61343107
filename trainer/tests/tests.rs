//! svrl-trainer's integration tests, in one test binary (a module per
//! area, helpers in `util`): the library driven as a user of the crate
//! would.

mod experiment;
mod libsvm_agreement;
mod log_parsers;
mod paper_exact;
mod parsers_and_degenerate_data;
mod quantized_fidelity;
mod retraining;
mod svm_q;
mod util;
mod value_by_hand;
