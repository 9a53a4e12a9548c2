"""``floatsys hydro FILE``: the printed summary and the error paths."""

from __future__ import annotations

from conftest import OES_SPHERE_H5, RM3_CAPYTAINE, shared_file

from floatsys.cli import main

SPHERE_NC = "WEC-Sim/examples/BEMIO/CAPYTAINE/sphere/outputs/sphere_hydrodynamics.nc"


def test_bemio_summary(capsys):
    assert main(["hydro", str(shared_file(OES_SPHERE_H5))]) == 0
    out = capsys.readouterr().out
    assert "format:      bemio-hdf5" in out
    assert "bodies:      sphere" in out
    assert "0.05 .. 12 rad/s (240 values)" in out
    assert "headings:    0 deg" in out
    assert "rho:         1000 kg/m^3    g: 9.81 m/s^2    depth: 200 m" in out
    # A33_inf = 130.877 rho, C33 = 78.531 rho g
    assert "heave=1.309e+05" in out
    assert "C33 = 770389 N/m" in out
    assert "also holds:  radiation_irf, excitation_irf" in out
    # the file's slightly negative heave damping at the top frequencies is reported
    assert "\nwarnings:    " in out
    assert "  - " in out and "radiation_damping[sphere.heave] is negative" in out


def test_rho_override(capsys):
    assert main(["hydro", str(shared_file(OES_SPHERE_H5)), "--rho", "1025"]) == 0
    out = capsys.readouterr().out
    assert "rho:         1025 kg/m^3" in out
    assert "C33 = 789649 N/m" in out  # 78.531 * 1025 * 9.81


def test_capytaine_without_inf_limit_fails_with_the_reason(capsys):
    assert main(["hydro", str(shared_file(RM3_CAPYTAINE))]) == 1
    err = capsys.readouterr().err
    assert err.startswith("floatsys hydro: error: ")
    assert "added_mass_inf" in err and "rm3_hydrodynamics.nc" in err


def test_capytaine_highest_frequency_option(capsys):
    assert main(["hydro", str(shared_file(SPHERE_NC)), "--added-mass-inf", "highest"]) == 0
    out = capsys.readouterr().out
    assert "format:      capytaine-netcdf" in out
    assert "bodies:      floating_sphere" in out
    assert "depth: 50 m" in out
    assert "0.08 .. 8.4 rad/s (417 values)" in out
    assert "highest frequency, 8.4 rad/s" in out
    assert "dropped 3 frequencies with NaN values" in out


def test_option_rejected_for_other_formats(capsys):
    assert main(["hydro", str(shared_file(OES_SPHERE_H5)), "--added-mass-inf", "highest"]) == 1
    assert "applies to Capytaine .nc files only" in capsys.readouterr().err


def test_missing_and_unknown_files(tmp_path, capsys):
    assert main(["hydro", str(tmp_path / "nope.h5")]) == 1
    assert "no such file" in capsys.readouterr().err
    junk = tmp_path / "data.xyz"
    junk.write_text("1 2 3\n")
    assert main(["hydro", str(junk)]) == 1
    assert "unknown hydrodynamic data format" in capsys.readouterr().err
