"""``floatsys run [MODEL]``: build a model, simulate it, save and plot the results."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

import numpy as np

from floatsys.commands import options
from floatsys.commands.options import add_model_options, add_run_options, model_build_kwargs
from floatsys.errors import ModelError
from floatsys.preflight import check_outputs

DEFAULT_MODEL = "two_body"
#: Runs longer than this many output steps show a progress bar.
PROGRESS_STEPS = 20_000


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``floatsys run``; returns its parser."""
    p = subparsers.add_parser(
        "run",
        help="simulate a model (default: the two-body example)",
        description="Simulate a model from models/ (single_body, two_body, rm3) or a .py file "
        "that defines build() with named keyword options (wave, tf, dt, ...). Options left out "
        "take the model's defaults.",
    )
    add_model_options(p, model_default=DEFAULT_MODEL)
    add_run_options(p)
    p.add_argument("--out", type=Path, help="results NetCDF file to write")
    p.add_argument("--plot", type=Path, help="motions plot (PNG, PDF, ...) to write")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    return p


def summary(ds: Any, wall: float) -> str:
    """Short text summary: max |heave| per body, tether tensions, PTO power, wall time."""
    lines = [f"{ds.attrs.get('model', 'model')}: {ds.attrs.get('solver')} "
             f"({ds.attrs.get('radiation')}), tf = {float(ds['time'][-1]):g} s, "
             f"dt = {ds.attrs.get('dt'):g} s"]
    if "position" in ds:
        for body in ds["body"].values:
            heave = ds["position"].sel(body=body, dof="heave").values
            lines.append(f"  {body}: max |heave| = {np.max(np.abs(heave)):.4g} m, "
                         f"final heave = {heave[-1]:.4g} m")
    if "tether_tension" in ds:
        for tet in ds["tether"].values:
            tens = ds["tether_tension"].sel(tether=tet).values
            # + 0.0 prints a slack line's exact zero as 0, not -0
            lines.append(f"  {tet}: max tension = {tens.max() + 0.0:.4g} N, "
                         f"min = {tens.min() + 0.0:.4g} N")
    if "pto_power" in ds:
        half = ds["time"].values >= 0.5 * float(ds["time"][-1])
        for pto in ds["pto"].values:
            power = ds["pto_power"].sel(pto=pto).values[half]
            lines.append(f"  {pto}: mean power (second half) = {power.mean():.4g} W")
    sim = float(ds.attrs.get("wall_time_s", wall))
    lines.append(f"  wall time {wall:.3g} s (simulate {sim:.3g} s, real-time factor "
                 f"{float(ds['time'][-1]) / max(sim, 1e-12):.3g})")
    return "\n".join(lines)


def run(args: argparse.Namespace) -> int:
    """Execute ``floatsys run``; returns the exit code."""
    from floatsys.models_loader import load_model, run_settings
    from floatsys.results import plot_motions, save_results
    from floatsys.simulation import simulate

    wall0 = time.perf_counter()
    check_outputs("run", out=args.out, plot=args.plot)
    module = load_model(args.model)
    system = module.build(**model_build_kwargs(module.build, args, owner="run", run_options=True))
    run_defaults = getattr(module, "RUN_DEFAULTS", {})
    settings = {**run_defaults, **run_settings(system, tf=args.tf, dt=args.dt,
                                               solver=args.solver, radiation=args.radiation)}
    missing = [k for k in ("tf", "dt") if k not in settings]
    if missing:
        raise ModelError(f"the model sets no {missing[0]}; pass --{missing[0]}", owner="run",
                         field=missing[0])
    n_steps = settings["tf"] / settings["dt"]
    solver_options = options.solver_options(args, settings.get("solver"))
    ds = simulate(
        system,
        tf=settings["tf"],
        dt=settings["dt"],
        solver=settings.get("solver"),
        radiation=settings.get("radiation", "state_space"),
        x0=settings.get("x0"),
        progress=not args.no_progress and n_steps > PROGRESS_STEPS,
        solver_options=solver_options,
    )
    if args.out is not None:
        save_results(ds, args.out)
    if args.plot is not None:
        plot_motions(ds, args.plot)
    print(summary(ds, time.perf_counter() - wall0))
    if args.out is not None:
        print(f"  results: {args.out}")
    if args.plot is not None:
        print(f"  plot: {args.plot}")
    return 0
