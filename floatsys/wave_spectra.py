"""Dispersion relation, wave spectra and the validation helpers of :mod:`floatsys.waves`.

Functions accept numpy arrays or CasADi expressions (``_NP`` / ``_CA`` name the same operations
for both), so one formula serves the numeric and the symbolic wave paths.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from functools import lru_cache
from types import SimpleNamespace
from typing import Any

import casadi as ca
import numpy as np

from floatsys.errors import ModelError

OWNER = "wave"
#: Gravity used when none is given: the reference ``IncWave`` default (m/s^2).
DEFAULT_G = 9.81
#: Newton iterations for the finite-depth dispersion relation. From Guo's initial guess (relative
#: error < 0.8 %) the errors are 2e-5, 2e-10, 4e-16 after 1, 2, 3 steps; 5 is a margin.
NEWTON_ITERATIONS = 5
#: Default ramp length in wave periods (peak periods for irregular seas).

_JONSWAP_SIGMA = (0.07, 0.09)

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

