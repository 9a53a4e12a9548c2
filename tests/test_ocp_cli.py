"""``floatsys ocp MODEL``: a model file in tmp_path that builds the heave test double."""

from __future__ import annotations

import argparse
import textwrap

import numpy as np
import pytest

from floatsys.cli import main
from floatsys.commands import ocp as ocp_command
from floatsys.results import load_results
from tests.test_ocp import HeaveDouble


@pytest.fixture
def model_file(tmp_path):
    path = tmp_path / "double.py"
    path.write_text(textwrap.dedent("""
        from tests.test_ocp import HeaveDouble

        def build(*, period=None, height=None, **_):
            return HeaveDouble(period=2.0 if period is None else period,
                               amplitude=0.5 if height is None else height / 2)
    """))
    return path


def test_add_parser_returns_the_subparser() -> None:
    parser = argparse.ArgumentParser()
    sub = parser.add_subparsers(dest="command")
    p = ocp_command.add_parser(sub)
    args = p.parse_args(["m", "--kind", "reactive", "--bounds", "1", "2"])
    assert args.kind == "reactive" and args.bounds == [1.0, 2.0]


def test_constant_damping_from_the_command_line(model_file, tmp_path, capsys) -> None:
    out = tmp_path / "res.nc"
    code = main(["ocp", str(model_file), "--horizon", "4", "--out", str(out)])
    assert code == 0
    text = capsys.readouterr().out
    assert "optimal damping" in text and "mean absorbed power" in text
    res = load_results(out)
    _, z = HeaveDouble().impedance(np.pi)
    assert res.attrs["optimal_damping"] == pytest.approx(abs(z), rel=1e-4)
    assert res.attrs["window_end"] == pytest.approx(4.0)


def test_reactive_with_limit_and_period_override(model_file, capsys) -> None:
    code = main(["ocp", str(model_file), "--kind", "reactive", "--force-limit", "300",
                 "--period", "3", "--horizon", "6.5"])
    assert code == 0
    text = capsys.readouterr().out
    assert "window 0..6 s (periodic)" in text  # rounded down to two 3 s periods
    f_min, f_max = (float(v) for v in text.split("force: ")[1].split(" N")[0].split(" .. "))
    assert max(abs(f_min), abs(f_max)) <= 300 * (1 + 1e-6)


@pytest.mark.parametrize(
    ("argv", "field"),
    [(["--bounds", "5", "1"], "bounds"), (["--damper", "winch"], "damper"),
     (["--horizon", "1"], "horizon"), (["--force-limit", "10"], "force_limit")],
)
def test_bad_input_is_a_clear_error(model_file, capsys, argv, field) -> None:
    code = main(["ocp", str(model_file), *argv])
    assert code == 1
    assert field in capsys.readouterr().err
