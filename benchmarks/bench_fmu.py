"""Wall time of the FMU against the Python path, 1000 s at a 0.1 s communication step.

Cases: a single floating body and the two-body example. Paths:

* ``fmpy CS``: ``fmpy.simulate_fmu`` on the FMU (embedded RODAS4, default tolerances), recording
  one output (``<body>.heave``), and recording every output (fmpy's default);
* ``C host``: ``benchmarks/fmu_host.c``, a minimal FMI 2.0 master (dlopen, doStep + getReal of
  one output per step), with the adaptive solver and with fixed-step RK4 (0.01 s);
* ``native core``: :class:`floatsys.fmu.native.NativeModel`, the same compiled core called once
  from Python through ctypes (no master);
* ``simulate``: ``floatsys.simulate`` with CVODES (default) and RK4 on the same system.

Accuracy: max |heave - heave of simulate at rtol = atol = 1e-10| / heave range. Export (CasADi
code generation + C compilation) and model building are timed apart. The bodies use
``wamit_results/buoy`` when present (``floatsys bem``); without it the one-body case is the OES
Task 10 sphere (../shared/data) and the two-body case uses the sphere's hydro data.

Run: ``python benchmarks/bench_fmu.py`` (``--tf`` to change the simulated time).
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import tempfile
import time
import warnings
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np

REPO = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(REPO))

SHARED = Path(os.environ.get("FLOATSYS_SHARED_DATA", REPO.parent / "shared" / "data"))
SPHERE = SHARED / "WEC-Sim_Applications/_Common_Input_Files/Sphere/hydroData/sphere.out"
HOST_SOURCE = REPO / "benchmarks" / "fmu_host.c"


def _cases() -> list[tuple[str, str, Callable[[], Any]]]:
    """(case name, body whose heave is recorded, system factory)."""
    import floatsys
    from floatsys.bodies import Body
    from floatsys.models_loader import load_model
    from floatsys.system import System
    from floatsys.waves import RegularWave

    single, two = load_model("single_body"), load_model("two_body")
    if single.HYDRO_PATH.exists():
        return [("single_body", "buoy", single.build), ("two_body", "buoy", two.build)]

    def sphere() -> Any:
        hydro = floatsys.read_hydro(SPHERE, rho=1000.0)
        body = Body.from_hydro(hydro, "sphere", mass="equilibrium",
                               inertia=np.diag([2.0e7, 2.0e7, 2.0e7]),
                               active_dofs=("surge", "heave", "pitch"))
        return System([body], hydro=hydro, wave=RegularWave(amplitude=1.0, period=8.0),
                      name="oes_sphere")

    def two_body() -> Any:
        return two.build(hydro_path=str(SPHERE),
                         wave=RegularWave(amplitude=1.0, period=8.0, direction=0.0))

    return [("OES sphere (1 body)", "sphere", sphere),
            ("two_body (sphere hydro)", "buoy", two_body)]


def _host(workdir: Path) -> Path:
    import fmpy

    exe = workdir / "fmu_host"
    subprocess.run(["cc", "-O2", f"-I{Path(fmpy.__file__).parent / 'c-code'}", "-o", str(exe),
                    str(HOST_SOURCE), "-ldl"], check=True)
    return exe


def _best(fn: Callable[[], Any], repeat: int = 3) -> tuple[float, Any]:
    best, out = np.inf, None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        best = min(best, time.perf_counter() - t0)
    return best, out


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--tf", type=float, default=1000.0, help="simulated time (s)")
    parser.add_argument("--dt", type=float, default=0.1, help="communication step (s)")
    args = parser.parse_args(argv)
    warnings.simplefilter("ignore")
    import fmpy

    from floatsys.fmu.export import export_fmu
    from floatsys.simulation import simulate

    tf, dt = args.tf, args.dt
    work = Path(tempfile.mkdtemp(prefix="bench_fmu_"))
    host = _host(work)
    rows = []
    for case, body, factory in _cases():
        system = factory()
        t0 = time.perf_counter()
        model = system.model("state_space")
        t_model = time.perf_counter() - t0
        t0 = time.perf_counter()
        fmu = export_fmu(system, work / f"{len(rows)}.fmu", build_dir=work / f"b{len(rows)}")
        t_export = time.perf_counter() - t0
        md = fmpy.read_model_description(str(fmu))
        vr = {v.name: v.valueReference for v in md.modelVariables}
        lib = next((work / f"b{len(rows)}" / "fmu" / "binaries").rglob("*.so"))
        heave = f"{body}.heave"
        truth = simulate(system, tf=tf, dt=dt, rtol=1e-10, atol=1e-10, outputs="motions")
        ref = truth["position"].sel(body=body, dof="heave").values
        span = np.ptp(ref)

        def err(x: np.ndarray, ref: np.ndarray = ref, span: float = span) -> float:
            return float(np.max(np.abs(np.asarray(x) - ref)) / span)

        paths: list[tuple[str, Callable[[], Any], Callable[[Any], np.ndarray] | None]] = [
            ("fmpy CS, 1 output",
             lambda fmu=fmu, heave=heave: fmpy.simulate_fmu(
                 str(fmu), stop_time=tf, output_interval=dt, output=[heave]),
             lambda r, heave=heave: r[heave]),
            ("fmpy CS, all outputs",
             lambda fmu=fmu: fmpy.simulate_fmu(str(fmu), stop_time=tf, output_interval=dt),
             lambda r, heave=heave: r[heave]),
        ]
        rows_case = []
        for name, run, pick in paths:
            wall, r = _best(run)
            rows_case.append((name, wall, err(pick(r))))
        for name, extra in (("C host, RODAS4", []), ("C host, RK4 0.01 s", ["rk4"])):
            cmd = [str(host), str(lib), md.guid, str(tf), str(dt), str(vr[heave])]
            if extra:  # the C host takes no parameters: use an FMU exported with RK4
                fmu_rk4 = export_fmu(system, work / f"{len(rows)}rk4.fmu", solver="rk4",
                                     build_dir=work / f"b{len(rows)}rk4")
                md_rk4 = fmpy.read_model_description(str(fmu_rk4))
                lib_rk4 = next((work / f"b{len(rows)}rk4" / "fmu" / "binaries").rglob("*.so"))
                cmd = [str(host), str(lib_rk4), md_rk4.guid, str(tf), str(dt), str(vr[heave])]
            walls = []
            for _ in range(3):
                out = subprocess.run(cmd, capture_output=True, text=True, check=True)
                walls.append(float(out.stdout.split()[0]))
            final = float(out.stdout.split()[1])
            rows_case.append((name, min(walls), abs(final - ref[-1]) / span))
        from floatsys.fmu.native import NativeModel

        native = NativeModel(system, build_dir=work / f"n{len(rows)}")
        wall, (_, y) = _best(lambda native=native, heave=heave: native.run(
            tf=tf, dt=dt, outputs=[heave]))
        rows_case.append(("native core (ctypes)", wall, err(y[heave])))
        for name, opts in (("simulate cvodes", {"solver": "cvodes"}),
                           ("simulate rk4", {"solver": "rk4"})):
            wall, ds = _best(lambda opts=opts, system=system: simulate(
                system, tf=tf, dt=dt, outputs="motions", **opts))
            rows_case.append((name, wall, err(ds["position"].sel(body=body, dof="heave"))))
        rows.append((case, len(model.states), t_model, t_export, rows_case))

    print(f"\nFMU benchmark: {tf:g} s simulated, communication/output step {dt:g} s "
          f"(best of 3; accuracy = max |heave error| / heave range vs simulate at 1e-10; "
          f"C host rows: error of the final value)")
    for case, nx, t_model, t_export, rows_case in rows:
        print(f"\n{case}: {nx} states; model build {t_model:.2f} s, FMU export {t_export:.1f} s")
        print(f"  {'path':26s} {'wall (s)':>9s} {'accuracy':>10s}")
        for name, wall, acc in rows_case:
            print(f"  {name:26s} {wall:9.3f} {acc:10.2e}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
