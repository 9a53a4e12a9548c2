"""OpenFAST HydroDyn radiation state-space files (``.ss``, the SS_Fitting output format).

Layout (whitespace-separated, LF or CRLF)::

    <one header line>
    1 1 1 1 1 1        %Enabled DoFs         (6 per body, 0/1)
    60                 %Radiation States     (N)
    14 14 6 10 10 6    %Radiation States per DoF (one per DOF, sum N)
    A: N rows of N values
    B: N rows of 6 NBody values
    C: 6 NBody rows of N values

States are grouped by the DOF whose velocity drives them (the "states per DoF" line).

Convention (checked against the IEA-15 UMaine semi file and its WAMIT data, rho = 1025):
the values are dimensional (kg, m, s), and ``C_ss e^{A t} B = -K(t)`` -- the HydroDyn output
``C_ss x`` is the radiation memory force itself. floatsys's RadiationFit has
``C e^{A t} B = K(t)`` and force ``-C z``, so ``C = -C_ss`` on reading and writing.
"""

from __future__ import annotations

from os import PathLike
from pathlib import Path

import numpy as np

from floatsys.conventions import DOF_NAMES, dof_label, split_dof_label
from floatsys.errors import FitError, HydroFileError, MissingHydroFileError
from floatsys.hydro.statespace import RadiationFit, state_components


def _states_per_dof(
    fit: RadiationFit, ndof: int, col_of: list[int]
) -> tuple[np.ndarray, np.ndarray]:
    """State order grouped by driving DOF, and the count per DOF slot."""
    group = np.full(fit.n_states, -1)
    for comp in state_components(fit.A):
        inputs = np.flatnonzero(np.any(fit.B[comp] != 0, axis=0))
        if inputs.size > 1:
            raise FitError(
                "write_ss: a group of coupled states is driven by several DOFs "
                f"({[fit.dofs[k] for k in inputs]}); the .ss format needs one driving DOF per state"
            )
        group[comp] = col_of[int(inputs[0])] if inputs.size else col_of[0]
    order = np.argsort(group, kind="stable")
    counts = np.bincount(group, minlength=ndof) if fit.n_states else np.zeros(ndof, dtype=int)
    return order, counts


def write_ss(fit: RadiationFit, path: str | PathLike[str], *, header: str | None = None) -> Path:
    """Write a RadiationFit as an OpenFAST HydroDyn ``.ss`` file.

    Parameters
    ----------
    fit
        The model; its DOFs may be a subset of the bodies' 6 DOFs (the others are written
        disabled, with zero B columns and C rows).
    path
        Output file.
    header
        First line (default names floatsys and the DOFs).

    Returns
    -------
    pathlib.Path
        The path written.
    """
    bodies: list[str] = []
    for d in fit.dofs:
        body, dof = split_dof_label(d)
        if dof not in DOF_NAMES:
            raise FitError(f"write_ss: DOF label {d!r} is not '<body>.<dof>'")
        if body not in bodies:
            bodies.append(body)
    ndof = 6 * len(bodies)
    slots = [dof_label(b, d) for b in bodies for d in DOF_NAMES]
    col_of = [slots.index(d) for d in fit.dofs]
    order, counts = _states_per_dof(fit, ndof, col_of)
    a = fit.A[np.ix_(order, order)]
    b = np.zeros((fit.n_states, ndof))
    b[:, col_of] = fit.B[order]
    c = np.zeros((ndof, fit.n_states))
    c[col_of] = -fit.C[:, order]
    enabled = np.zeros(ndof, dtype=int)
    enabled[col_of] = 1
    text = [
        header
        or f"floatsys radiation state space (HydroDyn .ss layout), bodies {', '.join(bodies)}",
        " ".join(str(v) for v in enabled) + "\t\t\t%Enabled DoFs",
        f"{fit.n_states}\t\t\t\t\t%Radiation States",
        " ".join(f"{v:2d}" for v in counts) + "\t\t\t%Radiation States per DoF",
    ]

    def rows(m: np.ndarray) -> list[str]:
        return [" ".join(f"{v:.15e}" for v in row) for row in m]

    text += rows(a) + rows(b) + rows(c)
    p = Path(path)
    tmp = p.with_name(p.name + ".tmp")
    tmp.write_text("\n".join(text) + "\n")
    tmp.replace(p)
    return p


def read_ss(
    path: str | PathLike[str], *, body_names: list[str] | None = None
) -> RadiationFit:
    """Read an OpenFAST HydroDyn ``.ss`` radiation state space.

    Parameters
    ----------
    path
        The ``.ss`` file.
    body_names
        Names of the bodies (default ``body1``, ``body2``, ...), one per 6 DOF flags.

    Returns
    -------
    RadiationFit
        Over the enabled DOFs, with ``C = -C_ss`` (see the module docstring) and no report.

    Raises
    ------
    MissingHydroFileError, HydroFileError
        Missing file; wrong counts or unparsable numbers (the message names file, line, field).
    """
    p = Path(path)
    if not p.is_file():
        raise MissingHydroFileError("no such file", file=p)
    lines = p.read_text(errors="replace").splitlines()

    def numbers(lineno: int, field: str, kind: type) -> list:
        if lineno > len(lines):
            raise HydroFileError("file ends early", file=p, line=lineno, field=field)
        tokens = lines[lineno - 1].split("%", 1)[0].split()
        try:
            vals = [float(tok) for tok in tokens]
        except ValueError as exc:
            raise HydroFileError(
                f"not a number ({exc})", file=p, line=lineno, field=field
            ) from None
        if kind is int:
            if not all(v.is_integer() for v in vals):
                raise HydroFileError(f"expected integers, got {tokens}", file=p, line=lineno,
                                     field=field)
            return [int(v) for v in vals]
        return vals

    flags = numbers(2, "Enabled DoFs", int)
    if not flags or len(flags) % 6 or any(f not in (0, 1) for f in flags):
        raise HydroFileError(
            f"expected 6 flags (0/1) per body, got {lines[1].split('%')[0].split()}",
            file=p, line=2, field="Enabled DoFs",
        )
    nbody = len(flags) // 6
    names = body_names or [f"body{k + 1}" for k in range(nbody)]
    if len(names) != nbody:
        raise HydroFileError(
            f"{len(names)} body names given for {nbody} bodies",
            file=p, line=2, field="Enabled DoFs",
        )
    n_line = numbers(3, "Radiation States", int)
    if len(n_line) != 1 or n_line[0] < 0:
        raise HydroFileError("expected one non-negative integer", file=p, line=3,
                             field="Radiation States")
    n = n_line[0]
    per = numbers(4, "Radiation States per DoF", int)
    if len(per) != len(flags) or sum(per) != n:
        raise HydroFileError(
            f"expected {len(flags)} counts summing to {n}, got {per}",
            file=p, line=4, field="Radiation States per DoF",
        )

    def matrix(first: int, rows: int, cols: int, field: str) -> np.ndarray:
        out = np.empty((rows, cols))
        for r in range(rows):
            vals = numbers(first + r, f"{field} row {r + 1}", float)
            if len(vals) != cols:
                raise HydroFileError(f"expected {cols} values, got {len(vals)}",
                                     file=p, line=first + r, field=f"{field} row {r + 1}")
            out[r] = vals
        return out

    a = matrix(5, n, n, "A")
    b = matrix(5 + n, n, len(flags), "B")
    c = matrix(5 + 2 * n, len(flags), n, "C")
    cols = [k for k, f in enumerate(flags) if f]
    dofs = tuple(dof_label(names[k // 6], DOF_NAMES[k % 6]) for k in cols)
    return RadiationFit(dofs=dofs, A=a, B=b[:, cols], C=-c[cols])
