"""``floatsys sweep MODEL --grid Hs=1:4:0.5 --grid Tp=4:14:1 --seeds 3 --out sweep.nc``."""

from __future__ import annotations

import argparse
import math
from pathlib import Path
from typing import Any

from floatsys.commands import options
from floatsys.commands.options import add_model_options, add_run_options, model_build_kwargs
from floatsys.errors import SweepError
from floatsys.preflight import check_outputs


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``floatsys sweep``; returns its parser."""
    p = subparsers.add_parser(
        "sweep",
        help="run a sea-state / parameter sweep on Dask",
        description="Simulate every combination of the --grid values (and seeds) as an "
        "independent task on a Dask cluster (a local one by default), saving each task as it "
        "finishes. Grid keys: Hs, Tp (irregular sea), H, T (regular wave), or any system "
        "parameter such as pto.damping or tether.damping. VALUES: start:stop:step (stop "
        "included), a,b,c or one number.",
    )
    add_model_options(p, exclude=("seed",))
    add_run_options(p)
    p.add_argument("--grid", action="append", default=[], metavar="KEY=VALUES", required=True,
                   help="a swept parameter, e.g. Hs=1:4:0.5 (repeat for more dimensions)")
    p.add_argument("--seeds", type=int, default=1, help="irregular-sea seeds per sea state")
    p.add_argument("--transient", type=float,
                   help="start of the averaging window (s); default: the wave ramp time")
    p.add_argument("--out", type=Path, help="sweep NetCDF file (task records in OUT.parts/)")
    p.add_argument("--resume", action="store_true",
                   help="keep the finished tasks of an interrupted sweep with the same --out")
    p.add_argument("--scheduler", default=None,
                   help="tcp://host:port of a Dask scheduler, or 'serial'; default: a local "
                   "cluster of 2 single-threaded workers")
    p.add_argument("--plot", type=Path, help="power-matrix plot (PNG, PDF ...) to write")
    p.add_argument("--capture-width-plot", type=Path, help="capture-width plot to write")
    p.add_argument("--no-progress", action="store_true", help="no progress bar")
    return p


def summary(ds: Any) -> str:
    """Short text summary: tasks, failures, best absorbed power."""
    n = int(ds.attrs.get("n_tasks", ds["status"].size))
    failed = int((ds["status"] != "ok").sum())
    lines = [f"sweep of {n} tasks over {', '.join(ds.attrs['grid_keys'].split())} x "
             f"{ds.sizes['seed']} seed(s): {n - failed} ok, {failed} failed"]
    power = ds["absorbed_power"].mean("seed")
    if "pto_power" not in ds and "tether_damper_power" not in ds:
        lines.append("  the model has no PTO or tether damper: no absorbed power")
    elif power.notnull().any():
        best = power.where(power == power.max(), drop=True)
        where = ", ".join(f"{k} = {float(best[k].values[0]):g}" for k in best.dims)
        lines.append(f"  best mean absorbed power {float(power.max()):.4g} W at {where}")
    if failed:
        bad = ds["error"].values[(ds["status"] != "ok").values]
        first = next((e for e in bad.ravel() if e), "")
        lines.append(f"  first error: {first}")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Execute ``floatsys sweep``; returns 0, or 1 when every task failed."""
    from floatsys.models_loader import load_model
    from floatsys.sweeps import plot_capture_width, plot_power_matrix, sweep
    from floatsys.sweeps.grid import parse_grid_specs

    if args.resume and args.out is None:
        raise SweepError("--resume needs --out (the sweep file to resume)")
    if args.seeds < 1:
        raise SweepError(f"--seeds: need at least 1, got {args.seeds}")
    for flag in ("tf", "dt", "transient"):
        v = getattr(args, flag)
        if v is not None and not math.isfinite(v):
            raise SweepError(f"--{flag}: must be finite, got {v}")
    check_outputs("sweep", out=args.out, plot=args.plot, capture_width_plot=args.capture_width_plot)
    grid = parse_grid_specs(args.grid)
    module = load_model(args.model)
    overrides = model_build_kwargs(module.build, args, owner="sweep")
    defaults = getattr(module, "RUN_DEFAULTS", {})
    tf = args.tf if args.tf is not None else defaults.get("tf")
    dt = args.dt if args.dt is not None else defaults.get("dt")
    for flag, v in (("tf", tf), ("dt", dt)):
        if v is None:
            raise SweepError(f"--{flag}: the model sets no default {flag}; pass --{flag}")
    solver = args.solver if args.solver is not None else defaults.get("solver")
    radiation = args.radiation or defaults.get("radiation") or "state_space"
    try:
        ds = sweep(args.model, grid, seeds=args.seeds, tf=tf, dt=dt, solver=args.solver,
                   radiation=radiation, scheduler=args.scheduler, out=args.out,
                   resume=args.resume, progress=not args.no_progress,
                   transient=args.transient, model_overrides=overrides,
                   solver_options=options.solver_options(args, solver))
    except SweepError as exc:
        # the library names its keywords; on the command line the fix is a flag
        text = str(exc).replace("pass transient= or a longer tf", "pass --transient or a "
                                "longer --tf")
        if text == str(exc):
            raise
        raise SweepError(text) from exc
    print(summary(ds))
    if args.out is not None:
        print(f"  results: {args.out}")
    if args.plot is not None:
        plot_power_matrix(ds, args.plot)
        print(f"  power matrix: {args.plot}")
    if args.capture_width_plot is not None:
        plot_capture_width(ds, args.capture_width_plot)
        print(f"  capture width: {args.capture_width_plot}")
    return 1 if bool((ds["status"] != "ok").all()) else 0
