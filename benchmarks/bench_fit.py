"""Benchmark of the radiation state-space fit on the real hydro files.

Run from the repository root::

    python benchmarks/bench_fit.py [--max-order N] [--tolerance T]

Prints one row per case: pairs fitted, total states, worst R² of K(t), B(w) and A(w) - A_inf
over the fitted pairs, the passivity margin, the fit time (wall clock, one run, reading the
file excluded), the slowest and fastest pole (|p|, rad/s) and the smallest damping ratio
-Re p / |p| of the model (light poles near the end of the data band set the step size of
adaptive solvers). Cases whose file is absent are listed as skipped. ``--dofs`` restricts
every case to the DOFs with those names (e.g. ``surge heave pitch``, as models/single_body.py).

Measured (2026-12-13, shared 2-core machine, so fit times vary by ~2x; "before" is commit
08b09d1, "after" adds the noise-coupling skip at 5e-2 and the band-edge pole rule):

    case                   states  min R2_K  passivity  fit s  |p| min..max  zeta min
    OES sphere   before        36   0.99944   1.10e-09   0.13   0.95..3.57     0.463
                 after         36   0.99944   1.10e-09   0.22   0.95..3.57     0.463
    RM3 12 DOF   before       171   0.99910  -2.29e-11   0.74   0.34..5.38     0.076
                 after        171   0.99910  -1.97e-11   1.46   0.34..5.38     0.076
    IEA-15 semi  before        96   0.99143  -1.07e-16   0.25   0.49..4.65     0.0031
                 after         95   0.99143  -1.07e-16   0.25   0.41..1.83     0.0124
    buoy 6 DOF   before       198  -1.31822  -5.06e-12   2.11   2.24..22.6     0.0023
                 after         60   0.99844   7.14e-10   0.23   2.24..11.1     0.0058
    buoy s/h/p   before        72  -0.02149   1.32e-08   0.21   2.24..13.0     0.0023
                 after         30   0.99943   7.14e-10   0.15   2.24..11.1     0.250

(buoy s/h/p: ``--dofs surge heave pitch``, the DOFs of models/single_body.py; its negative
R2 before came from fitting the 0.4-0.6 % noise couplings surge-heave and heave-pitch. The
6-DOF buoy's remaining light poles, 9.3-9.4 rad/s in sway-roll, come from the roll data, whose
damping is negative by up to 35 % of its peak. RM3 keeps its 5.36 rad/s pole pair in two
float-spar couplings because no fit without it meets the tolerance.)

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
    header = (f"{'case':<22s} {'dofs':>4s} {'pairs':>5s} {'states':>6s} {'min R2_K':>9s} "
              f"{'min R2_B':>9s} {'min R2_A':>9s} {'passivity':>10s} {'fit s':>7s} "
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
        not_met = int(((~rep["converged"].values) & fitted & upper).sum())
        worst = {k: float(np.nanmin(rep[k].values[fitted])) for k in ("r2_K", "r2_B", "r2_A")}
        notes = [n for n in (note, f"{not_met} pairs below tolerance" if not_met else "",
                             f"{len(caught)} warnings" if caught else "") if n]
        print(f"{name:<22s} {len(fit.dofs):4d} {pairs:5d} {fit.n_states:6d} "
              f"{worst['r2_K']:9.5f} {worst['r2_B']:9.5f} {worst['r2_A']:9.4f} "
              f"{fit.passivity_margin:10.2e} {elapsed:7.2f} {mag.min():7.3f} {mag.max():7.2f} "
              f"{zeta:8.4f}  {'; '.join(notes)}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
