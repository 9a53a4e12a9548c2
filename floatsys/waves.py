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

import abc
import math
import re
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass
from functools import cached_property, lru_cache
from os import PathLike
from pathlib import Path
from types import SimpleNamespace
from typing import Any, NamedTuple

import casadi as ca
import numpy as np

from floatsys.errors import HydroFileError, MissingHydroFileError, ModelError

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

OWNER = "wave"
#: Gravity used when none is given: the reference ``IncWave`` default (m/s^2).
DEFAULT_G = 9.81
#: Newton iterations for the finite-depth dispersion relation. From Guo's initial guess (relative
#: error < 0.8 %) the errors are 2e-5, 2e-10, 4e-16 after 1, 2, 3 steps; 5 is a margin.
NEWTON_ITERATIONS = 5
#: Default ramp length in wave periods (peak periods for irregular seas).
DEFAULT_RAMP_PERIODS = 3.0
#: Default irregular band as multiples of the peak frequency w_p = 2 pi / Tp: S_PM(0.4 w_p) is
#: below 1e-21 of the peak and the tail above 5 w_p holds 0.2 % of m0 (0.1 % of Hs).
DEFAULT_BAND = (0.4, 5.0)
#: Band a sea state must keep inside [omega_min, omega_max] for symbolic Tp (sets Tp's bounds):
#: below 0.6 w_p S_PM < 1e-4 of its peak; above 3 w_p lies 1.5 % of m0.
COVERED_BAND = (0.6, 3.0)
_JONSWAP_SIGMA = (0.07, 0.09)
#: Elements per temporary array in the numeric component sums (bounds memory use).
_CHUNK_ELEMENTS = 2_000_000

_NP = SimpleNamespace(
    exp=np.exp, expm1=np.expm1, cos=np.cos, sin=np.sin, sqrt=np.sqrt, tanh=np.tanh, log=np.log,
    sign=np.sign, fmin=np.minimum, fmax=np.maximum,
)
_CA = SimpleNamespace(
    exp=ca.exp, expm1=ca.expm1, cos=ca.cos, sin=ca.sin, sqrt=ca.sqrt, tanh=ca.tanh, log=ca.log,
    sign=ca.sign, fmin=ca.fmin, fmax=ca.fmax,
)

_CASADI_TYPES = (ca.SX, ca.MX, ca.DM)


def _is_casadi(*values: Any) -> bool:
    return any(isinstance(v, _CASADI_TYPES) for v in values)


# --------------------------------------------------------------------------------------------
# validation
# --------------------------------------------------------------------------------------------


def _real(
    value: Any,
    field: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
    minimum: float | None = None,
    allow_inf: bool = False,
) -> float:
    if isinstance(value, bool) or not isinstance(value, int | float | np.integer | np.floating):
        raise ModelError(f"must be a real number, got {value!r}", owner=OWNER, field=field)
    v = float(value)
    if math.isnan(v) or (math.isinf(v) and not allow_inf):
        raise ModelError(f"must be finite, got {v!r}", owner=OWNER, field=field)
    if positive and not v > 0:
        raise ModelError(f"must be > 0, got {v!r}", owner=OWNER, field=field)
    if nonnegative and not v >= 0:
        raise ModelError(f"must be >= 0, got {v!r}", owner=OWNER, field=field)
    if minimum is not None and not v >= minimum:
        raise ModelError(f"must be >= {minimum}, got {v!r}", owner=OWNER, field=field)
    return v


def _integer(value: Any, field: str, *, minimum: int) -> int:
    if isinstance(value, bool) or not isinstance(value, int | np.integer):
        raise ModelError(f"must be an integer, got {value!r}", owner=OWNER, field=field)
    if value < minimum:
        raise ModelError(f"must be >= {minimum}, got {value!r}", owner=OWNER, field=field)
    return int(value)


def _common(obj: Any, ramp_default: Callable[[], float]) -> None:
    """Validate and normalise the fields every propagating wave has (frozen dataclass)."""
    set_ = object.__setattr__
    set_(obj, "direction", _real(obj.direction, "direction"))
    set_(obj, "g", _real(obj.g, "g", positive=True))
    set_(obj, "water_depth", _real(obj.water_depth, "water_depth", positive=True, allow_inf=True))
    if obj.ramp_time is None:
        set_(obj, "ramp_time", ramp_default())
    else:
        set_(obj, "ramp_time", _real(obj.ramp_time, "ramp_time", nonnegative=True))


# --------------------------------------------------------------------------------------------
# dispersion, spectra
# --------------------------------------------------------------------------------------------


def _wavenumber(ops: SimpleNamespace, omega: Any, water_depth: float, g: float) -> Any:
    if math.isinf(water_depth):
        return omega * omega / g
    h = water_depth
    x2 = omega * omega * h / g  # deep-water k h
    # Guo (2002) explicit approximation, relative error < 0.8 % for all depths.
    y = x2 / (-ops.expm1(-(x2**1.25))) ** 0.4
    for _ in range(NEWTON_ITERATIONS):
        th = ops.tanh(y)
        y = y - (y * th - x2) / (th + y * (1.0 - th * th))
    return y / h


def wavenumber(omega: Any, water_depth: float = math.inf, g: float = DEFAULT_G) -> Any:
    """Wavenumber from the linear dispersion relation ``w^2 = g k tanh(k h)``.

    Parameters
    ----------
    omega
        Angular frequency (rad/s), > 0: numpy array or CasADi expression.
    water_depth
        Depth h (m); ``inf`` for deep water (k = w^2 / g).
    g
        Gravity (m/s^2).

    Returns
    -------
    k (1/m), same kind as ``omega``. Finite depth: Guo's explicit guess and a fixed number of
    Newton steps (so CasADi gets a closed-form expression), relative error ~1e-15.
    """
    h = _real(water_depth, "water_depth", positive=True, allow_inf=True)
    g = _real(g, "g", positive=True)
    if _is_casadi(omega):
        return _wavenumber(_CA, omega, h, g)
    return _wavenumber(_NP, np.asarray(omega, dtype=float), h, g)


@lru_cache(maxsize=32)
def _jonswap_norm(gamma: float) -> float:
    """C(gamma) so that the JONSWAP spectrum has exactly 4 sqrt(m0) = Hs."""
    if gamma == 1.0:
        return 1.0
    from scipy.integrate import quad

    def shape(nu: float) -> float:  # S(w) wp / Hs^2 before normalisation, nu = w / wp
        if nu <= 0.0:
            return 0.0
        sigma = _JONSWAP_SIGMA[0] if nu <= 1.0 else _JONSWAP_SIGMA[1]
        r = math.exp(-((nu - 1.0) ** 2) / (2.0 * sigma * sigma))
        return 5.0 / 16.0 * nu**-5 * math.exp(-1.25 * nu**-4) * gamma**r

    parts = [(0.0, 0.8), (0.8, 1.0), (1.0, 1.3), (1.3, 4.0), (4.0, math.inf)]
    total = sum(quad(shape, a, b, epsabs=0.0, epsrel=1e-13, limit=200)[0] for a, b in parts)
    return 1.0 / (16.0 * total)


def _sqrt_spectrum(
    ops: SimpleNamespace, omega: Any, hs: Any, tp: Any, gamma: float
) -> Any:
    """sqrt(S(w)) of a JONSWAP spectrum (gamma = 1: Pierson-Moskowitz), omega > 0.

    Written as a square root so that amplitudes sqrt(2 S dw) have finite derivatives even where
    S underflows to 0.
    """
    wp = 2.0 * math.pi / tp
    nu = omega / wp
    nu4 = nu**-4
    root = hs * ops.sqrt(5.0 / 16.0 * _jonswap_norm(gamma) / wp) * nu**-2.5 * ops.exp(-0.625 * nu4)
    if gamma != 1.0:
        sigma = 0.5 * (_JONSWAP_SIGMA[0] + _JONSWAP_SIGMA[1]) + 0.5 * (
            _JONSWAP_SIGMA[1] - _JONSWAP_SIGMA[0]
        ) * ops.sign(nu - 1.0)  # 0.07 below the peak, 0.09 above (either at the peak: r = 1)
        r = ops.exp(-((nu - 1.0) ** 2) / (2.0 * sigma * sigma))
        root = root * ops.exp(0.5 * math.log(gamma) * r)
    return root


def _spectrum(omega: Any, hs: Any, tp: Any, gamma: float) -> Any:
    if _is_casadi(omega, hs, tp):
        root = _sqrt_spectrum(_CA, omega, hs, tp, gamma)
        return root * root
    w = np.asarray(omega, dtype=float)
    if np.any(w < 0) or not np.all(np.isfinite(w)):
        raise ModelError("frequencies must be finite and >= 0", owner=OWNER, field="omega")
    hs = _real(hs, "Hs", nonnegative=True)
    tp = _real(tp, "Tp", positive=True)
    safe = np.where(w > 0, w, 1.0)
    root = _sqrt_spectrum(_NP, safe, hs, tp, gamma)
    return np.where(w > 0, root * root, 0.0)


def pierson_moskowitz(omega: Any, Hs: Any, Tp: Any) -> Any:
    """Pierson-Moskowitz spectrum in terms of Hs and Tp.

    ``S(w) = 5/16 Hs^2 wp^4 w^-5 exp(-5/4 (wp/w)^4)``, wp = 2 pi / Tp, so 4 sqrt(m0) = Hs exactly
    and the peak is at wp.

    Parameters
    ----------
    omega
        Angular frequency (rad/s), >= 0 (S(0) = 0); numpy array or CasADi expression (> 0).
    Hs
        Significant wave height (m), >= 0; a number or a CasADi expression.
    Tp
        Peak period (s), > 0; a number or a CasADi expression.

    Returns
    -------
    S (m^2 s/rad), same kind as the inputs.
    """
    return _spectrum(omega, Hs, Tp, 1.0)


def jonswap(omega: Any, Hs: Any, Tp: Any, gamma: float = 3.3) -> Any:
    """JONSWAP spectrum: Pierson-Moskowitz times gamma^r, normalised to 4 sqrt(m0) = Hs.

    ``r = exp(-(w - wp)^2 / (2 sigma^2 wp^2))`` with sigma = 0.07 (w <= wp), 0.09 (w > wp). The
    normalisation constant depends on gamma only and is computed by quadrature (exact, not the
    1 - 0.287 ln(gamma) approximation).

    Parameters
    ----------
    omega
        Angular frequency (rad/s), >= 0; numpy array or CasADi expression (> 0).
    Hs, Tp
        Significant wave height (m) and peak period (s); numbers or CasADi expressions.
    gamma
        Peak enhancement factor (-), a number >= 1 (1 gives Pierson-Moskowitz).

    Returns
    -------
    S (m^2 s/rad).
    """
    g = _real(gamma, "gamma", minimum=1.0)
    return _spectrum(omega, Hs, Tp, g)


def spectral_moments(omega: Any, S: Any, orders: Sequence[int] = (0, 1, 2, 4)) -> dict[int, float]:
    """Spectral moments ``m_n = integral w^n S(w) dw`` by the trapezoidal rule.

    Parameters
    ----------
    omega
        Ascending angular frequencies (rad/s).
    S
        Spectral density at ``omega`` (m^2 s/rad).
    orders
        Moment orders n.

    Returns
    -------
    ``{n: m_n}`` (m^2 (rad/s)^n). Hs = 4 sqrt(m0), Tm01 = 2 pi m0 / m1, Tz = 2 pi sqrt(m0 / m2).
    """
    w = np.asarray(omega, dtype=float)
    s = np.asarray(S, dtype=float)
    if w.ndim != 1 or s.shape != w.shape or w.size < 2:
        raise ModelError("omega and S must be 1-D arrays of the same length >= 2",
                         owner=OWNER, field="spectrum")
    return {int(n): float(np.trapezoid(w**n * s, w)) for n in orders}


def direction_from_beta(beta: float) -> float:
    """Direction (rad) of the reference toolkit's ``beta``: +1 -> 0 (towards +x), -1 -> pi."""
    if beta == 1:
        return 0.0
    if beta == -1:
        return math.pi
    raise ModelError(f"beta must be +1 or -1, got {beta!r}", owner=OWNER, field="beta")


# --------------------------------------------------------------------------------------------
# components and kinematics kernels (shared by the numpy and CasADi paths)
# --------------------------------------------------------------------------------------------


class WaveComponents(NamedTuple):
    """The linear components of a wave (numpy 1-D arrays of equal length)."""

    omega: np.ndarray  #: angular frequency (rad/s)
    amplitude: np.ndarray  #: amplitude (m)
    phase: np.ndarray  #: phase at the origin (rad)
    direction: np.ndarray  #: direction of travel (rad)
    wavenumber: np.ndarray  #: wavenumber (1/m)

    def spectral_moment(self, n: int = 0) -> float:
        """``sum_i w_i^n a_i^2 / 2`` (m^2 (rad/s)^n): the discrete spectral moment m_n."""
        return float(np.sum(self.omega**n * self.amplitude**2 / 2.0))

    def significant_height(self) -> float:
        """Hs = 4 sqrt(m0) of the components (m)."""
        return 4.0 * math.sqrt(self.spectral_moment(0))


class SymbolicComponents(NamedTuple):
    """Components as CasADi column vectors (numeric ones as ``casadi.DM``)."""

    omega: Any
    amplitude: Any
    phase: Any
    direction: Any
    wavenumber: Any


def _ramp(ops: SimpleNamespace, t: Any, ramp_time: float) -> tuple[Any, Any]:
    """Ramp value and its time derivative; the clip makes one formula valid for all t."""
    if ramp_time == 0.0:
        return 1.0 + 0.0 * t, 0.0 * t
    s = ops.fmin(ops.fmax(t / ramp_time, 0.0), 1.0)
    value = 0.5 * (1.0 - ops.cos(math.pi * s))
    rate = 0.5 * math.pi / ramp_time * ops.sin(math.pi * s)
    return value, rate


def _terms(
    ops: SimpleNamespace, c: Any, t: Any, x: Any, y: Any, z: Any, h: float, kind: str
) -> tuple[Any, ...]:
    """Per-component terms (before the ramp) of a kinematic quantity."""
    cb, sb = ops.cos(c.direction), ops.sin(c.direction)
    theta = c.omega * t - c.wavenumber * (x * cb + y * sb) + c.phase
    if kind == "eta":
        return (c.amplitude * ops.cos(theta),)
    if kind == "eta_t":
        return (-c.amplitude * c.omega * ops.sin(theta),)
    zc = ops.fmin(ops.fmax(z, -h), 0.0)
    ez = ops.exp(c.wavenumber * zc)
    if math.isinf(h):
        fc = fs = ez
    else:
        # cosh(k(z+h))/sinh(kh) and sinh(k(z+h))/sinh(kh) without overflow for large kh
        bottom = ops.exp(-c.wavenumber * (zc + 2.0 * h))
        denom = -ops.expm1(-2.0 * c.wavenumber * h)
        fc, fs = (ez + bottom) / denom, (ez - bottom) / denom
    aw = c.amplitude * c.omega
    if kind == "vel":
        uh = aw * fc * ops.cos(theta)
        return (uh * cb, uh * sb, -aw * fs * ops.sin(theta))
    ah = -aw * c.omega * fc * ops.sin(theta)
    return (ah * cb, ah * sb, -aw * c.omega * fs * ops.cos(theta))


def _numeric_sum(c: WaveComponents, kind: str, t: Any, x: Any, y: Any, z: Any, h: float) -> Any:
    """Sum of the per-component terms over the components, numpy, chunked."""
    arrays = np.broadcast_arrays(*(np.asarray(v, dtype=float) for v in (t, x, y, z)))
    shape = arrays[0].shape
    flat = [a.reshape(-1, 1) for a in arrays]
    m = flat[0].shape[0]
    nout = 1 if kind.startswith("eta") else 3
    out = np.zeros((m, nout))
    n = c.omega.size
    step = max(1, min(n, _CHUNK_ELEMENTS // max(m, 1)))
    for start in range(0, n, step):
        part = WaveComponents(*(v[start : start + step] for v in c))
        terms = _terms(_NP, part, *flat, h, kind)
        for j, term in enumerate(terms):
            out[:, j] += term.sum(axis=1)
    return out[:, 0].reshape(shape) if nout == 1 else out.reshape((*shape, 3))


# --------------------------------------------------------------------------------------------
# parameters and the symbolic wave
# --------------------------------------------------------------------------------------------


@dataclass(frozen=True)
class WaveParameter:
    """A tunable wave parameter, exposed as an ODE/FMU parameter.

    Attributes: ``name`` (e.g. ``"wave.period"``), ``value`` (default), ``unit``,
    ``description``, ``lower`` and ``upper`` (range the wave model is valid for; a bound of 0 on a
    quantity that must be positive is exclusive).
    """

    name: str
    value: float
    unit: str
    description: str
    lower: float
    upper: float


@dataclass(frozen=True, eq=False)
class SymbolicWave:
    """The kinematics of a wave as CasADi expressions (returned by ``Wave.symbolic``).

    ``t``, ``x``, ``y``, ``z`` may be numbers or CasADi scalars; results are CasADi expressions
    (scalars for elevations, 3x1 for velocity and acceleration).
    """

    symbolic_components: SymbolicComponents
    ramp_time: float
    water_depth: float

    def components(self) -> SymbolicComponents:
        """omega, amplitude, phase, direction, wavenumber as CasADi column vectors."""
        return self.symbolic_components

    def _sum(self, kind: str, t: Any, x: Any, y: Any, z: Any) -> list[Any]:
        c = self.symbolic_components
        nout = 1 if kind.startswith("eta") else 3
        if c.omega.shape[0] == 0:
            return [ca.DM(0.0)] * nout
        return [ca.sum1(term) for term in _terms(_CA, c, t, x, y, z, self.water_depth, kind)]

    def ramp(self, t: Any) -> Any:
        """Ramp factor (-)."""
        return _ramp(_CA, t, self.ramp_time)[0]

    def elevation(self, t: Any, x: Any = 0.0, y: Any = 0.0) -> Any:
        """Free-surface elevation (m)."""
        return self.ramp(t) * self._sum("eta", t, x, y, 0.0)[0]

    def elevation_rate(self, t: Any, x: Any = 0.0, y: Any = 0.0) -> Any:
        """d eta / dt (m/s), including the ramp's derivative."""
        r, dr = _ramp(_CA, t, self.ramp_time)
        return dr * self._sum("eta", t, x, y, 0.0)[0] + r * self._sum("eta_t", t, x, y, 0.0)[0]

    def velocity(self, t: Any, x: Any = 0.0, y: Any = 0.0, z: Any = 0.0) -> Any:
        """Fluid velocity (m/s), 3x1."""
        return self.ramp(t) * ca.vertcat(*self._sum("vel", t, x, y, z))

    def acceleration(self, t: Any, x: Any = 0.0, y: Any = 0.0, z: Any = 0.0) -> Any:
        """Local fluid acceleration du/dt (m/s^2), 3x1, including the ramp's derivative."""
        r, dr = _ramp(_CA, t, self.ramp_time)
        vel = ca.vertcat(*self._sum("vel", t, x, y, z))
        acc = ca.vertcat(*self._sum("acc", t, x, y, z))
        return dr * vel + r * acc


def _column(values: np.ndarray) -> ca.DM:
    return ca.DM(np.asarray(values, dtype=float).reshape(-1, 1))


def _resolve(params: Mapping[str, Any] | None, defaults: list[WaveParameter]) -> dict[str, Any]:
    """Parameter values by name: those given in ``params``, the defaults for the others."""
    params = dict(params or {})
    known = {p.name: p.value for p in defaults}
    unknown = sorted(set(params) - set(known))
    if unknown:
        raise ModelError(
            f"unknown wave parameter(s) {', '.join(unknown)}; this wave has "
            f"{', '.join(known) or 'none'}", owner=OWNER, field=unknown[0],
        )
    known.update(params)
    return known


class Wave(abc.ABC):
    """Numpy kinematics shared by every wave type, computed from ``components()``.

    Arguments broadcast against each other (numpy rules); ``velocity`` and ``acceleration``
    append an axis of length 3 (x, y, z components). A new wave type implements
    ``components``, ``parameters`` and ``symbolic`` and has ``ramp_time`` and ``water_depth``.
    """

    ramp_time: float
    water_depth: float

    @abc.abstractmethod
    def components(self) -> WaveComponents:
        """The linear components (numpy arrays)."""

    @abc.abstractmethod
    def parameters(self) -> list[WaveParameter]:
        """The tunable parameters, with their default values."""

    @abc.abstractmethod
    def symbolic(self, params: Mapping[str, Any] | None = None) -> SymbolicWave:
        """The kinematics as CasADi expressions; parameters not in ``params`` keep their value."""

    def ramp(self, t: Any) -> np.ndarray:
        """Ramp factor (-) at times ``t`` (s)."""
        return _ramp(_NP, np.asarray(t, dtype=float), self.ramp_time)[0]

    def elevation(self, t: Any, x: Any = 0.0, y: Any = 0.0) -> np.ndarray:
        """Free-surface elevation (m) at times ``t`` (s) and horizontal positions x, y (m)."""
        t = np.asarray(t, dtype=float)
        return self.ramp(t) * _numeric_sum(self.components(), "eta", t, x, y, 0.0,
                                           self.water_depth)

    def elevation_rate(self, t: Any, x: Any = 0.0, y: Any = 0.0) -> np.ndarray:
        """d eta / dt (m/s), including the ramp's derivative."""
        t = np.asarray(t, dtype=float)
        r, dr = _ramp(_NP, t, self.ramp_time)
        c, h = self.components(), self.water_depth
        return dr * _numeric_sum(c, "eta", t, x, y, 0.0, h) + r * _numeric_sum(
            c, "eta_t", t, x, y, 0.0, h
        )

    def velocity(self, t: Any, x: Any = 0.0, y: Any = 0.0, z: Any = 0.0) -> np.ndarray:
        """Fluid velocity (m/s), shape ``broadcast(t, x, y, z).shape + (3,)``."""
        t = np.asarray(t, dtype=float)
        u = _numeric_sum(self.components(), "vel", t, x, y, z, self.water_depth)
        return self.ramp(t)[..., None] * u

    def acceleration(self, t: Any, x: Any = 0.0, y: Any = 0.0, z: Any = 0.0) -> np.ndarray:
        """Local fluid acceleration du/dt (m/s^2), shape ``... + (3,)``."""
        t = np.asarray(t, dtype=float)
        r, dr = _ramp(_NP, t, self.ramp_time)
        c, h = self.components(), self.water_depth
        vel = _numeric_sum(c, "vel", t, x, y, z, h)
        acc = _numeric_sum(c, "acc", t, x, y, z, h)
        return dr[..., None] * vel + r[..., None] * acc

    def _symbolic_wave(self, comps: SymbolicComponents) -> SymbolicWave:
        return SymbolicWave(comps, self.ramp_time, self.water_depth)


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
            amp = self._amplitudes(_CA, _column(omega), _column(dw), p["wave.Hs"], p["wave.Tp"])
        else:
            amp = p["wave.scale"] * _column(np.sqrt(2.0 * self._user_density() * dw))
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
