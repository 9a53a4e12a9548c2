"""Plots of a sweep Dataset: the power matrix (Hs x Tp heat map) and the capture width."""

from __future__ import annotations

import os
from typing import Any

import xarray as xr

from floatsys.errors import SweepError

#: (height axis, period axis) pairs a sea-state plot can use, in order of preference.
AXES = (("Hs", "Tp"), ("wave.Hs", "wave.Tp"), ("H", "T"), ("wave.amplitude", "wave.period"))


def sea_state_axes(ds: xr.Dataset) -> tuple[str, str]:
    """The (height, period) dimensions of a sweep, e.g. ``("Hs", "Tp")``."""
    for h, t in AXES:
        if h in ds.dims and t in ds.dims:
            return h, t
    raise SweepError(f"plot: the sweep has no height x period grid (dims {list(ds.dims)}); "
                     "sweep Hs and Tp (or H and T)")


def reduce_to_sea_states(da: xr.DataArray, height: str, period: str) -> xr.DataArray:
    """Mean over seeds, then the best (max) over every other swept parameter (e.g. the PTO
    damping: the power matrix of the best setting in each sea state)."""
    if "seed" in da.dims:
        da = da.mean("seed")
    others = [d for d in da.dims if d not in (height, period)]
    return da.max(others) if others else da


def reduction_note(ds: xr.Dataset, da: xr.DataArray, height: str, period: str) -> str:
    """How :func:`reduce_to_sea_states` reduced ``da`` to the height x period map, in words
    (e.g. ``"mean over 3 seeds; best (max) over tether.damping = 0 .. 2e+04 N s/m (3 values)"``);
    empty when nothing was reduced."""
    parts = []
    if ds.sizes.get("seed", 1) > 1 and "seed" in da.dims:
        parts.append(f"mean over {ds.sizes['seed']} seeds")
    for d in da.dims:
        if d in (height, period, "seed"):
            continue
        v = ds[d].values
        unit = ds[d].attrs.get("units", "")
        span = f"{v.min():g} .. {v.max():g}" if v.size > 1 else f"{v[0]:g}"
        parts.append(f"best (max) over {d} = {span}{' ' + unit if unit else ''} "
                     f"({v.size} values)")
    return "; ".join(parts)


def _best_of(da: xr.DataArray, height: str, period: str) -> xr.DataArray | None:
    """The value of the one other swept parameter that gives the max in each sea state."""
    if "seed" in da.dims:
        da = da.mean("seed")
    others = [d for d in da.dims if d not in (height, period)]
    if len(others) != 1 or not bool(da.notnull().any()):
        return None
    filled = da.fillna(-float("inf"))
    return da[others[0]][filled.argmax(others[0])].where(da.notnull().any(others[0]))


def _save(fig: Any, path: str | os.PathLike[str] | None) -> Any:
    if path is not None:
        fig.savefig(path, dpi=120)
        import matplotlib.pyplot as plt

        plt.close(fig)
    return fig


def plot_power_matrix(ds: xr.Dataset, path: str | os.PathLike[str] | None = None,
                      variable: str = "absorbed_power") -> Any:
    """Heat map of mean absorbed power (kW) over the height x period grid.

    Parameters
    ----------
    ds
        A sweep Dataset (:func:`floatsys.sweep`).
    path
        Image file to write (PNG, PDF ...); ``None``: return the open figure.
    variable
        The variable to show (W).
    """
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    h, t = sea_state_axes(ds)
    da = reduce_to_sea_states(ds[variable], h, t).transpose(h, t) / 1e3
    best = _best_of(ds[variable], h, t)
    if best is not None:
        best = best.transpose(h, t)
    fig, ax = plt.subplots(figsize=(8, 5), layout="constrained")
    mesh = ax.pcolormesh(ds[t].values, ds[h].values, da.values, shading="nearest",
                         cmap="viridis")
    for i, hv in enumerate(ds[h].values):
        for j, tv in enumerate(ds[t].values):
            v = float(da.values[i, j])
            bright = v == v and mesh.norm(v) > 0.6  # dark text on the light end of viridis
            text = "-" if v != v else f"{v:.3g}"
            if best is not None and v == v:
                text += f"\n@{float(best.values[i, j]):.3g}"
            ax.text(tv, hv, text, ha="center", va="center", fontsize=7,
                    color="k" if bright else "w")
    fig.colorbar(mesh, ax=ax, label=f"{variable} (kW)")
    ax.set_xlabel(f"{t} ({ds[t].attrs.get('units', 's')})")
    ax.set_ylabel(f"{h} ({ds[h].attrs.get('units', 'm')})")
    note = reduction_note(ds, ds[variable], h, t)
    if best is not None:
        note += f"\n(cells: kW @ the {best.name} that gives it)"
    ax.set_title("power matrix" + (f"\n{note}" if note else ""), fontsize=10)
    return _save(fig, path)


def plot_capture_width(ds: xr.Dataset, path: str | os.PathLike[str] | None = None) -> Any:
    """Capture width (m) against the period, one line per height."""
    import matplotlib

    if path is not None:
        matplotlib.use("Agg", force=False)
    import matplotlib.pyplot as plt

    if "capture_width" not in ds:
        raise SweepError("plot: the sweep has no capture_width (no regular or named-spectrum "
                         "wave)")
    h, t = sea_state_axes(ds)
    da = reduce_to_sea_states(ds["capture_width"], h, t).transpose(h, t)
    fig, ax = plt.subplots(figsize=(8, 4.5), layout="constrained")
    for i, hv in enumerate(ds[h].values):
        unit = ds[h].attrs.get("units", "m")
        ax.plot(ds[t].values, da.values[i], marker="o", label=f"{h} = {hv:g} {unit}")
    note = reduction_note(ds, ds["capture_width"], h, t)
    if note:
        ax.set_title(f"capture width\n{note}", fontsize=10)
    ax.set_xlabel(f"{t} (s)")
    ax.set_ylabel("capture width P / J (m)")
    ax.grid(True, alpha=0.3)
    ax.legend(fontsize=8)
    return _save(fig, path)
