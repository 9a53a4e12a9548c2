"""Stiff tethers: the slack law is right for any line stiffness (issue 10).

Still water, the reference two-body example: the plate hangs on the line, so at rest the line
carries the plate's wet weight W, stretched W / k, and the buoy sinks by W / (rho g S). That
holds for k from a soft 1e3 N/m (6.7 m of stretch) to a 1e12 N/m line that is a rigid rod. A
smoothing of width k eps (the old law: 1e9 N at k = 1e12) held the plate 17 m above its place
with a slack line still pulling 14.6 kN.
"""

from __future__ import annotations

import math
import warnings

import casadi as ca
import numpy as np
import pytest

from floatsys.models_loader import load_model


def _two_body():
    single = load_model("single_body")
    if not single.HYDRO_PATH.exists():
        pytest.skip(f"the example buoy's hydro data are missing: {single.HYDRO_PATH}")
    two = load_model("two_body")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fit-quality notes of the buoy data
        system = two.build(wave="none")
    return two, system


def _static_equilibrium(system, k: float) -> tuple[np.ndarray, dict[str, float]]:
    """Heave positions of buoy and plate where their accelerations vanish at rest (Newton on
    the system's ODE; surge and pitch held at 0: the line is vertical)."""
    model = system.model("none")
    dofs = system.dofs
    nq = len(dofs)
    heave = [dofs.index("buoy.heave"), dofs.index("plate.heave")]
    zs = ca.SX.sym("z", 2)
    q = ca.SX.zeros(nq)
    for j, i in enumerate(heave):
        q[i] = zs[j]
    x = ca.vertcat(q, ca.SX.zeros(model.x.numel() - nq))
    p = model.parameter_vector({"tether.stiffness": k})
    u = np.zeros(model.u.numel())
    qdd = model.ode(0.0, x, u, p)[nq:2 * nq]
    residual = ca.Function("r", [zs], [ca.vertcat(*[qdd[i] for i in heave])])
    solve = ca.rootfinder("statics", "newton", residual, {"abstol": 1e-10, "max_iter": 200,
                                                            "error_on_fail": False})
    two = load_model("two_body")
    sink = two.PLATE_WET_WEIGHT / (system.rho * system.g * system.body("buoy").S)
    z = np.asarray(solve([-0.5 * sink, -0.5 * sink - 2.0 * two.PLATE_WET_WEIGHT / k])).ravel()
    left = np.abs(np.asarray(residual(z)).ravel()).max()
    # rounding: 2e-15 m of a 20 m line times k = 1e12 N/m is 2e-3 N on 2.6e4 kg
    assert left < 1e-6, f"no static equilibrium found (residual {left:.3g} m/s^2)"
    qs = np.zeros(nq)
    qs[heave] = z
    y = np.asarray(model.output(0.0, np.r_[qs, np.zeros(model.x.numel() - nq)], u, p)).ravel()
    out = {s.name: float(y[i]) for i, s in enumerate(model.outputs)
           if s.name in ("tether.tension", "tether.elongation")}
    return qs, out


@pytest.mark.parametrize("k", [1e3, 6.6877e3, 1e5, 1e8, 1e10, 1e12])
def test_still_water_statics_for_any_stiffness(k):
    two, system = _two_body()
    qs, line = _static_equilibrium(system, k)
    dofs = system.dofs
    wet = two.PLATE_WET_WEIGHT
    c33 = system.rho * system.g * system.body("buoy").S  # the buoy's waterplane formula
    buoy, plate = qs[dofs.index("buoy.heave")], qs[dofs.index("plate.heave")]
    # the line is taut and carries the wet weight: a static force balance (to the rounding of
    # a 20 m line length, 2e-15 m, times k)
    assert line["tether.tension"] == pytest.approx(wet, rel=1e-6)
    assert line["tether.elongation"] > 0
    # stretched W / k (the smoothing band ends before W: the law is exact there), so the plate
    # hangs W / k below the buoy, which sinks by W / (rho g S)
    assert line["tether.elongation"] == pytest.approx(wet / k, rel=1e-5, abs=1e-13)
    assert plate - buoy == pytest.approx(-wet / k, rel=1e-5, abs=1e-13)
    assert buoy == pytest.approx(-wet / c33, rel=1e-6)


def test_rigid_line_in_a_run_keeps_the_plate_on_the_line():
    """k = 1e10 N/m in still water, cvodes: the plate neither flies off nor stretches the line
    by more than the static W / k plus the dynamic load of the settling pair."""
    from floatsys.simulation import simulate

    two, system = _two_body()
    k = 1e10
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fit-quality notes of the buoy data
        ds = simulate(system, tf=2.0, dt=0.05, parameters={"tether.stiffness": k},
                      outputs=["tether.tension", "tether.elongation"])
    elong = ds["tether_elongation"].values[:, 0]
    tension = ds["tether_tension"].values[:, 0]
    # rigid: |e| within a few W / k = 0.67 um (the old law had e = -17 m, pulling 14.6 kN)
    assert np.abs(elong).max() < 5 * two.PLATE_WET_WEIGHT / k
    assert tension.min() >= 0.0
    # the pair settles together: the mean tension is the wet weight within the inertia load
    # of the plate (its heave added mass times the pair's acceleration, < 50 % here)
    assert tension.mean() == pytest.approx(two.PLATE_WET_WEIGHT, rel=0.5)
    assert np.all(tension[elong < 0] == 0.0)
    assert math.isfinite(ds.attrs["wall_time_s"])


def test_sweep_over_stiffness_reports_the_damper_power_of_the_line():
    """A sweep over ``tether.stiffness`` in the example wave: the damper power of each cell is
    the damper's force (T - k e while taut) times the elongation rate, not the smoothing's
    artefact (the old law reported 645 W for k = 1e8 N/m, a line that barely stretches, and
    0 W beyond). A near-rigid Kelvin-Voigt line dissipates almost nothing: c (T_dot / k)^2."""
    import floatsys
    from floatsys.simulation import simulate

    two, system = _two_body()
    stiff = [two.PLATE_WET_WEIGHT / 1.0, 1e8]
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # fit-quality notes of the buoy data
        sw = floatsys.sweep(system, {"tether.stiffness": stiff}, tf=10.0, dt=0.05,
                            transient=4.0, scheduler="serial", progress=False)
        runs = [simulate(system, tf=10.0, dt=0.05, parameters={"tether.stiffness": k},
                         outputs=["tether.tension", "tether.elongation",
                                  "tether.elongation_rate"]) for k in stiff]
    assert list(sw["status"].values.ravel()) == ["ok", "ok"]
    power = sw["tether_damper_power"].values.reshape(len(stiff))
    # the independent formula from sampled outputs only where the output step resolves the
    # line's motion: the 1e8 N/m line chatters far faster than dt = 0.05 s, so a product of its
    # samples means nothing; for it the physics bounds below hold
    for k, ds, got in zip(stiff[:1], runs[:1], power[:1], strict=True):
        late = ds["time"].values >= 4.0 - 1e-9
        t = ds["time"].values[late]
        tension = ds["tether_tension"].values[late, 0]
        e = ds["tether_elongation"].values[late, 0]
        rate = ds["tether_elongation_rate"].values[late, 0]
        # the damper's force is what the line carries beyond its spring (T - k e while taut,
        # nothing while slack, also when the tension is clipped to 0 on a fast retraction)
        damper_power = (tension - k * e) * rate * (e > 0)
        expected = np.trapezoid(damper_power, t) / (t[-1] - t[0])
        assert got == pytest.approx(expected, rel=0.02), f"k = {k:g} N/m"
    assert power[0] > 100.0  # the example's soft line works its damper
    assert 0.0 <= power[1] < 1e-2 * power[0]  # the stiff one barely moves it, never feeds it
