"""A task's result does not depend on where it runs.

The same two-body sweep task gave 8.4e-6 relative different ``absorbed_power`` on a Dask worker
and serially: the worker's nanny sets ``OPENBLAS_NUM_THREADS=1``, the serial process used two
BLAS threads, the radiation fit's SVDs and least squares came out different in the last bits
(A and C of the fitted state-space model), and the adaptive solver turned that into a
different step sequence, i.e. a difference of the order of its tolerance. The wave tables of
an irregular sea (one complex matrix product per block of times) differed the same way (6.2e-6
relative on a single-body sweep's RMS motion). The fit and the tables now run with one BLAS thread
everywhere, and so does every sweep task (floatsys.reproducible): the model, and every result,
is the same bit for bit.
"""

from __future__ import annotations

import numpy as np
import pytest
from threadpoolctl import threadpool_info, threadpool_limits

import floatsys
from floatsys.hydro.prony import fit_radiation

DOFS = ["buoy.surge", "buoy.heave", "buoy.pitch"]  # buoy.1 names its body after the stem


def _blas() -> bool:
    return any(i["user_api"] == "blas" for i in threadpool_info())


@pytest.fixture(scope="module")
def hydro():
    from models import single_body

    return single_body.read_buoy_hydro()


@pytest.mark.filterwarnings("ignore::UserWarning")  # the buoy fit's own tolerance note
def test_radiation_fit_is_bitwise_the_same_with_one_or_two_blas_threads(hydro):
    if not _blas():
        pytest.skip("numpy has no BLAS that threadpoolctl can limit")
    fits = []
    for n in (2, 1):
        with threadpool_limits(limits=n, user_api="blas"):
            fits.append(fit_radiation(hydro, dofs=[d for d in DOFS
                                                   if d in hydro["influenced_dof"].values]))
    for name in ("A", "B", "C"):
        assert np.array_equal(getattr(fits[0], name), getattr(fits[1], name)), name
    # the outer limit is back once the fit returns
    with threadpool_limits(limits=2, user_api="blas"):
        fit_radiation(hydro, dofs=DOFS[1:2])
        assert all(i["num_threads"] == 2 for i in threadpool_info() if i["user_api"] == "blas")


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_two_body_task_on_a_dask_worker_equals_the_serial_one():
    distributed = pytest.importorskip("distributed")
    grid = {"H": [1.0, 2.0]}
    kw = {"tf": 20.0, "dt": 0.1, "transient": 8.0, "progress": False}
    with threadpool_limits(limits=2, user_api="blas"):  # as a 2-core laptop process runs
        serial = floatsys.sweep("two_body", grid, scheduler="serial", **kw)
    with distributed.LocalCluster(n_workers=1, threads_per_worker=1, processes=True,
                                  dashboard_address=":0") as cluster, \
            distributed.Client(cluster) as client:
        env = client.run(lambda: __import__("os").environ.get("OPENBLAS_NUM_THREADS"))
        dask = floatsys.sweep("two_body", grid, scheduler=client, **kw)
    assert set(env.values()) == {"1"}  # the worker does run with one BLAS thread
    assert (serial["status"].values == "ok").all() and (dask["status"].values == "ok").all()
    for var in ("absorbed_power", "tether_damper_power", "max_tension", "rms_motion"):
        np.testing.assert_array_equal(dask[var].values, serial[var].values, err_msg=var)


@pytest.mark.filterwarnings("ignore::UserWarning")
def test_wave_tables_are_bitwise_the_same_with_one_or_two_blas_threads():
    if not _blas():
        pytest.skip("numpy has no BLAS that threadpoolctl can limit")
    from models import single_body

    system = single_body.build(wave="irregular")
    tables = []
    for n in (2, 1):
        with threadpool_limits(limits=n, user_api="blas"):
            tables.append(system.wave_tables(900.0)[2])
    assert tables[0].shape[0] > 20_000
    assert np.array_equal(tables[0], tables[1])


@pytest.mark.slow
@pytest.mark.filterwarnings("ignore::UserWarning")
def test_an_irregular_sea_sweep_is_the_same_in_any_process():
    from floatsys.sweeps import worker

    kw = {"tf": 20.0, "dt": 0.1, "transient": 5.0, "scheduler": "serial", "progress": False,
          "model_overrides": {"wave": "irregular"}}
    out = []
    for n in (2, 1):  # a 2-core laptop process, a Dask worker (its nanny sets one thread)
        worker.clear_cache()
        with threadpool_limits(limits=n, user_api="blas"):
            out.append(floatsys.sweep("single_body", {"wind.speed": [0.0, 10.0]}, **kw))
    for var in ("rms_motion", "max_motion", "measured_Hs"):
        np.testing.assert_array_equal(out[0][var].values, out[1][var].values, err_msg=var)
