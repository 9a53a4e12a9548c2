"""The FMU's compiled core loaded in-process: same numbers as the FMU through fmpy."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import simulate_fmu
from fmu_doubles import BlowUp, HeaveBuoy
from fmu_support import reference

from floatsys.errors import SimulationError
from floatsys.fmu.export import FMUOptionError
from floatsys.fmu.native import NativeModel

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")


@pytest.fixture(scope="module")
def native(tmp_path_factory):
    return NativeModel(HeaveBuoy(), build_dir=tmp_path_factory.mktemp("native"))


def test_same_numbers_as_the_fmu(native, tmp_path_factory):
    fmu = next(p for p in tmp_path_factory.getbasetemp().rglob("model.fmu"))
    t, y = native.run(tf=30.0, dt=0.1, outputs=["Buoy.heave", "tether.tension"])
    r = simulate_fmu(str(fmu), stop_time=30.0, output_interval=0.1,
                     output=["Buoy.heave", "tether.tension"])
    assert np.allclose(t, r["time"])
    np.testing.assert_allclose(y["Buoy.heave"], r["Buoy.heave"], rtol=0, atol=1e-12)
    assert native.stats["accepted"] > 0


def test_inputs_parameters_and_rk4(native):
    buoy = native.model
    n = 300
    u = 1e4 * np.sin(0.2 * np.arange(n) * 0.1)
    p = buoy.p0.copy()
    p[buoy.index("parameter", "pto.damping")] = 3e4
    _t, x = reference(buoy, 30.0, 0.1, p=p, u=u)
    for solver in ("rosenbrock", "rk4"):
        _, y = native.run(tf=30.0, dt=0.1, parameters={"pto.damping": 3e4},
                          inputs={"Buoy.heave.force_input": u}, solver=solver,
                          outputs=["Buoy.heave"])
        assert np.max(np.abs(y["Buoy.heave"] - x[:, 0])) < 1e-4 * np.ptp(x[:, 0])


def test_parameter_only_part_follows_each_run(native):
    """wave.period enters only through the hoisted fsys_pre(p) (2 pi / T): a run with another
    period must integrate that period, and the next run with the default one the default."""
    buoy = native.model
    p = buoy.p0.copy()
    p[buoy.index("parameter", "wave.period")] = 9.0
    _t, x = reference(buoy, 30.0, 0.1, p=p)
    _, base = native.run(tf=30.0, dt=0.1, solver="rk4", outputs=["Buoy.heave"])
    _, long = native.run(tf=30.0, dt=0.1, solver="rk4", parameters={"wave.period": 9.0},
                         outputs=["Buoy.heave"])
    # RK4 at 0.1 s on a 6-9 s wave: local error O(h^5), far below 1e-4 of the heave range
    assert np.max(np.abs(long["Buoy.heave"] - x[:, 0])) < 1e-4 * np.ptp(x[:, 0])
    assert np.max(np.abs(long["Buoy.heave"] - base["Buoy.heave"])) > 1e-2 * np.ptp(x[:, 0])
    _, again = native.run(tf=30.0, dt=0.1, solver="rk4", outputs=["Buoy.heave"])
    np.testing.assert_array_equal(again["Buoy.heave"], base["Buoy.heave"])


def test_errors(native, tmp_path):
    with pytest.raises(FMUOptionError, match="outputs"):
        native.run(tf=1.0, dt=0.1, outputs=["nope"])
    with pytest.raises(FMUOptionError, match="whole number"):
        native.run(tf=1.05, dt=0.1)
    with pytest.raises(SimulationError, match=r"pto\.damping"):
        native.run(tf=1.0, dt=0.1, parameters={"pto.damping": -1.0})
    blow = NativeModel(BlowUp(), build_dir=tmp_path / "b")
    with pytest.raises(SimulationError, match="t = "):
        blow.run(tf=2.0, dt=0.5)
