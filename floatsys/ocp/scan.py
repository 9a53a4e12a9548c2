"""Global optimum of a constant damping: bracket on a log grid of simulations, refine by Brent.

The mean power of a slack-tethered system is not a smooth, unimodal function of the damping
(the line snaps and goes slack; the two-body example's curve has two peaks), so a gradient
method alone lands in whichever local optimum is nearest its start. Here the power is
evaluated by simulation (:mod:`floatsys.ocp.metered`) on a log grid over the search range,
the grid's best point brackets the optimum with its two neighbours, a fine log grid over that
bracket narrows it (the curve is rough near its peak), and Brent's method
(golden section + parabolic steps, :func:`scipy.optimize.minimize_scalar` ``"bounded"``) on
log b refines it inside the bracket. The returned optimum is the best of ALL evaluations, so
it is never below the grid's best point. An optimum on the edge of the range extends the grid
by a decade (within the bounds) before refining.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np

from floatsys.errors import OCPError

#: Grid points per decade of damping.
POINTS_PER_DECADE = 6
#: Relative resolution of b at which Brent stops (the power error is ~ its square).
REL_TOL = 1e-3
#: Points of the fine grid over the coarse bracket (two coarse steps).
FINE_POINTS = 17
#: Decades the grid may grow past an edge where the optimum sits.
MAX_EXTENSIONS = 2


@dataclass
class ScanResult:
    """Outcome of :func:`bracket_and_refine`.

    Attributes
    ----------
    damping, power
        Every evaluated damping (N s/m, sorted) and its mean power (W).
    grid
        The log-grid points (N s/m), before refinement.
    b_opt, p_opt
        The best evaluation.
    bracket
        ``(b_lo, b_hi)`` (N s/m) of the refinement.
    converged
        Brent met its tolerance inside the bracket (or the optimum is on a bound).
    status
        ``"Brent_Converged"``, ``"Optimum_At_Bound"`` or ``"Brent_Not_Converged"``.
    evaluations
        Number of simulations.
    seconds
        Wall time (s).
    """

    damping: np.ndarray
    power: np.ndarray
    grid: np.ndarray
    b_opt: float
    p_opt: float
    bracket: tuple[float, float]
    converged: bool
    status: str
    evaluations: int
    seconds: float
    notes: list[str] = field(default_factory=list)


def log_grid(lower: float, upper: float, per_decade: int = POINTS_PER_DECADE) -> np.ndarray:
    """A log-spaced grid from ``lower`` to ``upper`` (both > 0, N s/m), ends included."""
    if not (0 < lower < upper and math.isfinite(upper)):
        raise OCPError(f"bounds: a log scan needs 0 < lower < upper < inf, got "
                       f"{lower!r}, {upper!r}")
    n = max(3, math.ceil(per_decade * math.log10(upper / lower)) + 1)
    return np.geomspace(lower, upper, n)


def bracket_and_refine(
    power: Callable[[float], float],
    lower: float,
    upper: float,
    *,
    bounds: tuple[float, float] = (0.0, math.inf),
    per_decade: int = POINTS_PER_DECADE,
    rel_tol: float = REL_TOL,
    progress: Callable[[str], None] | None = None,
) -> ScanResult:
    """Maximise ``power(b)`` over b: log-grid bracket, then Brent on log b in the bracket.

    Parameters
    ----------
    power
        Mean power (W) of a constant damping b (N s/m), e.g. one simulation.
    lower, upper
        The scan range (N s/m, 0 < lower < upper < inf).
    bounds
        The problem's bounds (N s/m): the grid may extend past the scan range up to them.
    per_decade
        Grid points per decade.
    rel_tol
        Relative resolution of the optimal b.
    progress
        Called with one line per evaluation.

    Returns
    -------
    ScanResult
    """
    from scipy.optimize import minimize_scalar

    t0 = time.perf_counter()
    cache: dict[float, float] = {}
    notes: list[str] = []

    def evaluate(b: float) -> float:
        b = float(b)
        if b not in cache:
            value = float(power(b))
            if not math.isfinite(value):
                raise OCPError(f"damping {b:.6g} N s/m: the simulated power is {value!r}")
            cache[b] = value
            if progress is not None:
                best = max(cache.values())
                progress(f"  simulation {len(cache)}: b = {b:.5g} N s/m, P = {value:.6g} W "
                         f"(best {best:.6g} W)")
        return cache[b]

    lo = max(lower, bounds[0]) if bounds[0] > 0 else lower
    hi = min(upper, bounds[1])
    grid = log_grid(lo, hi, per_decade)
    values = np.array([evaluate(b) for b in grid])
    step = grid[1] / grid[0]
    for _ in range(MAX_EXTENSIONS):
        i = int(np.argmax(values))
        if i == grid.size - 1 and grid[-1] * 1.0000001 < bounds[1]:
            new_hi = min(grid[-1] * 10.0, bounds[1])
            extra = grid[-1] * step ** np.arange(1, math.ceil(math.log(new_hi / grid[-1])
                                                              / math.log(step)) + 1)
            extra = np.minimum(extra, new_hi)
            notes.append(f"optimum at the scan's upper edge {grid[-1]:.4g} N s/m: extended "
                         f"to {extra[-1]:.4g}")
        elif i == 0 and grid[0] > max(bounds[0], 0.0) * 1.0000001 and grid[0] > 0:
            new_lo = max(grid[0] / 10.0, bounds[0]) if bounds[0] > 0 else grid[0] / 10.0
            extra = grid[0] / step ** np.arange(1, math.ceil(math.log(grid[0] / new_lo)
                                                             / math.log(step)) + 1)
            extra = np.maximum(extra, new_lo)
            notes.append(f"optimum at the scan's lower edge {grid[0]:.4g} N s/m: extended "
                         f"to {extra[-1]:.4g}")
        else:
            break
        grid = np.unique(np.concatenate([grid, extra]))
        values = np.array([evaluate(b) for b in grid])
    i = int(np.argmax(values))
    b_lo, b_hi = grid[max(i - 1, 0)], grid[min(i + 1, grid.size - 1)]
    if i in (0, grid.size - 1):
        status, converged = "Optimum_At_Bound", True
        notes.append(f"the best point {grid[i]:.4g} N s/m is at the end of the allowed range")
        if i == 0:
            b_lo = grid[0]
        else:
            b_hi = grid[-1]
    if i not in (0, grid.size - 1):
        # the power of a snapping line is rough near its peak (two-body, short window: a local
        # maximum 1.2 % below the best one inside one coarse bracket): a fine grid over the
        # bracket first, Brent between the fine grid's neighbours of its best point
        fine = np.geomspace(b_lo, b_hi, FINE_POINTS)
        fine_values = np.array([evaluate(b) for b in fine])
        j = int(np.argmax(fine_values))
        b_lo, b_hi = fine[max(j - 1, 0)], fine[min(j + 1, fine.size - 1)]
    res = minimize_scalar(lambda u: -evaluate(math.exp(u)),
                          bounds=(math.log(b_lo), math.log(b_hi)), method="bounded",
                          options={"xatol": rel_tol, "maxiter": 60})
    if i not in (0, grid.size - 1):
        converged = bool(res.success)
        status = "Brent_Converged" if converged else "Brent_Not_Converged"
    damping = np.array(sorted(cache))
    power_values = np.array([cache[b] for b in damping])
    j = int(np.argmax(power_values))
    return ScanResult(damping=damping, power=power_values, grid=grid, b_opt=float(damping[j]),
                      p_opt=float(power_values[j]), bracket=(float(b_lo), float(b_hi)),
                      converged=converged, status=status, evaluations=len(cache),
                      seconds=time.perf_counter() - t0, notes=notes)
