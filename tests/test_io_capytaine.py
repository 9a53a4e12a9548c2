"""Capytaine NetCDF reader: WEC-Sim's Capytaine 2.3.1 runs of RM3 and the sphere.

Capytaine 3.0 output (our own BEM run) is read in tests/test_bem.py.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import xarray as xr
from conftest import RM3_CAPYTAINE, shared_file

from floatsys.errors import HydroFileError, MissingHydroFileError
from floatsys.hydro.data import HydroDataWarning
from floatsys.io import read_hydro
from floatsys.io.capytaine import read_capytaine_nc

SPHERE_NC = "WEC-Sim/examples/BEMIO/CAPYTAINE/sphere/outputs/sphere_hydrodynamics.nc"
RM3_DOT3 = "WEC-Sim/examples/BEMIO/WAMIT/RM3/rm3.3"
RM3_DOT1 = "WEC-Sim/examples/BEMIO/WAMIT/RM3/rm3.1"
FH = "rm3_float.heave"


def _rm3():
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        return read_capytaine_nc(shared_file(RM3_CAPYTAINE), added_mass_inf="highest")


@pytest.fixture(scope="module")
def rm3():
    return _rm3()


def _wamit_rows(path, period, ncol):
    """Rows of a header-line WAMIT numeric file at one period (independent of floatsys)."""
    rows = [ln.split() for ln in path.read_text().splitlines()[1:] if ln.strip()]
    data = np.array([[float(v) for v in r[:ncol]] for r in rows if len(r) >= ncol])
    return data[np.isclose(data[:, 0], period, rtol=1e-5)]


def test_no_infinite_frequency_raises_unless_asked():
    with pytest.raises(HydroFileError) as err:
        read_capytaine_nc(shared_file(RM3_CAPYTAINE))
    assert err.value.field == "added_mass_inf"
    assert "added_mass_inf='highest'" in str(err.value)
    with pytest.warns(HydroDataWarning, match="highest frequency, 5.2 rad/s"):
        h = read_capytaine_nc(shared_file(RM3_CAPYTAINE), added_mass_inf="highest")
    np.testing.assert_array_equal(h["added_mass_inf"].values,
                                  h["added_mass"].sel(omega=5.2).values)


def test_rm3_asymmetry_is_reported():
    # Both Capytaine's and WAMIT's RM3 float have A(1,5) and A(5,1) far apart: reported.
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        read_capytaine_nc(shared_file(RM3_CAPYTAINE), added_mass_inf="highest")
    msgs = [str(w.message) for w in caught if issubclass(w.category, HydroDataWarning)]
    assert any("added_mass is not symmetric: (rm3_float.surge, rm3_float.pitch)" in m
               for m in msgs)


def test_rm3_values_and_dof_mapping(rm3):
    assert rm3.attrs["rho"] == 1000.0 and rm3.attrs["g"] == 9.81
    assert np.isinf(rm3.attrs["water_depth"])
    assert [str(b) for b in rm3["body"].values] == ["rm3_float", "rm3_spar"]
    assert str(rm3["influenced_dof"].values[8]) == "rm3_spar.heave"
    a33 = float(rm3["added_mass"].sel(omega=0.02, influenced_dof=FH, radiating_dof=FH))
    assert a33 == pytest.approx(2.0217e6, rel=1e-4)
    # WAMIT on the same geometry: 1.9883e6 kg; two BEM codes, ~2 % apart at the lowest w
    assert a33 == pytest.approx(1.9883e6, rel=0.03)
    assert rm3.attrs["capytaine_version"] == "2.3.1"


def test_radiation_matrices_are_in_wamit_order(rm3):
    # The RM3 float's surge-pitch coupling is far from symmetric, which exposes the I/J order.
    w = 1.02
    rows = _wamit_rows(shared_file(RM3_DOT1), 2 * np.pi / w, 5)
    wam = {(int(r[1]), int(r[2])): r[3] * 1000.0 for r in rows}
    a = rm3["added_mass"].sel(omega=w, method="nearest").values
    assert a[0, 4] == pytest.approx(wam[(1, 5)], rel=0.06)
    assert a[4, 0] == pytest.approx(wam[(5, 1)], rel=0.06)
    # the swapped order would be 25-40 % off
    assert abs(a[4, 0] / wam[(1, 5)] - 1) > 0.2


def test_phase_is_converted_to_exp_plus_iwt(rm3):
    # WAMIT .3 of the same geometry (exp(+iwt)); Capytaine stores the complex conjugate.
    for w in (0.52, 2.02):
        rows = _wamit_rows(shared_file(RM3_DOT3), 2 * np.pi / w, 7)
        r = rows[rows[:, 2] == 3][0]
        x_wamit = (r[5] + 1j * r[6]) * 1000.0 * 9.81
        x = complex(rm3["excitation_force"].sel(wave_direction=0.0, influenced_dof=FH)
                    .sel(omega=w, method="nearest"))
        assert abs(x) == pytest.approx(abs(x_wamit), rel=0.06)
        assert abs(np.angle(x / x_wamit)) < np.radians(5.0)
    # low frequency: heave excitation -> C33, real positive, phase lead small and positive
    x_low = complex(rm3["excitation_force"].sel(omega=0.02, wave_direction=0.0,
                                                influenced_dof=FH))
    c33 = float(rm3["hydrostatic_stiffness"].sel(influenced_dof=FH, radiating_dof=FH))
    assert x_low.real == pytest.approx(c33, rel=2e-3)
    assert x_low.imag > 0


def test_excitation_is_fk_plus_diffraction(rm3):
    total = rm3["excitation_force"].values
    parts = rm3["froude_krylov_force"].values + rm3["diffraction_force"].values
    np.testing.assert_allclose(total, parts, rtol=1e-9, atol=1e-9 * np.abs(total).max())


def test_sphere_single_body_nan_rows_dropped_and_depth():
    with pytest.warns(HydroDataWarning, match="dropped 3 frequencies with NaN"):
        h = read_capytaine_nc(shared_file(SPHERE_NC), added_mass_inf="highest")
    assert [str(b) for b in h["body"].values] == ["floating_sphere"]
    assert str(h["influenced_dof"].values[2]) == "floating_sphere.heave"
    assert h.attrs["water_depth"] == 50.0
    assert float(h["omega"].min()) == pytest.approx(0.08)
    assert "dropped 3 frequencies" in h.attrs["notes"]


def test_rho_override_rescales_and_g_override_warns(rm3):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        h = read_capytaine_nc(shared_file(RM3_CAPYTAINE), rho=1025.0, added_mass_inf="highest")
    np.testing.assert_allclose(h["added_mass"].values, 1.025 * rm3["added_mass"].values)
    np.testing.assert_allclose(h["hydrostatic_stiffness"].values,
                               1.025 * rm3["hydrostatic_stiffness"].values)
    with pytest.warns(HydroDataWarning, match="only the hydrostatic stiffness is rescaled"):
        h2 = read_capytaine_nc(shared_file(RM3_CAPYTAINE), g=9.80665,
                               added_mass_inf="highest")
    np.testing.assert_allclose(h2["hydrostatic_stiffness"].values,
                               9.80665 / 9.81 * rm3["hydrostatic_stiffness"].values)
    np.testing.assert_array_equal(h2["added_mass"].values, rm3["added_mass"].values)


def _sphere_copy(tmp_path, edit):
    with xr.open_dataset(shared_file(SPHERE_NC)) as ds:
        ds = edit(ds.load())
    out = tmp_path / "edited.nc"
    ds.to_netcdf(out)
    return out


def test_missing_variable_is_named(tmp_path):
    bad = _sphere_copy(tmp_path, lambda ds: ds.drop_vars("hydrostatic_stiffness"))
    with pytest.raises(HydroFileError) as err:
        read_capytaine_nc(bad, added_mass_inf="highest")
    assert err.value.field == "hydrostatic_stiffness"
    assert str(bad) in str(err.value)


def test_non_rigid_dof_is_rejected(tmp_path):
    def rename(ds):
        names = [str(v) for v in ds["radiating_dof"].values]
        names[5] = "Flex1"
        return ds.assign_coords(radiating_dof=names, influenced_dof=names)

    bad = _sphere_copy(tmp_path, rename)
    with pytest.raises(HydroFileError, match="'Flex1' is not a rigid-body DOF"):
        read_capytaine_nc(bad, added_mass_inf="highest")


def test_dof_order_in_file_does_not_matter(tmp_path):
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", HydroDataWarning)
        ref = read_capytaine_nc(shared_file(SPHERE_NC), added_mass_inf="highest")
        shuffled = _sphere_copy(tmp_path, lambda ds: ds.isel(
            radiating_dof=[2, 0, 5, 1, 4, 3], influenced_dof=[4, 2, 0, 3, 5, 1]))
        h = read_capytaine_nc(shuffled, added_mass_inf="highest")
    for name in ("added_mass", "radiation_damping", "hydrostatic_stiffness", "excitation_force"):
        np.testing.assert_array_equal(h[name].values, ref[name].values)


def test_truncated_file_names_the_file(tmp_path):
    src = shared_file(SPHERE_NC)
    bad = tmp_path / "trunc.nc"
    bad.write_bytes(src.read_bytes()[: src.stat().st_size // 3])
    with pytest.raises(HydroFileError) as err:
        read_capytaine_nc(bad)
    assert str(bad) in str(err.value)


def test_not_netcdf(tmp_path):
    bad = tmp_path / "junk.nc"
    bad.write_text("this is not a NetCDF file\n")
    with pytest.raises(HydroFileError, match="cannot read as NetCDF"):
        read_hydro(bad)


def test_missing_file(tmp_path):
    with pytest.raises(MissingHydroFileError):
        read_capytaine_nc(tmp_path / "nope.nc")
