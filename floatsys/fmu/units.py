"""SI unit strings -> FMI ``<BaseUnit>`` exponents, for ``<UnitDefinitions>``.

floatsys writes units as short SI strings ("m/s^2", "N s/m", "N m/rad", "W"). FMI tools want each
unit declared with its exponents of the SI base units (kg, m, s, A, K, mol, cd, rad) and a factor.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass

BASE = ("kg", "m", "s", "A", "K", "mol", "cd", "rad")

# atom -> (factor, {base: exponent})
_ATOMS: dict[str, tuple[float, dict[str, int]]] = {
    "kg": (1.0, {"kg": 1}),
    "g": (1e-3, {"kg": 1}),
    "t": (1e3, {"kg": 1}),
    "m": (1.0, {"m": 1}),
    "km": (1e3, {"m": 1}),
    "s": (1.0, {"s": 1}),
    "min": (60.0, {"s": 1}),
    "h": (3600.0, {"s": 1}),
    "A": (1.0, {"A": 1}),
    "K": (1.0, {"K": 1}),
    "mol": (1.0, {"mol": 1}),
    "cd": (1.0, {"cd": 1}),
    "rad": (1.0, {"rad": 1}),
    "deg": (math.pi / 180.0, {"rad": 1}),
    "Hz": (1.0, {"s": -1}),
    "N": (1.0, {"kg": 1, "m": 1, "s": -2}),
    "kN": (1e3, {"kg": 1, "m": 1, "s": -2}),
    "J": (1.0, {"kg": 1, "m": 2, "s": -2}),
    "W": (1.0, {"kg": 1, "m": 2, "s": -3}),
    "kW": (1e3, {"kg": 1, "m": 2, "s": -3}),
    "Pa": (1.0, {"kg": 1, "m": -1, "s": -2}),
    "1": (1.0, {}),
}

_TOKEN = re.compile(r"^([A-Za-z]+|1)(?:\^?(-?\d+))?$")


@dataclass(frozen=True)
class BaseUnit:
    """One FMI unit: its name, factor to SI and base-unit exponents (None: not understood)."""

    name: str
    factor: float
    exponents: dict[str, int] | None


def parse_unit(name: str) -> BaseUnit:
    """Decompose a unit string such as ``"N m s/rad"`` or ``"m/s^2"``.

    Parameters
    ----------
    name
        Unit string: atoms separated by spaces or ``*``, optional integer exponents (``m2``,
        ``s^-1``), at most one ``/`` part after which exponents are negated.

    Returns
    -------
    BaseUnit
        ``exponents`` is None when a token is not a known SI atom (the unit is then declared
        without a ``<BaseUnit>``, which FMI allows).
    """
    parts = name.split("/")
    factor = 1.0
    exps: dict[str, int] = {}
    for k, part in enumerate(parts):
        sign = 1 if k == 0 else -1
        for token in re.split(r"[\s*·]+", part.strip()):
            if not token:
                continue
            m = _TOKEN.match(token)
            if m is None or m.group(1) not in _ATOMS:
                return BaseUnit(name, 1.0, None)
            f, atom = _ATOMS[m.group(1)]
            power = sign * int(m.group(2) or 1)
            factor *= f**power
            for base, e in atom.items():
                exps[base] = exps.get(base, 0) + e * power
    return BaseUnit(name, factor, {b: e for b, e in exps.items() if e != 0})
