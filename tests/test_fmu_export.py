"""FMI 2.0 export: validation, and the FMU (CS with the embedded solvers, ME with fmpy's
solver) against a tight CVODES run of the same CasADi ODE."""

from __future__ import annotations

import numpy as np
import pytest
from fmpy import read_model_description, simulate_fmu
from fmu_doubles import HeaveBuoy, StiffOscillator
from fmu_support import reference

from floatsys.errors import FMUError
from floatsys.fmu.export import FMUOptionError, export_fmu
from floatsys.fmu.validate import fmpy_problems, fmutool_available, fmutool_problems

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

TF, DT = 60.0, 0.1


@pytest.fixture(scope="module")
def buoy():
    return HeaveBuoy()


@pytest.fixture(scope="module")
def fmu2(buoy, tmp_path_factory):
    d = tmp_path_factory.mktemp("fmu2")
    return export_fmu(buoy, d / "buoy.fmu", build_dir=d / "build")


def _motion(result, names):
    return np.column_stack([result[n] for n in names])


def test_fmpy_validates(fmu2):
    assert fmpy_problems(fmu2) == []


@pytest.mark.skipif(not fmutool_available(), reason="fmutool (fmu-manipulation-toolbox) missing")
def test_fmutool_checks(fmu2):
    assert fmutool_problems(fmu2) == []


def test_model_description_names_units_and_bounds(fmu2):
    md = read_model_description(str(fmu2))
    v = {m.name: m for m in md.modelVariables}
    assert md.variableNamingConvention == "structured"
    assert v["Buoy.heave"].causality == "output" and v["Buoy.heave"].unit == "m"
    assert v["der(Buoy.heave)"].derivative is v["Buoy.heave"]
    assert v["pto.damping"].causality == "parameter" and float(v["pto.damping"].min) == 0.0
    assert v["wave.period"].min == "0.1"
    assert v["Buoy.heave.force_input"].causality == "input"
    assert float(v["Buoy.heave_start"].start) == pytest.approx(0.1)
    assert v["solver.method"].type == "Integer"
    units = {u.name: u for u in md.unitDefinitions}
    assert set(units) >= {"m", "m/s", "N", "W", "N s/m", "m/s^2", "s"}
    assert units["N s/m"].baseUnit.kg == 1 and units["N s/m"].baseUnit.s == -1
    assert md.coSimulation is not None and md.modelExchange is not None
    files = {f for bc in md.buildConfigurations for fs in bc.sourceFileSets
             for f in fs.sourceFiles}
    assert files >= {"fsys_core.c", "fsys_casadi.c", "fmi2_wrapper.c"}


def test_archive_carries_sources(fmu2):
    import zipfile

    names = set(zipfile.ZipFile(fmu2).namelist())
    for f in ("fsys_core.c", "fsys_core.h", "fsys_model.h", "fsys_casadi.c", "fmi2_wrapper.c",
              "fmi2Functions.h"):
        assert f"sources/{f}" in names


@pytest.mark.parametrize("kind", ["CoSimulation", "ModelExchange"])
def test_matches_cvodes_free_run(buoy, fmu2, kind):
    t, x = reference(buoy, TF, DT)
    opts = {"relative_tolerance": 1e-9} if kind == "ModelExchange" else {}
    r = simulate_fmu(str(fmu2), stop_time=TF, output_interval=DT, fmi_type=kind,
                     output=["Buoy.heave", "Buoy.heave_velocity"], **opts)
    assert np.allclose(r["time"], t)
    got = _motion(r, ["Buoy.heave", "Buoy.heave_velocity"])
    span = np.ptp(x[:, :2], axis=0)
    # 1e-4 of the motion range: the acceptance figure for the adaptive embedded solver
    assert np.all(np.max(np.abs(got - x[:, :2]), axis=0) < 1e-4 * span)


def test_matches_cvodes_with_held_inputs_and_parameters(buoy, fmu2):
    n = round(TF / DT)
    rng = np.random.default_rng(4)
    u = 2e4 * np.sin(0.3 * np.arange(n) * DT) + 5e3 * rng.standard_normal(n)
    p = buoy.p0.copy()
    p[0], p[1], p[2] = 0.8, 7.5, 3.0e4
    t, x = reference(buoy, TF, DT, p=p, u=u)
    signal = np.zeros(n + 1, dtype=[("time", float), ("Buoy.heave.force_input", float)])
    signal["time"] = t
    signal["Buoy.heave.force_input"] = np.append(u, u[-1])
    r = simulate_fmu(str(fmu2), stop_time=TF, output_interval=DT, input=signal,
                     start_values={"wave.amplitude": 0.8, "wave.period": 7.5,
                                   "pto.damping": 3.0e4},
                     output=["Buoy.heave", "Buoy.heave_velocity"])
    got = _motion(r, ["Buoy.heave", "Buoy.heave_velocity"])
    span = np.ptp(x[:, :2], axis=0)
    assert np.all(np.max(np.abs(got - x[:, :2]), axis=0) < 1e-4 * span)


def test_rk4_option_converges_at_fourth_order(buoy, tmp_path):
    # a wider slack smoothing keeps the RHS gentle enough for the asymptotic regime at h ~ 0.1 s
    p = buoy.p0.copy()
    p[buoy.index("parameter", "tether.slack_smoothing")] = 0.2
    _t, x = reference(buoy, 20.0, DT, p=p)
    path = export_fmu(buoy, tmp_path / "rk4.fmu", solver="rk4", build_dir=tmp_path / "b")
    errs = []
    for h in (0.1, 0.05):
        r = simulate_fmu(str(path), stop_time=20.0, output_interval=DT,
                         start_values={"solver.rk4_step": h, "tether.slack_smoothing": 0.2},
                         output=["Buoy.heave"])
        errs.append(np.max(np.abs(r["Buoy.heave"] - x[:, 0])))
    # halving the step divides the error by ~16 for a 4th-order method
    assert 11.0 < errs[0] / errs[1] < 22.0


def test_tolerance_parameter_controls_the_error(buoy, fmu2):
    _t, x = reference(buoy, TF, DT)
    errs = []
    for rtol in (1e-4, 1e-8):
        r = simulate_fmu(str(fmu2), stop_time=TF, output_interval=DT,
                         start_values={"solver.rtol": rtol, "solver.atol": rtol * 1e-2},
                         output=["Buoy.heave"])
        errs.append(np.max(np.abs(r["Buoy.heave"] - x[:, 0])))
    assert errs[1] < errs[0] / 100


@pytest.mark.parametrize(("kwargs", "field"), [
    ({"fmi_version": "1.0"}, "fmi_version"), ({"solver": "euler"}, "solver"),
    ({"rtol": 0.0}, "rtol"), ({"atol": 1.0}, "atol"), ({"rtol": "abc"}, "rtol"),
    ({"rk4_step": float("inf")}, "rk4_step"), ({"stop_time": float("nan")}, "stop_time"),
    ({"step_size": -1.0}, "step_size"), ({"build_dir": 3}, "build_dir"),
    ({"model_identifier": "1 bad!"}, "model_identifier"),
])
def test_bad_arguments_raise_naming_the_field(buoy, tmp_path, kwargs, field):
    with pytest.raises(FMUOptionError, match=field) as err:
        export_fmu(buoy, tmp_path / "x.fmu", **kwargs)
    assert isinstance(err.value, ValueError) and isinstance(err.value, FMUError)


def test_bad_path_and_system_raise(buoy, tmp_path):
    (tmp_path / "file").write_text("")
    with pytest.raises(FMUOptionError, match="path"):
        export_fmu(buoy, tmp_path / "file" / "x.fmu")
    with pytest.raises(FMUOptionError, match="system"):
        export_fmu("abc", tmp_path / "x.fmu")


def test_stiff_system_takes_the_pivoting_lu_path(tmp_path):
    """|w0^2| >> 1/(h g): the solver's LU must interchange rows and still be right."""
    stiff = StiffOscillator()
    path = export_fmu(stiff, tmp_path / "stiff.fmu", build_dir=tmp_path / "b")
    _t, x = reference(stiff, 5.0, DT)
    r = simulate_fmu(str(path), stop_time=5.0, output_interval=DT, output=["mass.heave"])
    # the forced response (amplitude 1e-5 m) after the initial transient has decayed
    steady = slice(10, None)
    err = np.max(np.abs(r["mass.heave"][steady] - x[steady, 0]))
    assert err < 1e-4 * np.ptp(x[steady, 0])
