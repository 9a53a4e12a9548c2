"""``floatsys fit`` (floatsys.commands.fit)."""

from __future__ import annotations

import re
import warnings

import pytest
from conftest import OES_SPHERE_OUT, shared_file

import floatsys
from floatsys.cli import main
from floatsys.io.openfast_ss import read_ss


@pytest.mark.slow
def test_fit_prints_the_report_and_writes_plot_and_ss(tmp_path, capsys):
    path = shared_file(OES_SPHERE_OUT)
    png = tmp_path / "fit.png"
    ss = tmp_path / "sphere.ss"
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(["fit", str(path), "--rho", "1000",
                     "--plot", str(png), "--ss", str(ss)])
    out = capsys.readouterr().out
    assert code == 0
    assert "sphere.heave" in out and "passivity margin" in out and "R2_K" in out
    assert "radiation IRF" in out  # what was done to the tail / negative damping
    assert png.stat().st_size > 10_000
    model = read_ss(ss, body_names=["sphere"])
    assert model.is_passive
    # heave K(0) of the written model against the kernel it was fitted to (which includes the
    # extrapolated high-frequency tail, ~3 % above BEMIO's 96.70 * rho computed without a tail):
    # the default fit (1 % in-band error of B and A, no pole above the data) is within 1 % at
    # t = 0 as well
    hydro = floatsys.read_hydro(path, rho=1000.0)
    k_data = floatsys.radiation_irf(hydro, [0.0]).sel(
        influenced_dof="sphere.heave", radiating_dof="sphere.heave").values[0]
    k0 = model.impulse_response([0.0])[0, 2, 2]
    assert abs(k0 / k_data - 1) < 0.01
    assert abs(k_data / 96.70e3 - 1) < 0.05


def test_fit_missing_file_is_a_clean_error(tmp_path, capsys):
    code = main(["fit", str(tmp_path / "nothing.out"), "--rho", "1000"])
    err = capsys.readouterr().err
    assert code == 1
    assert "floatsys fit: error:" in err and "nothing.out" in err


def test_fit_help_lists_options(capsys):
    with pytest.raises(SystemExit) as exc:
        main(["fit", "--help"])
    assert exc.value.code == 0
    out = capsys.readouterr().out
    for opt in ("--rho", "--g", "--tolerance", "--max-order", "--plot", "--ss", "--skip-threshold",
                "--band"):
        assert opt in out


def test_default_tolerance_is_met_and_reported_as_met(capsys):
    """Issue 11: at the default tolerance every fitted pair of the OES sphere reads ``met: yes``
    and no FitWarning is raised; the report says what the tolerance means."""
    from floatsys.hydro.prony import FitWarning

    path = shared_file(OES_SPHERE_OUT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        warnings.simplefilter("error", FitWarning)
        code = main(["fit", str(path), "--rho", "1000"])
    out = capsys.readouterr().out
    assert code == 0
    rows = [ln for ln in out.splitlines() if ln.strip().startswith("sphere.")
            and ln.split()[-1] in ("yes", "no")]
    assert rows and all(ln.split()[-1] == "yes" for ln in rows), out
    assert "largest in-band error of B" in out and "unreduced fit" in out


def test_fit_band_option_sets_the_error_band(capsys):
    path = shared_file(OES_SPHERE_OUT)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        code = main(["fit", str(path), "--rho", "1000", "--band", "5"])
    assert code == 0
    assert re.search(r"over [0-9.]+\.\.5 rad/s", capsys.readouterr().out)
