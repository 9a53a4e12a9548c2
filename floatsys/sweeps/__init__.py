"""Sea-state and parameter sweeps on Dask: :func:`sweep`, power-matrix and capture-width plots.

The package is named ``sweeps`` so that it never shadows the function ``floatsys.sweep``.
"""

from __future__ import annotations

from floatsys.sweeps.core import sweep
from floatsys.sweeps.plots import plot_capture_width, plot_power_matrix

__all__ = ["plot_capture_width", "plot_power_matrix", "sweep"]
