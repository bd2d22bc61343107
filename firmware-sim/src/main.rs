//! `firmware-sim`: replays an svrl model through svrl-core alone.
fn main() {}
