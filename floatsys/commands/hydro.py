"""``floatsys hydro FILE``: summarise a hydrodynamic data file."""

from __future__ import annotations

import argparse
import re
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from floatsys.conventions import split_dof_label
from floatsys.errors import HydroFileError


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``floatsys hydro``."""
    p = subparsers.add_parser(
        "hydro",
        help="summarise a hydrodynamic data file (WAMIT, Capytaine .nc, BEMIO .h5)",
        description="Read a hydro file as floatsys would and print what it holds: format, "
                    "bodies, DOFs, frequencies, headings, rho/g/depth, A_inf diagonal, C33, "
                    "and every warning raised while reading.",
    )
    p.add_argument("file", type=Path, help="hydro file (.out, .1/.3/.hst or stem, .nc, .h5)")
    p.add_argument("--rho", type=float, default=None, help="water density, kg/m^3")
    p.add_argument("--g", type=float, default=None, help="gravity, m/s^2")
    p.add_argument("--added-mass-inf", choices=["highest"], default=None,
                   help="Capytaine .nc without an omega = inf row: use the highest frequency's "
                        "added mass as A_inf (warned)")
    return p


def run(args: argparse.Namespace) -> int:
    """Read the file and print the summary."""
    from floatsys.io import read_hydro

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        options = {}
        if args.added_mass_inf is not None:
            if args.file.suffix.lower() != ".nc":
                raise HydroFileError("--added-mass-inf applies to Capytaine .nc files only",
                                     file=args.file)
            options["added_mass_inf"] = args.added_mass_inf
        hydro = read_hydro_cli(read_hydro, args.file, rho=args.rho, g=args.g, **options)
    # the one-line summary per file is for other commands; here every note is listed
    messages = [m for w in caught for m in (getattr(w.message, "details", ()) or
                                            (str(w.message),))]
    print(summary(hydro, messages))
    return 0


def read_hydro_cli(reader: Any, path: Any, **kwargs: Any) -> xr.Dataset:
    """``reader(path, **kwargs)`` with a missing rho / g reported as the CLI flag to pass.

    The library says ``pass rho=`` (its keyword); on the command line the fix is ``--rho``.
    """
    try:
        return reader(path, **kwargs)
    except HydroFileError as exc:
        if exc.field is None or exc.field.rpartition("/")[2] not in ("rho", "g"):
            raise
        reason = re.sub(r"\b(rho|g)=(\d[\d.]*)?",
                        lambda m: f"--{m[1]}" + (f" {m[2]}" if m[2] else ""), exc.reason)
        raise type(exc)(reason, file=exc.file, line=exc.line, field=exc.field) from exc


def _fmt_range(v: np.ndarray, unit: str) -> str:
    if v.size == 1:
        return f"{v[0]:.4g} {unit} (1 value)"
    return f"{v.min():.4g} .. {v.max():.4g} {unit} ({v.size} values)"


def summary(hydro: xr.Dataset, warning_messages: list[str] | None = None) -> str:
    """A human-readable multi-line summary of a HydroData dataset.

    Parameters
    ----------
    hydro
        HydroData.
    warning_messages
        Warnings raised while reading, listed at the end.
    """
    a = hydro.attrs
    lines = [
        f"source:      {a.get('source', '?')}",
        f"format:      {a.get('format', '?')}",
        f"bodies:      {', '.join(str(b) for b in hydro['body'].values)}",
        f"DOFs:        {hydro.sizes['influenced_dof']} "
        f"({', '.join(str(d) for d in hydro['influenced_dof'].values[:6])}"
        f"{', ...' if hydro.sizes['influenced_dof'] > 6 else ''})",
        f"omega:       {_fmt_range(hydro['omega'].values, 'rad/s')}"
        + ("; w = 0 limit present" if "added_mass_zero" in hydro.data_vars else "")
        + "; w = inf limit present",
        f"headings:    {', '.join(f'{np.degrees(b):g}' for b in hydro['wave_direction'].values)}"
        " deg",
        f"rho:         {a['rho']:g} kg/m^3    g: {a['g']:g} m/s^2    depth: "
        + ("infinite" if np.isinf(a["water_depth"]) else f"{a['water_depth']:g} m"),
        "hydrostatics include the m g zG term: "
        + {"0": "no", "1": "yes"}.get(str(a.get("hydrostatics_include_gravity")), "unknown"),
    ]
    ainf = np.diag(hydro["added_mass_inf"].values)
    c = np.diag(hydro["hydrostatic_stiffness"].values)
    lines.append("A_inf diagonal and C33 per body:")
    labels = [str(v) for v in hydro["influenced_dof"].values]
    for body in hydro["body"].values:
        idx = [k for k, lab in enumerate(labels) if split_dof_label(lab)[0] == str(body)]
        vals = "  ".join(f"{split_dof_label(labels[k])[1]}={ainf[k]:.4g}" for k in idx)
        heave = next(k for k in idx if split_dof_label(labels[k])[1] == "heave")
        lines.append(f"  {body}: A_inf {vals}")
        lines.append(f"  {body}: C33 = {c[heave]:.6g} N/m")
    extras = [v for v in ("radiation_irf", "excitation_irf", "froude_krylov_force",
                          "diffraction_force") if v in hydro.data_vars]
    if extras:
        lines.append(f"also holds:  {', '.join(extras)}")
    notes = a.get("notes")
    if notes:
        lines.append(f"notes:       {notes}")
    msgs = warning_messages or []
    lines.append(f"warnings:    {len(msgs)}")
    lines.extend(f"  - {m}" for m in msgs)
    return "\n".join(lines)
