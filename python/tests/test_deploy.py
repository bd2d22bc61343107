"""svrl.export_c and svrl.quantize give the files of `trainer export` and
`trainer quantize`, byte for byte."""

import pytest

import svrl
from conftest import NAV_MODEL, cli_error, run


@pytest.mark.parametrize("fmt", ["c-array", "cmsis-dsp"])
def test_export_c_writes_the_clis_files(bins, tmp_path, fmt):
    model_path = tmp_path / "nav.bin"
    model_path.write_bytes(NAV_MODEL.read_bytes())
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    run([bins["trainer"], "export", "--model", str(model_path), "--format", fmt,
         "--out-dir", str(tmp_path / "cli"), "--name", "nav_model"])
    c, h = svrl.export_c(svrl.Model.load(model_path), tmp_path / "py", fmt, name="nav_model")
    assert (c, h) == (str(tmp_path / "py" / "nav_model.c"), str(tmp_path / "py" / "nav_model.h"))
    for f in ["nav_model.c", "nav_model.h"]:
        assert (tmp_path / "py" / f).read_bytes() == (tmp_path / "cli" / f).read_bytes()


def test_export_errors(tmp_path, bins):
    m = svrl.Model.load(NAV_MODEL)
    p = run([bins["trainer"], "export", "--model", str(NAV_MODEL), "--format", "c-array",
             "--out-dir", str(tmp_path), "--name", "int"], ok=False)
    with pytest.raises(svrl.ExportError) as e:
        svrl.export_c(m, tmp_path, name="int")
    assert str(e.value) == cli_error(p)
    with pytest.raises(svrl.ExportError, match="format"):
        svrl.export_c(m, tmp_path, format="verilog")
    with pytest.raises(FileNotFoundError):
        svrl.export_c(m, tmp_path / "missing")


def test_quantize_is_trainer_quantize(bins, tmp_path):
    out = tmp_path / "q.bin"
    run([bins["trainer"], "quantize", str(NAV_MODEL), "--out", str(out)])
    q, fidelity = svrl.quantize(svrl.Model.load(NAV_MODEL), fidelity=True)
    assert q.bytes == out.read_bytes()
    assert q.encoding == "i16" and q.quantization["coef_frac"] > 0
    assert fidelity["greedy_agreement"] > 0.99
    with pytest.raises(svrl.QuantizeError, match="already quantized"):
        svrl.quantize(q)


def test_a_simulator_model_is_not_quantized(cartpole_model):
    model, _ = cartpole_model
    with pytest.raises(svrl.QuantizeError, match="implemented for navigation models"):
        svrl.quantize(model)
