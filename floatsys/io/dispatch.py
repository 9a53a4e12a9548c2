"""``read_hydro``: pick the reader from the file's name and contents."""

from __future__ import annotations

import warnings
from os import PathLike
from pathlib import Path
from typing import Any

import xarray as xr

from floatsys.errors import HydroFileError, MissingHydroFileError, ModelError
from floatsys.validation import number

#: Endings of the files of a WAMIT numeric set.
WAMIT_NUMERIC_SUFFIXES = (".1", ".3", ".3fk", ".3sc", ".hst")


def read_hydro(
    path: str | PathLike[str],
    *,
    rho: float | None = None,
    g: float | None = None,
    **options: Any,
) -> xr.Dataset:
    """Read frequency-domain hydrodynamic data into a HydroData dataset (SI units).

    Parameters
    ----------
    path
        A WAMIT ``.out`` (also ``.out.wamit``), any file of a WAMIT numeric set (``.1``, ``.3``,
        ``.hst``, ...) or its stem, a Capytaine NetCDF (``.nc``), or a BEMIO HDF5 (``.h5``).
    rho
        Water density (kg/m^3). Overrides the file's value. Required when the file states none.
    g
        Gravity (m/s^2). Overrides the file's value.
    **options
        Passed to the reader, e.g. ``require_limits=False`` for a WAMIT file without the
        infinite-frequency limit, ``added_mass_inf="highest"`` for a Capytaine ``.nc`` without an
        w = inf row, ``validate=False``.

    Returns
    -------
    xarray.Dataset
        HydroData, see :mod:`floatsys.hydro.data`.

    Raises
    ------
    MissingHydroFileError
        The file (or the numeric set's ``.1``) does not exist.
    MissingDensityError
        Neither the file nor the caller gives rho.
    HydroFileError
        Unknown format, truncated or corrupted file; the message names file, line and field.
    ModelError
        ``rho`` or ``g`` not a positive finite number (a bool is not a number).

    Warns
    -----
    HydroDataWarning
        At most one per call: every data problem of the file in one line (its ``details``
        hold the full notes; ``floatsys hydro FILE`` lists them).
    """
    for key, value in (("rho", rho), ("g", g)):
        if value is not None and not number("read_hydro", key, value) > 0:
            raise ModelError(f"must be positive, got {value!r}", owner="read_hydro", field=key)
    p = Path(path)
    ds = None
    try:
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always")
            ds = _read(p, rho=rho, g=g, **options)
    finally:
        _report_once(p, ds, caught)
    return ds


def _report_once(p: Path, ds: xr.Dataset | None, caught: list[warnings.WarningMessage]) -> None:
    """Re-issue the warnings of one read: the HydroDataWarnings merged into one line."""
    from floatsys.hydro.data import HydroDataWarning

    prefixes = [f"{x}: " for x in (None if ds is None else ds.attrs.get("source"), p) if x]
    topics: list[str] = []
    details: list[str] = []
    for w in caught:
        if not issubclass(w.category, HydroDataWarning):
            warnings.warn_explicit(w.message, w.category, w.filename, w.lineno)
            continue
        text = str(w.message)
        for prefix in prefixes:
            if text.startswith(prefix):
                text = text[len(prefix):]
                break
        topics.append(text)
        details.extend(getattr(w.message, "details", ()) or (text,))
    if topics:
        warnings.warn(HydroDataWarning(f"{p}: {'; '.join(topics)} (details: floatsys hydro "
                                       f"{p})", details=details), stacklevel=3)


def _read(p: Path, *, rho: float | None, g: float | None, **options: Any) -> xr.Dataset:
    """The reader for the file's format."""
    name = p.name.lower()
    if name.endswith(".out") or name.endswith(".out.wamit"):
        from floatsys.io.wamit import read_wamit_out

        _require(p)
        return read_wamit_out(p, rho=rho, g=g, **options)
    if p.suffix.lower() in WAMIT_NUMERIC_SUFFIXES or (not p.suffix and not p.is_dir()):
        from floatsys.io.wamit import read_wamit_numeric

        return read_wamit_numeric(p, rho=rho, g=g, **options)
    if name.endswith(".nc"):
        from floatsys.io.capytaine import read_capytaine_nc

        _require(p)
        return read_capytaine_nc(p, rho=rho, g=g, **options)
    if name.endswith(".h5") or name.endswith(".hdf5"):
        from floatsys.io.bemio import read_bemio_h5

        _require(p)
        return read_bemio_h5(p, rho=rho, g=g, **options)
    _require(p)
    raise HydroFileError(
        "unknown hydrodynamic data format; expected a WAMIT .out, a WAMIT numeric file "
        "(.1 .3 .3fk .3sc .hst or their stem), a Capytaine .nc or a BEMIO .h5",
        file=p,
    )


def _require(p: Path) -> None:
    if not p.is_file():
        raise MissingHydroFileError("no such file", file=p)
