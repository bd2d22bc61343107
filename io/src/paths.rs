//! Inputs and outputs kept apart: an output that resolves to an input, or
//! to another output, is refused before any work starts.
//!
//! A path is resolved after symbolic links: the whole path with
//! `canonicalize` when it exists (and then also identified by device and
//! inode, which catches hard links and bind mounts), else its parent's
//! canonical form joined with its file name. Two paths clash when their
//! resolved forms are equal or they are the same existing file. The null
//! device is the one exception: any number of outputs may discard into
//! `/dev/null` (reading it is harmless too).

use std::os::unix::fs::MetadataExt;
use std::path::{Path, PathBuf};

/// An output that is an input or another output.
#[derive(Debug, Clone, thiserror::Error)]
#[error("{out_flag} {} and {other_flag} {} are the same file ({}): {}", out.display(), other.display(), resolved.display(), if *other_is_input { "writing it would destroy the input" } else { "two outputs cannot share one file" })]
pub struct ClashError {
    /// The output's flag, e.g. `--out`.
    pub out_flag: String,
    /// The output as given.
    pub out: PathBuf,
    /// The other path's flag.
    pub other_flag: String,
    /// The other path as given.
    pub other: PathBuf,
    /// What both resolve to.
    pub resolved: PathBuf,
    /// Whether the other path is an input.
    pub other_is_input: bool,
}

/// A path resolved as the module doc says.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct Resolved {
    /// The canonical path (or the canonical parent joined with the name).
    pub path: PathBuf,
    /// Device and inode, when the file exists.
    pub id: Option<(u64, u64)>,
}

/// Resolves `path`.
#[must_use]
pub fn resolve(path: &Path) -> Resolved {
    let id = std::fs::metadata(path).ok().map(|m| (m.dev(), m.ino()));
    if let Ok(c) = std::fs::canonicalize(path) {
        return Resolved { path: c, id };
    }
    let absolute = std::path::absolute(path).unwrap_or_else(|_| path.to_path_buf());
    let path = match (absolute.parent(), absolute.file_name()) {
        (Some(parent), Some(name)) => {
            std::fs::canonicalize(parent).map_or_else(|_| absolute.clone(), |p| p.join(name))
        }
        _ => absolute,
    };
    Resolved { path, id }
}

impl Resolved {
    fn same(&self, other: &Resolved) -> bool {
        self.path == other.path || (self.id.is_some() && self.id == other.id)
    }
}

fn null_device() -> Option<(u64, u64)> {
    std::fs::metadata("/dev/null")
        .ok()
        .map(|m| (m.dev(), m.ino()))
}

/// Refuses any output (flag, path) that resolves to one of `inputs` or to
/// an earlier output. The null device is never a clash.
///
/// # Errors
///
/// The first clash, naming both flags and paths.
pub fn check_distinct(
    inputs: &[(&str, &Path)],
    outputs: &[(&str, &Path)],
) -> Result<(), Box<ClashError>> {
    let null = null_device();
    let ins: Vec<Resolved> = inputs.iter().map(|(_, p)| resolve(p)).collect();
    let outs: Vec<Resolved> = outputs.iter().map(|(_, p)| resolve(p)).collect();
    for (i, (out_flag, out)) in outputs.iter().enumerate() {
        let r = &outs[i];
        let clash = |other_flag: &str, other: &Path, other_is_input| ClashError {
            out_flag: (*out_flag).to_string(),
            out: out.to_path_buf(),
            other_flag: other_flag.to_string(),
            other: other.to_path_buf(),
            resolved: r.path.clone(),
            other_is_input,
        };
        if r.id.is_some() && r.id == null {
            continue;
        }
        for ((flag, path), ri) in inputs.iter().zip(&ins) {
            if r.same(ri) {
                return Err(Box::new(clash(flag, path, true)));
            }
        }
        for ((flag, path), ro) in outputs[..i].iter().zip(&outs) {
            if r.same(ro) {
                return Err(Box::new(clash(flag, path, false)));
            }
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn same_file_by_any_name_is_refused_naming_both_flags() {
        let dir = tempfile::tempdir().unwrap();
        let m = dir.path().join("m.bin");
        std::fs::write(&m, b"x").unwrap();
        let link = dir.path().join("link.bin");
        std::os::unix::fs::symlink(&m, &link).unwrap();
        let hard = dir.path().join("hard.bin");
        std::fs::hard_link(&m, &hard).unwrap();
        let dotted = dir.path().join(".").join("m.bin");
        for out in [&m, &link, &hard, &dotted] {
            let e = check_distinct(&[("--model", &m)], &[("--trace", out)]).unwrap_err();
            let s = e.to_string();
            assert!(s.contains("--trace") && s.contains("--model"), "{s}");
            assert!(s.contains("destroy the input"), "{s}");
        }
        let new = dir.path().join("new.csv");
        let e = check_distinct(&[], &[("--out", &new), ("--curve", &new)]).unwrap_err();
        assert!(e.to_string().contains("two outputs"), "{e}");
        let other = dir.path().join("other.csv");
        check_distinct(&[("--model", &m)], &[("--out", &new), ("--curve", &other)]).unwrap();
    }

    #[test]
    fn any_number_of_outputs_may_discard_into_dev_null() {
        let null = Path::new("/dev/null");
        check_distinct(&[("--config", null)], &[("--out", null), ("--curve", null)]).unwrap();
    }
}
