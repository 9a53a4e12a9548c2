"""Force terms: weight, hydrostatics (reference formula and file matrix), drag, wind, excitation."""

from __future__ import annotations

import warnings

import casadi as ca
import numpy as np
import pytest

from floatsys.bodies import Body
from floatsys.forces import (
    buoyancy_force,
    drag,
    excitation_coefficients,
    excitation_superposition,
    formula_stiffness,
    matrix_stiffness,
    weight,
    wind,
)

RHO, G = 1025.0, 9.81
BUOY = Body("buoy", mass=2050.0, inertia=np.diag([702.6, 702.6, 588.7]), xG=(0.0, 0.0, -0.38),
            xB=(0.0, 0.0, -0.22), S=5.0, S11=1.92, S22=1.92, displacement=2.0,
            drag_area=(1.935, 1.935, 4.9), drag_coefficient=(10.0, 1.5, 1.0),
            wind_area=(0.875, 0.875, 0.0), wind_drag_coefficient=(1.5, 1.5, 0.0))


def _eval(expr_fn, *values):
    """Evaluate a CasADi expression builder at numeric 6-vectors."""
    syms = [ca.SX.sym(f"a{i}", np.size(v)) for i, v in enumerate(values)]
    f = ca.Function("f", syms, [expr_fn(*syms)])
    return f(*values).full().ravel()


def test_formula_stiffness_manual_values():
    c = formula_stiffness(BUOY, RHO, G)
    rg = RHO * G
    assert c[2, 2] == pytest.approx(rg * 5.0)
    assert c[3, 3] == pytest.approx(rg * (1.92 + 2.0 * -0.22))
    assert c[4, 4] == pytest.approx(rg * (1.92 + 2.0 * -0.22))
    assert c[3, 5] == 0.0 and c[4, 5] == 0.0  # xB on the z axis
    off = Body("b", mass=1.0, inertia=np.eye(3), xB=(0.3, -0.2, -0.1), displacement=2.0)
    c_off = formula_stiffness(off, RHO, G)
    assert c_off[3, 5] == pytest.approx(-rg * 2.0 * 0.3)
    assert c_off[4, 5] == pytest.approx(-rg * 2.0 * -0.2)


def test_buoy_is_in_static_equilibrium_at_rest():
    # mass 2050 kg = rho * disp = 1025 * 2.0: weight and buoyancy balance, CG above/below CB
    f_w = _eval(lambda x: weight(BUOY, x, G), np.zeros(6))
    f_b = buoyancy_force(BUOY, RHO, G)
    np.testing.assert_allclose(f_w + f_b, 0.0, atol=1e-9)
    assert f_b[2] == pytest.approx(RHO * G * 2.0)


def test_weight_carries_the_gravity_restoring_term():
    # total pitch stiffness = rho g (S11 + V zB) - m g zG (Newman); buoyancy part in C55
    def pitch_moment(x):
        c = ca.DM(formula_stiffness(BUOY, RHO, G))
        return (weight(BUOY, x, G) - ca.mtimes(c, x) + ca.DM(buoyancy_force(BUOY, RHO, G)))[4]

    x = ca.SX.sym("x", 6)
    k55 = -float(ca.Function("k", [x], [ca.jacobian(pitch_moment(x), x)])(np.zeros(6))[4])
    expected = RHO * G * (1.92 + 2.0 * -0.22) - 2050.0 * G * -0.38
    assert k55 == pytest.approx(expected, rel=1e-12)
    # exact moment at a finite roll angle: m g zG sin(phi) about x
    phi = 0.3
    m = _eval(lambda x: weight(BUOY, x, G), np.array([0, 0, 0, phi, 0, 0.0]))
    assert m[3] == pytest.approx(2050.0 * G * -0.38 * np.sin(phi), rel=1e-12)


def test_matrix_stiffness_gravity_handling():
    c_file = np.diag([0, 0, 5e4, 1e4, 1e4, 0.0])
    mg_zg = 2050.0 * G * -0.38
    excluded = matrix_stiffness(BUOY, c_file, False, G)
    np.testing.assert_allclose(excluded, c_file)
    included = matrix_stiffness(BUOY, c_file + np.diag([0, 0, 0, -mg_zg, -mg_zg, 0]), True, G)
    np.testing.assert_allclose(included, c_file, atol=1e-9)
    with pytest.warns(UserWarning, match="hydrostatics_include_gravity"):
        unknown = matrix_stiffness(BUOY, c_file, "unknown", G)
    np.testing.assert_allclose(unknown, c_file)


def test_drag_still_water_and_relative_velocity():
    v = np.array([0.5, -0.2, 1.5, 0.1, 0.0, 0.0])
    f = _eval(lambda vel: drag(BUOY, vel, None, RHO), v)
    coef = 0.5 * RHO * BUOY.drag_coefficient * BUOY.drag_area
    np.testing.assert_allclose(f[:3], -coef * np.abs(v[:3]) * v[:3], rtol=1e-14)
    np.testing.assert_allclose(f[3:], 0.0)
    u_fluid = np.array([1.0, 0.0, -0.3])
    f2 = _eval(lambda vel, uf: drag(BUOY, vel, uf, RHO), v, u_fluid)
    rel = u_fluid - v[:3]
    np.testing.assert_allclose(f2[:3], coef * np.abs(rel) * rel, rtol=1e-14)
    # a body moving with the fluid feels no drag
    f3 = _eval(lambda vel, uf: drag(BUOY, vel, uf, RHO), np.r_[u_fluid, 0, 0, 0], u_fluid)
    np.testing.assert_allclose(f3, 0.0, atol=1e-12)


def test_wind_force():
    f = _eval(lambda vel: wind(BUOY, vel, 10.0, 0.0, 1.225), np.zeros(6))
    assert f[0] == pytest.approx(0.5 * 1.225 * 1.5 * 0.875 * 100.0)
    np.testing.assert_allclose(f[1:], 0.0, atol=1e-9)
    f_side = _eval(lambda vel: wind(BUOY, vel, 10.0, np.pi / 2, 1.225), np.r_[0, 2.0, 0, 0, 0, 0])
    assert f_side[1] == pytest.approx(0.5 * 1.225 * 1.5 * 0.875 * 8.0**2)


def _x_data():
    w = np.array([0.5, 1.0, 1.5, 2.0])
    b = np.array([0.0, np.pi / 2])
    rng = np.random.default_rng(0)
    x = rng.normal(size=(4, 2, 6)) + 1j * rng.normal(size=(4, 2, 6))
    return w, b, x


def test_excitation_single_component_on_grid():
    w, b, x = _x_data()
    t = ca.SX.sym("t")
    comps = (ca.DM([1.0]), ca.DM([0.7]), ca.DM([0.4]), ca.DM([0.0]), ca.DM([0.1]))
    f = ca.Function("f", [t], [excitation_superposition(t, comps, 1.0, w, b, x, "test")])
    for tv in (0.0, 1.3, 7.9):
        expected = (0.7 * x[1, 0] * np.exp(1j * (1.0 * tv + 0.4))).real
        np.testing.assert_allclose(f(tv).full().ravel(), expected, rtol=1e-12, atol=1e-12)


def test_symbolic_period_matches_fixed_components_off_grid():
    w, b, x = _x_data()
    t, period, beta = ca.SX.sym("t"), ca.SX.sym("T"), ca.SX.sym("b")
    sym = (2 * np.pi / period, ca.SX(0.9), ca.SX(0.2), beta, ca.SX(0.0))
    f_sym = ca.Function("f", [t, period, beta],
                        [excitation_superposition(t, sym, 1.0, w, b, x, "test")])
    for period_v, beta_v in ((4.9, 0.0), (3.7, 0.6), (5.5, np.pi / 2)):
        fixed = (ca.DM([2 * np.pi / period_v]), ca.DM([0.9]), ca.DM([0.2]), ca.DM([beta_v]),
                 ca.DM([0.0]))
        f_num = ca.Function("g", [t], [excitation_superposition(t, fixed, 1.0, w, b, x, "t")])
        for tv in (0.3, 2.1):
            np.testing.assert_allclose(f_sym(tv, period_v, beta_v).full(), f_num(tv).full(),
                                       rtol=1e-10, atol=1e-10)


def test_excitation_coefficients_interpolate_linearly_and_warn_outside():
    w, b, x = _x_data()
    got = excitation_coefficients(np.array([0.75]), np.array([np.pi / 4]), w, b, x, "t")
    expected = 0.25 * (x[0, 0] + x[1, 0] + x[0, 1] + x[1, 1])
    np.testing.assert_allclose(got[0], expected, rtol=1e-12)
    # a heading of 2 pi is heading 0
    got0 = excitation_coefficients(np.array([1.0]), np.array([2 * np.pi]), w, b, x, "t")
    np.testing.assert_allclose(got0[0], x[1, 0])
    with pytest.warns(UserWarning, match="outside the excitation data"):
        excitation_coefficients(np.array([3.0]), np.array([0.0]), w, b, x, "t")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        excitation_coefficients(np.array([2.0]), np.array([0.0]), w, b, x, "t")


def test_sum_components_is_the_direct_sum():
    from floatsys.forces import sum_components

    rng = np.random.default_rng(1)
    omega = rng.uniform(0.2, 3.0, 50)
    coeffs = rng.normal(size=(50, 2)) + 1j * rng.normal(size=(50, 2))
    t = 0.07 * np.arange(1500)  # several blocks, the last one partial
    direct = (coeffs[None, :, :] * np.exp(1j * omega[None, :, None] * t[:, None, None])).sum(1)
    assert np.allclose(sum_components(omega, coeffs, t), direct.real, rtol=0, atol=1e-10)


@pytest.mark.parametrize("omega", [0.5, 1.5, 3.0])
def test_time_table_error_follows_its_step_rule(omega):
    from floatsys.forces import TABLE_TOLERANCE, table_step, time_table

    dt = table_step(np.array([omega]), np.ones((1, 1)))
    grid = dt * np.arange(int(60.0 / dt) + 1)
    t = ca.SX.sym("t")
    f = ca.Function("f", [t], [time_table("f", dt, np.cos(omega * grid + 0.3), t)])
    times = np.random.default_rng(2).uniform(1.0, 59.0, 2000)
    err = np.asarray(f.map(times.size)(times[None, :])).ravel() - np.cos(omega * times + 0.3)
    assert np.abs(err).max() < TABLE_TOLERANCE
    assert np.abs(err).max() > TABLE_TOLERANCE / 20  # the step is not needlessly fine
