"""``floatsys fmu MODEL --out X.fmu``: export a model as a native FMU and validate it."""

from __future__ import annotations

import argparse
import time
from pathlib import Path
from typing import Any

from floatsys.commands.options import add_model_options, model_build_kwargs
from floatsys.errors import FMUError
from floatsys.preflight import check_outputs


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register ``floatsys fmu``; returns its parser."""
    p = subparsers.add_parser(
        "fmu",
        help="export a model as an FMI 2.0 / 3.0 FMU (Co-Simulation + Model Exchange)",
        description="Export a model from models/ (or a .py file defining build()) as a native "
        "FMU: C code of the model's CasADi ODE, an embedded stiff solver, no Python inside. "
        "The FMU is checked with fmpy (and fmutool when installed) after it is built.",
    )
    add_model_options(p)
    p.add_argument("--out", type=Path, required=True, help="the .fmu file to write")
    p.add_argument("--fmi", choices=("2", "3"), default="2", help="FMI version (default 2)")
    p.add_argument("--solver", choices=("rosenbrock", "rk4"), default="rosenbrock",
                   help="default embedded solver (FMU parameter solver.method)")
    p.add_argument("--rtol", type=float, default=1e-7, help="default relative tolerance")
    p.add_argument("--atol", type=float, default=1e-9,
                   help="default absolute tolerance (units of each state's nominal value)")
    p.add_argument("--rk4-step", type=float, default=0.01, help="default RK4 step (s)")
    p.add_argument("--identifier", help="model identifier (C name of the binary)")
    p.add_argument("--build-dir", type=Path, help="build folder (default fmu_build/<id>-fmiN)")
    p.add_argument("--no-validate", action="store_true", help="skip fmpy/fmutool checks")
    return p


def run(args: argparse.Namespace) -> int:
    """Build the model, export the FMU, validate it; returns the exit code."""
    from floatsys.fmu.export import export_fmu
    from floatsys.fmu.validate import fmutool_available, validate
    from floatsys.models_loader import load_model

    check_outputs("fmu", out=args.out, build_dir=args.build_dir)
    module = load_model(args.model)
    system = module.build(**model_build_kwargs(module.build, args, owner="fmu"))
    t0 = time.perf_counter()
    path = export_fmu(system, args.out, fmi_version=f"{args.fmi}.0", solver=args.solver,
                      rtol=args.rtol, atol=args.atol, rk4_step=args.rk4_step,
                      model_identifier=args.identifier, build_dir=args.build_dir)
    model = system.model("state_space")
    print(f"{path}: FMI {args.fmi}.0 CS+ME, {len(model.states)} states, "
          f"{len(model.inputs)} inputs, {len(model.parameters)} parameters, "
          f"{len(model.outputs)} outputs ({time.perf_counter() - t0:.1f} s)")
    if args.no_validate:
        return 0
    problems = validate(path)
    if problems:
        raise FMUError(f"{path} fails validation:\n  " + "\n  ".join(problems))
    print("validation: no problems (fmpy" + (", fmutool" if fmutool_available() else "") + ")")
    return 0
