"""Co-simulation: the floatsys FMU beside a hand-written controller FMU (examples/cosim),
through fmpy.ssp, libcosim and a Gauss-Seidel loop, against the same loop in CasADi."""

from __future__ import annotations

import itertools
import sys
from pathlib import Path

import numpy as np
import pytest
from conftest import OES_SPHERE_OUT, REPO, shared_file

from floatsys.fmu.export import export_fmu
from floatsys.fmu.validate import validate

sys.path.insert(0, str(REPO / "examples" / "cosim"))
import cosim

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

TF = 40.0
GAIN = 1.0e4  # N s/m
STEPS = (0.2, 0.1, 0.05)


def hydro_path() -> str | None:
    from floatsys.models_loader import load_model

    if load_model("single_body").HYDRO_PATH.exists():
        return None
    return str(shared_file(OES_SPHERE_OUT))


@pytest.fixture(scope="module")
def loop(tmp_path_factory):
    d = tmp_path_factory.mktemp("cosim")
    system = cosim.plant_system(hydro_path())
    plant = export_fmu(system, d / "plant.fmu", build_dir=d / "plant")
    ctrl = cosim.build_controller(d / "controller.fmu", gain=GAIN, build_dir=d / "ctrl")
    ssp = cosim.write_ssp(d / "loop.ssp", plant, ctrl)
    t_ref, v_ref = cosim.reference(system, gain=GAIN, tf=TF, dt=min(STEPS))
    return {"plant": plant, "ctrl": ctrl, "ssp": ssp, "ref": (t_ref, v_ref)}


def _errors(loop, run) -> list[float]:
    _, v_ref = loop["ref"]
    errs = []
    for dt in STEPS:
        t, v = run(dt)
        assert np.allclose(t, dt * np.arange(1, round(TF / dt) + 1))
        ref = v_ref[np.rint(t / min(STEPS)).astype(int) - 1]
        errs.append(float(np.max(np.abs(v - ref)) / np.ptp(v_ref)))
    return errs


def _first_order(errs: list[float]) -> None:
    # halving the communication step halves the error (zero-order hold of the force)
    for coarse, fine in itertools.pairwise(errs):
        assert 0.35 < fine / coarse < 0.65, errs
    assert errs[-1] < 0.01, errs


def test_controller_fmu_is_valid(loop):
    assert validate(loop["ctrl"]) == []


def test_ssp_with_fmpy(loop):
    errs = _errors(loop, lambda dt: cosim.run_ssp(loop["ssp"], tf=TF, dt=dt))
    _first_order(errs)


def test_libcosim(loop):
    pytest.importorskip("libcosimpy", reason="libcosimpy is not installed")
    errs = _errors(loop, lambda dt: cosim.run_libcosim(loop["plant"], loop["ctrl"], tf=TF, dt=dt))
    _first_order(errs)


def test_gauss_seidel_master(loop):
    errs = _errors(loop, lambda dt: cosim.run_gauss_seidel(loop["plant"], loop["ctrl"], tf=TF,
                                                           dt=dt))
    _first_order(errs)
    # without the Jacobi masters' extra step of delay the error is smaller
    ssp = _errors(loop, lambda dt: cosim.run_ssp(loop["ssp"], tf=TF, dt=dt))
    assert all(g < s for g, s in zip(errs, ssp, strict=True))


def test_ssp_file_layout(loop):
    import zipfile

    names = zipfile.ZipFile(loop["ssp"]).namelist()
    assert set(names) == {"SystemStructure.ssd", "resources/plant.fmu",
                          "resources/controller.fmu"}
    assert Path(loop["ssp"]).stat().st_size > 0
