"""The FMU of the shipped models (single_body, two_body) against ``floatsys.simulate``:
regular and irregular waves, with and without inputs held per communication step."""

from __future__ import annotations

import math

import numpy as np
import pytest
from conftest import OES_SPHERE_OUT, shared_file
from fmpy import simulate_fmu
from fmpy.fmi1 import FMICallException
from fmu_support import Logged

from floatsys.fmu.export import export_fmu
from floatsys.models_loader import load_model
from floatsys.simulation import simulate

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

TF, DT = 40.0, 0.1
#: simulate (CVODES) tolerance of the reference runs: tight enough to be the truth at 1e-5
REF_TOL = 1e-12
#: irregular-sea components in these tests (the C code and its compile time grow with them)
N_COMPONENTS = 60
DOFS = ("surge", "heave", "pitch")


def build(name: str, wave: str):
    """The model with its own hydro data, or (while wamit_results/ is not generated) with the
    WEC-Sim sphere's hydro data and a wave along its single heading."""
    module = load_model(name)
    from floatsys.waves import IrregularWave, RegularWave

    hydro = getattr(module, "HYDRO_PATH", None)
    if hydro is not None and hydro.exists():
        if wave == "regular":
            return module.build(wave=wave)
        return module.build(wave=IrregularWave(Hs=2.0, Tp=8.0, spectrum="pm", seed=0,
                                               direction=math.pi, n_components=N_COMPONENTS))
    sphere = shared_file(OES_SPHERE_OUT)
    w = (RegularWave(amplitude=1.0, period=8.0, direction=0.0) if wave == "regular"
         else IrregularWave(Hs=2.0, Tp=8.0, spectrum="pm", seed=0, direction=0.0,
                            n_components=N_COMPONENTS))
    return module.build(wave=w, hydro_path=str(sphere))


def _bodies(system) -> list[str]:
    return sorted({s.name.split(".")[0] for s in system.model().states
                   if not s.name.startswith("radiation.")})


def _compare(system, result, ds) -> dict[str, float]:
    """max |FMU - simulate| / motion range, per body DOF that moves."""
    errs = {}
    for body in _bodies(system):
        for dof in DOFS:
            ref = ds["position"].sel(body=body, dof=dof).values
            span = np.ptp(ref)
            if span > 1e-6:
                errs[f"{body}.{dof}"] = float(np.max(np.abs(result[f"{body}.{dof}"] - ref)) / span)
    assert errs, "nothing moved"
    return errs


CASES = [("single_body", "regular"), ("two_body", "regular"), ("two_body", "irregular")]


@pytest.fixture(scope="module", params=CASES, ids=["-".join(c) for c in CASES])
def exported(request, tmp_path_factory):
    name, wave = request.param
    system = build(name, wave)
    d = tmp_path_factory.mktemp(f"{name}-{wave}")
    return system, export_fmu(system, d / f"{name}.fmu", build_dir=d / "build")


@pytest.fixture(scope="module")
def free_run(exported):
    return simulate(exported[0], tf=TF, dt=DT, rtol=REF_TOL, atol=REF_TOL)


def test_cs_matches_simulate(exported, free_run):
    system, fmu = exported
    ds = free_run
    r = simulate_fmu(str(fmu), stop_time=TF, output_interval=DT)
    errs = _compare(system, r, ds)
    # the acceptance bound for the adaptive embedded solver at its default tolerances
    assert max(errs.values()) < 1e-4, errs


def test_cs_with_held_inputs_matches_simulate(exported):
    system, fmu = exported
    model = system.model()
    n = round(TF / DT)
    t = np.arange(n + 1) * DT
    rng = np.random.default_rng(1)
    names = [s.name for s in model.inputs if s.name.endswith("heave.force_input")
             or s.name == "tether.force_input"]
    u = {nm: 2e3 * np.sin(0.4 * t + k) + 5e2 * rng.standard_normal(n + 1)
         for k, nm in enumerate(names)}
    ds = simulate(system, tf=TF, dt=DT, rtol=REF_TOL, atol=REF_TOL, inputs=u)
    signal = np.zeros(n + 1, dtype=[("time", float)] + [(nm, float) for nm in names])
    signal["time"] = t
    for nm in names:
        signal[nm] = u[nm]
    r = simulate_fmu(str(fmu), stop_time=TF, output_interval=DT, input=signal)
    errs = _compare(system, r, ds)
    assert max(errs.values()) < 1e-4, errs


def test_me_with_fmpy_solver_matches_simulate(exported, free_run):
    system, fmu = exported
    ds = free_run
    r = simulate_fmu(str(fmu), stop_time=TF, output_interval=DT, fmi_type="ModelExchange",
                     relative_tolerance=1e-9)
    errs = _compare(system, r, ds)
    assert max(errs.values()) < 1e-4, errs


def test_parameters_are_live(exported):
    """A parameter set on the FMU (wave amplitude; tether damping) gives simulate's answer."""
    system, fmu = exported
    model = system.model()
    names = {s.name for s in model.parameters}
    change = {"wave.amplitude": 0.6} if "wave.amplitude" in names else {"wave.Hs": 1.2}
    if "tether.damping" in names:
        change["tether.damping"] = 2.0e4
    ds = simulate(system, tf=TF, dt=DT, rtol=REF_TOL, atol=REF_TOL, parameters=change)
    r = simulate_fmu(str(fmu), stop_time=TF, output_interval=DT, start_values=change)
    assert max(_compare(system, r, ds).values()) < 1e-4


def test_zero_wave_period_is_an_error_with_a_message(exported):
    system, fmu = exported
    names = {s.name for s in system.model().parameters}
    pname = "wave.period" if "wave.period" in names else "wave.Tp"
    i = Logged(fmu)
    try:
        i.fmu.setupExperiment(startTime=0.0)
        with pytest.raises(FMICallException):
            # refused by the parameter's bounds, or else at the end of initialisation because
            # the right-hand side is not finite
            i.fmu.setReal([i.vr[pname]], [0.0])
            i.fmu.enterInitializationMode()
            i.fmu.exitInitializationMode()
        assert i.errors(), "a zero period must be refused with a log message"
    finally:
        i.fmu.freeInstance()


def test_slack_tether_does_not_stall_the_solver(exported):
    """The tether goes slack every wave; even without smoothing the adaptive solver goes on."""
    system, fmu = exported
    if "tether.slack_smoothing" not in {s.name for s in system.model().parameters}:
        pytest.skip("no tether in this model")
    steps = {}
    for smoothing in (None, 0.0):
        i = Logged(fmu, logging_on=True)
        try:
            i.start(**({} if smoothing is None else {"tether.slack_smoothing": smoothing}))
            tension = []
            for k in range(round(TF / DT)):
                i.fmu.doStep(k * DT, DT)
                tension.append(i.get("tether.tension")[0])
            i.fmu.terminate()
            stats = next(m for _, m in i.messages if "accepted steps" in m)
            steps[smoothing] = int(stats.split(":")[1].split()[0])
        finally:
            i.fmu.freeInstance()
        assert min(tension) < 1e-3 * max(tension)  # it does go slack
    assert steps[0.0] < 2 * steps[None], steps
