//! Reading and loading the model file as the firmware does: the whole file
//! in ONE byte buffer, loaded zero-copy by [`Model::from_bytes`] and checked
//! against the navigation world by [`check_model`].

use std::path::Path;

use anyhow::Context;
use svrl_core::control::check_model;
use svrl_core::{Model, NavConfig, NavWorld};

/// Reads the model file into one buffer. The error names the file.
pub fn read(path: &Path) -> anyhow::Result<Vec<u8>> {
    std::fs::read(path).with_context(|| format!("{}: cannot read model file", path.display()))
}

/// Loads `bytes` (read from `path`) zero-copy and checks that the model fits
/// [`NavWorld`]. The error names the file and the check that failed (the
/// [`svrl_core::ModelError`] or [`svrl_core::ControlError`] message).
pub fn load<'a>(path: &Path, bytes: &'a [u8]) -> anyhow::Result<Model<'a>> {
    let model = Model::from_bytes(bytes)
        .map_err(anyhow::Error::from)
        .with_context(|| format!("{}: invalid model file", path.display()))?;
    let world = NavWorld::new(NavConfig::default())?;
    check_model(&world, &model)
        .map_err(anyhow::Error::from)
        .with_context(|| format!("{}: model does not fit the navigation task", path.display()))?;
    Ok(model)
}
