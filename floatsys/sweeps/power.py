"""Wave power flux and capture width of a sweep (deep water).

Irregular sea: ``J = rho g^2 Hs^2 Te / (64 pi)`` (W/m), with the energy period
``Te = 2 pi m_{-1} / m_0`` of the spectrum. For the shapes of :class:`floatsys.IrregularWave`
``Te / Tp`` is a constant of the shape, computed here by quadrature: 0.857 for
Pierson-Moskowitz, 0.903 for JONSWAP with gamma = 3.3 (sigma 0.07 / 0.09).
Regular wave: ``J = rho g^2 H^2 T / (32 pi)``. Capture width ``= P / J`` (m).
"""

from __future__ import annotations

import math
from functools import lru_cache
from typing import Any

import numpy as np


@lru_cache(maxsize=32)
def energy_period_ratio(gamma: float = 1.0) -> float:
    """``Te / Tp`` of a JONSWAP spectrum (gamma = 1: Pierson-Moskowitz).

    Parameters
    ----------
    gamma
        Peak enhancement factor (-), >= 1.
    """
    nu = np.linspace(0.2, 40.0, 400_001)  # omega / omega_p; the tails beyond add < 1e-6
    s = nu**-5.0 * np.exp(-1.25 * nu**-4.0)
    if gamma != 1.0:
        sigma = np.where(nu <= 1.0, 0.07, 0.09)
        s = s * gamma ** np.exp(-((nu - 1.0) ** 2) / (2.0 * sigma**2))
    m0 = np.trapezoid(s, nu)
    m_1 = np.trapezoid(s / nu, nu)
    return float(m_1 / m0)  # Te/Tp = (2 pi m_-1 / m0) / (2 pi / omega_p)


def irregular_power_flux(rho: float, g: float, hs: Any, te: Any) -> Any:
    """Deep-water power flux of an irregular sea (W/m): rho g^2 Hs^2 Te / (64 pi).

    ``hs`` (m) and ``te`` (s) may be floats, arrays or xarray objects (broadcast by name).
    """
    return rho * g**2 * hs**2 * te / (64.0 * math.pi)


def regular_power_flux(rho: float, g: float, height: Any, period: Any) -> Any:
    """Deep-water power flux of a regular wave (W/m): rho g^2 H^2 T / (32 pi)."""
    return rho * g**2 * height**2 * period / (32.0 * math.pi)
