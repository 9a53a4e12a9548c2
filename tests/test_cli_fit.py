"""``floatsys fit`` (floatsys.commands.fit)."""

from __future__ import annotations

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
    # the default 1 - R2_K <= 1e-5 bounds the error at t = 0 to well below 1 %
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
    for opt in ("--rho", "--g", "--tolerance", "--max-order", "--plot", "--ss", "--skip-threshold"):
        assert opt in out
