"""floatsys.simulate on the OES Task 10 sphere (heave only): solvers, inputs, options, errors."""

from __future__ import annotations

import math
import warnings

import numpy as np
import pytest

from floatsys.errors import FloatsysError, ModelError
from floatsys.simulation import simulate, time_grid
from tests.conftest import OES_SPHERE_OUT, shared_file

OMEGA = 0.8  # rad/s: a frequency of the data grid, so the RAO needs no interpolation
AMPLITUDE = 0.5  # m


@pytest.fixture(scope="module")
def sphere():
    """The OES sphere, heave only, mass = rho V (equilibrium at the reference position)."""
    import floatsys
    from floatsys.bodies import Body
    from floatsys.system import System
    from floatsys.waves import RegularWave

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # the data's small negative B at 11.5-12 rad/s
        hydro = floatsys.read_hydro(shared_file(OES_SPHERE_OUT), rho=1000.0)
    body = Body.from_hydro(hydro, "sphere", mass="equilibrium", active_dofs=("heave",))
    system = System([body], hydro=hydro, wave=RegularWave(amplitude=AMPLITUDE,
                                                          period=2 * math.pi / OMEGA),
                    name="sphere")
    system.model("state_space")
    system.model("external")
    return system


def _heave(ds):
    return ds["position"].sel(body="sphere", dof="heave").values


def _amplitude(ds, t_start: float) -> float:
    """Least-squares amplitude of the heave at OMEGA after t_start."""
    t = ds["time"].values
    k = t >= t_start
    basis = np.column_stack([np.cos(OMEGA * t[k]), np.sin(OMEGA * t[k]), np.ones(k.sum())])
    c = np.linalg.lstsq(basis, _heave(ds)[k], rcond=None)[0]
    return float(np.hypot(c[0], c[1]))


def _rao_amplitude(system) -> float:
    """Frequency-domain steady state |X a / (-w^2 (m + A) + i w B + C)| from the data."""
    h = system.hydro
    pair = {"influenced_dof": "sphere.heave", "radiating_dof": "sphere.heave"}
    sel = {"omega": OMEGA, "method": "nearest"}
    a = float(h["added_mass"].sel(**pair).sel(**sel))
    b = float(h["radiation_damping"].sel(**pair).sel(**sel))
    c = float(h["hydrostatic_stiffness"].sel(**pair))
    x = complex(h["excitation_force"].sel(influenced_dof="sphere.heave")
                .isel(wave_direction=0).sel(**sel))
    m = system.body("sphere").mass
    return abs(x * AMPLITUDE / (-OMEGA**2 * (m + a) + 1j * OMEGA * b + c))


def test_time_grid_and_bad_options(sphere):
    assert np.allclose(time_grid(1.0, 0.25), [0, 0.25, 0.5, 0.75, 1.0])
    bad = [
        ({"tf": 10, "dt": 0}, "dt"),
        ({"tf": 10, "dt": -0.1}, "dt"),
        ({"tf": 0, "dt": 0.1}, "tf"),
        ({"tf": -5, "dt": 0.1}, "tf"),
        ({"tf": 1, "dt": 2}, "dt"),
        ({"tf": 1, "dt": 0.3}, "tf"),
        ({"tf": float("nan"), "dt": 0.1}, "tf"),
        ({"tf": 10, "dt": 0.1, "solver": "euler"}, "solver"),
        ({"tf": 10, "dt": 0.1, "radiation": "prony"}, "radiation"),
        ({"tf": 10, "dt": 0.1, "radiation": "convolution", "solver": "cvodes"}, "solver"),
        ({"tf": 10, "dt": 0.1, "rtol": 0}, "rtol"),
        ({"tf": 10, "dt": 0.1, "inputs": {"nope.force_input": 1.0}}, "inputs"),
        ({"tf": 10, "dt": 0.1, "inputs": {"sphere.heave.force_input": np.zeros(7)}},
         "sphere.heave.force_input"),
        ({"tf": 10, "dt": 0.1, "parameters": {"wave.colour": 1.0}}, "parameters"),
        ({"tf": 10, "dt": 0.1, "x0": [1.0, 2.0, 3.0]}, "x0"),
        ({"tf": 10, "dt": 0.1, "outputs": "some"}, "outputs"),
        ({"tf": 10, "dt": 0.1, "kernel_length": 30.0}, "kernel_length"),
        ({"tf": 10, "dt": 0.1, "solver": "rk4", "solver_options": {"order": 5}},
         "solver_options"),
    ]
    for kwargs, field in bad:
        with pytest.raises(ModelError) as err:
            simulate(sphere, **kwargs)
        assert isinstance(err.value, ValueError)
        assert err.value.field == field, (kwargs, str(err.value))


def test_solvers_agree(sphere):
    """cvodes, idas and rk4 integrate the same ODE: they agree to their own error levels.

    cvodes and idas at rtol 1e-9 agree to ~1e-8 m. RK4's global error is O(dt^4): measured
    against cvodes it must drop by ~2^4 = 16 when dt halves (order check, 10..22 allowed), and
    at dt = 0.05 s stay below 1e-5 of the amplitude.
    """
    tight = {"tf": 60.0, "rtol": 1e-9, "atol": 1e-10}
    ref = simulate(sphere, dt=0.05, solver="cvodes", **tight)
    ida = simulate(sphere, dt=0.05, solver="idas", **tight)
    assert np.abs(_heave(ida) - _heave(ref)).max() < 1e-7
    errors = []
    for dt in (0.2, 0.1):
        ds = simulate(sphere, tf=60.0, dt=dt, solver="rk4")
        stride = round(dt / 0.05)
        errors.append(np.abs(_heave(ds) - _heave(ref)[::stride]).max())
    assert 10 < errors[0] / errors[1] < 22, errors
    rk = simulate(sphere, tf=60.0, dt=0.05, solver="rk4")
    assert np.abs(_heave(rk) - _heave(ref)).max() < 1e-5 * AMPLITUDE
    # outputs other than the states come from the same output function
    assert np.allclose(rk["force_radiation"], ref["force_radiation"], atol=1e-4 * float(
        np.abs(ref["force_radiation"]).max()))


def test_steady_state_matches_rao_and_convolution(sphere):
    """Steady-state heave amplitude vs the frequency-domain RAO.

    Convolution path: error O(dt^2) of the trapezoid (< 0.1 % at dt = 0.1 s) plus the IRF
    transform, so within 0.1 %. State space: the fit is accurate to 1 - R^2 ~ 1e-3, so within
    0.5 %. Both paths are compared with the RAO, not with each other's printout.
    """
    rao = _rao_amplitude(sphere)
    ss = simulate(sphere, tf=200.0, dt=0.1, outputs="motions")
    conv = simulate(sphere, tf=200.0, dt=0.1, radiation="convolution", outputs="motions")
    assert conv.attrs["solver"] == "rk4" and conv.attrs["radiation"] == "convolution"
    assert abs(_amplitude(conv, 120.0) / rao - 1) < 1e-3
    assert abs(_amplitude(ss, 120.0) / rao - 1) < 5e-3
    # a longer kernel changes nothing once K has decayed (sphere: K < 1e-3 K(0) by 30 s)
    conv30 = simulate(sphere, tf=200.0, dt=0.1, radiation="convolution", kernel_length=30.0,
                      outputs="motions")
    assert np.abs(_heave(conv30) - _heave(conv)).max() < 1e-3 * rao


def test_inputs_held_per_step(sphere):
    """A force input that switches at t = 10 s: array, callable and restart paths agree."""
    t = time_grid(30.0, 0.05)
    force = np.where(t >= 10.0, 2e5, 0.0)
    name = "sphere.heave.force_input"
    common = {"tf": 30.0, "dt": 0.05, "parameters": {"wave.amplitude": 0.0}}
    cv = simulate(sphere, inputs={name: force}, **common)
    rk = simulate(sphere, inputs={name: force}, solver="rk4", **common)
    fn = simulate(sphere, inputs={name: lambda tt: np.where(tt >= 10.0, 2e5, 0.0)}, **common)
    assert cv.attrs["stats_restarts"] == t.size - 1
    assert np.abs(_heave(cv)[t <= 10.0]).max() < 1e-9  # still water, at rest until the switch
    assert np.abs(_heave(fn) - _heave(cv)).max() < 1e-12
    assert np.abs(_heave(rk) - _heave(cv)).max() < 1e-4 * np.abs(_heave(cv)).max()
    # held over a step: the force acting during [t_k, t_k+1) is the value at t_k, so the
    # body is exactly at rest at t = 10 s and then accelerates with F / (m + A_inf)
    k = int(np.argmax(t >= 10.0))
    m_total = float(sphere.mass_matrix()[0, 0])
    acc = cv["acceleration"].sel(body="sphere", dof="heave").values
    assert acc[k - 1] == 0.0 and _heave(cv)[k] == 0.0
    assert acc[k] == pytest.approx(2e5 / m_total, rel=1e-9)
    # first step from rest: x = a dt^2 / 2 up to the restoring and memory terms, O((w dt)^2)
    assert _heave(cv)[k + 1] == pytest.approx(0.5 * acc[k] * 0.05**2, rel=1e-2)
    # a constant input of the same size gives the static offset F / C33 in the long run
    c33 = float(sphere.hydro["hydrostatic_stiffness"].sel(influenced_dof="sphere.heave",
                                                          radiating_dof="sphere.heave"))
    long = simulate(sphere, tf=300.0, dt=0.1, inputs={name: 2e5},
                    parameters={"wave.amplitude": 0.0})
    assert _heave(long)[-200:].mean() == pytest.approx(2e5 / c33, rel=2e-3)


def test_x0_parameters_and_output_selection(sphere):
    """Free decay from a named x0 loses energy; parameter override and output selection."""
    ds = simulate(sphere, tf=40.0, dt=0.1, x0={"sphere.heave": 1.0},
                  parameters={"wave.amplitude": 0.0}, outputs=["sphere.heave", "eta"])
    assert set(ds.data_vars) == {"position", "eta"}
    h = _heave(ds)
    assert h[0] == 1.0
    assert np.abs(ds["eta"]).max() == 0.0
    # the envelope decays: radiation only removes energy
    assert np.abs(h[200:]).max() < np.abs(h[:200]).max()
    full = np.zeros(len(sphere.model().states))
    full[0] = 1.0
    ds2 = simulate(sphere, tf=40.0, dt=0.1, x0=full, parameters={"wave.amplitude": 0.0},
                   outputs="motions")
    assert np.allclose(_heave(ds2), h)
    # the convolution model accepts the same state-space vector (states matched by name)
    ds3 = simulate(sphere, tf=40.0, dt=0.1, x0=full, radiation="convolution",
                   parameters={"wave.amplitude": 0.0}, outputs="motions")
    assert np.abs(_heave(ds3) - h).max() < 1e-2


def test_results_metadata(sphere):
    ds = simulate(sphere, tf=10.0, dt=0.1)
    for key in ("solver", "radiation", "rtol", "atol", "wall_time_s", "floatsys_version",
                "model", "stats_nsteps"):
        assert key in ds.attrs, key
    assert ds.attrs["model"] == "sphere"
    assert ds.attrs["stats_nsteps"] > 0
    assert list(ds["dof"].values) == ["surge", "sway", "heave", "roll", "pitch", "yaw"]
    assert ds["position"].dims == ("time", "body", "dof")
    wave = sphere.wave
    assert np.allclose(ds["eta"].values, wave.elevation(ds["time"].values, 0.0, 0.0),
                       atol=1e-12)
    # acceleration is the derivative of velocity (central differences, O(dt^2))
    v = ds["velocity"].sel(body="sphere", dof="heave").values
    a = ds["acceleration"].sel(body="sphere", dof="heave").values
    assert np.abs(np.gradient(v, 0.1)[1:-1] - a[1:-1]).max() < 1e-2 * np.abs(a).max()


def test_simulation_errors_are_floatsys_errors(sphere):
    """A diverging fixed-step run raises SimulationError, not a numpy warning storm."""
    from floatsys.errors import SimulationError

    # dt far beyond the stability limit of RK4 for the fitted radiation poles
    with pytest.raises(SimulationError) as err, np.errstate(all="ignore"):
        simulate(sphere, tf=2000.0, dt=20.0, solver="rk4")
    assert isinstance(err.value, FloatsysError)


def test_progress_bar_chunks_give_the_same_answer(sphere, capsys):
    """With a progress bar the adaptive solver restarts at ~50 chunk boundaries; the answer
    stays within the solver tolerance of the single-call run."""
    one = simulate(sphere, tf=60.0, dt=0.05, rtol=1e-9, atol=1e-10, outputs="motions")
    bar = simulate(sphere, tf=60.0, dt=0.05, rtol=1e-9, atol=1e-10, outputs="motions",
                   progress=True)
    assert np.abs(_heave(bar) - _heave(one)).max() < 1e-7
    assert "cvodes" in capsys.readouterr().err


def test_rk4_substeps_equal_a_finer_grid(sphere):
    """rk4 with 2 substeps per 0.2 s output step does exactly the steps of rk4 at 0.1 s."""
    fine = simulate(sphere, tf=40.0, dt=0.1, solver="rk4", outputs="motions")
    coarse = simulate(sphere, tf=40.0, dt=0.2, solver="rk4", outputs="motions",
                      solver_options={"substeps": 2})
    assert coarse.attrs["stats_n_steps"] == 400
    assert np.abs(_heave(coarse) - _heave(fine)[::2]).max() < 1e-12
    with pytest.raises(ModelError) as err:
        simulate(sphere, tf=1.0, dt=0.1, solver="rk4", solver_options={"substeps": 0})
    assert err.value.field == "substeps"


@pytest.mark.skipif(not any(__import__("shutil").which(c) for c in ("cc", "gcc", "clang")),
                    reason="no C compiler for the native core")
@pytest.mark.slow
def test_native_core_equals_rk4(sphere):
    """solver='native' (the FMU's compiled RK4) gives the CasADi rk4 numbers, with parameters
    and held inputs."""
    t = time_grid(20.0, 0.1)
    common = {"tf": 20.0, "dt": 0.1, "outputs": ["sphere.heave", "sphere.heave_velocity"],
              "parameters": {"wave.amplitude": 0.3},
              "inputs": {"sphere.heave.force_input": np.where(t >= 5.0, 1e5, 0.0)},
              "x0": {"sphere.heave": 0.1}}
    native = simulate(sphere, solver="native", **common)
    rk4 = simulate(sphere, solver="rk4", **common)
    scale = np.abs(_heave(rk4)).max()
    assert np.abs(_heave(native) - _heave(rk4)).max() < 1e-10 * scale
    assert native.attrs["solver"] == "native"
    with pytest.raises(ModelError) as err:
        simulate(sphere, tf=1.0, dt=0.1, solver="native", solver_options={"jit": True})
    assert err.value.field == "solver_options"


def test_tabulated_and_exact_wave_terms_give_the_same_run(sphere):
    """A 20-component sea: the default run (tables) and a run with a wave parameter set (the
    exact sums) agree to the table tolerance."""
    from floatsys.system import System
    from floatsys.waves import IrregularWave

    wave = IrregularWave(Hs=1.0, Tp=8.0, n_components=20, seed=3)
    system = System(sphere.bodies, hydro=sphere.hydro, wave=wave,
                    radiation_fit=sphere.model().radiation_fit)
    table = simulate(system, tf=100.0, dt=0.1, outputs="motions")
    exact = simulate(system, tf=100.0, dt=0.1, outputs="motions",
                     parameters={"wave.Hs": 1.0})
    scale = np.abs(_heave(exact)).max()
    assert np.abs(_heave(table) - _heave(exact)).max() < 3e-4 * scale
    eta = table["eta"].values
    assert np.abs(eta - exact["eta"].values).max() < 3e-4 * np.abs(eta).max()
