"""BEMIO HDF5 reader: the OES sphere file against its own WAMIT .out."""

from __future__ import annotations

import shutil
import warnings

import h5py
import numpy as np
import pytest
from conftest import OES_SPHERE_H5, OES_SPHERE_OUT, shared_file

from floatsys.errors import HydroFileError, MissingHydroFileError
from floatsys.io import read_hydro
from floatsys.io.bemio import read_bemio_h5

H = "sphere.heave"


def _read(path, **kw):
    with warnings.catch_warnings():
        # the file's top-frequency heave damping is slightly negative (reported, tested elsewhere)
        warnings.simplefilter("ignore")
        return read_bemio_h5(path, **kw)


@pytest.fixture(scope="module")
def sphere():
    return _read(shared_file(OES_SPHERE_H5))


def _pair(h, name, i=H, j=H):
    return h[name].sel(influenced_dof=i, radiating_dof=j)


def test_known_values_dimensionalised_with_file_rho_g(sphere):
    rho, g = 1000.0, 9.81
    assert sphere.attrs["rho"] == rho and sphere.attrs["g"] == g
    assert float(_pair(sphere, "added_mass_inf")) / rho == pytest.approx(130.877, rel=1e-5)
    assert float(_pair(sphere, "hydrostatic_stiffness")) / (rho * g) == pytest.approx(78.531,
                                                                                     rel=1e-5)
    assert float(_pair(sphere, "radiation_irf").isel(irf_time=0)) / rho == pytest.approx(
        96.70, rel=1e-4)
    # the sphere.out block at T = 6.283185 s: A33 = 152.0806, B33 = 88.53946 (nondimensional)
    w1 = sphere["omega"].sel(omega=1.0, method="nearest")
    assert float(w1) == pytest.approx(1.0, rel=1e-6)
    assert float(_pair(sphere, "added_mass").sel(omega=w1)) / rho == pytest.approx(152.0806,
                                                                                  rel=1e-6)
    assert float(_pair(sphere, "radiation_damping").sel(omega=w1)) / (rho * float(w1)) == (
        pytest.approx(88.53946, rel=1e-6))


def test_phase_convention_matches_wamit(sphere):
    # sphere.out, diffraction, T = 6.283185 s: Mod X3 = 41.67828, phase 13 deg (whole degrees)
    x3 = complex(sphere["excitation_force"].sel(influenced_dof=H, wave_direction=0.0)
                 .sel(omega=1.0, method="nearest")) / 9810.0
    assert abs(x3) == pytest.approx(41.67828, rel=1e-6)
    assert np.degrees(np.angle(x3)) == pytest.approx(13.0, abs=0.5)


def test_irf_orientation_and_consistency_with_damping(sphere):
    k = sphere["radiation_irf"]
    assert k.dims == ("irf_time", "influenced_dof", "radiating_dof")
    assert k.shape == (1001, 6, 6)
    t = sphere["irf_time"].values
    assert t[0] == 0.0 and t[-1] == pytest.approx(15.0)
    # K(0) = (2/pi) int B dw over the file's band (BEMIO integrates the same data)
    b = _pair(sphere, "radiation_damping").values
    k0 = 2 / np.pi * np.trapezoid(b, sphere["omega"].values)
    assert float(k.sel(influenced_dof=H, radiating_dof=H)[0]) == pytest.approx(k0, rel=1e-3)
    # surge-pitch coupling is non-zero and symmetric for the sphere (the .out's B15 and B51
    # differ in the 6th digit, so the kernels agree to ~1e-5 of their peak)
    k15 = k.sel(influenced_dof="sphere.surge", radiating_dof="sphere.pitch").values
    k51 = k.sel(influenced_dof="sphere.pitch", radiating_dof="sphere.surge").values
    assert np.abs(k15).max() > 100 * 1000
    np.testing.assert_allclose(k15, k51, rtol=0, atol=1e-5 * np.abs(k15).max())


def test_excitation_irf_is_inverse_transform_of_x(sphere):
    e = sphere["excitation_irf"].sel(wave_direction=0.0, influenced_dof=H)
    assert sphere["excitation_irf"].dims == ("excitation_irf_time", "wave_direction",
                                             "influenced_dof")
    t = sphere["excitation_irf_time"].values
    assert t[0] == pytest.approx(-62.5) and t[-1] == pytest.approx(62.5)
    x = sphere["excitation_force"].sel(wave_direction=0.0, influenced_dof=H).values
    w = sphere["omega"].values
    # h(0) = (1/pi) int_0^inf Re X dw
    h0 = np.trapezoid(x.real, w) / np.pi
    assert float(e.sel(excitation_irf_time=0.0)) == pytest.approx(h0, rel=2e-3)


def test_agrees_with_wamit_out_of_the_same_run(sphere):
    pytest.importorskip("floatsys.io.wamit")
    from floatsys.io.wamit import read_wamit_out

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        out = read_wamit_out(shared_file(OES_SPHERE_OUT), rho=1000.0, g=9.81)
    np.testing.assert_allclose(out["omega"].values, sphere["omega"].values, rtol=1e-6)
    for name in ("added_mass", "radiation_damping"):
        a, b = out[name].values, sphere[name].values
        np.testing.assert_allclose(b, a, rtol=1e-5, atol=1e-6 * np.abs(a).max())
    np.testing.assert_allclose(sphere["added_mass_inf"].values, out["added_mass_inf"].values,
                               rtol=1e-5, atol=1e-3)
    xo = out["excitation_force"].sel(influenced_dof=H).values
    xb = sphere["excitation_force"].sel(influenced_dof=H).values
    np.testing.assert_allclose(np.abs(xb), np.abs(xo), rtol=1e-5)
    # the .out prints phases in whole degrees
    np.testing.assert_allclose(np.angle(xb * np.conj(xo)), 0.0, atol=np.radians(0.51))


def test_rho_override_scales_everything(sphere):
    h = _read(shared_file(OES_SPHERE_H5), rho=1025.0)
    assert h.attrs["rho"] == 1025.0
    for name in ("added_mass", "radiation_damping", "radiation_irf", "hydrostatic_stiffness"):
        np.testing.assert_allclose(h[name].values, 1.025 * sphere[name].values, rtol=1e-12)
    np.testing.assert_allclose(h["excitation_force"].values,
                               1.025 * sphere["excitation_force"].values, rtol=1e-12)


def test_dispatch_and_all_nan_parts_omitted(sphere):
    h = None
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        h = read_hydro(shared_file(OES_SPHERE_H5))
    assert h.attrs["format"] == "bemio-hdf5"
    # this file's Froude-Krylov and scattering parts are NaN placeholders: not carried over
    assert "froude_krylov_force" not in h.data_vars
    assert "froude-krylov is all NaN" in h.attrs["notes"]


def test_truncated_file(tmp_path):
    src = shared_file(OES_SPHERE_H5)
    bad = tmp_path / "sphere.h5"
    bad.write_bytes(src.read_bytes()[: src.stat().st_size // 2])
    with pytest.raises(HydroFileError) as err:
        read_bemio_h5(bad)
    assert str(bad) in str(err.value)


def test_missing_dataset_is_named(tmp_path):
    bad = tmp_path / "sphere.h5"
    shutil.copy(shared_file(OES_SPHERE_H5), bad)
    with h5py.File(bad, "r+") as f:
        del f["body1/hydro_coeffs/added_mass/inf_freq"]
    with pytest.raises(HydroFileError) as err:
        _read(bad)
    assert err.value.field == "body1/hydro_coeffs/added_mass/inf_freq"
    assert str(bad) in str(err.value)


def test_wrong_shape_is_named(tmp_path):
    bad = tmp_path / "sphere.h5"
    shutil.copy(shared_file(OES_SPHERE_H5), bad)
    with h5py.File(bad, "r+") as f:
        k = f["body1/hydro_coeffs/radiation_damping/all"][()]
        del f["body1/hydro_coeffs/radiation_damping/all"]
        f["body1/hydro_coeffs/radiation_damping/all"] = k[:, :, :-1]
    with pytest.raises(HydroFileError, match="expected") as err:
        _read(bad)
    assert err.value.field == "body1/hydro_coeffs/radiation_damping/all"


def test_missing_file(tmp_path):
    with pytest.raises(MissingHydroFileError):
        read_bemio_h5(tmp_path / "nope.h5")
