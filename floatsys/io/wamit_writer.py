"""Write HydroData as a WAMIT numeric set: ``<stem>.1``, ``<stem>.3``, ``<stem>.hst``.

Format (WAMIT manual, numeric output files), header-less as WAMIT writes them by default, one
record per line, ``L = 1`` (ULEN), time convention exp(+i w t):

``.1``   ``PER I J Abar Bbar``; ``PER = -1`` (w = 0) and ``PER = 0`` (w = inf) rows carry Abar only.
``.3``   ``PER BETA I Mod(Xbar) Pha(Xbar) Re(Xbar) Im(Xbar)``, BETA and Pha in degrees.
``.3fk`` / ``.3sc``  the same for the Froude-Krylov and scattering (diffraction) parts, when the
         data hold them.
``.hst`` ``I J Cbar``.

Nondimensionalisation: Abar = A / rho, Bbar = B / (rho w), Xbar = X / (rho g), Cbar = C / (rho g)
(L = 1 so the length powers drop out). I is the row (force) DOF, J the column (motion) DOF, in
WAMIT order: DOF 6(n-1)+k of body n, k = 1..6 = surge..yaw. Rows of the ``.1`` are written for the
w = 0 limit (if present), the w = inf limit, then by decreasing period, all 6N x 6N pairs.
Each file is written to a temporary file in the same directory and moved into place.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Iterator
from os import PathLike
from pathlib import Path
from typing import TextIO

import numpy as np
import xarray as xr

from floatsys.errors import HydroDataError

_REAL = "{:14.6E}"


def write_wamit_numeric(hydro: xr.Dataset, stem: str | PathLike[str]) -> list[Path]:
    """Write ``<stem>.1``, ``<stem>.3`` and ``<stem>.hst`` (and ``.3fk``/``.3sc`` if available).

    Parameters
    ----------
    hydro
        HydroData (SI units, exp(+i w t)).
    stem
        Path without suffix, e.g. ``wamit_results/buoy/buoy``; its directory is created.

    Returns
    -------
    list of Path
        The files written, in the order ``.1 .3 [.3fk .3sc] .hst``.
    """
    stem = Path(stem)
    stem.parent.mkdir(parents=True, exist_ok=True)
    rho = float(hydro.attrs["rho"])
    g = float(hydro.attrs["g"])
    if not (rho > 0 and g > 0):
        raise HydroDataError(f"{hydro.attrs.get('source', '<hydro>')}: rho = {rho}, g = {g} "
                             "must be positive to nondimensionalise")
    written = [_atomic(stem.with_name(stem.name + ".1"), lambda f: _write_1(f, hydro, rho))]
    parts = [("excitation_force", ".3"), ("froude_krylov_force", ".3fk"),
             ("diffraction_force", ".3sc")]
    for var, suffix in parts:
        if var in hydro.data_vars:
            written.append(_atomic(stem.with_name(stem.name + suffix),
                                   lambda f, v=var: _write_3(f, hydro, v, rho * g)))
    written.append(_atomic(stem.with_name(stem.name + ".hst"),
                           lambda f: _write_hst(f, hydro, rho * g)))
    return written


def _atomic(path: Path, write: Callable[[TextIO], None]) -> Path:
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        with open(tmp, "w", encoding="ascii", newline="\n") as f:
            write(f)
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def _pairs(n: int) -> Iterator[tuple[int, int]]:
    for i in range(n):
        for j in range(n):
            yield i, j


def _periods(omega: np.ndarray) -> np.ndarray:
    return 2 * np.pi / omega


def _write_1(f: TextIO, hydro: xr.Dataset, rho: float) -> None:
    n = hydro.sizes["influenced_dof"]
    fmt = _REAL + " {:5d} {:5d} " + _REAL
    limits = []
    if "added_mass_zero" in hydro.data_vars:
        limits.append((-1.0, hydro["added_mass_zero"].values))
    limits.append((0.0, hydro["added_mass_inf"].values))
    for per, a in limits:
        for i, j in _pairs(n):
            f.write(fmt.format(per, i + 1, j + 1, a[i, j] / rho) + "\n")
    omega = hydro["omega"].values
    a = hydro["added_mass"].values
    b = hydro["radiation_damping"].values
    fmt2 = fmt + " " + _REAL
    for k in range(omega.size):  # ascending omega = decreasing period, as WAMIT orders them
        per = _periods(omega[k])
        for i, j in _pairs(n):
            f.write(fmt2.format(per, i + 1, j + 1, a[k, i, j] / rho,
                                b[k, i, j] / (rho * omega[k])) + "\n")


def _write_3(f: TextIO, hydro: xr.Dataset, var: str, scale: float) -> None:
    x = hydro[var].transpose("omega", "wave_direction", "influenced_dof").values / scale
    omega = hydro["omega"].values
    beta = np.degrees(hydro["wave_direction"].values)
    fmt = _REAL + " " + _REAL + " {:5d} " + " ".join([_REAL] * 4) + "\n"
    for k in range(omega.size):
        per = _periods(omega[k])
        for m in range(beta.size):
            for i in range(x.shape[2]):
                z = complex(x[k, m, i])
                f.write(fmt.format(per, beta[m], i + 1, abs(z), np.degrees(np.angle(z)),
                                   z.real, z.imag))


def _write_hst(f: TextIO, hydro: xr.Dataset, scale: float) -> None:
    c = hydro["hydrostatic_stiffness"].values / scale
    fmt = "{:5d} {:5d} " + _REAL + "\n"
    for i, j in _pairs(c.shape[0]):
        f.write(fmt.format(i + 1, j + 1, c[i, j]))
