"""``floatsys fmu MODEL --out X.fmu`` end to end, on a model file defining build()."""

from __future__ import annotations

from pathlib import Path

import pytest
from fmpy import read_model_description

from floatsys.cli import main

MODEL = '''
import sys
sys.path.insert(0, {tests!r})
from fmu_doubles import HeaveBuoy


def build(**overrides):
    return HeaveBuoy()
'''


def _model_file(tmp_path: Path) -> Path:
    f = tmp_path / "buoy_model.py"
    f.write_text(MODEL.format(tests=str(Path(__file__).parent)))
    return f


@pytest.mark.slow
def test_cli_exports_and_validates(tmp_path, capsys):
    out = tmp_path / "cli.fmu"
    code = main(["fmu", str(_model_file(tmp_path)), "--out", str(out), "--fmi", "3",
                 "--solver", "rk4", "--build-dir", str(tmp_path / "b")])
    assert code == 0
    text = capsys.readouterr().out
    assert "validation: no problems" in text and "3 states" in text
    md = read_model_description(str(out))
    assert md.fmiVersion == "3.0"
    assert next(v for v in md.modelVariables if v.name == "solver.method").start == "1"


def test_cli_skips_validation_and_reports_unknown_models(tmp_path, capsys):
    code = main(["fmu", str(_model_file(tmp_path)), "--out", str(tmp_path / "x.fmu"),
                 "--build-dir", str(tmp_path / "b"), "--no-validate"])
    assert code == 0
    code = main(["fmu", "no_such_model", "--out", str(tmp_path / "y.fmu")])
    assert code == 1
    assert "unknown model" in capsys.readouterr().err
