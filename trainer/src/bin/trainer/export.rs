//! `trainer export`: a model file as C source (`NAME.c`, `NAME.h`), the
//! file's bytes or CMSIS-DSP SVMs ([`svrl_trainer::deploy::export`]), written
//! atomically into a directory.

use std::path::PathBuf;

use anyhow::Context;
use svrl_trainer::deploy::export::{self, ExportFormat};
use svrl_trainer::io::write_atomic;

use crate::outputs::Paths;

/// The formats of `--format`.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum FormatFlag {
    /// The model file as a `const uint8_t[]` and its length (for svrl-ffi).
    CArray,
    /// Per-action `arm_svm_rbf_instance_f32` arrays and parameters (CMSIS-DSP).
    CmsisDsp,
}

impl From<FormatFlag> for ExportFormat {
    fn from(f: FormatFlag) -> Self {
        match f {
            FormatFlag::CArray => Self::CArray,
            FormatFlag::CmsisDsp => Self::CmsisDsp,
        }
    }
}

/// `trainer export`.
#[derive(Debug, Clone, clap::Args)]
pub struct ExportArgs {
    /// Model file to export.
    #[arg(long, value_name = "FILE")]
    pub model: PathBuf,
    /// `c-array` (the file as bytes, for svrl-ffi) or `cmsis-dsp`.
    #[arg(long, value_enum)]
    pub format: FormatFlag,
    /// Directory that receives NAME.c and NAME.h (must exist).
    #[arg(long, value_name = "DIR", default_value = ".")]
    pub out_dir: PathBuf,
    /// C identifier used as the file stem and the prefix of every symbol
    /// [default: svrl_model_data for c-array, svrl_cmsis for cmsis-dsp].
    #[arg(long)]
    pub name: Option<String>,
}

/// Runs `trainer export`: reads and checks the model, writes `NAME.c` and
/// `NAME.h`, prints their paths.
pub fn run(args: &ExportArgs) -> anyhow::Result<()> {
    let format = ExportFormat::from(args.format);
    let name = args
        .name
        .clone()
        .unwrap_or_else(|| format.default_name().to_string());
    // Before any path is made of it.
    export::check_name(&name)?;
    let path = &args.model;
    let c = args.out_dir.join(format!("{name}.c"));
    let h = args.out_dir.join(format!("{name}.h"));
    Paths::new()
        .input("--model", Some(path))
        .output("--out-dir", Some(&c))
        .output("--out-dir", Some(&h))
        .check()?;
    let bytes = crate::outputs::read_model("--model", path)?;
    let origin = path
        .file_name()
        .map_or_else(|| "model".into(), |n| n.to_string_lossy().into_owned());
    let (source, header) = export::export(&bytes, format, &name, &origin)
        .with_context(|| format!("cannot export {}", path.display()))?;
    write_atomic(&h, header.as_bytes())?;
    write_atomic(&c, source.as_bytes())?;
    for f in [c, h] {
        outln!("wrote {}", f.display());
    }
    Ok(())
}
