//! svrl-tests: end-to-end tests of the svrl binaries and crates (see `tests/`).
