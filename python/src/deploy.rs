//! The deployment steps of the command line from Python: `export_c` is
//! `trainer export` (svrl-trainer's `deploy::export::export`, `NAME.c` and
//! `NAME.h` written atomically by svrl-io), `quantize` is `trainer
//! quantize` (svrl-trainer's `deploy::quantize_file`).

use std::path::PathBuf;

use pyo3::prelude::*;
use pyo3::types::PyDict;
use svrl_trainer::deploy::export::{self, ExportFormat};
use svrl_trainer::deploy::quantize::Refit;
use svrl_trainer::deploy::quantize_file;

use crate::errors::{Kind, error, os_error};
use crate::model::PyModel;

/// Writes `model` as C source into the existing directory `out_dir`:
/// `format` `"c-array"` (the file's bytes, for svrl-ffi) or `"cmsis-dsp"`
/// (per-action `arm_svm_rbf_instance_f32`); `name` is the file stem and
/// the symbols' prefix (default `svrl_model_data` or `svrl_cmsis`).
/// Returns the paths written, the `.c` first.
#[pyfunction]
#[pyo3(signature = (model, out_dir, format = "c-array", name = None))]
pub fn export_c(
    model: &Bound<'_, PyModel>,
    out_dir: PathBuf,
    format: &str,
    name: Option<String>,
) -> PyResult<(PathBuf, PathBuf)> {
    let format = match format {
        "c-array" => ExportFormat::CArray,
        "cmsis-dsp" => ExportFormat::CmsisDsp,
        other => {
            return Err(error(
                Kind::Export,
                format!("format {other:?} is not one of \"c-array\", \"cmsis-dsp\""),
            ));
        }
    };
    let name = name.unwrap_or_else(|| format.default_name().to_string());
    export::check_name(&name).map_err(|e| error(Kind::Export, e.to_string()))?;
    let m = model.get();
    let origin = m.origin().unwrap_or("model").to_string();
    let (source, header) = export::export(m.file_bytes(), format, &name, &origin)
        .map_err(|e| error(Kind::Export, format!("cannot export {origin}: {e}")))?;
    let c = out_dir.join(format!("{name}.c"));
    let h = out_dir.join(format!("{name}.h"));
    for (path, text) in [(&h, &header), (&c, &source)] {
        svrl_io::write(path, text.as_bytes()).map_err(|e| os_error(e.io_error(), e.to_string()))?;
    }
    Ok((c, h))
}

/// `trainer quantize`: the int16 model of an f32 navigation model and its
/// fidelity against it (`refit`: `"lsq"`, `"bias"` or `"none"`).
#[pyfunction]
#[pyo3(signature = (model, refit = "lsq"))]
pub fn quantize<'py>(
    py: Python<'py>,
    model: &Bound<'py, PyModel>,
    refit: &str,
) -> PyResult<(PyModel, Bound<'py, PyDict>)> {
    let refit = match refit {
        "lsq" => Refit::LeastSquares,
        "bias" => Refit::Bias,
        "none" => Refit::None,
        other => {
            return Err(error(
                Kind::Quantize,
                format!("refit {other:?} is not one of \"lsq\", \"bias\", \"none\""),
            ));
        }
    };
    let m = model.get();
    let bytes = m.file_bytes();
    let (q, f) = py
        .detach(|| quantize_file(bytes, refit))
        .map_err(|e| error(Kind::Quantize, e.to_string()))?;
    let d = PyDict::new(py);
    d.set_item("observations", f.observations)?;
    d.set_item("greedy_agreement", f.greedy_agreement)?;
    d.set_item("distinct_observations", f.distinct_observations)?;
    d.set_item("distinct_greedy_agreeing", f.distinct_greedy_agreeing)?;
    d.set_item("positive_set_agreement", f.positive_set_agreement)?;
    d.set_item("f32_success_rate", f.f32_deployed.success_rate)?;
    d.set_item("i16_success_rate", f.quantized_deployed.success_rate)?;
    d.set_item("f32_mean_steps", f.f32_deployed.mean_steps)?;
    d.set_item("i16_mean_steps", f.quantized_deployed.mean_steps)?;
    d.set_item("summary", f.render())?;
    let qm = PyModel::new(&q, m.origin().map(|o| format!("{o}.i16")))
        .map_err(|e| error(Kind::Model, e.to_string()))?;
    Ok((qm, d))
}
