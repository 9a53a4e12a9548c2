"""The exported FMU never crashes its host: corrupted FMU states (every field, and random byte
edits), RK4 step counts beyond the per-call cap, bad solver settings, a second free, and NULL
arguments all return an FMI error status with a log message.

Each scenario runs in its own process (tests/fmu_misuse_driver.py), so a crash of the FMU
fails the test with the case that caused it instead of killing pytest.
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest
from fmpy import extract
from fmu_doubles import HeaveBuoy

from floatsys.fmu.export import export_fmu

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

DRIVER = Path(__file__).with_name("fmu_misuse_driver.py")
VERSIONS = ["2.0", "3.0"]


@pytest.fixture(scope="module", params=VERSIONS)
def built(request, tmp_path_factory):
    version = request.param
    d = tmp_path_factory.mktemp(f"hard{version[0]}")
    fmu = export_fmu(HeaveBuoy(), d / "buoy.fmu", fmi_version=version, build_dir=d / "build")
    return version, str(fmu), extract(str(fmu), unzipdir=str(d / "u"))


def _drive(built, scenario: str, timeout: float = 300.0) -> dict[str, dict]:
    """Run one scenario; its cases by name. A crash or hang fails with the last case seen."""
    version, fmu, where = built
    try:
        proc = subprocess.run([sys.executable, str(DRIVER), version, fmu, where, scenario],
                              capture_output=True, text=True, timeout=timeout)
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        pytest.fail(f"{scenario}: no answer within {timeout} s; last output: "
                    f"{out.strip().splitlines()[-1:]}")
    lines = [json.loads(ln) for ln in proc.stdout.splitlines() if ln.startswith("{")]
    cases = [ln for ln in lines if "case" in ln]
    assert proc.returncode == 0 and cases and cases[-1]["case"] == "done", (
        f"{scenario} (FMI {version}) died with code {proc.returncode} after "
        f"{lines[-1:] if lines else 'nothing'}\n{proc.stderr[-3000:]}")
    return {c["case"]: c for c in cases}


def test_every_corrupted_state_field_is_an_error_naming_it(built):
    cases = _drive(built, "state_fields")
    layout = cases.pop("layout")
    # the test's mirror of fsys_data matches the binary's layout
    assert layout["size"] == layout["size_field"] == layout["mirror"]
    bad = {k: v for k, v in cases.items() if k.startswith(("bad ", "blob "))}
    assert len(bad) >= 30
    for name, c in bad.items():
        assert not c["accepted"], name
        assert any(c["text"] in m for m in c["errors"]), (name, c["errors"])
        assert not c["set_accepted"] and c["set_errors"], name  # fmi*SetFMUstate path too
        assert c["step_after"] and c["set_step_after"], f"{name}: instance unusable after"
    for name in (k for k in cases if k.startswith("good ")):
        c = cases[name]
        assert c["accepted"] and not c["errors"], (name, c["errors"])
        assert c["got"] == c["want"], name


def test_fuzzed_state_blobs_never_crash_and_errors_say_why(built):
    c = _drive(built, "state_fuzz")["fuzz"]
    assert c["rejected"] > 0 and c["accepted"] > 0  # the fuzz reaches both sides
    assert c["silent_errors"] == 0


def test_random_call_sequences_never_crash_and_errors_say_why(built):
    c = _drive(built, "call_fuzz")["call fuzz"]
    assert 0 < c["errors"] < c["n"]  # the sequences reach both refusals and real work
    assert c["silent_errors"] == 0
    assert abs(c["heave"]) < 1.0  # reset and run again after all of it: a sane answer


def test_rk4_step_count_is_capped_per_do_step(built):
    cases = _drive(built, "rk4_cap", timeout=120.0)
    c = cases["rk4 1e-9 over 100 s"]
    assert not c["accepted"]
    assert any("rk4_step" in m and "1e+11 steps" in m for m in c["errors"]), c["errors"]
    # a refusal before any step leaves the instance usable with a sane step
    assert cases["rk4 0.01 after the refusal"]["accepted"]
    c = cases["rk4 1e-12 from a restored state"]
    assert not c["accepted"] and any("rk4_step" in m for m in c["errors"])


def test_bad_solver_settings_are_refused(built):
    cases = _drive(built, "set_checks")
    checked = [c for k, c in cases.items() if k.startswith("solver.")]
    assert len(checked) == 10
    for c in checked:
        assert not c["accepted"], c["case"]
        assert c["errors"], c["case"]
    assert cases["defaults kept"]["rtol"] == 1e-7 and cases["defaults kept"]["method"] == 0


def test_freeing_an_instance_twice_is_harmless(built):
    cases = _drive(built, "free_twice")
    for name in ("first free", "second free", "foreign and NULL pointers", "new instance after"):
        assert name in cases
    c = cases["state freed twice"]
    assert c["first"] == 0 and c["second"] == 3 and any("freed already" in m for m in c["errors"])


def test_null_arguments_are_errors_with_messages(built):
    cases = _drive(built, "null_args")
    calls = {k: c for k, c in cases.items() if "status" in c}
    assert len(calls) >= 9
    for name, c in calls.items():
        if name == "ME EnterContinuousTimeMode":  # a step of the sequence, not a misuse
            assert c["status"] == 0
            continue
        assert c["status"] == 3, name
        if c["expects_message"]:
            assert c["errors"], name


@pytest.mark.parametrize("method", [0, 1])
def test_a_state_taken_after_a_solver_failure_restores(tmp_path, method):
    """Every state the FMU makes passes the checks: after a failed step the state holds the
    last finite values and their time (x' = x^2 leaves every bound at t = 1)."""
    from fmpy.fmi1 import FMICallException
    from fmu_doubles import BlowUp
    from fmu_support import Logged

    fmu = export_fmu(BlowUp(), tmp_path / "blow.fmu", build_dir=tmp_path / "b")
    i = Logged(fmu)
    try:
        i.fmu.setupExperiment(startTime=0.0)
        i.fmu.setInteger([i.vr["solver.method"]], [method])
        i.fmu.enterInitializationMode()
        i.fmu.exitInitializationMode()
        i.fmu.doStep(0.0, 0.5)
        with pytest.raises(FMICallException):
            i.fmu.doStep(0.5, 1.0)
        t_last = i.fmu.getRealStatus(2)  # fmi2LastSuccessfulTime
        assert 0.5 <= t_last < 1.5  # the numerical solution may outlive t = 1 a little
        x_last = i.get("body.heave")[0]
        assert np.isfinite(x_last) and x_last >= 2.0
        blob = i.fmu.serializeFMUstate(i.fmu.getFMUstate())
        i.fmu.setFMUstate(i.fmu.deSerializeFMUstate(blob))  # accepted: no exception
        assert i.get("body.heave")[0] == x_last
    finally:
        i.fmu.freeInstance()
