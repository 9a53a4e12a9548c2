"""FMI 2.0 semantics of the exported FMU: FMU state, reset, many instances, and misuse that
must return an error status with a log message (never crash)."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract
from fmpy.fmi1 import FMICallException
from fmu_doubles import HeaveBuoy
from fmu_support import Logged

from floatsys.fmu.export import export_fmu

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

DT = 0.1
OUT = ("Buoy.heave", "Buoy.heave_velocity", "tether.tension")


@pytest.fixture(scope="module")
def unzipped(tmp_path_factory):
    d = tmp_path_factory.mktemp("sem")
    fmu = export_fmu(HeaveBuoy(), d / "buoy.fmu", build_dir=d / "build")
    return fmu, extract(str(fmu), unzipdir=str(d / "unzipped"))


@pytest.fixture
def inst(unzipped):
    fmu, where = unzipped
    i = Logged(fmu, where)
    yield i
    i.fmu.freeInstance()


def _run(i: Logged, t0: float, n: int) -> np.ndarray:
    rows = []
    for k in range(n):
        i.fmu.doStep(t0 + k * DT, DT)
        rows.append(i.get(*OUT))
    return np.array(rows)


def test_state_get_set_continues_bit_identically(inst):
    inst.start()
    _run(inst, 0.0, 50)
    state = inst.fmu.getFMUstate()
    first = _run(inst, 5.0, 80)
    inst.fmu.setFMUstate(state)
    again = _run(inst, 5.0, 80)
    inst.fmu.freeFMUstate(state)
    assert np.array_equal(first, again)


def test_serialized_state_restores_in_another_instance(unzipped, inst):
    fmu, where = unzipped
    inst.start(**{"wave.amplitude": 0.7})
    _run(inst, 0.0, 30)
    blob = inst.fmu.serializeFMUstate(inst.fmu.getFMUstate())
    first = _run(inst, 3.0, 40)
    other = Logged(fmu, where, name="other")
    try:
        other.start()
        other.fmu.setFMUstate(other.fmu.deSerializeFMUstate(blob))
        assert other.get("wave.amplitude") == [0.7]
        assert np.array_equal(_run(other, 3.0, 40), first)
    finally:
        other.fmu.freeInstance()


def test_reset_then_rerun_is_identical(inst):
    inst.start(**{"pto.damping": 2e4})
    first = _run(inst, 0.0, 60)
    inst.fmu.terminate()
    inst.fmu.reset()
    assert inst.get("pto.damping") == [1e4]  # reset restores the defaults
    inst.start(**{"pto.damping": 2e4})
    assert np.array_equal(_run(inst, 0.0, 60), first)


def test_hundred_instances_in_one_process(unzipped):
    fmu, where = unzipped
    amps = np.linspace(0.1, 1.0, 100)
    insts = [Logged(fmu, where, name=f"i{k}") for k in range(100)]
    try:
        for i, a in zip(insts, amps, strict=True):
            i.start(**{"wave.amplitude": float(a)})
        for k in range(100):  # interleaved: each step of every instance in turn
            for i in insts:
                i.fmu.doStep(k * DT, DT)
        final = np.array([i.get("Buoy.heave")[0] for i in insts])
    finally:
        for i in insts:
            i.fmu.freeInstance()
    solo = Logged(fmu, where, name="solo")
    try:
        solo.start(**{"wave.amplitude": float(amps[37])})
        for k in range(100):
            solo.fmu.doStep(k * DT, DT)
        assert solo.get("Buoy.heave")[0] == final[37]
    finally:
        solo.fmu.freeInstance()
    assert len(set(final.tolist())) == 100


def _set(i: Logged, name: str, value: float) -> None:
    i.fmu.setReal([i.vr[name]], [value])


def _fails(i: Logged, call, *args, match: str) -> None:
    before = len(i.errors())
    with pytest.raises(FMICallException):
        call(*args)
    new = i.errors()[before:]
    assert new, "no error message was logged"
    assert any(match in m for m in new), new


def test_invalid_parameter_values(inst):
    _fails(inst, _set, inst, "pto.damping", -1.0, match="pto.damping")
    _fails(inst, _set, inst, "wave.period", 0.0, match="wave.period")
    _fails(inst, _set, inst, "wave.amplitude", float("nan"), match="not finite")
    _fails(inst, _set, inst, "solver.rtol", 0.0, match="solver.rtol")
    _fails(inst, inst.fmu.setInteger, [inst.vr["solver.method"]], [7], match="solver.method")
    inst.start()  # the rejected values left the defaults in place
    assert inst.get("pto.damping", "wave.period") == [1e4, 6.0]


def test_nan_input_and_bad_steps(inst):
    inst.start()
    _fails(inst, _set, inst, "Buoy.heave.force_input", float("nan"), match="not finite")
    _fails(inst, inst.fmu.doStep, 0.0, 0.0, match="step size")
    _fails(inst, inst.fmu.doStep, 0.0, -0.1, match="step size")
    _fails(inst, inst.fmu.doStep, 1.0, 0.1, match="communication point")
    inst.fmu.doStep(0.0, DT)  # still usable after rejected calls


def test_calls_in_the_wrong_state(unzipped):
    fmu, where = unzipped
    i = Logged(fmu, where)
    try:
        _fails(i, i.fmu.doStep, 0.0, DT, match="not allowed in instantiated")
        _fails(i, i.fmu.exitInitializationMode, match="not allowed")
        i.start()
        _fails(i, i.fmu.enterInitializationMode, match="not allowed")
        _fails(i, _set, i, "Buoy.heave_start", 0.3, match="Buoy.heave_start")
        _fails(i, _set, i, "Buoy.heave", 0.3, match="not an input or parameter")
        _fails(i, i.fmu.setInteger, [i.vr["solver.method"]], [1], match="not allowed")
        i.fmu.terminate()
        _fails(i, i.fmu.doStep, 0.0, DT, match="not allowed in terminated")
    finally:
        i.fmu.freeInstance()


def test_tunable_parameter_between_steps(unzipped):
    fmu, where = unzipped
    a, b = Logged(fmu, where, name="a"), Logged(fmu, where, name="b")
    try:
        a.start()
        b.start()
        _run(a, 0.0, 20)
        _run(b, 0.0, 20)
        b.fmu.setReal([b.vr["pto.damping"]], [5e4])
        ya, yb = _run(a, 2.0, 30), _run(b, 2.0, 30)
        assert not np.allclose(ya[:, 1], yb[:, 1])
    finally:
        a.fmu.freeInstance()
        b.fmu.freeInstance()


def test_debug_logging_reports_solver_statistics(unzipped):
    fmu, where = unzipped
    i = Logged(fmu, where, logging_on=True)
    try:
        i.start()
        _run(i, 0.0, 10)
        i.fmu.terminate()
        assert any("accepted steps" in m for _, m in i.messages)
    finally:
        i.fmu.freeInstance()


def test_only_fmi_symbols_are_exported(unzipped):
    import ctypes
    from pathlib import Path

    _, where = unzipped
    lib = ctypes.CDLL(str(next(Path(where, "binaries").rglob("*.so"))))
    assert hasattr(lib, "fmi2DoStep") and hasattr(lib, "fmi2Instantiate")
    for internal in ("fsys_do_step", "fsys_ode", "fsys_init", "lu_factor"):
        assert not hasattr(lib, internal), internal


def test_two_different_fmus_in_one_process(unzipped, tmp_path):
    """Both binaries define the same internal names (fsys_ode, ...): hidden, they cannot clash."""
    from fmu_doubles import StiffOscillator

    fmu, where = unzipped
    other = export_fmu(StiffOscillator(), tmp_path / "stiff.fmu", build_dir=tmp_path / "b")
    a, b = Logged(fmu, where, name="buoy"), Logged(other, name="stiff")
    try:
        a.start()
        b.start()
        for k in range(20):
            a.fmu.doStep(k * DT, DT)
            b.fmu.doStep(k * DT, DT)
        assert abs(b.get("mass.heave")[0]) < 1e-3  # the stiff model's own answer, not the buoy's
        ref = Logged(fmu, where, name="alone")
        try:
            ref.start()
            for k in range(20):
                ref.fmu.doStep(k * DT, DT)
            assert ref.get("Buoy.heave") == a.get("Buoy.heave")
        finally:
            ref.fmu.freeInstance()
    finally:
        a.fmu.freeInstance()
        b.fmu.freeInstance()


@pytest.mark.parametrize("method", [0, 1])
def test_solution_blow_up_is_an_error_with_a_message(tmp_path, method):
    from fmu_doubles import BlowUp

    fmu = export_fmu(BlowUp(), tmp_path / "blow.fmu", build_dir=tmp_path / "b")
    i = Logged(fmu)
    try:
        i.fmu.setupExperiment(startTime=0.0)
        i.fmu.setInteger([i.vr["solver.method"]], [method])
        i.fmu.enterInitializationMode()
        i.fmu.exitInitializationMode()
        i.fmu.doStep(0.0, 0.5)  # x(0.5) = 2: fine
        assert i.get("body.heave")[0] == pytest.approx(2.0, rel=1e-5)
        _fails(i, i.fmu.doStep, 0.5, 1.0, match="t = ")
        assert any(w in i.errors()[-1] for w in ("underflow", "not finite", "non-finite"))
        # the instance is now in the error state: only reset helps
        _fails(i, i.fmu.doStep, 1.5, 0.1, match="not allowed in error")
        i.fmu.reset()
        i.start()
        i.fmu.doStep(0.0, 0.5)
        assert i.get("body.heave")[0] == pytest.approx(2.0, rel=1e-5)
    finally:
        i.fmu.freeInstance()
