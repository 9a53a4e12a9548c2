"""FMI 3.0 export: validation, CS and ME against CVODES, FMU state, misuse with log messages."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import extract, read_model_description, simulate_fmu
from fmpy.fmi1 import FMICallException
from fmpy.fmi3 import FMU3Slave
from fmu_doubles import HeaveBuoy
from fmu_support import reference

from floatsys.fmu.export import export_fmu
from floatsys.fmu.validate import fmpy_problems, fmutool_available, fmutool_problems

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

TF, DT = 40.0, 0.1


@pytest.fixture(scope="module")
def buoy():
    return HeaveBuoy()


@pytest.fixture(scope="module")
def fmu3(buoy, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu3")
    return export_fmu(buoy, d / "buoy3.fmu", fmi_version="3.0", build_dir=d / "build")


def test_fmpy_validates(fmu3):
    assert fmpy_problems(fmu3) == []


@pytest.mark.skipif(not fmutool_available(), reason="fmutool (fmu-manipulation-toolbox) missing")
def test_fmutool_checks(fmu3):
    assert fmutool_problems(fmu3) == []


def test_description_and_build_description(fmu3):
    import zipfile

    md = read_model_description(str(fmu3))
    assert md.fmiVersion == "3.0"
    v = {m.name: m for m in md.modelVariables}
    assert v["time"].causality == "independent"
    assert v["der(Buoy.heave_velocity)"].derivative is v["Buoy.heave_velocity"]
    assert v["solver.method"].type == "Int32"
    names = zipfile.ZipFile(fmu3).namelist()
    assert "sources/buildDescription.xml" in names and "sources/fmi3_wrapper.c" in names


@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_matches_cvodes(buoy, fmu3, kind):
    _t, x = reference(buoy, TF, DT)
    opts = {"relative_tolerance": 1e-9} if kind == "ModelExchange" else {}
    r = simulate_fmu(str(fmu3), stop_time=TF, output_interval=DT, fmi_type=kind,
                     output=["Buoy.heave", "Buoy.heave_velocity"], **opts)
    got = np.column_stack([r["Buoy.heave"], r["Buoy.heave_velocity"]])
    assert np.all(np.max(np.abs(got - x[:, :2]), axis=0) < 1e-4 * np.ptp(x[:, :2], axis=0))


class Slave3:
    def __init__(self, fmu, where):
        self.md = read_model_description(str(fmu))
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        self.fmu = FMU3Slave(guid=self.md.guid, unzipDirectory=where,
                             modelIdentifier=self.md.coSimulation.modelIdentifier)
        self.fmu.instantiate(logMessage=self._log)

    def _log(self, env, status, category, message):
        self.messages.append((status, message.decode()))

    def start(self):
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def run(self, t0, n):
        out = []
        for k in range(n):
            self.fmu.doStep(t0 + k * DT, DT)
            out.append(self.fmu.getFloat64([self.vr["Buoy.heave"], self.vr["Buoy.heave_velocity"]]))
        return np.array(out)


@pytest.fixture
def slave(fmu3, tmp_path):
    s = Slave3(fmu3, extract(str(fmu3), unzipdir=str(tmp_path / "u")))
    yield s
    s.fmu.freeInstance()


def test_state_and_reset(slave):
    slave.start()
    slave.run(0.0, 20)
    state = slave.fmu.getFMUState()
    a = slave.run(2.0, 40)
    blob = slave.fmu.serializeFMUState(state)
    slave.fmu.setFMUState(slave.fmu.deserializeFMUState(blob))
    assert np.array_equal(slave.run(2.0, 40), a)
    slave.fmu.reset()
    slave.start()
    b = slave.run(0.0, 60)
    slave.fmu.reset()
    slave.start()
    assert np.array_equal(slave.run(0.0, 60), b)


def _expect_error(slave, call, text):
    n = len(slave.messages)
    with pytest.raises(FMICallException):
        call()
    assert any(s == 3 and text in m for s, m in slave.messages[n:]), (text, slave.messages[n:])


def test_misuse_returns_error_with_message(slave):
    f, vr = slave.fmu, slave.vr
    _expect_error(slave, lambda: f.doStep(0.0, DT), "not allowed in instantiated")
    _expect_error(slave, lambda: f.setFloat64([vr["pto.damping"]], [-5.0]), "pto.damping")
    _expect_error(slave, lambda: f.setFloat64([vr["wave.period"]], [0.0]), "wave.period")
    slave.start()
    _expect_error(slave, lambda: f.setFloat64([vr["Buoy.heave.force_input"]], [float("nan")]),
                  "not finite")
    _expect_error(slave, lambda: f.doStep(0.0, -1.0), "step size")
    _expect_error(slave, lambda: f.setInt32([vr["solver.method"]], [1]), "not allowed")
    f.doStep(0.0, DT)
