"""The README's Python example runs as written (in a temporary directory)
and does what its comments say."""

import re

import pytest

from conftest import ROOT, needs_gym


@needs_gym
def test_the_readme_example_runs(tmp_path, monkeypatch, capsys):
    text = (ROOT / "README.md").read_text()
    section = text.split("\n## Python\n", 1)[1].split("\n## ", 1)[0]
    blocks = re.findall(r"```python\n(.*?)```", section, re.S)
    assert len(blocks) == 1 and len(blocks[0].strip().splitlines()) <= 10
    monkeypatch.chdir(tmp_path)
    exec(compile(blocks[0], "README.md", "exec"), {})
    assert "return -100.56 ± 7.40" in capsys.readouterr().out
    assert (tmp_path / "mountain-car.bin").stat().st_size > 0
    assert "svrl_model_data" in (tmp_path / "svrl_model_data.c").read_text()
    assert (tmp_path / "svrl_model_data.h").exists()
