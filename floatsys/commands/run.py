"""``floatsys run [MODEL]``: build a model, simulate it, save and plot the results."""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from floatsys.errors import ModelError
from floatsys.preflight import check_outputs

DEFAULT_MODEL = "two_body"
#: Runs longer than this many output steps show a progress bar.
PROGRESS_STEPS = 20_000


def _number(kind: str) -> Any:
    """argparse type: a finite float, > 0 (``"positive"``) or >= 0 (``"nonnegative"``)."""

    def parse(text: str) -> float:
        try:
            v = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected a number, got {text!r}") from None
        if not math.isfinite(v) or v < 0 or (kind == "positive" and v == 0):
            bound = "> 0" if kind == "positive" else ">= 0"
            raise argparse.ArgumentTypeError(f"must be finite and {bound}, got {text}")
        return v

    parse.__name__ = f"{kind} number"
    return parse


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``floatsys run``; returns its parser."""
    p = subparsers.add_parser(
        "run",
        help="simulate a model (default: the two-body example)",
        description="Simulate a model from models/ (single_body, two_body, rm3) or a .py file "
        "that defines build() with named keyword options (wave, tf, dt, ...). Options left out "
        "take the model's defaults.",
    )
    p.add_argument("model", nargs="?", default=DEFAULT_MODEL,
                   help=f"model name or path to a .py file (default: {DEFAULT_MODEL})")
    p.add_argument("--out", type=Path, help="results NetCDF file to write")
    p.add_argument("--plot", type=Path, help="motions plot (PNG, PDF, ...) to write")
    p.add_argument("--tf", type=_number("positive"), help="simulated time (s)")
    p.add_argument("--dt", type=_number("positive"), help="output step (s)")
    p.add_argument("--solver", choices=("cvodes", "idas", "rk4"), help="integrator")
    p.add_argument("--radiation", choices=("state_space", "convolution"),
                   help="radiation memory method")
    p.add_argument("--wave", choices=("regular", "irregular", "none"), help="wave kind")
    p.add_argument("--height", type=_number("nonnegative"), help="regular wave height H (m)")
    p.add_argument("--period", type=_number("positive"), help="regular wave period (s)")
    p.add_argument("--Hs", type=_number("positive"), help="irregular sea significant height (m)")
    p.add_argument("--Tp", type=_number("positive"), help="irregular sea peak period (s)")
    p.add_argument("--seed", type=int, help="irregular sea phase seed")
    p.add_argument("--hydro", type=Path, help="hydro data file for the model")
    p.add_argument("--no-progress", action="store_true", help="never show a progress bar")
    return p


def _build_kwargs(build: Any, args: argparse.Namespace) -> dict[str, Any]:
    """The CLI options given, as ``build`` keyword arguments (rejecting ones it lacks)."""
    from floatsys.models_loader import build_kwargs

    given = {
        "wave": args.wave, "height": args.height, "period": args.period, "Hs": args.Hs,
        "Tp": args.Tp, "seed": args.seed, "tf": args.tf, "dt": args.dt, "solver": args.solver,
        "radiation": args.radiation,
        "hydro_path": None if args.hydro is None else str(args.hydro),
    }
    return build_kwargs(build, given, owner="run", flags={"hydro_path": "--hydro"})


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
            lines.append(f"  {tet}: max tension = {tens.max():.4g} N, min = {tens.min():.4g} N")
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
    system = module.build(**_build_kwargs(module.build, args))
    run_defaults = getattr(module, "RUN_DEFAULTS", {})
    settings = {**run_defaults, **run_settings(system, tf=args.tf, dt=args.dt,
                                               solver=args.solver, radiation=args.radiation)}
    missing = [k for k in ("tf", "dt") if k not in settings]
    if missing:
        raise ModelError(f"the model sets no {missing[0]}; pass --{missing[0]}", owner="run",
                         field=missing[0])
    n_steps = settings["tf"] / settings["dt"]
    ds = simulate(
        system,
        tf=settings["tf"],
        dt=settings["dt"],
        solver=settings.get("solver"),
        radiation=settings.get("radiation", "state_space"),
        x0=settings.get("x0"),
        progress=not args.no_progress and n_steps > PROGRESS_STEPS,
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
