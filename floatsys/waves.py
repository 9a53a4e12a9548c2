"""Incident waves: still water, regular, irregular (spectral) and imported elevation series.

Every wave reduces to a set of linear (Airy) components (``docs/architecture.md``, "Waves")::

    eta(x, y, t) = ramp(t) * sum_i a_i cos(w_i t - k_i (x cos b_i + y sin b_i) + phi_i)

with w_i (rad/s), a_i (m), phi_i (rad, phase at the origin), b_i (rad, direction of travel,
0 = towards +x, pi = towards -x: the reference ``beta = +1 / -1``) and k_i from the dispersion
relation w^2 = g k tanh(k h). In the exp(+iwt) convention the complex amplitude of component i at
the origin is a_i e^{i phi_i}, so the excitation force is
``ramp(t) * sum_i Re(X(w_i, b_i) a_i e^{i(w_i t + phi_i)})``.

Conventions of this module (documented choices):

- Ramp: ``ramp(t) = 0.5 (1 - cos(pi t / Tr))`` for 0 <= t < Tr, 0 before t = 0 and 1 after Tr
  (the WEC-Sim / reference cosine ramp, C1-continuous). ``ramp_time=0`` means no ramp. The ramp
  time is fixed when the wave is built (default 3 periods, or 3 peak periods) and is not an ODE
  parameter. Time derivatives (``elevation_rate``, ``acceleration``) include the ramp's own
  derivative, so they are the exact derivatives of ``elevation`` and ``velocity``.
- Kinematics are linear Airy theory. Above the mean water level (z > 0) the value at z = 0 is used
  (no Wheeler stretching); below the sea bed (z < -h) the value at z = -h is used.
- ``acceleration`` is the local (Eulerian) acceleration du/dt at a fixed point, the term linear
  theory keeps.
- Irregular seas: ``n_components`` equal-width frequency bins on [omega_min, omega_max]; in each bin
  the component frequency is drawn uniformly (seeded), which removes the repetition period of an
  equally spaced set; a_i = sqrt(2 S(w_i) dw). Random numbers come from
  ``numpy.random.default_rng(seed)`` in this order: frequency offsets, phases, then (with
  spreading) directions.
- Imported elevation series: the record, minus its mean, is the periodic signal of period N dt
  (N samples); its discrete Fourier series is exact at the sample times. The mean is kept as
  ``mean_level`` (a still-water-level offset, not a wave) and is not part of the components.
- Default g = 9.81 m/s^2, the reference ``IncWave`` default.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass
from functools import cached_property
from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

from floatsys import wave_kernel
from floatsys.errors import ModelError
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
from floatsys.wave_series import ElevationSeries
from floatsys.wave_spectra import (
    _CA,
    _NP,
    DEFAULT_G,
    NEWTON_ITERATIONS,  # noqa: F401  (public constant, kept importable here)
    OWNER,
    _integer,
    _real,
    _sqrt_spectrum,
    _wavenumber,
    direction_from_beta,
    jonswap,
    pierson_moskowitz,
    spectral_moments,
    wavenumber,
)

__all__ = [
    "ElevationSeries",
    "IrregularWave",
    "NoWave",
    "RegularWave",
    "SymbolicComponents",
    "SymbolicWave",
    "Wave",
    "WaveComponents",
    "WaveParameter",
    "direction_from_beta",
    "jonswap",
    "pierson_moskowitz",
    "spectral_moments",
    "wavenumber",
]

DEFAULT_RAMP_PERIODS = 3.0
#: Default irregular band as multiples of the peak frequency w_p = 2 pi / Tp: S_PM(0.4 w_p) is
#: below 1e-21 of the peak and the tail above 5 w_p holds 0.2 % of m0 (0.1 % of Hs).
DEFAULT_BAND = (0.4, 5.0)
#: Band a sea state must keep inside [omega_min, omega_max] for symbolic Tp (sets Tp's bounds):
#: below 0.6 w_p S_PM < 1e-4 of its peak; above 3 w_p lies 1.5 % of m0.
COVERED_BAND = (0.6, 3.0)


# --------------------------------------------------------------------------------------------
# wave types
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class NoWave(Wave):
    """Still water: no components, every kinematic quantity is zero."""

    ramp_time: float = 0.0
    water_depth: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "ramp_time", _real(self.ramp_time, "ramp_time", nonnegative=True))
        object.__setattr__(self, "water_depth", _real(self.water_depth, "water_depth",
                                                      positive=True, allow_inf=True))

    def components(self) -> WaveComponents:
        """Empty component arrays."""
        e = np.zeros(0)
        return WaveComponents(e, e, e, e, e)

    def parameters(self) -> list[WaveParameter]:
        """No parameters."""
        return []

    def symbolic(self, params: Mapping[str, Any] | None = None) -> SymbolicWave:
        """Still water as (zero) CasADi expressions."""
        _resolve(params, [])
        e = ca.DM.zeros(0, 1)
        return self._symbolic_wave(SymbolicComponents(e, e, e, e, e))


@dataclass(frozen=True)
class RegularWave(Wave):
    """A regular (monochromatic) Airy wave, the reference ``IncWave`` Type 1.

    Parameters
    ----------
    amplitude
        Wave amplitude a (m), >= 0 (height H = 2 a).
    period
        Wave period T (s), > 0.
    direction
        Direction of travel (rad): 0 towards +x (reference ``beta = +1``), pi towards -x.
    phase
        Phase at the origin (rad): eta(0, 0, t) = ramp(t) a cos(w t + phase).
    ramp_time
        Ramp length (s); ``None``: 3 periods; 0: no ramp.
    g
        Gravity (m/s^2).
    water_depth
        Depth (m); ``inf`` for deep water.
    """

    amplitude: float
    period: float
    direction: float = 0.0
    phase: float = 0.0
    ramp_time: float | None = None
    g: float = DEFAULT_G
    water_depth: float = math.inf

    def __post_init__(self) -> None:
        object.__setattr__(self, "amplitude", _real(self.amplitude, "amplitude", nonnegative=True))
        object.__setattr__(self, "period", _real(self.period, "period", positive=True))
        object.__setattr__(self, "phase", _real(self.phase, "phase"))
        _common(self, lambda: DEFAULT_RAMP_PERIODS * self.period)

    @property
    def omega(self) -> float:
        """Angular frequency (rad/s)."""
        return 2.0 * math.pi / self.period

    @property
    def wavenumber(self) -> float:
        """Wavenumber (1/m)."""
        return float(_wavenumber(_NP, np.float64(self.omega), self.water_depth, self.g))

    def components(self) -> WaveComponents:
        """One component."""
        return WaveComponents(*(np.array([v]) for v in (
            self.omega, self.amplitude, self.phase, self.direction, self.wavenumber)))

    def parameters(self) -> list[WaveParameter]:
        """``wave.amplitude`` (m), ``wave.period`` (s), ``wave.direction`` (rad)."""
        return [
            WaveParameter("wave.amplitude", self.amplitude, "m", "regular wave amplitude",
                          0.0, math.inf),
            WaveParameter("wave.period", self.period, "s", "regular wave period", 0.0, math.inf),
            WaveParameter("wave.direction", self.direction, "rad",
                          "direction of travel (0 = towards +x)", -2.0 * math.pi, 2.0 * math.pi),
        ]

    def symbolic(self, params: Mapping[str, Any] | None = None) -> SymbolicWave:
        """Kinematics as CasADi expressions of t, position and the parameters.

        The wavenumber follows a symbolic period (unrolled Newton steps in finite depth). The ramp
        time stays the value fixed at construction.
        """
        p = _resolve(params, self.parameters())
        omega = 2.0 * math.pi / p["wave.period"]
        k = _wavenumber(_CA, omega, self.water_depth, self.g)
        one = ca.DM.ones(1, 1)
        comps = SymbolicComponents(omega * one, p["wave.amplitude"] * one, self.phase * one,
                                   p["wave.direction"] * one, k * one)
        return self._symbolic_wave(comps)


def _is_symbolic(value: Any) -> bool:
    return isinstance(value, ca.SX | ca.MX) and bool(ca.symvar(value))


def _spreading_directions(rng: np.random.Generator, n: int, s: float) -> np.ndarray:
    """n angles drawn from D(theta) ~ cos^(2s)(theta / 2) on (-pi, pi] (inverse CDF on a grid)."""
    theta = np.linspace(-math.pi, math.pi, 4097)
    density = np.cos(theta / 2.0) ** (2.0 * s)
    cdf = np.concatenate([[0.0], np.cumsum(0.5 * (density[1:] + density[:-1]) * np.diff(theta))])
    cdf /= cdf[-1]
    return np.interp(rng.random(n), cdf, theta)


@dataclass(frozen=True)
class IrregularWave(Wave):
    """An irregular long-crested (or spread) sea from a spectrum, by random-phase superposition.

    Parameters
    ----------
    Hs
        Significant wave height (m), > 0. Required with a named spectrum; must be ``None`` with a
        callable spectrum (the callable sets the level).
    Tp
        Peak period (s), > 0; same rule as ``Hs``.
    spectrum
        ``"jonswap"``, ``"pm"`` (Pierson-Moskowitz) or a callable ``S(omega)`` returning the
        spectral density (m^2 s/rad) for an array of omega (rad/s).
    gamma
        JONSWAP peak enhancement (-), >= 1 (ignored for ``"pm"``).
    n_components
        Number of components (the reference default 300).
    seed
        Seed of ``numpy.random.default_rng`` (frequency offsets, phases, directions).
    omega_min, omega_max
        Band (rad/s). Defaults 0.4 and 5 times 2 pi / Tp; required with a callable spectrum.
        Resolved at construction, like ``ramp_time``: ``dataclasses.replace(wave, Hs=...)``
        keeps the component frequencies and phases.
    direction
        Mean direction of travel (rad).
    ramp_time
        Ramp length (s); ``None``: 3 peak periods; 0: no ramp.
    g, water_depth
        Gravity (m/s^2) and depth (m, ``inf`` deep).
    spreading
        ``None`` (long-crested) or the exponent s > 0 of a cos^(2s)(theta/2) spreading function;
        each component then gets one random direction drawn from it (single direction per
        frequency, which keeps the sea ergodic without more components).
    """

    Hs: float | None = None
    Tp: float | None = None
    spectrum: str | Callable[[np.ndarray], Any] = "jonswap"
    gamma: float = 3.3
    n_components: int = 300
    seed: int = 0
    omega_min: float | None = None
    omega_max: float | None = None
    direction: float = 0.0
    ramp_time: float | None = None
    g: float = DEFAULT_G
    water_depth: float = math.inf
    spreading: float | None = None

    def __post_init__(self) -> None:
        set_ = object.__setattr__
        named = isinstance(self.spectrum, str)
        if named:
            if self.spectrum not in ("jonswap", "pm"):
                raise ModelError(f"unknown spectrum {self.spectrum!r}; use 'jonswap', 'pm' or a "
                                 "callable S(omega)", owner=OWNER, field="spectrum")
            if self.Hs is None or self.Tp is None:
                raise ModelError("Hs and Tp are required with a named spectrum", owner=OWNER,
                                 field="Hs" if self.Hs is None else "Tp")
            set_(self, "Hs", _real(self.Hs, "Hs", positive=True))
            set_(self, "Tp", _real(self.Tp, "Tp", positive=True))
            if self.spectrum == "jonswap":
                set_(self, "gamma", _real(self.gamma, "gamma", minimum=1.0))
            wp = 2.0 * math.pi / self.Tp
            if self.omega_min is None:
                set_(self, "omega_min", DEFAULT_BAND[0] * wp)
            if self.omega_max is None:
                set_(self, "omega_max", DEFAULT_BAND[1] * wp)
        else:
            if not callable(self.spectrum):
                raise ModelError(f"must be 'jonswap', 'pm' or a callable, got {self.spectrum!r}",
                                 owner=OWNER, field="spectrum")
            for name in ("Hs", "Tp"):
                if getattr(self, name) is not None:
                    raise ModelError("not used with a callable spectrum (the callable sets the "
                                     "sea state); leave it None", owner=OWNER, field=name)
            for name in ("omega_min", "omega_max"):
                if getattr(self, name) is None:
                    raise ModelError("required with a callable spectrum", owner=OWNER, field=name)
        set_(self, "omega_min", _real(self.omega_min, "omega_min", positive=True))
        set_(self, "omega_max", _real(self.omega_max, "omega_max", positive=True))
        if not self.omega_max > self.omega_min:
            raise ModelError(f"must be > omega_min = {self.omega_min}", owner=OWNER,
                             field="omega_max")
        set_(self, "n_components", _integer(self.n_components, "n_components", minimum=1))
        set_(self, "seed", _integer(self.seed, "seed", minimum=0))
        if self.spreading is not None:
            set_(self, "spreading", _real(self.spreading, "spreading", positive=True))
        if named:
            _common(self, lambda: DEFAULT_RAMP_PERIODS * self.Tp)
        else:
            _common(self, lambda: DEFAULT_RAMP_PERIODS * 2.0 * math.pi / self._peak_omega())
            self._user_density()  # a bad callable fails at construction

    def _peak_omega(self) -> float:
        return float(self._grid[0][int(np.argmax(self._user_density()))])

    @classmethod
    def from_spectrum(cls, omega: Any, S: Any, **kwargs: Any) -> IrregularWave:
        """An irregular sea from a tabulated spectrum (linear interpolation of S(omega)).

        Parameters
        ----------
        omega
            Ascending angular frequencies (rad/s), > 0.
        S
            Spectral density (m^2 s/rad), >= 0, same length.
        **kwargs
            Other ``IrregularWave`` arguments; ``omega_min``/``omega_max`` default to the first
            and last table frequency.
        """
        w = np.asarray(omega, dtype=float)
        s = np.asarray(S, dtype=float)
        if w.ndim != 1 or w.size < 2 or not np.all(np.isfinite(w)) or np.any(w <= 0):
            raise ModelError("must be a 1-D array of >= 2 finite frequencies > 0", owner=OWNER,
                             field="omega")
        if np.any(np.diff(w) <= 0):
            raise ModelError("must be strictly ascending", owner=OWNER, field="omega")
        if s.shape != w.shape or not np.all(np.isfinite(s)) or np.any(s < 0):
            raise ModelError("must be finite, >= 0 and the same length as omega", owner=OWNER,
                             field="spectrum")
        kwargs.setdefault("omega_min", float(w[0]))
        kwargs.setdefault("omega_max", float(w[-1]))
        w, s = w.copy(), s.copy()
        w.setflags(write=False)
        s.setflags(write=False)
        return cls(spectrum=_TabulatedSpectrum(w, s), **kwargs)

    @cached_property
    def _grid(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(omega, dw, phase, direction) of the components: the seeded part of the sea."""
        n = self.n_components
        rng = np.random.default_rng(self.seed)
        edges = np.linspace(self.omega_min, self.omega_max, n + 1)
        dw = np.diff(edges)
        omega = edges[:-1] + dw * rng.random(n)
        phase = 2.0 * math.pi * rng.random(n)
        if self.spreading is None:
            direction = np.full(n, self.direction)
        else:
            direction = self.direction + _spreading_directions(rng, n, self.spreading)
        return omega, dw, phase, direction

    def _user_density(self) -> np.ndarray:
        omega = self._grid[0]
        try:
            s = np.asarray(self.spectrum(omega.copy()), dtype=float)
        except Exception as exc:
            raise ModelError(f"the spectrum callable failed: {exc}", owner=OWNER,
                             field="spectrum") from exc
        if s.shape != omega.shape or not np.all(np.isfinite(s)) or np.any(s < 0):
            raise ModelError(f"the spectrum callable must return {omega.size} finite values >= 0 "
                             "for an array of omega", owner=OWNER, field="spectrum")
        return s

    def _gamma(self) -> float:
        return float(self.gamma) if self.spectrum == "jonswap" else 1.0

    def _amplitudes(self, ops: SimpleNamespace, omega: Any, dw: Any, hs: Any, tp: Any) -> Any:
        return ops.sqrt(2.0 * dw) * _sqrt_spectrum(ops, omega, hs, tp, self._gamma())

    def components(self) -> WaveComponents:
        """The seeded components (frequencies fixed by seed and band)."""
        omega, dw, phase, direction = self._grid
        if isinstance(self.spectrum, str):
            amp = self._amplitudes(_NP, omega, dw, self.Hs, self.Tp)
        else:
            amp = np.sqrt(2.0 * self._user_density() * dw)
        k = _wavenumber(_NP, omega, self.water_depth, self.g)
        return WaveComponents(omega.copy(), amp, phase.copy(), direction.copy(), k)

    def parameters(self) -> list[WaveParameter]:
        """``wave.Hs`` (m) and ``wave.Tp`` (s); a callable spectrum: ``wave.scale`` (-).

        Tp's bounds keep [0.6, 3] w_p inside [omega_min, omega_max], where the fixed component
        set still resolves the spectrum (see ``COVERED_BAND``).
        """
        if not isinstance(self.spectrum, str):
            return [WaveParameter("wave.scale", 1.0, "1", "amplitude factor on the spectrum's "
                                  "components", 0.0, math.inf)]
        lo, hi = COVERED_BAND
        return [
            WaveParameter("wave.Hs", self.Hs, "m", "significant wave height", 0.0, math.inf),
            WaveParameter("wave.Tp", self.Tp, "s", "peak period",
                          2.0 * math.pi * hi / self.omega_max, 2.0 * math.pi * lo / self.omega_min),
        ]

    def symbolic(self, params: Mapping[str, Any] | None = None) -> SymbolicWave:
        """Kinematics as CasADi expressions; the frequencies stay fixed, the amplitudes follow
        ``a_i = sqrt(2 S(w_i; Hs, Tp) dw_i)`` (named spectra) or ``scale * a_i``."""
        p = _resolve(params, self.parameters())
        omega, dw, phase, direction = self._grid
        if isinstance(self.spectrum, str):

            def amplitudes(hs: Any, tp: Any) -> Any:
                return self._amplitudes(_CA, _column(omega), _column(dw), hs, tp)

            names, args = ("Hs", "Tp"), (p["wave.Hs"], p["wave.Tp"])
        else:
            fixed = _column(np.sqrt(2.0 * self._user_density() * dw))

            def amplitudes(scale: Any) -> Any:
                return scale * fixed

            names, args = ("scale",), (p["wave.scale"],)
        if omega.size >= wave_kernel.KERNEL_MIN_COMPONENTS and any(
                isinstance(v, ca.SX | ca.MX) for v in args):
            # one call node for the n amplitudes (parameter-only: evaluated once per run)
            amp = wave_kernel.amplitude_function(amplitudes, names)(*args)
        else:
            amp = amplitudes(*args)
        k = _wavenumber(_NP, omega, self.water_depth, self.g)
        comps = SymbolicComponents(_column(omega), amp, _column(phase), _column(direction),
                                   _column(k))
        return self._symbolic_wave(comps)


@dataclass(frozen=True, eq=False)
class _TabulatedSpectrum:
    """S(omega) by linear interpolation of a table, 0 outside it."""

    omega: np.ndarray
    S: np.ndarray

    def __call__(self, omega: np.ndarray) -> np.ndarray:
        return np.interp(omega, self.omega, self.S, left=0.0, right=0.0)


