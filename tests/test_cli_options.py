"""One CLI: the model/run options run, ocp, sweep and fmu share; concise warnings, shown once."""

from __future__ import annotations

import pickle
import subprocess
import sys
import textwrap
import warnings

import pytest
from conftest import REPO, shared_file

from floatsys import reporting
from floatsys.cli import build_parser, main
from floatsys.commands.options import MODEL_KEYWORDS
from floatsys.errors import FloatsysWarning, ModelWarning
from floatsys.hydro.data import HydroDataWarning

RM3_OUT = "WEC-Sim/examples/BEMIO/WAMIT/RM3/rm3.out"

#: A model whose build() reports the keywords it received (as an error, so nothing is solved)
#: after issuing one ModelWarning.
ECHO_MODEL = textwrap.dedent('''
    import warnings

    from floatsys.errors import ModelError, ModelWarning

    RUN_DEFAULTS = {"tf": 10.0, "dt": 0.1}


    def build(*, wave=None, height=None, period=None, Hs=None, Tp=None, seed=None,
              tf=None, dt=None, solver=None, radiation=None, hydro_path=None):
        given = {k: v for k, v in sorted(locals().items()) if v is not None}
        warnings.warn(ModelWarning("echo: built once"), stacklevel=2)
        raise ModelError(f"build got {given}", owner="echo")
''')


@pytest.fixture
def echo_model(tmp_path):
    path = tmp_path / "echo.py"
    path.write_text(ECHO_MODEL)
    return str(path)


def _dests(command: str) -> set[str]:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    return {a.dest for a in sub.choices[command]._actions}


def test_one_definition_of_the_model_options():
    model_opts = set(MODEL_KEYWORDS)
    for command in ("run", "ocp", "fmu"):
        assert model_opts <= _dests(command), command
    # sweep sets the seed itself (--seeds)
    assert model_opts - {"seed"} <= _dests("sweep")
    run_opts = {"tf", "dt", "solver", "radiation", "substeps"}
    assert run_opts <= _dests("run") and run_opts <= _dests("sweep")


@pytest.mark.parametrize("command, extra", [
    ("run", []),
    ("ocp", []),
    ("fmu", ["--out", "x.fmu"]),
    ("sweep", ["--grid", "Hs=1,2", "--scheduler", "serial"]),
])
def test_every_command_passes_the_model_options_to_build(command, extra, echo_model, capsys,
                                                          recwarn):
    argv = [command, echo_model, *extra, "--hydro", "/data/x.out", "--wave", "irregular",
            "--Hs", "1.5", "--Tp", "7"]
    assert main(argv) == 1
    err = capsys.readouterr().err
    assert "echo: build got" in err
    assert "'hydro_path': '/data/x.out'" in err and "'Hs': 1.5" in err and "'Tp': 7.0" in err
    assert len([w for w in recwarn if issubclass(w.category, ModelWarning)]) == 1


def test_warnings_are_one_line_without_source_echo(echo_model):
    # a real process: pytest would capture the warnings before they are formatted
    proc = subprocess.run([sys.executable, "-m", "floatsys", "run", echo_model],
                          capture_output=True, text=True, cwd=REPO, timeout=120)
    assert proc.returncode == 1
    lines = proc.stderr.splitlines()
    assert lines[0] == "ModelWarning: echo: built once"
    assert lines[1].startswith("floatsys run: error: echo: build got")
    assert len(lines) == 2  # no file:line prefix, no echoed source line


def test_formatting_is_scoped_to_the_command():
    before = warnings.formatwarning
    with reporting.concise_warnings():
        assert warnings.formatwarning is reporting.format_warning
        text = reporting.format_warning(ModelWarning("one line"), ModelWarning, "/x/y.py", 3,
                                        "source()")
        assert text == "ModelWarning: one line\n"
        other = reporting.format_warning(UserWarning("u"), UserWarning, "/x/y.py", 3, "src")
        assert "/x/y.py:3" in other  # not floatsys's: Python's own format
    assert warnings.formatwarning is before


def test_substeps_only_with_rk4(echo_model, capsys):
    assert main(["run", "single_body", "--substeps", "4"]) == 1
    assert "--substeps applies to the rk4 solver only" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        main(["run", "--substeps", "0"])


def test_hydro_missing_density_names_the_cli_flag(capsys):
    assert main(["hydro", "wamit_results/buoy/buoy.1"]) == 1
    err = capsys.readouterr().err
    assert "pass --rho" in err and "rho=" not in err


def test_data_problems_are_one_warning_per_file_with_details(capsys):
    import floatsys

    path = shared_file(RM3_OUT)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        floatsys.read_hydro(path, rho=1000.0)
    hydro = [w for w in caught if issubclass(w.category, HydroDataWarning)]
    assert len(hydro) == 1
    message = hydro[0].message
    assert "\n" not in str(message) and f"floatsys hydro {path}" in str(message)
    assert len(message.details) >= 4  # asymmetric A, B, A_inf; negative damping per DOF
    assert main(["hydro", str(path), "--rho", "1000"]) == 0
    out = capsys.readouterr().out
    assert f"warnings:    {len(message.details)}" in out
    for line in message.details:
        assert f"  - {line}" in out


def test_worker_warnings_travel_as_records_and_show_once():
    with reporting.capture() as caught:
        warnings.warn(HydroDataWarning("f.nc: problem", details=["long a", "long b"]), stacklevel=1)
        warnings.warn(UserWarning("plain"), stacklevel=1)
    assert [r["message"] for r in caught] == ["f.nc: problem", "plain"]
    records = pickle.loads(pickle.dumps(caught)) * 3  # e.g. main process + 2 workers
    with warnings.catch_warnings(record=True) as shown:
        warnings.simplefilter("always")
        assert reporting.replay(records) == 2
    assert [type(w.message) for w in shown] == [HydroDataWarning, UserWarning]
    assert shown[0].message.details == ("long a", "long b")


def test_floatsys_warning_keeps_details_through_pickle():
    w = pickle.loads(pickle.dumps(HydroDataWarning("x", details=["d1"])))
    assert isinstance(w, FloatsysWarning) and str(w) == "x" and w.details == ("d1",)
