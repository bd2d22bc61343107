//! Every command's inputs and outputs, checked before any work starts: no
//! output may be an input or another output (after symbolic links, by
//! inode), and every output must be writable where it is
//! ([`svrl_io::output::check`]).

use std::path::Path;

use anyhow::Context;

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
            svrl_io::output::check(path).with_context(|| format!("{flag}"))?;
        }
        Ok(())
    }
}
