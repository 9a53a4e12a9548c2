"""Benchmark of the radiation state-space fit on the real hydro files.

Run from the repository root (``PYTHONPATH`` so that the worktree's floatsys is measured)::

    PYTHONPATH=$PWD python benchmarks/bench_fit.py [--max-order N] [--tolerance T] [--dofs ...]

Prints one row per case: pairs fitted, total states, ``full`` (the states the unreduced fits
would have: every stable pencil pole at max_order, no band rule), the worst in-band error of B
and A over the fitted pairs (%, what ``tolerance`` bounds), how many pairs meet the tolerance,
the worst R² of K(t), the passivity margin, the fit time (wall clock, one run, reading the file
excluded), the slowest and fastest pole (|p|, rad/s) and the smallest damping ratio -Re p / |p|
(light or fast poles set the step size of adaptive solvers). Cases whose file is absent are
listed as skipped. ``--dofs`` restricts every case to the DOFs with those names (e.g.
``surge heave pitch``, as models/single_body.py; ``heave``: RM3's float and spar heave, as
models/rm3.py).

Measured 2026-12-18 on the shared 2-core machine (load ~10, so fit times vary by 2-5x).
"before" is commit 21f93d4 (tolerance 1 - R² of K <= 1e-5, max_order 10, same benchmark),
"after" the in-band tolerance 1e-2 (max_order 12), before -> after; met = pairs meeting
their own tolerance::

    case         dofs   states      |p| max       zeta min       met
    OES sphere   6      77 -> 45    12.8 -> 2.73  0.047 -> 0.42  7/7 -> 7/7
    OES sphere   s/h/p  41 -> 25    12.8 -> 2.73  0.047 -> 0.42  4/4 -> 4/4
    OES sphere   heave   5 -> 5     2.32 -> 2.32  0.73 -> 0.73   1/1 -> 1/1
    buoy         6      78 -> 55    12.8 -> 9.12  0.0051 -> 0.31 0/7 -> 7/7
    buoy         s/h/p  41 -> 31    12.8 -> 7.20  0.0051 -> 0.31 0/4 -> 4/4
    buoy         heave   8 -> 7     9.35 -> 9.24  0.0051 -> 0.015 0/1 -> 0/1
    RM3          12    303 -> 241   5.71 -> 2.62  0.038 -> 0.017 5/23 -> 5/23
    RM3          s/h/p 168 -> 163   5.71 -> 5.18  0.038 -> 0.064 4/13 -> 3/13
    RM3          heave  35 -> 44    5.22 -> 4.94  0.50 -> 0.072  3/3 -> 3/3
    IEA-15 semi  6      98 -> 104   4.15 -> 1.89  0.0030 -> 0.017 0/8 -> 1/8
    IEA-15 semi  s/h/p  48 -> 52    4.15 -> 2.26  0.0030 -> 0.017 0/4 -> 1/4

The buoy rows are on the earlier buoy data (not mesh-converged, noisy above ~6.5 rad/s). On
the mesh-converged data now in wamit_results/buoy (to 11.2 rad/s), surge/heave/pitch: 38 -> 30
states, |p| max 10.6 -> 9.24, zeta min 0.23 -> 0.35, met 3/4 -> 4/4; 6 DOF after: 55 states,
7/7 met.

Worst in-band error (after): sphere 0.37 %, buoy 0.96 % (6 DOF) and 0.39 % (s/h/p), RM3 heave
0.89 %. Not met: RM3 with surge/pitch (4.1-4.2 %; its symmetrised damping is itself non-passive,
-3.6 % at 2.96 rad/s, so the correction moves B in the band by that much), IEA-15 surge/sway
(8.7 %: the multi-column ripples of B need more than 12 poles), the buoy's heave alone (1.9 %:
its data are clean to 10.7 rad/s and carry a noise bump near 9.5 rad/s that a pole follows; with
surge and pitch the data band ends at 6.4 rad/s, where pitch damping turns negative). RM3 heave
has more states than before (the coupled heave data are non-passive by 0.4 % at 1.5 rad/s: the
correction and the refits that keep the in-band error below 1 % cost 9 states).

BLAS runs single-threaded unless OPENBLAS_NUM_THREADS / OMP_NUM_THREADS are set: the fit is a
sequence of small dense problems, and on a shared, loaded machine OpenBLAS threads contend
(measured here, load ~6 on 2 cores: IEA-15 0.2 s single-threaded vs 3.3 s with the default
thread count).
"""

from __future__ import annotations

import os

os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")
os.environ.setdefault("OMP_NUM_THREADS", "1")

import argparse
import sys
import time
import warnings
from pathlib import Path

import numpy as np

REPO = Path(__file__).resolve().parents[1]
SHARED = REPO.parent / "shared" / "data"

CASES = [
    ("OES sphere (.out)",
     SHARED / "WEC-Sim_Applications/_Common_Input_Files/Sphere/hydroData/sphere.out", 1000.0),
    ("RM3 (.out)", SHARED / "WEC-Sim/examples/BEMIO/WAMIT/RM3/rm3.out", 1000.0),
    ("IEA-15 semi (.out)", SHARED / "IEA-15-240-RWT/OpenFAST/IEA-15-240-RWT-UMaineSemi/HydroData/"
     "IEA-15-240-RWT-UMaineSemi_1stOrder.out.wamit", None),
    ("buoy (wamit_results)", REPO / "wamit_results/buoy/buoy.1", 1025.0),
]
#: gravity where the file states none (the buoy's WAMIT numeric files; see its README)
GRAVITY = {"buoy (wamit_results)": 9.81}


def _read(path: Path, rho: float | None, g: float | None = None):
    """read_hydro; data that validate_hydro rejects (asymmetric BEM output) are read without
    validation, and that is said in the table."""
    from floatsys.errors import HydroDataError
    from floatsys.io.dispatch import read_hydro

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            return read_hydro(path, rho=rho, g=g), ""
        except HydroDataError as exc:
            from floatsys.io.wamit import read_wamit_numeric, read_wamit_out

            reader = read_wamit_out if ".out" in path.name else read_wamit_numeric
            return (reader(path, rho=rho, g=g, validate=False),
                    f"unvalidated: {str(exc)[-60:]}")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    # None: fit_radiation's own defaults, so the benchmark measures what users get
    parser.add_argument("--max-order", type=int, default=None)
    parser.add_argument("--tolerance", type=float, default=None)
    parser.add_argument("--skip-threshold", type=float, default=None,
                        help="fit_radiation's skip_threshold (default: its own default)")
    parser.add_argument("--dofs", nargs="*", default=None,
                        help="DOF names to keep per body, e.g. surge heave pitch")
    args = parser.parse_args(argv)
    from floatsys.hydro.prony import fit_radiation

    given = {"tolerance": args.tolerance, "max_order": args.max_order,
             "skip_threshold": args.skip_threshold}
    options = {k: v for k, v in given.items() if v is not None}
    header = (f"{'case':<22s} {'dofs':>4s} {'pairs':>5s} {'states':>6s} {'full':>5s} "
              f"{'err %':>6s} {'met':>5s} {'min R2_K':>9s} {'passivity':>10s} {'fit s':>7s} "
              f"{'|p| min':>7s} {'|p| max':>7s} {'zeta min':>8s}  notes")
    shown = ", ".join(f"{k}={v:g}" for k, v in options.items()) or "fit_radiation defaults"
    print(shown + (f", dofs {' '.join(args.dofs)}" if args.dofs else ""))
    print(header)
    print("-" * len(header))
    for name, path, rho in CASES:
        if not path.exists():
            print(f"{name:<22s} skipped: {path} not present")
            continue
        hydro, note = _read(path, rho, GRAVITY.get(name))
        dofs = [str(d) for d in hydro["influenced_dof"].values
                if not args.dofs or str(d).rsplit(".", 1)[-1] in args.dofs]
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            start = time.perf_counter()
            fit = fit_radiation(hydro, dofs=dofs, **options)
            elapsed = time.perf_counter() - start
        lam = fit.eigenvalues()
        mag = np.abs(lam)
        zeta = float((-lam.real / mag).min()) if lam.size else float("nan")
        rep = fit.report
        fitted = ~rep["skipped"].values
        upper = np.triu(np.ones_like(fitted, dtype=bool))
        pairs = int((fitted & upper).sum())
        met = int((rep["converged"].values & fitted & upper).sum())
        err = float(np.nanmax(np.maximum(rep["err_B"].values, rep["err_A"].values)[fitted]))
        worst_k = float(np.nanmin(rep["r2_K"].values[fitted]))
        notes = [n for n in (note, f"{len(caught)} warnings" if caught else "") if n]
        print(f"{name:<22s} {len(fit.dofs):4d} {pairs:5d} {fit.n_states:6d} "
              f"{rep.attrs.get('n_states_full', 0):5d} {100 * err:6.2f} {met:2d}/{pairs:<2d} "
              f"{worst_k:9.5f} {fit.passivity_margin:10.2e} {elapsed:7.2f} {mag.min():7.3f} "
              f"{mag.max():7.2f} {zeta:8.4f}  {'; '.join(notes)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
