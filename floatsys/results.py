"""Simulation results: the Dataset schema, atomic NetCDF save/load, and plots.

Schema of a results Dataset (SI units, rotations in rad):

dims
    ``time`` (s), ``body``, ``dof`` (surge sway heave roll pitch yaw), ``tether``, ``pto``.
variables
    ``position`` (time, body, dof): displacement from the body's reference position x0;
    ``velocity``, ``acceleration`` (same dims); ``eta`` (time): wave elevation at the origin;
    ``force_<kind>`` (time, body, dof) for every force kind the system outputs (``excitation``,
    ``radiation``, ``hydrostatic``, ``weight``, ``drag``, ``wind``, ``tether``, ``pto``,
    ``user_<name>``); ``tether_tension``, ``tether_elongation`` (time, tether);
    ``pto_force``, ``pto_power``, ``pto_relative_displacement``, ``pto_relative_velocity``
    (time, pto). Any other system output is kept under its own name with dim ``time``.
attrs
    ``model``, ``solver``, ``radiation``, ``rtol``, ``atol``, ``dt``, ``tf``, ``wall_time_s``,
    ``floatsys_version`` and solver statistics ``stats_<name>``.

The Dataset is built from the system's output names (see docs/architecture.md), so this module
knows nothing about how the outputs were computed.
"""

from __future__ import annotations

import os
import re
import tempfile
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from floatsys.conventions import DOF_FORCE_UNITS, DOF_NAMES, DOF_POSITION_UNITS
from floatsys.errors import FloatsysError, MissingResultsFileError, ResultsFileError
from floatsys.preflight import honour_umask

#: Per-DOF motion outputs: output suffix -> results variable.
_MOTION_SUFFIX = {"": "position", "_velocity": "velocity", "_acceleration": "acceleration"}
#: Connection outputs: output field -> (dimension, results variable).
_CONNECTION_FIELDS = {
    "tension": ("tether", "tether_tension"),
    "elongation": ("tether", "tether_elongation"),
    "elongation_rate": ("tether", "tether_elongation_rate"),
    "damper_power": ("tether", "tether_damper_power"),
    "force": ("pto", "pto_force"),
    "power": ("pto", "pto_power"),
    "relative_displacement": ("pto", "pto_relative_displacement"),
    "relative_velocity": ("pto", "pto_relative_velocity"),
}


#: ``<body>.<dof>.force_<kind>``; the kind (e.g. ``user:my.force``) may contain any character.
_FORCE_RE = re.compile(r"^(.+)\.(" + "|".join(DOF_NAMES) + r")\.force_(.+)$")


def _motion_units(kind: str) -> str:
    t = {"position": "m", "velocity": "m/s", "acceleration": "m/s^2"}[kind]
    r = {"position": "rad", "velocity": "rad/s", "acceleration": "rad/s^2"}[kind]
    return f"{t} (translations), {r} (rotations)"


def classify_output(name: str) -> tuple[str, Any] | None:
    """Where an output goes in the Dataset.

    Returns ``("motion", (body, dof, variable))``, ``("force", (body, dof, kind))``,
    ``("connection", (owner, dim, variable))``, ``("eta", None)`` or ``None`` (kept as is).
    """
    if name == "eta":
        return ("eta", None)
    force = _FORCE_RE.match(name)
    if force:
        body, dof, kind = force.groups()
        return ("force", (body, dof, re.sub(r"[^0-9A-Za-z_]", "_", kind)))
    head, _, last = name.rpartition(".")
    if not head:
        return None
    for suffix, var in _MOTION_SUFFIX.items():
        if suffix and last.endswith(suffix):
            dof = last[: -len(suffix)]
        elif not suffix:
            dof = last
        else:
            continue
        if dof in DOF_NAMES:
            return ("motion", (head, dof, var))
    if last in _CONNECTION_FIELDS:
        dim, var = _CONNECTION_FIELDS[last]
        return ("connection", (head, dim, var))
    return None


def build_results(
    time: np.ndarray,
    output_names: Sequence[str],
    output_units: Sequence[str],
    values: np.ndarray,
    attrs: Mapping[str, Any] | None = None,
) -> xr.Dataset:
    """Arrange output time series into the results Dataset.

    Parameters
    ----------
    time
        Output times (s), shape (nt,).
    output_names, output_units
        Names (``"<body>.<dof>"``, ``"<body>.<dof>.force_<kind>"``, ``"<tether>.tension"`` ...)
        and SI units of the rows of ``values``.
    values
        Output values, shape (len(output_names), nt).
    attrs
        Run metadata (solver, tolerances, statistics); non-NetCDF types are converted.

    Returns
    -------
    xarray.Dataset
        The results Dataset described in the module docstring.
    """
    values = np.asarray(values, dtype=float)
    nt = time.size
    if values.shape != (len(output_names), nt):
        raise ValueError(
            f"results: values have shape {values.shape}, expected ({len(output_names)}, {nt})"
        )
    bodies: list[str] = []
    tethers: list[str] = []
    ptos: list[str] = []
    placed: list[tuple[str, Any, int]] = []
    for row, name in enumerate(output_names):
        where = classify_output(name)
        kind = "other" if where is None else where[0]
        placed.append((kind, where[1] if where else name, row))
        if kind in ("motion", "force") and where[1][0] not in bodies:
            bodies.append(where[1][0])
        elif kind == "connection":
            owner, dim, _ = where[1]
            owners = tethers if dim == "tether" else ptos
            if owner not in owners:
                owners.append(owner)

    coords: dict[str, Any] = {
        "time": ("time", np.asarray(time, dtype=float), {"units": "s"}),
        "dof": ("dof", list(DOF_NAMES)),
    }
    if bodies:
        coords["body"] = ("body", bodies)
    if tethers:
        coords["tether"] = ("tether", tethers)
    if ptos:
        coords["pto"] = ("pto", ptos)

    body_vars: dict[str, np.ndarray] = {}
    conn_vars: dict[str, tuple[str, np.ndarray]] = {}
    data_vars: dict[str, Any] = {}
    units_of: dict[str, str] = {}
    for kind, key, row in placed:
        if kind in ("motion", "force"):
            body, dof, what = key
            var = what if kind == "motion" else f"force_{what}"
            arr = body_vars.setdefault(var, np.zeros((nt, len(bodies), len(DOF_NAMES))))
            arr[:, bodies.index(body), DOF_NAMES.index(dof)] = values[row]
        elif kind == "connection":
            owner, dim, var = key
            owners = tethers if dim == "tether" else ptos
            _, arr = conn_vars.setdefault(var, (dim, np.zeros((nt, len(owners)))))
            arr[:, owners.index(owner)] = values[row]
            units_of[var] = output_units[row]
        elif kind == "eta":
            data_vars["eta"] = (
                "time", values[row], {"units": "m", "long_name": "wave elevation at the origin"}
            )
        else:
            data_vars[key] = ("time", values[row], {"units": output_units[row]})

    for var, arr in body_vars.items():
        if var in _MOTION_SUFFIX.values():
            units = _motion_units(var)
            long_name = f"body {var}" + (" (displacement from x0)" if var == "position" else "")
        else:
            units = "N (translations), N m (rotations)"
            long_name = f"{var[len('force_'):]} force, global axes at the body reference point"
        data_vars[var] = (("time", "body", "dof"), arr, {"units": units, "long_name": long_name})
    for var, (dim, arr) in conn_vars.items():
        data_vars[var] = (("time", dim), arr, {"units": units_of[var]})

    ds = xr.Dataset(data_vars, coords=coords)
    ds.attrs.update(netcdf_attrs(attrs or {}))
    return ds


def netcdf_attrs(attrs: Mapping[str, Any]) -> dict[str, Any]:
    """Convert metadata to types NetCDF attributes accept (nested dicts are flattened).

    ``None`` values are dropped, booleans become 0/1, other objects become strings.
    """
    out: dict[str, Any] = {}
    for key, value in attrs.items():
        if value is None:
            continue
        if isinstance(value, Mapping):
            for k, v in netcdf_attrs(value).items():
                out[f"{key}_{k}"] = v
        elif isinstance(value, bool | np.bool_):
            out[key] = int(value)
        elif isinstance(value, int | float | str | np.integer | np.floating):
            out[key] = value
        elif isinstance(value, list | tuple | np.ndarray) and np.asarray(value).dtype.kind in "iuf":
            out[key] = np.asarray(value)
        else:
            out[key] = str(value)
    return out


def save_results(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write results to NetCDF atomically.

    The file is written to a temporary file in the destination directory and renamed over
    ``path`` only when complete, so a failed write never leaves a partial file under ``path``.

    Parameters
    ----------
    ds
        A results Dataset (real-valued; complex variables are rejected).
    path
        Destination ``.nc`` file.

    Returns
    -------
    pathlib.Path
        The path written.
    """
    path = Path(path)
    for name, var in ds.variables.items():
        if np.iscomplexobj(var.values):
            raise ResultsFileError(
                f"{path}: {name}: complex values cannot be stored; save real and imaginary "
                "parts as separate variables"
            )
    if not path.parent.is_dir():
        raise MissingResultsFileError(f"{path}: {path.parent} is not an existing directory")
    try:
        fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise ResultsFileError(f"{path}: cannot write in {path.parent}: {exc}") from exc
    honour_umask(fd)
    os.close(fd)
    try:
        ds.to_netcdf(tmp)
        os.replace(tmp, path)
    except Exception as exc:
        Path(tmp).unlink(missing_ok=True)
        if isinstance(exc, FloatsysError):
            raise
        raise ResultsFileError(f"{path}: writing failed: {exc}") from exc
    return path


def load_results(path: str | os.PathLike[str]) -> xr.Dataset:
    """Read a results file written by :func:`save_results` (fully loaded, file closed)."""
    path = Path(path)
    if not path.exists():
        raise MissingResultsFileError(f"{path}: no such results file")
    try:
        return xr.load_dataset(path)
    except (OSError, ValueError) as exc:
        raise ResultsFileError(f"{path}: not a readable NetCDF results file: {exc}") from exc


def _active_dofs(ds: xr.Dataset, var: str = "position", rel: float = 1e-9) -> list[str]:
    """DOFs in which some body moves (or a force acts), largest first kept in DOF order."""
    a = np.abs(ds[var].values)
    peak = a.max(axis=(0, 1)) if a.size else np.zeros(len(DOF_NAMES))
    scale = peak.max() if peak.size and peak.max() > 0 else 1.0
    active = [d for d, v in zip(ds["dof"].values, peak, strict=True) if v > rel * scale]
    return active or ["heave"]


def _new_figure(nrows: int, width: float = 9.0, row_height: float = 2.4) -> Any:
    # Figure + Agg canvas directly: no pyplot state, no global backend switch.
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, row_height * nrows + 0.6), layout="constrained")
    FigureCanvasAgg(fig)
    return fig


def plot_motions(ds: xr.Dataset, path: str | os.PathLike[str] | None = None) -> Any:
    """Plot the position of every body in each moving DOF (and eta with heave).

    Parameters
    ----------
    ds
        Results Dataset.
    path
        Image file to write (format from the suffix); nothing is written when ``None``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    dofs = _active_dofs(ds)
    fig = _new_figure(len(dofs))
    axes = fig.subplots(len(dofs), 1, sharex=True, squeeze=False)[:, 0]
    t = ds["time"].values
    for ax, dof in zip(axes, dofs, strict=True):
        for body in ds["body"].values:
            ax.plot(t, ds["position"].sel(body=body, dof=dof).values, label=str(body))
        if dof == "heave" and "eta" in ds:
            ax.plot(t, ds["eta"].values, "k:", lw=0.8, label="eta")
        ax.set_ylabel(f"{dof} ({DOF_POSITION_UNITS[dof]})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="small")
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"{ds.attrs.get('model', '')} motions ({ds.attrs.get('solver', '')})".strip())
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig


def plot_forces(ds: xr.Dataset, body: str, path: str | os.PathLike[str] | None = None) -> Any:
    """Plot every force kind acting on one body, one panel per DOF in which the body moves.

    Parameters
    ----------
    ds
        Results Dataset.
    body
        Body name (a value of the ``body`` coordinate).
    path
        Image file to write; nothing is written when ``None``.

    Returns
    -------
    matplotlib.figure.Figure
    """
    if "body" not in ds.coords or body not in ds["body"].values:
        known = ", ".join(map(str, ds["body"].values)) if "body" in ds.coords else "none"
        raise ResultsFileError(f"body: {body!r} is not in the results (bodies: {known})")
    kinds = [v for v in ds.data_vars if str(v).startswith("force_")]
    dofs = _active_dofs(ds.sel(body=[body]))
    fig = _new_figure(len(dofs))
    axes = fig.subplots(len(dofs), 1, sharex=True, squeeze=False)[:, 0]
    t = ds["time"].values
    for ax, dof in zip(axes, dofs, strict=True):
        for var in kinds:
            y = ds[var].sel(body=body, dof=dof).values
            if np.any(y != 0):
                ax.plot(t, y, label=str(var)[len("force_"):], lw=0.9)
        ax.set_ylabel(f"{dof} ({DOF_FORCE_UNITS[dof]})")
        ax.grid(True, alpha=0.3)
        ax.legend(loc="upper right", fontsize="x-small", ncol=2)
    axes[-1].set_xlabel("time (s)")
    fig.suptitle(f"forces on {body}")
    if path is not None:
        fig.savefig(path, dpi=110)
    return fig
