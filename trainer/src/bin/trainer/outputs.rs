//! Every command's inputs and outputs, checked before any work starts: no
//! output may be an input or another output (after symbolic links, by
//! inode), and every output must be writable where it is
//! ([`svrl_io::output::check`]).

use std::path::Path;

use anyhow::Context;
use svrl_trainer::budget;

/// Reads the model file `path` (given as `flag`) header first, never past
/// the length its header declares, and refuses a declared length that
/// passes the memory budget before reading the payload.
pub fn read_model(flag: &str, path: &Path) -> anyhow::Result<Vec<u8>> {
    let limit = budget::get().saturating_sub(budget::in_use());
    let what = format!(
        "a model file may have in the memory budget ({} left, --memory)",
        svrl_io::memory::human(limit)
    );
    svrl_io::read::read_model(path, limit, &what).with_context(|| flag.to_string())
}

/// Checks that a text input `path` (given as `flag`), read into memory
/// whole with about `factor` bytes of data per byte of text, fits in the
/// memory budget.
pub fn check_input_size(flag: &str, path: &Path, factor: u64) -> anyhow::Result<()> {
    if let Ok(m) = std::fs::metadata(path)
        && m.is_file()
    {
        let need = m.len().saturating_mul(factor);
        budget::check(
            || format!("{flag} {} ({} bytes) and its data", path.display(), m.len()),
            need,
            |left| {
                Some(format!(
                    "files up to about {} fit",
                    svrl_io::memory::human(left / factor.max(1))
                ))
            },
        )?;
    }
    Ok(())
}

/// The paths of one command: `(flag, path)` pairs.
#[derive(Debug, Default)]
pub struct Paths<'a> {
    inputs: Vec<(&'a str, &'a Path)>,
    outputs: Vec<(&'a str, &'a Path)>,
}

impl<'a> Paths<'a> {
    /// No paths yet.
    pub fn new() -> Self {
        Self::default()
    }

    /// An input read by the command (if given).
    pub fn input(mut self, flag: &'a str, path: Option<&'a Path>) -> Self {
        if let Some(p) = path {
            self.inputs.push((flag, p));
        }
        self
    }

    /// An output written by the command (if given).
    pub fn output(mut self, flag: &'a str, path: Option<&'a Path>) -> Self {
        if let Some(p) = path {
            self.outputs.push((flag, p));
        }
        self
    }

    /// Refuses clashes, then checks each output.
    pub fn check(self) -> anyhow::Result<()> {
        svrl_io::check_distinct(&self.inputs, &self.outputs)?;
        for (flag, path) in &self.outputs {
            svrl_io::output::check(path).with_context(|| flag.to_string())?;
        }
        Ok(())
    }
}
