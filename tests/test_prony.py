"""Matrix-pencil fits of radiation kernels (floatsys.hydro.prony)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from conftest import OES_SPHERE_OUT, RM3_NUMERIC, RM3_OUT, shared_file
from test_irf import exact_k, physical_kernel, synthetic_hydro

from floatsys.errors import FitError
from floatsys.hydro.prony import (
    FitWarning,
    band_edge_poles,
    clean_poles,
    fit_pair,
    fit_radiation,
    matrix_pencil_poles,
)


def _sorted(p: np.ndarray) -> np.ndarray:
    return p[np.lexsort((p.imag, p.real))]


def test_matrix_pencil_recovers_poles_exactly():
    p, r = physical_kernel()
    dt = 0.05
    t = dt * np.arange(400)
    poles = matrix_pencil_poles(exact_k(p, r, t), dt, order=5)
    np.testing.assert_allclose(_sorted(poles), _sorted(p), rtol=1e-6)


def test_fit_pair_recovers_poles_and_residues_of_known_order():
    p, r = physical_kernel()
    dt = 0.05
    t = dt * np.arange(400)
    w = np.linspace(0.05, 10, 200)
    h = (r[None] / (1j * w[:, None] - p[None])).sum(axis=1)
    fit = fit_pair(exact_k(p, r, t), dt, w, h.real, h.imag / w, tolerance=1e-9, max_order=8)
    assert fit.order == 5
    assert fit.converged
    order = np.lexsort((fit.poles.imag, fit.poles.real))
    ref = np.lexsort((p.imag, p.real))
    np.testing.assert_allclose(fit.poles[order], p[ref], rtol=1e-6)
    np.testing.assert_allclose(fit.residues[order], r[ref], rtol=1e-6)
    assert fit.r2_b > 1 - 1e-9 and fit.r2_a > 1 - 1e-9


def test_unstable_poles_are_reflected():
    p = np.array([0.02 + 0.4j, 0.02 - 0.4j, -0.5 + 1.3j, -0.5 - 1.3j, 0.1])
    clean, reflected = clean_poles(p, dt=0.1)
    assert reflected == 3
    np.testing.assert_allclose(_sorted(clean), _sorted(-np.abs(p.real) + 1j * p.imag))
    # a slowly growing component (non-physical, e.g. from noisy data) never gives an unstable fit
    dt = 0.1
    t = dt * np.arange(300)
    k = np.exp(-0.5 * t) * np.cos(1.3 * t) + 0.05 * np.exp(0.02 * t) * np.cos(0.4 * t)
    w = np.linspace(0.05, 5, 100)
    for order in range(1, 7):
        fit = fit_pair(k, dt, w, np.ones_like(w), np.ones_like(w), tolerance=1e-12,
                       max_order=order, zero_dc=False)
        assert np.all(fit.poles.real < 0)


def test_order_grows_with_tighter_tolerance():
    hydro = synthetic_hydro(np.linspace(0.02, 30, 1500), {(2, 2): physical_kernel()})
    loose = fit_radiation(hydro, tolerance=0.05, max_order=10)
    tight = fit_radiation(hydro, tolerance=1e-6, max_order=10)
    o_loose = int(loose.report["order"].sel(influenced_dof="b.heave", radiating_dof="b.heave"))
    o_tight = int(tight.report["order"].sel(influenced_dof="b.heave", radiating_dof="b.heave"))
    assert o_loose < o_tight
    assert float(tight.report["r2_K"][2, 2]) >= 1 - 1e-6


def test_fit_radiation_reproduces_synthetic_data_and_skips_negligible_pairs():
    p, r = physical_kernel()
    p2 = np.array([-0.5 + 0.8j, -0.5 - 0.8j, -1.2])
    r2 = np.array([4e4 + 2e4j, 4e4 - 2e4j, 0.0])
    r2[2] = -(2 * (r2[0] / p2[0]).real) * p2[2]  # int K = 0
    pairs = {
        (0, 0): (p2, r2),
        (2, 2): (p, r),
        (0, 4): (p2, 0.3 * r2),
        (4, 4): (p2, 2.0 * r2),
        (0, 2): (p, 1e-6 * r),  # negligible coupling
    }
    w = np.linspace(0.02, 30, 1500)
    hydro = synthetic_hydro(w, pairs)
    fit = fit_radiation(hydro, tolerance=1e-4)
    rep = fit.report
    assert bool(rep["skipped"].sel(influenced_dof="b.surge", radiating_dof="b.heave"))
    assert bool(rep["skipped"].sel(influenced_dof="b.sway", radiating_dof="b.sway"))
    assert not bool(rep["skipped"].sel(influenced_dof="b.surge", radiating_dof="b.pitch"))
    assert fit.stable and fit.is_passive
    h = fit.frequency_response(w)
    b = hydro["radiation_damping"].values
    a = hydro["added_mass"].values - hydro["added_mass_inf"].values
    for i, j in [(0, 0), (2, 2), (0, 4), (4, 0), (4, 4)]:
        scale = np.abs(b[:, i, j]).max()
        # the IRF of band-limited data (w <= 30) and the 1e-4 tolerance bound the error
        assert np.abs(h[:, i, j].real - b[:, i, j]).max() < 1e-2 * scale
        assert np.abs(h[:, i, j].imag / w - a[:, i, j]).max() < 1e-2 * np.abs(a[:, i, j]).max()
    np.testing.assert_allclose(h[:, 0, 4], h[:, 4, 0])
    # states: surge, heave, pitch diagonals + two blocks for surge-pitch, nothing for the rest
    orders = rep["order"].values
    assert fit.n_states == orders[0, 0] + orders[2, 2] + orders[4, 4] + 2 * orders[0, 4]


def test_noise_couplings_are_skipped_and_real_ones_kept():
    p, r = physical_kernel()
    p2 = np.array([-0.5 + 0.8j, -0.5 - 0.8j, -1.2])
    r2 = np.array([4e4 + 2e4j, 4e4 - 2e4j, 0.0])
    r2[2] = -(2 * (r2[0] / p2[0]).real) * p2[2]  # int K = 0
    pairs = {
        (0, 0): (p2, r2),
        (1, 1): (p2, 0.03 * r2),  # a small but real diagonal (RM3 spar surge: 3 % of float's)
        (2, 2): (p, r),
        (0, 4): (p2, 0.3 * r2),  # real coupling, 30 % of the diagonals
        (4, 4): (p2, r2),
        (0, 2): (p, 0.02 * r),  # BEM-noise-level coupling, 2 %
    }
    hydro = synthetic_hydro(np.linspace(0.02, 30, 1500), pairs)
    fit = fit_radiation(hydro, tolerance=1e-4)
    rep = fit.report

    def skipped(a: str, b: str) -> bool:
        return bool(rep["skipped"].sel(influenced_dof=f"b.{a}", radiating_dof=f"b.{b}"))

    assert skipped("surge", "heave") and not skipped("surge", "pitch")
    assert not skipped("sway", "sway")
    ratio = float(rep["coupling_ratio"].sel(influenced_dof="b.surge", radiating_dof="b.heave"))
    t = np.linspace(0, 20, 4001)
    k11, k33 = np.abs(exact_k(p2, r2, t)).max(), np.abs(exact_k(p, r, t)).max()
    # peak |K_13| / sqrt(peak K_11 peak K_33), up to the sampling of the fit grid
    assert ratio == pytest.approx(0.02 * k33 / np.sqrt(k11 * k33), rel=0.05)
    assert "b.surge/b.heave (coupling" in rep.attrs["skipped_pairs"]
    assert f"b.surge/b.heave {ratio:.2g}" in fit.report_table()
    # a lower threshold fits the small coupling too
    low = fit_radiation(hydro, tolerance=1e-4, skip_threshold=1e-3).report
    assert not bool(low["skipped"].sel(influenced_dof="b.surge", radiating_dof="b.heave"))


def test_band_edge_poles_mask():
    w_max = 10.0
    p = np.array([-0.3 + 9.5j, -0.3 + 12.0j, -5.0 + 9.5j, -0.3 + 8.5j, -0.5 + 0.0j])
    # narrow resonances in or above the top 10 % of the band; broad or lower ones are kept
    np.testing.assert_array_equal(band_edge_poles(p, w_max), [True, True, False, False, False])
    np.testing.assert_array_equal(band_edge_poles(np.conj(p), w_max),
                                  band_edge_poles(p, w_max))


def test_truncated_data_leave_no_ringing_poles():
    """Data cut at 2.5 rad/s, where B is still large (tail='none'): the hard end rings in K(t)
    and the pencil offers narrow poles at w_max; the fit drops them and still meets 1e-3."""
    p, r = physical_kernel()
    hydro = synthetic_hydro(np.linspace(0.02, 2.5, 150), {(2, 2): (p, r)})
    fit = fit_radiation(hydro, dofs=["b.heave"], tail="none", tolerance=1e-3)
    rep = fit.report
    assert int(rep["edge_poles"][0, 0]) > 0 and int(rep["edge_poles_kept"][0, 0]) == 0
    assert not np.any(band_edge_poles(fit.eigenvalues(), 2.5))
    assert bool(rep["converged"][0, 0]) and fit.is_passive
    lam = fit.eigenvalues()
    assert (-lam.real / np.abs(lam)).min() > 0.1


def test_a_resolved_resonance_at_the_band_edge_is_kept():
    """A narrow resonance at 0.95 w_max that the data resolve: no fit without it meets the
    tolerance, so the fallback keeps it (and says so)."""
    p, r = physical_kernel()
    pn = np.array([-0.2 + 9.5j, -0.2 - 9.5j])
    rn = np.array([2e3 + 0j, 2e3 - 0j])
    w = np.linspace(0.02, 10.0, 1000)
    hydro = synthetic_hydro(w, {(2, 2): (np.concatenate([p, pn]), np.concatenate([r, rn]))})
    fit = fit_radiation(hydro, dofs=["b.heave"], tolerance=1e-2, max_order=10)
    rep = fit.report
    assert bool(rep["converged"][0, 0])
    assert int(rep["edge_poles_kept"][0, 0]) == 2
    lam = fit.eigenvalues()
    assert np.min(np.abs(lam - pn[0])) < 0.05


def test_joint_refit_matches_time_and_frequency_data():
    hydro = synthetic_hydro(np.linspace(0.02, 30, 1500), {(2, 2): physical_kernel()})
    fit = fit_radiation(hydro, tolerance=1e-6, refit="joint")
    rep = fit.report.sel(influenced_dof="b.heave", radiating_dof="b.heave")
    # exact rational data: only the band limit of the IRF (B above 30 rad/s) is missing
    assert float(rep["r2_K"]) > 1 - 1e-6
    assert float(rep["r2_B"]) > 1 - 1e-5 and float(rep["r2_A"]) > 1 - 1e-5
    with pytest.raises(FitError, match="refit"):
        fit_radiation(hydro, refit="frequency")


def test_bad_arguments_are_errors():
    hydro = synthetic_hydro(np.linspace(0.1, 10, 100), {(2, 2): physical_kernel()})
    with pytest.raises(FitError, match="unknown DOFs"):
        fit_radiation(hydro, dofs=["b.heave", "x.surge"])
    with pytest.raises(FitError, match="tolerance"):
        fit_radiation(hydro, tolerance=0)
    with pytest.raises(FitError, match="method"):
        fit_radiation(hydro, method="prony")
    bad = [("hydro", {"hydro": "abc"}), ("max_order", {"max_order": 2.5}),
           ("tolerance", {"tolerance": "abc"}), ("tolerance", {"tolerance": np.nan}),
           ("t_end", {"t_end": np.nan}), ("t_end", {"t_end": np.inf}),
           ("t_end", {"t_end": "abc"}), ("dt", {"dt": np.inf}), ("dt", {"dt": -1.0}),
           ("skip_threshold", {"skip_threshold": np.nan}),
           ("skip_threshold", {"skip_threshold": -1.0}),
           ("enforce_passivity", {"enforce_passivity": "no"}), ("dofs", {"dofs": "b.heave"})]
    for field, kwargs in bad:
        args = {"hydro": hydro, **kwargs}
        with pytest.raises(FitError, match=field):
            fit_radiation(args.pop("hydro"), **args)


def test_tolerance_not_met_warns():
    hydro = synthetic_hydro(np.linspace(0.02, 30, 1500), {(2, 2): physical_kernel()})
    with pytest.warns(FitWarning, match="not met"):
        fit_radiation(hydro, tolerance=1e-12, max_order=2)


def _read(path, rho):
    from floatsys.io.dispatch import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_hydro(path, rho=rho)


def test_oes_sphere_fit_reproduces_a_and_b():
    hydro = _read(shared_file(OES_SPHERE_OUT), 1000.0)
    fit = fit_radiation(hydro, dofs=["sphere.heave"], tolerance=1e-4)
    w = hydro["omega"].values
    h = fit.frequency_response(w)[:, 0, 0]
    b = hydro["radiation_damping"].sel(influenced_dof="sphere.heave",
                                       radiating_dof="sphere.heave").values
    a = (hydro["added_mass"] - hydro["added_mass_inf"]).sel(
        influenced_dof="sphere.heave", radiating_dof="sphere.heave").values
    # 1e-4 of the heave peak damping is ~10 N s/m: below the BEM noise at the top (-392 N s/m)
    assert np.abs(h.real - b).max() < 0.01 * b.max()
    # A(w) - A_inf: 2 % of its range below 11 rad/s. Above, the BEM data are noisy (negative B
    # from 11.5 rad/s, A rising above A_inf), which no causal model follows.
    band = w < 11.0
    assert np.abs(h.imag / w - a)[band].max() < 0.02 * np.ptp(a)
    assert float(fit.report["r2_K"][0, 0]) >= 1 - 1e-4
    assert fit.is_passive


@pytest.mark.slow
def test_rm3_coupling_pairs_are_fitted():
    path = shared_file(RM3_NUMERIC)
    with warnings.catch_warnings():
        # the RM3 file has a 30 % sway-roll added-mass asymmetry (reported by validate_hydro);
        # the fit uses the symmetric part and reports the damping asymmetry
        warnings.simplefilter("ignore")
        hydro = _read(path, 1000.0)
        dofs = [str(d) for d in hydro["influenced_dof"].values
                if str(d).rsplit(".", 1)[1] in ("surge", "heave", "pitch")]
        assert len(dofs) == 6
        fit = fit_radiation(hydro, dofs=dofs, tolerance=1e-3)
    rep = fit.report
    heave = [d for d in fit.dofs if d.endswith("heave")]
    assert not bool(rep["skipped"].sel(influenced_dof=heave[0], radiating_dof=heave[1]))
    assert fit.stable and fit.is_passive
    w = hydro["omega"].values
    h = fit.frequency_response(w)
    i, j = fit.dofs.index(heave[0]), fit.dofs.index(heave[1])
    b = hydro["radiation_damping"].sel(influenced_dof=heave[0], radiating_dof=heave[1]).values
    # float-spar heave coupling damping within 5 % of its peak (R2_K tolerance 1e-3 and the
    # passivity correction)
    assert np.abs(h[:, i, j].real - b).max() < 0.05 * np.abs(b).max()


def test_rm3_heave_pair_passivity_check_on_refined_grid():
    """Regression: the refined passivity grid was scaled by its own diagonal maxima, and a DOF
    whose G_ii is not positive there was dropped (ValueError in passivity, RM3 heave pair)."""
    hydro = _read(shared_file(RM3_OUT), 1000.0)
    dofs = ["float.heave", "spar.heave"]
    hydro = hydro.sel(influenced_dof=dofs, radiating_dof=dofs).copy(deep=True)
    # body-to-body coupling dropped, as System(coupling=False) does
    for name in ("radiation_damping", "added_mass", "added_mass_inf"):
        hydro[name].loc[{"influenced_dof": dofs[0], "radiating_dof": dofs[1]}] = 0.0
        hydro[name].loc[{"influenced_dof": dofs[1], "radiating_dof": dofs[0]}] = 0.0
    fit = fit_radiation(hydro, dofs=dofs)
    assert fit.stable and fit.is_passive
    margin, w_worst = fit.passivity()
    assert margin >= -1e-9 and w_worst >= 0


def test_example_buoy_heave_order_vs_reference():
    """DESIGN reference (2.5 m cylinder heave, matrix pencil): R² 0.9998 at order 4, 0.99999 at 6.

    The reference is about the pencil itself: K(t) of the project's own Capytaine run of that
    buoy, pencil poles of order n, residues by least squares on K with int K dt = 0. On the
    mesh-converged data R² is 0.99952 at order 4 (within 5x of the reference's deficit) and
    reaches the reference's order-4 figure by order 6. (fit_radiation chooses its order on the
    in-band error of B and A instead.)
    """
    from conftest import REPO

    from floatsys.hydro.irf import radiation_irf
    from floatsys.hydro.pencil import (
        basis,
        lstsq_equality,
        most_energetic,
        r_squared,
        zero_dc_row,
    )

    path = REPO / "wamit_results" / "buoy" / "buoy.1"
    if not path.exists():
        pytest.skip(f"{path} not generated (floatsys bem)")
    from floatsys.io.dispatch import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = read_hydro(path, rho=1025.0, g=9.81)
        heave = [str(d) for d in hydro["influenced_dof"].values if str(d).endswith(".heave")]
        sub = hydro.sel(influenced_dof=heave, radiating_dof=heave)
        # fit_radiation's sampling: Nyquist at 2 w_max, 400 samples, window to where |K|
        # falls below 1e-3 of its peak (+20 %)
        dt = np.pi / (2 * float(hydro["omega"][-1]))
        k = radiation_irf(sub, dt * np.arange(400)).values[:, 0, 0]
        k = k[:int(1.2 * (np.flatnonzero(np.abs(k) > 1e-3 * np.abs(k).max())[-1] + 1))]
        t = dt * np.arange(k.size)
    def r2_of(poles: np.ndarray) -> float:
        coef = lstsq_equality(basis(poles, t), k, zero_dc_row(poles))
        return r_squared(k, basis(poles, t) @ coef)

    r2 = {}
    for order in (4, 6):
        # the pencil of order n, and the n most energetic poles of the 2n pencil (as the fit)
        poles, _ = clean_poles(matrix_pencil_poles(k, dt, order), dt)
        wide, _ = clean_poles(matrix_pencil_poles(k, dt, 2 * order), dt)
        wide = most_energetic(wide, lstsq_equality(basis(wide, t), k, zero_dc_row(wide)), order)
        assert poles.size == order and wide.size <= order
        r2[order] = max(r2_of(poles), r2_of(wide))
    assert 1 - r2[4] < 5 * (1 - 0.9998)
    assert r2[6] >= 0.9998
    assert r2[6] > r2[4]


def _buoy_hydro():
    from conftest import REPO

    path = REPO / "wamit_results" / "buoy" / "buoy.1"
    if not path.exists():
        pytest.skip(f"{path} not generated (floatsys bem)")
    from floatsys.io.dispatch import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        return read_hydro(path, rho=1025.0, g=9.81)


def _zero_dc_case(case: str):
    if case == "buoy":
        hydro = _buoy_hydro()
        dofs = [str(d) for d in hydro["influenced_dof"].values
                if str(d).rsplit(".", 1)[1] in ("surge", "heave", "pitch")]
    elif case == "rm3":
        hydro = _read(shared_file(RM3_OUT), 1000.0)
        dofs = [str(d) for d in hydro["influenced_dof"].values]
    else:
        hydro = _read(shared_file(OES_SPHERE_OUT), 1000.0)
        dofs = [f"sphere.{case}"]
    return hydro, dofs


@pytest.mark.slow
@pytest.mark.parametrize("case", ["surge", "heave", "pitch", "buoy", "rm3"])
def test_passivity_correction_keeps_zero_damping_at_zero_frequency(case):
    """Regression: after the passivity correction Re H(0) = B(0) = int K dt was up to 1 % of
    the peak damping (sphere surge 3.6e3 N s/m), which damps slow drifts on the state-space
    path only. It is now an equality of the correction: round-off level of the peak B."""
    hydro, dofs = _zero_dc_case(case)
    with warnings.catch_warnings():
        # RM3's symmetrised damping is itself non-passive (-3.6 % at 2.96 rad/s): the
        # correction costs some pairs their in-band accuracy (FitWarning)
        warnings.simplefilter("ignore", FitWarning)
        fit = fit_radiation(hydro, dofs=dofs, tolerance=5e-2)
    if case == "buoy":
        assert fit.report.attrs["passivity_iterations"] >= 1  # the correction did run
    assert fit.is_passive
    b = hydro["radiation_damping"].sel(influenced_dof=dofs, radiating_dof=dofs).values
    b_peak = np.sqrt(np.abs(np.einsum("wii->wi", b)).max(axis=0))
    h0 = fit.frequency_response([0.0])[0].real
    assert np.all(np.abs(h0) <= 1e-9 * np.outer(b_peak, b_peak))


def test_sphere_surge_kernel_integrates_to_zero():
    """A drift (constant velocity) feels no steady radiation force: int_0^inf K dt = 0, also
    on the passivity-corrected model's impulse response."""
    hydro, dofs = _zero_dc_case("surge")
    fit = fit_radiation(hydro, dofs=dofs)
    slowest = float(np.abs(fit.eigenvalues().real).min())
    fastest = float(np.abs(fit.eigenvalues()).max())
    # until the slowest mode has decayed by e^-40, 40 samples per fastest period (Simpson
    # error ~ (dt w)^4 / 180 of the integral of |K|)
    dt = 2 * np.pi / fastest / 40
    t = np.arange(0.0, 40.0 / slowest + dt, dt)
    k = fit.impulse_response(t)[:, 0, 0]
    from scipy.integrate import simpson

    assert abs(simpson(k, x=t)) < 1e-5 * simpson(np.abs(k), x=t)


@pytest.mark.parametrize("dofs, omega", [(("heave",), 1.45), (("surge", "heave", "pitch"), 1.3)])
def test_default_fit_keeps_the_sphere_rao_within_half_a_percent(dofs, omega):
    """The default tolerance: the steady-state RAO with the fitted A(w), B(w) (the state-space
    path's steady state) is within the issue's 0.5 % of the data's RAO near resonance (at
    1 - R² <= 1e-3 the heave RAO at 1.45 rad/s was 1.6 % off)."""
    from floatsys.frequency_domain import gravity_stiffness, rao

    hydro = _read(shared_file(OES_SPHERE_OUT), 1000.0)
    labels = [f"sphere.{d}" for d in dofs]
    fit = fit_radiation(hydro, dofs=labels)
    sel = {"influenced_dof": labels, "radiating_dof": labels}
    grid = hydro["omega"].values
    w = np.array([grid[np.argmin(np.abs(grid - omega))]])
    mass = 261.8e3  # kg (OES Task 10); pitch inertia as tests/test_verification_rao.py
    m = np.diag([mass if d != "pitch" else 2.6e6 for d in dofs])
    idx = [("surge", "sway", "heave", "roll", "pitch", "yaw").index(d) for d in dofs]
    c = hydro["hydrostatic_stiffness"].sel(influenced_dof=labels, radiating_dof=labels).values
    c = c + gravity_stiffness(mass, (0.0, 0.0, 0.0), 9.81)[np.ix_(idx, idx)]
    if "surge" in dofs:  # a surge spring/damper and a pitch damper (as the verification case)
        c[0, 0] += 1.0e4
    pto = np.zeros((1, len(dofs), len(dofs)))
    if "surge" in dofs:
        pto[0, 0, 0], pto[0, -1, -1] = 3.0e4, 8.0e5
    f = hydro["excitation_force"].sel(influenced_dof=labels).isel(wave_direction=0).sel(
        omega=w).values
    a_inf = hydro["added_mass_inf"].sel(**sel).values
    a_data = hydro["added_mass"].sel(**sel).sel(omega=w).values
    b_data = hydro["radiation_damping"].sel(**sel).sel(omega=w).values
    k = fit.frequency_response(w)
    x_data = rao(w, m, a_data, b_data + pto, c, f)
    x_fit = rao(w, m, a_inf[None] + k.imag / w[:, None, None], k.real + pto, c, f)
    assert np.all(np.abs(x_fit - x_data) <= 5e-3 * np.abs(x_data)), (x_fit, x_data)
