"""Radiation and excitation impulse responses (floatsys.hydro.irf)."""

from __future__ import annotations

import numpy as np
import pytest
import xarray as xr
from conftest import OES_SPHERE_H5, OES_SPHERE_OUT, shared_file

from floatsys.errors import HydroDataError
from floatsys.hydro.data import make_hydro
from floatsys.hydro.irf import excitation_irf, filon_weights, irf_report, radiation_irf


def physical_kernel() -> tuple[np.ndarray, np.ndarray]:
    """Poles/residues of a kernel with int K dt = 0 and K'(0) = 0 (as radiation kernels)."""
    p = np.array([-0.4 + 1.1j, -0.4 - 1.1j, -0.9 + 2.3j, -0.9 - 2.3j, -0.6])
    r1 = 3.0e4 - 1.0e4j
    # solve for r2 = a (real) and r3 (real): Re sum r/p = 0, Re sum r p = 0
    m = np.array([[2 * (1 / p[2]).real, 1 / p[4].real], [2 * p[2].real, p[4].real]])
    rhs = -np.array([2 * (r1 / p[0]).real, 2 * (r1 * p[0]).real])
    a, r3 = np.linalg.solve(m, rhs)
    r = np.array([r1, np.conj(r1), a, a, r3], dtype=complex)
    return p, r


def synthetic_hydro(omega: np.ndarray, pairs: dict, ndof: int = 6) -> xr.Dataset:
    """HydroData whose B(w) and A(w) - A_inf come exactly from rational kernels."""
    nw = omega.size
    h = np.zeros((nw, ndof, ndof), dtype=complex)
    for (i, j), (p, r) in pairs.items():
        hij = (r[None, :] / (1j * omega[:, None] - p[None, :])).sum(axis=1)
        h[:, i, j] = hij
        h[:, j, i] = hij
    a_inf = np.eye(ndof) * 1e5
    return make_hydro(
        body_names=["b"], omega=omega, added_mass=a_inf[None] + h.imag / omega[:, None, None],
        radiation_damping=h.real, added_mass_inf=a_inf,
        excitation_force=np.ones((nw, 1, ndof), complex), wave_direction=[0.0],
        hydrostatic_stiffness=np.eye(ndof), rho=1000.0, g=9.81, water_depth=np.inf,
        source="synthetic",
    )


def exact_k(p: np.ndarray, r: np.ndarray, t: np.ndarray) -> np.ndarray:
    return (r[None, :] * np.exp(p[None, :] * t[:, None])).sum(axis=1).real


def test_filon_is_exact_for_piecewise_linear_data():
    # triangle of height h on [0, 2a]: int tri(w) cos(wt) dw = (h/a)(2 cos at - 1 - cos 2at)/t^2
    a, h = 1.5, 2.0
    w = np.array([0.0, 0.4, a, 2.1, 2 * a])
    f = np.interp(w, [0, a, 2 * a], [0, h, 0])
    t = np.array([1e-2, 0.3, 7.0, 50.0, 333.3])
    wc, ws = filon_weights(w, t)
    exact_c = h / a * (2 * np.cos(a * t) - 1 - np.cos(2 * a * t)) / t**2
    np.testing.assert_allclose(wc @ f, exact_c, rtol=1e-9, atol=1e-12)
    # sine part of the same triangle: (h/a)(2 sin at - sin 2at)/t^2
    exact_s = h / a * (2 * np.sin(a * t) - np.sin(2 * a * t)) / t**2
    np.testing.assert_allclose(ws @ f, exact_s, rtol=1e-9, atol=1e-12)
    # t = 0: the integral of the hat itself
    wc0, _ = filon_weights(w, np.array([0.0]))
    assert wc0 @ f == pytest.approx(a * h, rel=1e-14)


def test_radiation_irf_of_a_known_kernel():
    p, r = physical_kernel()
    w = np.linspace(0.01, 40.0, 4000)
    hydro = synthetic_hydro(w, {(2, 2): (p, r)})
    t = np.linspace(0.0, 30.0, 301)
    k = radiation_irf(hydro, t, tail="extrapolate")
    assert k.dims == ("time", "influenced_dof", "radiating_dof")
    err = np.abs(k.sel(influenced_dof="b.heave", radiating_dof="b.heave").values - exact_k(p, r, t))
    # error budget: linear interpolation (dw^2/8 |B''| over the band) and the part of the tail
    # that the c/w^n extrapolation misses; both bounded from the data themselves
    b = hydro["radiation_damping"].values[:, 2, 2]
    dw = w[1] - w[0]
    interp = (2 / np.pi) * dw**2 / 8 * np.trapezoid(np.abs(np.gradient(np.gradient(b, w), w)), w)
    tail = (2 / np.pi) * abs(b[-1]) * w[-1] / 2  # B ~ c/w^2 beyond w_max, int = B(w_max) w_max
    assert err.max() < interp + 0.05 * tail
    assert err.max() < 1e-3 * abs(exact_k(p, r, t)).max()


def test_tail_extrapolation_beats_truncation_at_t0():
    p, r = physical_kernel()
    w = np.linspace(0.01, 6.0, 600)  # B(w_max) still ~ 3 % of its peak
    hydro = synthetic_hydro(w, {(2, 2): (p, r)})
    t = np.array([0.0, 0.5, 1.0])
    exact = exact_k(p, r, t)
    none = radiation_irf(hydro, t, tail="none").values[:, 2, 2]
    ext = radiation_irf(hydro, t, tail="extrapolate")
    assert abs(ext.values[0, 2, 2] - exact[0]) < 0.2 * abs(none[0] - exact[0])
    assert ext.attrs["tail_energy_fraction_max"] > 0
    assert "extrapolate" in irf_report(ext)


def test_negative_damping_is_clipped_and_reported_and_input_untouched():
    p, r = physical_kernel()
    w = np.linspace(0.05, 12.0, 240)
    hydro = synthetic_hydro(w, {(2, 2): (p, r)})
    b = hydro["radiation_damping"].values.copy()
    b[-3:, 2, 2] = -5.0
    hydro["radiation_damping"].values[...] = b
    before = hydro.copy(deep=True)
    k = radiation_irf(hydro, np.linspace(0, 10, 11))
    xr.testing.assert_identical(hydro, before)
    assert k.attrs["negative_points_clipped"] == 3
    assert k.attrs["added_zero_frequency"] == 1
    assert "b.heave" in k.attrs["report"]


def test_bad_tail_option_is_an_error():
    w = np.linspace(0.1, 5, 50)
    hydro = synthetic_hydro(w, {(2, 2): physical_kernel()})
    with pytest.raises(HydroDataError, match="tail"):
        radiation_irf(hydro, [0.0, 1.0], tail="magic")
    with pytest.raises(HydroDataError, match="finite"):
        radiation_irf(hydro, [0.0, np.nan])


def test_excitation_irf_reproduces_regular_wave_force():
    # X(w) smooth and band-limited, with a delay of 4 s: K_e is centred near t = 4 s
    w = np.linspace(0.02, 6.0, 600)
    x = (1e5 * np.exp(-((w - 1.2) ** 2) / 0.3) * np.exp(-1j * w * 4.0)).astype(complex)
    xf = np.zeros((w.size, 1, 6), dtype=complex)
    xf[:, 0, 2] = x
    hydro = make_hydro(
        body_names=["b"], omega=w, added_mass=np.zeros((w.size, 6, 6)),
        radiation_damping=np.zeros((w.size, 6, 6)), added_mass_inf=np.zeros((6, 6)),
        excitation_force=xf, wave_direction=[0.0], hydrostatic_stiffness=np.eye(6),
        rho=1000.0, g=9.81, water_depth=np.inf, source="synthetic",
    )
    tau = np.arange(-30.0, 30.0 + 1e-9, 0.02)
    ke = excitation_irf(hydro, tau, taper_fraction=0.0)
    assert ke.dims == ("time", "wave_direction", "influenced_dof")
    kh = ke.values[:, 0, 2]
    w0, a = 1.1, 0.7
    t = np.array([0.0, 3.3, 10.0])
    conv = np.array([np.trapezoid(kh * a * np.cos(w0 * (tk - tau)), tau) for tk in t])
    x0 = 1e5 * np.exp(-((w0 - 1.2) ** 2) / 0.3) * np.exp(-1j * w0 * 4.0)
    expected = (a * x0 * np.exp(1j * w0 * t)).real
    # trapezoid error (dtau w0)^2/12 ~ 4e-5 and the discretised X (dw^2 |X''|) ~ 1e-4
    np.testing.assert_allclose(conv, expected, atol=1e-3 * abs(a * x0))


def test_excitation_taper_is_reported():
    w = np.linspace(0.1, 3.0, 60)
    hydro = synthetic_hydro(w, {(2, 2): physical_kernel()})
    ke = excitation_irf(hydro, np.linspace(-5, 5, 11))
    assert 0 < ke.attrs["taper_energy_fraction_max"] < 0.1
    assert "taper" in irf_report(ke)


def test_oes_sphere_heave_irf_matches_bemio():
    """K33 of the OES sphere vs the K stored in HydroChrono's sphere.h5 (BEMIO, ÷rho)."""
    h5py = pytest.importorskip("h5py")
    out = shared_file(OES_SPHERE_OUT)
    h5 = shared_file(OES_SPHERE_H5)
    from floatsys.io.dispatch import read_hydro

    with pytest.warns(UserWarning):
        hydro = read_hydro(out, rho=1000.0, g=9.81)
    with h5py.File(h5) as f:
        grp = f["body1/hydro_coeffs/radiation_damping/impulse_response_fun"]
        k_ref = grp["K"][()][2, 2]
        t = grp["t"][()].ravel()
    # BEMIO: trapezoid over the data (0.05..12 rad/s), no tail, no clipping
    k = radiation_irf(hydro, t, tail="none", clip_negative=False).values[:, 2, 2] / 1000.0
    assert k_ref[0] == pytest.approx(96.70, abs=0.01)
    # at t = 0 both integrate the same piecewise-linear B; ours adds the [0, 0.05] segment
    # (B33(0.05) * 0.05 / 2 = 6e-6 of K(0))
    assert k[0] == pytest.approx(k_ref[0], rel=2e-5)
    # for t > 0 the trapezoid rule on B(w) cos(wt) errs by ~ (dw t)^2 / 12 locally
    assert np.abs(k - k_ref).max() < 1e-3 * k_ref[0]
