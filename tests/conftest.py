"""Shared fixtures: where the verification data live, and skipping cleanly when they do not."""

from __future__ import annotations

import os

# The machine has 2 cores: threaded BLAS in small dense fits fights over them (IEA-15 fit 0.2 s
# single-threaded vs 3.3 s threaded). Must be set before numpy is first imported.
for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

from pathlib import Path  # noqa: E402

import pytest  # noqa: E402

REPO = Path(__file__).resolve().parents[1]
#: ../shared/data beside the clone; FLOATSYS_SHARED_DATA overrides.
SHARED_DATA = Path(os.environ.get("FLOATSYS_SHARED_DATA", REPO.parent / "shared" / "data"))


def shared_file(relative: str) -> Path:
    """Path of a file in ../shared/data; skip the test with a clear reason when it is absent."""
    p = SHARED_DATA / relative
    if not p.exists():
        pytest.skip(f"verification data not present: {p} (../shared/data is not beside the clone)")
    return p


@pytest.fixture
def shared():
    """The ``shared_file`` helper as a fixture."""
    return shared_file


# Frequently used real files (paths relative to ../shared/data).
OES_SPHERE_OUT = "WEC-Sim_Applications/_Common_Input_Files/Sphere/hydroData/sphere.out"
OES_SPHERE_H5 = "HydroChrono/demos/sphere/hydroData/sphere.h5"
RM3_OUT = "WEC-Sim/examples/BEMIO/WAMIT/RM3/rm3.out"
RM3_NUMERIC = "WEC-Sim/examples/BEMIO/WAMIT/RM3/rm3.1"
RM3_CAPYTAINE = "WEC-Sim/examples/BEMIO/CAPYTAINE/rm3/outputs/rm3_hydrodynamics.nc"
IEA15_DIR = "IEA-15-240-RWT/OpenFAST/IEA-15-240-RWT-UMaineSemi/HydroData"
IEA15_OUT = IEA15_DIR + "/IEA-15-240-RWT-UMaineSemi_1stOrder.out.wamit"
IEA15_NUMERIC = IEA15_DIR + "/IEA-15-240-RWT-UMaineSemi.1"
IEA15_SS = IEA15_DIR + "/IEA-15-240-RWT-UMaineSemi.ss"
HEMISPHERE_OUT = "WEC-Sim_Applications/Mean_Drift/WAMIT/outputFiles/sphere.out"
TEST01_OUT = (
    "OpenWARP/Contest_Output/Test_Case_Implementations/Part1/source/automated_test/"
    "testruns/out/test01.out"
)
MBARI_SNL = "mbari_wec_gz/buoy_description/models/mbari_wec_base/hydrodynamic_coeffs/mbari_snl"
BEMIO_SPHERE = "WEC-Sim/examples/BEMIO/WAMIT/Sphere/sphere"
