//! Reading and loading the model file as the firmware does: the whole file
//! in ONE byte buffer, loaded zero-copy by [`Model::from_bytes`] and checked
//! against its world by [`check_model`].
//!
//! The file is read header first ([`svrl_io::read::read_model`]): nothing
//! past the length its header declares is read, and a declared length
//! above the largest model this machine can hold (the default memory
//! budget of [`svrl_io::memory`]) is refused before the payload is read, so
//! `--model /dev/zero` or a 2 GB file fails at once.

use std::path::Path;

use anyhow::Context;
use svrl_core::control::check_model;
use svrl_core::{Model, MountainCar, NavConfig, NavWorld};

use crate::WorldName;

/// Reads the model file into one buffer. The error names the file.
pub fn read(path: &Path) -> anyhow::Result<Vec<u8>> {
    let limit = svrl_io::memory::default_budget();
    let what = format!(
        "a model may have in the memory budget ({}: half of this machine's memory, at most what is available)",
        svrl_io::memory::human(limit)
    );
    svrl_io::read::read_model(path, limit, &what).context("--model")
}

/// Loads `bytes` (read from `path`) zero-copy and checks that the model fits
/// `world` (by default the world it records). The error names the file and
/// the check that failed (the [`svrl_core::ModelError`] or
/// [`svrl_core::ControlError`] message, or the two worlds' names). The
/// world is `None` for a model of a world firmware-sim does not simulate
/// (a real robot's, from `trainer fit`), which only the open loop can run.
pub fn load<'a>(
    path: &Path,
    bytes: &'a [u8],
    world: Option<WorldName>,
) -> anyhow::Result<(Model<'a>, Option<WorldName>)> {
    let name = path.display();
    let model = Model::from_bytes(bytes)
        .map_err(anyhow::Error::from)
        .with_context(|| format!("{name}: invalid model file"))?;
    let recorded = WorldName::from_name(model.world());
    let world = match (world, recorded) {
        (Some(w), _) if w.name() != model.world() => anyhow::bail!(
            "{name}: the model was trained on world `{}`, not `{}`",
            model.world(),
            w.name()
        ),
        (Some(w), _) | (None, Some(w)) => w,
        (None, None) => return Ok((model, None)),
    };
    let fits = match world {
        WorldName::Navigation => check_model(&NavWorld::new(NavConfig::default())?, &model),
        WorldName::MountainCar => check_model(&MountainCar::default(), &model),
    };
    fits.map_err(anyhow::Error::from)
        .with_context(|| format!("{name}: model does not fit the {} task", world.name()))?;
    Ok((model, Some(world)))
}
