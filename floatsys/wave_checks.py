"""Checks where a wave meets the hydro data and the water: frequency range and breaking.

A regular wave whose frequency lies outside the excitation data would take the value at the
nearest end of the data (the interpolant clamps): the buoy then answers a 1 ms "wave" with the
forces of a 0.5 s one. That is refused here, naming the period and the data's range. Irregular
seas keep their warning per component (:func:`floatsys.forces.excitation_coefficients`): their
few tail components outside the data carry little energy.

Breaking: linear wave theory holds for waves well below the steepness limit ``H / L = 1/7``
(Michell) and the depth limit ``H = 0.78 d`` (McCowan); a wave beyond either gets a
:class:`WaveWarning` naming the limit (it is physically a breaking wave, the results are those
of a linear wave that cannot exist).
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import numpy as np

from floatsys.errors import FloatsysWarning, ModelError

#: Steepness H / L beyond which a wave breaks (Michell 1893).
BREAKING_STEEPNESS = 1.0 / 7.0
#: Height over depth beyond which a wave breaks in shallow water (McCowan 1894).
BREAKING_DEPTH_RATIO = 0.78


class WaveWarning(FloatsysWarning):
    """A wave outside the range where linear theory describes it (e.g. beyond breaking)."""


def excitation_band(hydro: Any) -> tuple[float, float] | None:
    """(lowest, highest) frequency (rad/s) of the excitation data, ``None`` without any."""
    if hydro is None or "excitation_force" not in hydro:
        return None
    w = np.asarray(hydro["omega"].values, dtype=float)
    w = w[np.isfinite(w) & (w > 0)]
    return (float(w.min()), float(w.max())) if w.size else None


def period_limits(band: tuple[float, float] | None) -> tuple[float, float]:
    """Allowed regular-wave periods (s) for an excitation band (``(0, inf)`` without data)."""
    if band is None:
        return 0.0, math.inf
    return 2.0 * math.pi / band[1], 2.0 * math.pi / band[0]


def check_regular_period(period: float, band: tuple[float, float] | None, owner: str) -> None:
    """Raise :class:`ModelError` if a regular wave's frequency is outside the excitation data.

    Parameters
    ----------
    period
        Wave period (s).
    band
        :func:`excitation_band` of the hydro data (``None``: nothing to check).
    owner
        System name, for the message.
    """
    if band is None:
        return
    omega = 2.0 * math.pi / period
    tol = 1e-9
    if band[0] * (1 - tol) <= omega <= band[1] * (1 + tol):
        return
    lo, hi = period_limits(band)
    raise ModelError(f"regular wave period {period:.6g} s (omega {omega:.6g} rad/s) is outside "
                     f"the hydro data's excitation frequencies {band[0]:.4g}..{band[1]:.4g} "
                     f"rad/s (periods {lo:.4g}..{hi:.4g} s); the excitation would be the value "
                     "at the nearest end of the data", owner=owner, field="period")


def check_breaking(height: float, wavenumber: float, depth: float, what: str,
                   owner: str) -> None:
    """Warn (:class:`WaveWarning`) if a wave is steeper than breaking or too high for the depth.

    Parameters
    ----------
    height
        Wave height H (m): ``2 a`` of a regular wave, ``Hs`` of a sea state.
    wavenumber
        Wavenumber k (1/m) at the wave's (peak) period; L = 2 pi / k.
    depth
        Water depth d (m), ``inf`` for deep water.
    what
        ``"H"`` or ``"Hs"`` (the message names it).
    owner
        System name.
    """
    if not (height > 0 and wavenumber > 0):
        return
    length = 2.0 * math.pi / wavenumber
    steep = height / length
    if steep > BREAKING_STEEPNESS:
        warnings.warn(f"{owner}: wave steepness {what}/L = {steep:.3g} ({what} = {height:.4g} m, "
                      f"L = {length:.4g} m) exceeds the breaking limit 1/7 = "
                      f"{BREAKING_STEEPNESS:.3f}: a linear wave this steep does not exist",
                      WaveWarning, stacklevel=4)
    if math.isfinite(depth) and height > BREAKING_DEPTH_RATIO * depth:
        warnings.warn(f"{owner}: wave height {what} = {height:.4g} m exceeds the depth-limited "
                      f"breaking height 0.78 d = {BREAKING_DEPTH_RATIO * depth:.4g} m "
                      f"(d = {depth:.4g} m)", WaveWarning, stacklevel=4)


def check_wave(wave: Any, hydro: Any, owner: str) -> None:
    """The checks at system construction: regular period inside the data, breaking.

    Parameters
    ----------
    wave
        The system's wave.
    hydro
        Hydro data whose excitation the wave drives, or ``None``.
    owner
        System name.
    """
    from floatsys.waves import _NP, IrregularWave, RegularWave, _wavenumber

    if isinstance(wave, RegularWave):
        check_regular_period(wave.period, excitation_band(hydro), owner)
        check_breaking(2.0 * wave.amplitude, wave.wavenumber, wave.water_depth, "H", owner)
    elif isinstance(wave, IrregularWave) and wave.Hs is not None and wave.Tp is not None:
        k = float(_wavenumber(_NP, np.float64(2.0 * math.pi / wave.Tp), wave.water_depth,
                              wave.g))
        check_breaking(float(wave.Hs), k, wave.water_depth, "Hs", owner)
