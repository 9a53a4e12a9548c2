"""Sweep grids: parsing ``KEY=start:stop:step`` specs, parameter aliases, and the task list.

A grid maps a key to the values it takes. Keys are system parameter names (``wave.Hs``,
``pto.damping``, ``tether.damping`` ...) or the short aliases below; every combination of the
values (times every seed) is one task.

=======  =================  ===============================================
alias    parameter          value conversion
=======  =================  ===============================================
``Hs``   ``wave.Hs``        significant wave height (m), as given
``Tp``   ``wave.Tp``        peak period (s), as given
``H``    ``wave.amplitude`` regular wave height (m): amplitude = H / 2
``T``    ``wave.period``    regular wave period (s), as given
=======  =================  ===============================================
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from floatsys.errors import SweepError
from floatsys.validation import has_bool

#: alias -> (system parameter, factor applied to the grid value)
ALIASES: dict[str, tuple[str, float]] = {
    "Hs": ("wave.Hs", 1.0),
    "Tp": ("wave.Tp", 1.0),
    "H": ("wave.amplitude", 0.5),
    "T": ("wave.period", 1.0),
}
#: Wave kind a model needs for each alias (used to pick ``wave=`` when building a model).
ALIAS_WAVE = {"Hs": "irregular", "Tp": "irregular", "H": "regular", "T": "regular"}
#: Largest number of values one range spec may expand to (guards against a typo in the step).
MAX_VALUES = 10_000


def parameter_of(key: str) -> tuple[str, float]:
    """System parameter name and value factor of a grid key (aliases resolved)."""
    return ALIASES.get(key, (key, 1.0))


def parse_values(key: str, text: str) -> list[float]:
    """Values of one grid spec.

    Parameters
    ----------
    key
        The grid key (for error messages).
    text
        ``start:stop:step`` (inclusive of ``stop`` when it lies on the grid), a comma list
        ``a,b,c`` or a single number.

    Returns
    -------
    list of float
    """
    text = text.strip()
    try:
        if ":" in text:
            parts = [float(s) for s in text.split(":")]
            if len(parts) != 3:
                raise ValueError("expected start:stop:step")
            start, stop, step = parts
            if not all(math.isfinite(v) for v in parts):
                raise ValueError("start, stop and step must be finite")
            if step <= 0 or stop < start:
                raise ValueError("need step > 0 and stop >= start")
            n = math.floor((stop - start) / step * (1 + 1e-12) + 1e-9) + 1
            if n > MAX_VALUES:
                raise ValueError(f"{n} values (more than {MAX_VALUES})")
            return [round(start + i * step, 12) for i in range(n)]
        values = [float(s) for s in text.split(",") if s.strip()]
    except ValueError as exc:
        raise SweepError(f"grid {key}: cannot read {text!r}: {exc}") from None
    if not values:
        raise SweepError(f"grid {key}: no values in {text!r}")
    return values


def parse_grid_specs(specs: Iterable[str]) -> dict[str, list[float]]:
    """``["Hs=1:4:0.5", "Tp=4,6,8"]`` -> ``{"Hs": [...], "Tp": [...]}``."""
    grid: dict[str, list[float]] = {}
    for spec in specs:
        key, sep, text = spec.partition("=")
        key = key.strip()
        if not sep or not key:
            raise SweepError(f"grid: expected KEY=VALUES (e.g. Hs=1:4:0.5), got {spec!r}")
        if key in grid:
            raise SweepError(f"grid {key}: given twice")
        grid[key] = parse_values(key, text)
    return grid


def normalise_grid(grid: Mapping[str, Any]) -> dict[str, np.ndarray]:
    """Check a grid mapping and return ``key -> 1-D float array`` (order kept).

    Raises
    ------
    SweepError
        Empty grid, non-numeric or non-finite values, repeated values, or two keys that name
        the same system parameter.
    """
    if not isinstance(grid, Mapping) or not grid:
        raise SweepError("grid: expected a non-empty mapping key -> values, got "
                         f"{grid!r}")
    out: dict[str, np.ndarray] = {}
    targets: dict[str, str] = {}
    for key, values in grid.items():
        if not isinstance(key, str) or not key:
            raise SweepError(f"grid: keys must be parameter names, got {key!r}")
        if isinstance(values, str):
            arr = np.asarray(parse_values(key, values))
        else:
            if has_bool(values):
                raise SweepError(f"grid {key}: values must be numbers, got the boolean(s) "
                                 f"{values!r}")
            try:
                arr = np.atleast_1d(np.asarray(values, dtype=float))
            except (TypeError, ValueError):
                raise SweepError(f"grid {key}: values must be numbers, got {values!r}") from None
        if arr.ndim != 1 or arr.size == 0:
            raise SweepError(f"grid {key}: expected a non-empty 1-D list of values")
        if not np.all(np.isfinite(arr)):
            raise SweepError(f"grid {key}: values must be finite, got {arr.tolist()}")
        if np.unique(arr).size != arr.size:
            raise SweepError(f"grid {key}: repeated values in {arr.tolist()}")
        name = parameter_of(key)[0]
        if name in targets:
            raise SweepError(f"grid {key}: names the same parameter {name} as {targets[name]}")
        targets[name] = key
        out[key] = arr
    return out


@dataclass(frozen=True)
class Task:
    """One simulation of a sweep.

    Attributes
    ----------
    index
        Position in the grid (one index per grid key, then the seed index).
    key
        Stable identifier (grid values and seed), used to name the saved record.
    parameters
        System parameter overrides (SI).
    seed
        Irregular-wave phase seed.
    build
        Extra model build overrides (e.g. the nominal ``Tp`` of the wave's component band).
    """

    index: tuple[int, ...]
    key: str
    parameters: tuple[tuple[str, float], ...]
    seed: int
    build: tuple[tuple[str, float], ...] = ()


def task_key(values: Sequence[tuple[str, float]], seed: int) -> str:
    """Readable, stable record name: ``Hs=1.5_Tp=8_seed=0`` (repr of the floats)."""
    parts = [f"{k}={float(v)!r}" for k, v in values]
    return "_".join([*parts, f"seed={seed}"]).replace("/", "-")


def make_tasks(grid: Mapping[str, np.ndarray], seeds: Sequence[int],
               build_of: Mapping[str, Mapping[float, tuple[tuple[str, float], ...]]] | None = None
               ) -> list[Task]:
    """Every combination of the grid values and seeds, in C order (last grid key fastest)."""
    keys = list(grid)
    tasks = []
    axes = [range(len(grid[k])) for k in keys] + [range(len(seeds))]
    for idx in itertools.product(*axes):
        vals = [(k, float(grid[k][i])) for k, i in zip(keys, idx[:-1], strict=True)]
        seed = int(seeds[idx[-1]])
        params = []
        build: tuple[tuple[str, float], ...] = ()
        for k, v in vals:
            name, factor = parameter_of(k)
            params.append((name, v * factor))
            if build_of and k in build_of:
                build = build + tuple(build_of[k][v])
        tasks.append(Task(index=tuple(idx), key=task_key(vals, seed), parameters=tuple(params),
                          seed=seed, build=build))
    return tasks


def band_groups(values: Sequence[float], lower_factor: float, upper_factor: float
                ) -> dict[float, float]:
    """Nominal values covering ``values`` when one build covers [lower_factor, upper_factor] x
    its nominal value: value -> nominal of its build (greedy from the smallest value)."""
    out: dict[float, float] = {}
    nominal = None
    for v in sorted(values):
        if nominal is None or v > nominal * upper_factor * (1 + 1e-12):
            nominal = v / lower_factor
        out[v] = nominal
    return out
