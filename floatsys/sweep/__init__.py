"""Sea-state and parameter sweeps on Dask: :func:`sweep`, power-matrix and capture-width plots.

``floatsys.sweep`` is both this package and the function: the package module is made callable
so that ``floatsys.sweep(...)`` works even after ``import floatsys.sweep.worker`` (which binds
the package, not the function, to the name ``floatsys.sweep``).
"""

from __future__ import annotations

import sys
import types
from typing import Any

from floatsys.sweep.core import sweep
from floatsys.sweep.plots import plot_capture_width, plot_power_matrix

__all__ = ["plot_capture_width", "plot_power_matrix", "sweep"]


class _CallableModule(types.ModuleType):
    def __call__(self, *args: Any, **kwargs: Any) -> Any:
        return sweep(*args, **kwargs)


sys.modules[__name__].__class__ = _CallableModule
