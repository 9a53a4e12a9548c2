"""Imported elevation records as waves: :class:`ElevationSeries` (a discrete Fourier series)."""

from __future__ import annotations

import math
import re
from collections.abc import Mapping
from dataclasses import dataclass
from functools import cached_property
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from floatsys.errors import HydroFileError, MissingHydroFileError, ModelError
from floatsys.wave_kinematics import (
    SymbolicComponents,
    SymbolicWave,
    Wave,
    WaveComponents,
    WaveParameter,
    _column,
    _common,
    _resolve,
)
from floatsys.wave_spectra import _NP, DEFAULT_G, OWNER, _real, _wavenumber

_SPLIT = re.compile(r"[\s,;:]+")


@dataclass(frozen=True, eq=False)
class ElevationSeries(Wave):
    """A measured or generated elevation record at the origin, as a Fourier series.

    Parameters
    ----------
    time
        Equally spaced ascending times (s); the spacing is taken as (t[-1] - t[0]) / (N - 1).
    eta
        Elevation (m) at ``time``.
    direction
        Direction of travel of every component (rad).
    ramp_time
        Extra ramp (s); default 0 (use the record as it is; a record usually carries its own).
    g, water_depth
        Gravity (m/s^2) and depth (m).
    omega_max
        ``None`` (keep all N // 2 components) or a cut-off (rad/s): components above it are
        dropped, so the wave is the low-pass filtered record (no longer exact at the samples).
        Use it to keep only the band the excitation data cover: a 600 s record sampled at
        0.015 s has 20000 components up to 209 rad/s.

    Notes
    -----
    The record minus its mean is extended periodically with period N dt; its N-point discrete
    Fourier series (components at w_j = 2 pi j / (N dt), j = 1..N/2) reproduces the samples to
    rounding error. Between samples it is the trigonometric interpolant; beyond the record it
    repeats. A record whose last sample differs from its first has a jump in that extension,
    which spreads a little energy over all frequencies. The mean is ``mean_level`` and is not a
    component.
    """

    time: Any
    eta: Any
    direction: float = 0.0
    ramp_time: float | None = 0.0
    g: float = DEFAULT_G
    water_depth: float = math.inf
    omega_max: float | None = None

    def __post_init__(self) -> None:
        if self.omega_max is not None:
            object.__setattr__(self, "omega_max", _real(self.omega_max, "omega_max",
                                                        positive=True))
        t = np.array(self.time, dtype=float).reshape(-1) if _arraylike(self.time) else None
        e = np.array(self.eta, dtype=float).reshape(-1) if _arraylike(self.eta) else None
        if t is None or np.ndim(self.time) != 1 or t.size < 2 or not np.all(np.isfinite(t)):
            raise ModelError("must be a 1-D array of >= 2 finite times", owner=OWNER, field="time")
        if e is None or np.ndim(self.eta) != 1 or e.shape != t.shape:
            raise ModelError(f"must be a 1-D array of the same length as time ({t.size})",
                             owner=OWNER, field="eta")
        if not np.all(np.isfinite(e)):
            i = int(np.flatnonzero(~np.isfinite(e))[0])
            raise ModelError(f"sample {i} is not finite", owner=OWNER, field="eta")
        dt = (t[-1] - t[0]) / (t.size - 1)
        if not dt > 0:
            raise ModelError("times must be ascending", owner=OWNER, field="time")
        # times printed with a few decimals are accepted; the samples are taken at t0 + k dt
        off = np.abs(t - (t[0] + dt * np.arange(t.size)))
        if np.max(off) > 1e-3 * dt:
            i = int(np.argmax(off))
            raise ModelError(f"times must be equally spaced (dt = {dt:g} s); sample {i} at "
                             f"t = {t[i]:g} s is off by {off[i]:g} s", owner=OWNER, field="time")
        t.setflags(write=False)
        e.setflags(write=False)
        object.__setattr__(self, "time", t)
        object.__setattr__(self, "eta", e)
        _common(self, lambda: 0.0)

    @classmethod
    def from_file(cls, path: str | PathLike[str], **kwargs: Any) -> ElevationSeries:
        """Read a two-column text file ``t eta`` (separators: spaces, tabs, ``,``, ``;``, ``:``).

        Lines starting with ``#``, ``%`` or ``!`` and blank lines are skipped; one non-numeric
        header line before the data is allowed (HydroChrono's ``eta.txt`` is ``t : eta`` rows).

        Raises
        ------
        MissingHydroFileError
            The file does not exist.
        HydroFileError
            A line does not hold two numbers, or the times are not equally spaced ascending.
        """
        p = Path(path)
        if not p.is_file():
            raise MissingHydroFileError("elevation file does not exist", file=p)
        times: list[float] = []
        values: list[float] = []
        lines: list[int] = []
        header_seen = False
        with p.open(encoding="utf-8", errors="replace") as fh:
            for number, raw in enumerate(fh, start=1):
                text = raw.strip()
                if not text or text[0] in "#%!":
                    continue
                try:
                    nums = [float(f) for f in _SPLIT.split(text) if f]
                except ValueError:
                    if not times and not header_seen:
                        header_seen = True
                        continue
                    raise HydroFileError(f"not a number in {text!r}", file=p, line=number,
                                         field="eta") from None
                if len(nums) != 2:
                    raise HydroFileError(f"expected 2 columns (t, eta), found {len(nums)}",
                                         file=p, line=number, field="eta")
                if not all(math.isfinite(v) for v in nums):
                    raise HydroFileError("value is not finite", file=p, line=number,
                                         field="eta" if math.isfinite(nums[0]) else "time")
                times.append(nums[0])
                values.append(nums[1])
                lines.append(number)
        if len(times) < 2:
            raise HydroFileError("fewer than 2 samples", file=p, field="eta")
        try:
            return cls(np.asarray(times), np.asarray(values), **kwargs)
        except ModelError as exc:
            if exc.field != "time":
                raise
            bad = np.flatnonzero(np.diff(np.asarray(times)) <= 0)
            line = lines[int(bad[0]) + 1] if bad.size else None
            reason = "time does not increase" if bad.size else exc.reason
            raise HydroFileError(reason, file=p, line=line, field="time") from None

    @property
    def dt(self) -> float:
        """Sample spacing (s)."""
        return float((self.time[-1] - self.time[0]) / (self.time.size - 1))

    @property
    def repeat_period(self) -> float:
        """Period of the periodic extension, N dt (s)."""
        return self.time.size * self.dt

    @cached_property
    def mean_level(self) -> float:
        """Mean of the record (m), excluded from the components."""
        return float(np.mean(self.eta))

    @cached_property
    def _components(self) -> WaveComponents:
        n = self.time.size
        spec = np.fft.rfft(self.eta - self.mean_level) / n
        j = np.arange(1, spec.size)
        amp = 2.0 * np.abs(spec[1:])
        if n % 2 == 0:
            amp[-1] *= 0.5  # the Nyquist term appears once in the inverse transform
        omega = 2.0 * math.pi * j / (n * self.dt)
        phase = np.angle(spec[1:]) - omega * self.time[0]
        if self.omega_max is not None:
            keep = omega <= self.omega_max
            omega, amp, phase = omega[keep], amp[keep], phase[keep]
        k = _wavenumber(_NP, omega, self.water_depth, self.g)
        comps = WaveComponents(omega, amp, phase, np.full(omega.size, self.direction), k)
        for v in comps:
            v.setflags(write=False)
        return comps

    def components(self) -> WaveComponents:
        """The Fourier components (N // 2 of them, fewer with ``omega_max``)."""
        return WaveComponents(*(v.copy() for v in self._components))

    def parameters(self) -> list[WaveParameter]:
        """``wave.scale`` (-): a factor on every amplitude."""
        return [WaveParameter("wave.scale", 1.0, "1", "amplitude factor on the imported "
                              "elevation record", 0.0, math.inf)]

    def symbolic(self, params: Mapping[str, Any] | None = None) -> SymbolicWave:
        """Kinematics as CasADi expressions; ``wave.scale`` multiplies the amplitudes."""
        p = _resolve(params, self.parameters())
        c = self._components
        comps = SymbolicComponents(_column(c.omega), p["wave.scale"] * _column(c.amplitude),
                                   _column(c.phase), _column(c.direction), _column(c.wavenumber))
        return self._symbolic_wave(comps)


def _arraylike(value: Any) -> bool:
    try:
        np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        return False
    return True
