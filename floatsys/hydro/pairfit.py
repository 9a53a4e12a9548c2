"""One DOF pair's radiation fit: pole candidates, the band rules, the in-band error, the order.

The model of a pair is ``H(s) = sum_k r_k / (s - p_k)`` (stable, conjugate-closed poles, no
direct term), fitted so that ``H(iw) ~ B(w) + i w (A(w) - A_inf)`` in the band the data
resolve. Its quality is the **in-band error**: ``max |B_fit - B| / b_scale`` and
``max |A_fit - A| / a_scale`` over the data frequencies ``band_low <= w <= band`` (the
scales are the pair's size, see :func:`floatsys.hydro.prony.fit_radiation`); the pair meets
``tolerance`` when both are at or below it.

Poles
    Candidates come from the matrix pencil of the sampled K(t) (order n, and the n most
    energetic of the 2n pencil), then moved by vector fitting to minimise the in-band error
    (:mod:`floatsys.hydro.vector_fit`). Only poles the data can show are admitted
    (:func:`admissible_poles`): resonances at or below the data band ``w_data`` whose
    half-width is at least half the local frequency step. Narrow resonances in the top of
    the data band (:func:`band_edge_poles`) are used only when no fit without them meets the
    tolerance. The order grows from 1 until a fit meets the tolerance (the lowest such order
    is kept) or reaches ``max_order`` (the best fit is kept and not flagged as met).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from floatsys.errors import FitError
from floatsys.hydro.pencil import (
    basis,
    basis_freq,
    clean_poles,
    complex_residues,
    lstsq_constrained,
    lstsq_equality,
    most_energetic,
    pencil_svd,
    poles_from_v,
    r_squared,
    zero_dc_row,
)
from floatsys.hydro.vector_fit import relocate_poles

#: Width of the top of the data band, relative to its end, where the BEM data end
#: (truncation ringing of K, irregular frequencies): the in-band error is measured below it,
#: and narrow resonances in it are dropped when the tolerance allows (band_edge_poles).
EDGE_FRACTION = 0.1
#: Half-width (|Re p|, relative to w_data) below which a resonance in the top of the band
#: counts as ringing: damping ratio below ~0.2. A hard truncation's ringing decays as 1/t,
#: and the pencil renders it with poles of damping ratio 0.1-0.2 (the example buoy's data,
#: truncated at 12 rad/s: -1.65 + 11.5j).
EDGE_WIDTH = 0.2
#: A resonance narrower than this fraction of the local data frequency step (half-width
#: |Re p|) is not resolved by the data: not admitted.
RESOLUTION = 0.5
#: Least-squares weight of the data above the error band (relative to 1 in the band): they
#: keep the fit's tail sensible without letting noise there drive it.
OUT_OF_BAND_WEIGHT = 0.3


@dataclass
class PairFit:
    """Result of fitting one pair (see the module docstring for the error measures)."""

    poles: np.ndarray
    residues: np.ndarray
    order: int
    r2_k: float
    r2_b: float
    r2_a: float
    converged: bool
    reflected: int
    n_samples: int = 0
    edge_poles: int = 0
    err_b: float = np.nan
    err_a: float = np.nan
    #: order and in-band error of the unreduced fit: every stable pencil pole at max_order
    ref_order: int = 0
    ref_error: float = np.nan

    @property
    def error(self) -> float:
        """The in-band error: the larger of err_b and err_a."""
        return float(max(self.err_b, self.err_a))


def band_edge_poles(poles: np.ndarray, w_max: float) -> np.ndarray:
    """Mask of the poles that model the end of the data band rather than the body.

    A pole ``p = -a + i b`` puts a resonance of half-width ``a`` at ``w = b`` into H(iw).
    When its centre lies in the top :data:`EDGE_FRACTION` of the data band or above
    (``b > (1 - EDGE_FRACTION) w_max``) and it is narrow (``a < EDGE_WIDTH w_max``), it fits
    the ringing that the end of the data (or its taper) leaves in K(t), not a feature of
    B(w) that the data resolve. Broad poles near ``w_max`` are kept.

    Parameters
    ----------
    poles
        Complex poles (1/s).
    w_max
        End of the data band (rad/s).
    """
    p = np.asarray(poles, dtype=complex)
    return ((np.abs(p.imag) > (1.0 - EDGE_FRACTION) * w_max)
            & (np.abs(p.real) < EDGE_WIDTH * w_max))


def admissible_poles(poles: np.ndarray, omega: np.ndarray, w_data: float) -> np.ndarray:
    """Mask of the poles the data can show.

    A resonance (complex pole ``-a + i b``) is admitted when ``b <= w_data`` (no resonance
    above the data band) and its half-width ``a`` is at least :data:`RESOLUTION` times the
    data's frequency step near ``b`` (a narrower peak falls between the data points: the
    data do not show it, and it forces small steps on adaptive solvers). No pole, real or
    complex, faster than the last data frequency (``|p| <= omega[-1]``) is admitted.

    Parameters
    ----------
    poles
        Complex poles (1/s).
    omega
        Data frequencies (rad/s), ascending.
    w_data
        End of the band the data resolve (rad/s).
    """
    p = np.asarray(poles, dtype=complex)
    im = np.abs(p.imag)
    resonance = im > 1e-9 * np.maximum(np.abs(p), 1e-300)
    w = np.asarray(omega, dtype=float)
    step = np.gradient(w) if w.size > 1 else np.array([np.inf])
    local = np.interp(im, w, step) if w.size > 1 else np.full(im.shape, np.inf)
    resolved = np.abs(p.real) >= RESOLUTION * local
    return (np.abs(p) <= w[-1]) & (~resonance | ((im <= w_data) & resolved))


#: Frequencies of the per-pair passivity constraint (log grid, plus the poles' frequencies).
PASSIVE_GRID_POINTS = 120


def passive_rows(poles: np.ndarray, omega: np.ndarray) -> np.ndarray:
    """Rows g with ``g @ coef = Re H(iw)`` on a log grid from 1/10 of the slowest pole (or
    data frequency) to 100 times the fastest, and at each resonance's frequency (+-1 %)."""
    mag = np.abs(poles)
    lo = 0.1 * max(min(float(mag.min()), float(omega[0])), 1e-6)
    hi = 100.0 * max(float(mag.max()), float(omega[-1]))
    res = np.abs(poles.imag[poles.imag > 0])
    w = np.unique(np.concatenate([np.geomspace(lo, hi, PASSIVE_GRID_POINTS), res,
                                  0.99 * res, 1.01 * res]))
    return basis_freq(poles, w).real


def _band_errors(h: np.ndarray, omega: np.ndarray, in_band: np.ndarray, b: np.ndarray,
                 a: np.ndarray, b_scale: float, a_scale: float) -> tuple[float, float]:
    """Largest in-band errors of B and A - A_inf relative to their scales."""
    if not np.any(in_band):
        return 0.0, 0.0
    err_b = float(np.abs(h.real - b)[in_band].max()) / b_scale
    pos = in_band & (omega > 0)
    err_a = (float(np.abs(h.imag[pos] / omega[pos] - a[pos]).max()) / a_scale
             if np.any(pos) else 0.0)
    return err_b, err_a


def _solver(k: np.ndarray, t: np.ndarray, w: np.ndarray, b_data: np.ndarray,
            a_data: np.ndarray, in_band: np.ndarray, weight: np.ndarray, sb: float, sa: float,
            refit: str, zero_dc: bool, passive: bool, tolerance: float) -> tuple:
    """The residue fit of a pole set (``solve``) and the scored fit (``candidate``)."""
    wu, bu, au = w, b_data, a_data
    safe_w = np.where(wu > 0, wu, np.inf)
    h_data = bu + 1j * wu * au
    k_norm = np.linalg.norm(k) / np.sqrt(k.size)
    h_norm = np.linalg.norm(h_data) / np.sqrt(max(h_data.size, 1))

    def solve(poles: np.ndarray) -> np.ndarray:
        phw = basis_freq(poles, wu)
        if refit == "band":
            lhs = np.vstack([phw.real * (weight / sb)[:, None],
                             phw.imag * (weight / (sa * safe_w))[:, None]])
            rhs = np.concatenate([bu * weight / sb, np.where(wu > 0, au, 0.0) * weight / sa])
        elif refit == "joint" and h_norm > 0:
            phi = basis(poles, t)
            lhs = np.vstack([phi / k_norm / np.sqrt(k.size),
                             phw.real / h_norm / np.sqrt(wu.size),
                             phw.imag / h_norm / np.sqrt(wu.size)])
            rhs = np.concatenate([k / k_norm / np.sqrt(k.size),
                                  h_data.real / h_norm / np.sqrt(wu.size),
                                  h_data.imag / h_norm / np.sqrt(wu.size)])
        else:
            lhs, rhs = basis(poles, t), k
        eq = zero_dc_row(poles) if zero_dc else np.zeros((1, lhs.shape[1]))
        x = (lstsq_equality(lhs, rhs, eq) if zero_dc
             else np.linalg.lstsq(lhs, rhs, rcond=None)[0])
        if passive:
            g = passive_rows(poles, w)
            re_h = g @ x
            if re_h.min() < -1e-9 * max(float(np.abs(re_h).max()), 1e-300):
                xc = lstsq_constrained(lhs, rhs, eq, g, np.zeros(g.shape[0]))
                if xc is not None:
                    return xc
        return x

    def candidate(poles: np.ndarray, reflected: int, n_edge: int) -> PairFit:
        coef = solve(poles)
        h_fit = basis_freq(poles, w) @ coef
        err_b, err_a = _band_errors(h_fit, w, in_band, b_data, a_data, sb, sa)
        r2_k = r_squared(k, basis(poles, t) @ coef)
        pos = w > 0
        ps, rs = complex_residues(poles, coef)
        return PairFit(ps, rs, int(ps.size), r2_k, r_squared(b_data, h_fit.real),
                       r_squared(a_data[pos], h_fit.imag[pos] / w[pos]),
                       max(err_b, err_a) <= tolerance, reflected, k.size, n_edge,
                       err_b, err_a)

    return solve, candidate


def _search(candidates: Callable[[int], tuple[list[PairFit], list[PairFit]]],
            n_orders: int) -> PairFit | None:
    """The lowest order whose best candidate without band-edge poles meets the tolerance;
    failing that, the lowest that meets it with them; failing that, the smallest error."""
    best: PairFit | None = None
    fallback: PairFit | None = None
    best_edge: PairFit | None = None
    for order in range(1, n_orders + 1):
        free, with_edge = candidates(order)
        if free:
            cand = min(free, key=lambda c: c.error)
            if cand.converged:
                return cand
            if best is None or cand.error < best.error:
                best = cand
        if with_edge:
            cand = min(with_edge, key=lambda c: c.error)
            if cand.converged and fallback is None:
                fallback = cand
            if best_edge is None or cand.error < best_edge.error:
                best_edge = cand
    return fallback if fallback is not None else (best if best is not None else best_edge)


def fit_pair(
    k: np.ndarray,
    dt: float,
    omega: np.ndarray,
    b_data: np.ndarray,
    a_data: np.ndarray,
    *,
    tolerance: float,
    max_order: int,
    refit: str = "band",
    zero_dc: bool = True,
    w_max: float | None = None,
    edge_fallback: bool = True,
    band: float | None = None,
    band_low: float = 0.0,
    b_scale: float | None = None,
    a_scale: float | None = None,
    relocate: bool = True,
    passive: bool = False,
    pencil_v: np.ndarray | None = None,
) -> PairFit:
    """Fit one pair at the lowest order that meets the in-band tolerance.

    Parameters
    ----------
    k
        K(n dt), n = 0..N-1 (N/m, N, N m): the source of the pencil's poles.
    dt
        Sample interval (s).
    omega, b_data, a_data
        Data frequencies (rad/s), B(w) and A(w) - A_inf of the pair.
    tolerance
        Largest in-band error (relative, see the module docstring).
    max_order
        Largest number of poles.
    refit
        How the residues are fitted to the chosen poles: ``"band"`` (least squares on B and
        A - A_inf, scaled as the error, weight 1 in the band and :data:`OUT_OF_BAND_WEIGHT`
        above), ``"time"`` (on K(t)) or ``"joint"`` (K(t) and H(iw), equal weights).
    zero_dc
        Constrain ``int_0^inf K dt = B(0) = 0`` exactly.
    w_max
        End of the data band the fit trusts (rad/s): resonances above it are not admitted
        and narrow ones in its top :data:`EDGE_FRACTION` are dropped when the tolerance
        allows. None: the last data frequency.
    edge_fallback
        When no fit without band-edge poles meets the tolerance, take the lowest order that
        meets it with them (True) or never use them (False).
    band
        Upper end of the error band (rad/s); default ``(1 - EDGE_FRACTION) w_max``.
    band_low
        Lower end of the error band (rad/s).
    b_scale, a_scale
        Scales of the B and A errors (default: the largest |B|, |A - A_inf| in the band).
    relocate
        Move the pencil's poles by vector fitting (:func:`relocate_poles`).
    passive
        Constrain the residues so that ``Re H(iw) >= 0`` on a frequency grid spanning the
        poles (a diagonal pair's own passivity), so the assembled model needs little or no
        correction afterwards (:func:`passive_rows`).
    pencil_v
        The right singular vectors of K's Hankel matrix (:func:`pencil_svd`), when known.
    """
    w = np.asarray(omega, dtype=float)
    w_data = float(w[-1]) if w_max is None else float(w_max)
    w_hi = (1.0 - EDGE_FRACTION) * w_data if band is None else float(band)
    in_band = (w <= w_hi) & (w >= band_low)
    if not np.any(in_band):
        in_band = w <= w_hi if np.any(w <= w_hi) else w <= w[0]
    sb = b_scale if b_scale else max(float(np.abs(b_data[in_band]).max()), 1e-300)
    sa = a_scale if a_scale else max(float(np.abs(a_data[in_band]).max()), 1e-300)
    t = dt * np.arange(k.size)
    v = pencil_svd(k, None)[1] if pencil_v is None else pencil_v
    weight = np.where(in_band, 1.0, OUT_OF_BAND_WEIGHT)
    safe_w = np.where(w > 0, w, np.inf)
    h_data = b_data + 1j * w * a_data
    solve, candidate = _solver(k, t, w, b_data, a_data, in_band, weight, sb, sa, refit,
                               zero_dc, passive, tolerance)

    def relocated(poles: np.ndarray, allow_edge: bool) -> np.ndarray:
        moved = relocate_poles(poles, w, h_data, weight / sb, weight / (sa * safe_w))
        keep = admissible_poles(moved, w, w_data)
        if not allow_edge:
            keep &= ~band_edge_poles(moved, w_data)
        return moved[keep]

    n_max = v.shape[1] - 1

    def candidates(n: int) -> tuple[list[PairFit], list[PairFit]]:
        """Fits of order n without band-edge poles, and (where there were any) with them."""
        sets = [(n, n)] + ([(2 * n, n)] if 2 * n <= n_max else [])
        free: list[PairFit] = []
        with_edge: list[PairFit] = []
        for n_pencil, n_keep in sets:
            poles, reflected = clean_poles(poles_from_v(v, dt, n_pencil), dt)
            poles = poles[admissible_poles(poles, w, w_data)]
            edge = band_edge_poles(poles, w_data)
            keep_edge = edge_fallback and bool(edge.any())
            for use, out in ((poles[~edge], free), (poles, with_edge if keep_edge else None)):
                if out is None or not use.size:
                    continue
                if n_pencil > n_keep:
                    # over-fit with twice the order, keep the poles that carry most of the
                    # energy (|r|^2 / 2|Re p|, the L2 norm of each mode)
                    use = most_energetic(use, solve(use), n_keep)
                    if not use.size:
                        continue
                n_edge = int(edge.sum()) if out is free else 0
                out.append(candidate(use, reflected, n_edge))
                if relocate and refit == "band":
                    moved = relocated(use, out is not free)
                    if moved.size:
                        out.append(candidate(moved, reflected, n_edge))
        return free, with_edge

    n_orders = min(max_order, n_max)
    result = _search(candidates, n_orders)
    if result is None:
        raise FitError("matrix pencil found no stable pole for this impulse response")
    ref_poles, _ = clean_poles(poles_from_v(v, dt, min(max_order, n_max)), dt)
    if ref_poles.size:
        ref = candidate(ref_poles, 0, 0)
        result.ref_order, result.ref_error = ref.order, ref.error
    return result
