"""``floatsys ocp MODEL``: optimal damping or PTO force of a model, solved on its ODE."""

from __future__ import annotations

import argparse
import math
from typing import Any

from floatsys.commands.options import add_model_options, model_build_kwargs
from floatsys.preflight import check_outputs

KINDS = ("constant", "time_varying", "reactive")
#: Default horizon, in wave periods.
DEFAULT_PERIODS = 5


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``ocp`` sub-command and return its parser."""
    p = subparsers.add_parser(
        "ocp",
        help="optimal damping / PTO force that maximises the mean absorbed power",
        description="Optimal control on the model's ODE (CasADi + IPOPT). In a regular wave "
        "the optimum is the periodic steady state over a whole number of wave periods; use "
        "--transient for a start-up from rest with the mean power taken over a window.",
    )
    add_model_options(p)
    p.add_argument("--damper", default=None,
                   help="PTO or tether to optimise (default: 'pto', or the only damper)")
    p.add_argument("--kind", choices=KINDS, default="constant",
                   help="constant damping, time-varying damping b(t), or reactive PTO force")
    p.add_argument("--bounds", nargs=2, type=float, metavar=("B_MIN", "B_MAX"), default=None,
                   help="damping bounds (N s/m); default 0 .. inf")
    p.add_argument("--horizon", type=float, default=None,
                   help=f"horizon (s); periodic: rounded down to whole wave periods "
                   f"(default {DEFAULT_PERIODS} periods)")
    p.add_argument("--window-start", type=float, default=None,
                   help="start of the averaging window (s); periodic default: end of the wave "
                   "ramp; transient default: half the horizon")
    p.add_argument("--transient", action="store_true",
                   help="start from the model's initial state at t = 0 instead of a periodic "
                   "steady state")
    p.add_argument("--force-limit", type=float, default=None, help="reactive: |F| <= F_MAX (N)")
    p.add_argument("--stroke-limit", type=float, default=None,
                   help="reactive: |stroke| <= S_MAX (m)")
    p.add_argument("--transcription",
                   choices=("collocation", "multiple_shooting", "single_shooting"),
                   default="collocation",
                   help="how the ODE becomes the NLP: collocation (default; Gauss-Legendre, "
                   "A-stable: stiff radiation poles do not limit --dt), multiple_shooting (RK4 "
                   "per interval, continuity constraints at the nodes) or single_shooting (RK4 "
                   "chained from the start: the smallest NLP, for damped systems and moderate "
                   "horizons)")
    p.add_argument("--dt", type=float, default=None,
                   help="interval length (s); default: wave period / 20")
    p.add_argument("--out", metavar="RES.nc", default=None, help="write the result (NetCDF)")
    return p


def _damper(system: Any, name: str | None) -> str:
    if name is not None:
        return name
    params = [s.name for s in system.model("state_space").parameters]
    dampers = [n[: -len(".damping")] for n in params if n.endswith(".damping")]
    if "pto" in dampers or len(dampers) != 1:
        return "pto"  # an unknown name is reported by the OCP with the list of dampers
    print(f"damper: {dampers[0]} (the model's only damper)")
    return dampers[0]


def _window(system: Any, problem_period: float, args: argparse.Namespace) -> tuple[float, float]:
    from floatsys.errors import OCPError

    ramp = float(getattr(getattr(system, "wave", None), "ramp_time", 0.0) or 0.0)
    horizon = args.horizon if args.horizon is not None else DEFAULT_PERIODS * problem_period
    if not (math.isfinite(horizon) and horizon > 0):
        raise OCPError(f"horizon: {horizon!r} s must be positive")
    if args.transient:
        start = args.window_start if args.window_start is not None else 0.5 * horizon
        return start, horizon
    start = args.window_start if args.window_start is not None else ramp
    n = math.floor(horizon / problem_period * (1 + 1e-9))
    if n < 1:
        raise OCPError(f"horizon: {horizon:g} s is shorter than one wave period "
                       f"({problem_period:g} s)")
    return start, start + n * problem_period


def run(args: argparse.Namespace) -> int:
    """Run ``floatsys ocp``; returns the exit code."""
    from floatsys.errors import OCPError
    from floatsys.models_loader import load_model
    from floatsys.ocp import OptimalDamping, ReactiveControl, solve

    check_outputs("ocp", out=args.out)
    module = load_model(args.model)
    system = module.build(**model_build_kwargs(module.build, args, owner="ocp"))
    model = system.model("state_space")
    names = [s.name for s in model.parameters]
    key = "wave.period" if "wave.period" in names else "wave.Tp"
    if key not in names:
        raise OCPError("model: its wave has no period (still water?); the OCP needs a wave")
    period = float(model.p0[names.index(key)])
    window = _window(system, period, args)
    periodic = False if args.transient else None
    damper = _damper(system, args.damper)
    if args.kind == "reactive":
        problem: Any = ReactiveControl(system, pto=damper, force_limit=args.force_limit,
                                       stroke_limit=args.stroke_limit, window=window,
                                       periodic=periodic)
    else:
        if args.force_limit is not None or args.stroke_limit is not None:
            raise OCPError("force_limit, stroke_limit: only for --kind reactive")
        bounds = (0.0, math.inf) if args.bounds is None else tuple(args.bounds)
        problem = OptimalDamping(system, damper=damper, kind=args.kind, bounds=bounds,
                                 window=window, periodic=periodic)
    res = solve(problem, transcription=args.transcription, dt=args.dt)
    a = res.attrs
    print(f"{getattr(system, 'name', args.model)}: {args.kind} control of {damper}, "
          f"{a['transcription']} ({a['n_intervals']} intervals of {a['dt']:.4g} s), "
          f"window {a['window_start']:g}..{a['window_end']:g} s"
          f"{' (periodic)' if a['periodic'] else ''}")
    if "optimal_damping" in a:
        print(f"optimal damping: {a['optimal_damping']:.6g} N s/m")
    elif args.kind == "time_varying":
        b = res["ocp_damping"].values
        print(f"damping b(t): {b.min():.6g} .. {b.max():.6g} N s/m")
    else:
        f = res["ocp_force"].values
        print(f"force: {f.min():.6g} .. {f.max():.6g} N")
    print(f"mean absorbed power: {float(res['objective']):.6g} W")
    print(f"solver: {a['solver_status']}, {a['iterations']} iterations, "
          f"{a['wall_time_s']:.2f} s")
    if args.out:
        from floatsys.results import save_results

        print(f"wrote {save_results(res, args.out)}")
    return 0
