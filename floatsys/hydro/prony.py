"""Per-pair matrix-pencil fits of the radiation impulse responses, assembled into a RadiationFit.

For each DOF pair (i, j), j >= i (K_ji = K_ij reuses the fit), ``K_ij(t)`` is sampled on a
uniform grid and fitted as ``Re sum_k r_k e^{p_k t}`` (stable poles, conjugate pairs, no direct
term) with the matrix-pencil method (Hua & Sarkar 1990). The order grows from 1 until the fit
meets the tolerance or reaches ``max_order`` (the lowest order that meets it is kept).
Narrow poles at the top of the data band (truncation ringing, :func:`band_edge_poles`) are
dropped before the residues are fitted, and noise-level couplings are not fitted at all
(``skip_threshold``).

Tolerance
    The fit quality of a pair is the coefficient of determination R² = 1 - SS_res / SS_tot
    (SS_tot about the mean) of three things: K(t) on the fit grid, B(w) and A(w) - A_inf at the
    data frequencies (the model's ``Re H`` and ``Im H / w``). A pair meets ``tolerance`` when
    ``1 - R²`` of K <= tolerance. B and A - A_inf are reported and used to choose between
    orders when the tolerance is not met, but not required: BEM data carry irregular-frequency
    spikes and are only approximately Kramers-Kronig consistent (the missing tail above
    w_max), which caps their R² whatever the order.

Symmetry
    The fit of pair (i, j) uses the symmetric part (B_ij + B_ji) / 2 (and the same for A);
    the largest asymmetry of the data is reported.
"""

from __future__ import annotations

import time
import warnings
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from floatsys.errors import FitError, FloatsysWarning
from floatsys.hydro.irf import radiation_irf
from floatsys.hydro.statespace import (
    RadiationFit,
    assemble,
    warn_not_passive,
)
from floatsys.hydro.statespace import (
    enforce_passivity as make_passive,
)
from floatsys.reproducible import one_blas_thread

#: Default ``1 - R²`` of K(t) per pair; see fit_radiation's ``tolerance`` for the measurements.
DEFAULT_TOLERANCE = 1e-5
#: |K| envelope below this fraction of the pair's peak ends the automatic fit window.
DECAY_FRACTION = 1e-3
#: A pair's block of Re H may dip this far below zero (relative) and count as passive.
PAIR_PASSIVITY_TOL = 1e-9
#: Diagonal pairs below this fraction of the largest diagonal of the same kind (translation,
#: rotation) are not fitted (unless skip_threshold is lower).
DIAGONAL_SKIP = 1e-3
#: Upper bound of the number of samples of one pair's K(t).
MAX_SAMPLES = 400
#: Width of the top of the data band, relative to w_max, whose narrow resonances are
#: truncation ringing (see :func:`band_edge_poles`); the IRF taper acts on the same width.
EDGE_FRACTION = 0.1
#: Half-width (|Re p|, relative to w_max) below which a resonance there counts as ringing:
#: damping ratio below ~0.2. A hard truncation's ringing decays as 1/t, not exponentially,
#: and the pencil renders it with poles of damping ratio 0.1-0.2 (the example buoy's data,
#: truncated at 12 rad/s: -1.65 + 11.5j).
EDGE_WIDTH = 0.2


class FitWarning(FloatsysWarning):
    """A pair did not reach the requested tolerance at max_order (the best order is kept)."""


@dataclass
class PairFit:
    """Result of fitting one K_ij(t)."""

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


def matrix_pencil_poles(
    y: np.ndarray, dt: float, order: int, pencil: int | None = None
) -> np.ndarray:
    """Continuous-time poles of a sampled sum of exponentials (matrix-pencil method).

    Parameters
    ----------
    y
        Samples y(k dt), k = 0..N-1.
    dt
        Sample interval (s).
    order
        Number of exponentials M.
    pencil
        Pencil parameter L (default N // 3).

    Returns
    -------
    numpy.ndarray
        Complex poles p (1/s), ``y(t) ~ sum r e^{p t}``; unstable and Nyquist poles included.
    """
    _, v = _pencil_svd(np.asarray(y, dtype=float), pencil)
    return _poles_from_v(v, dt, order)


def _pencil_svd(y: np.ndarray, pencil: int | None) -> tuple[np.ndarray, np.ndarray]:
    n = y.size
    ell = pencil if pencil is not None else max(2, n // 3)
    rows = n - ell
    idx = np.arange(rows)[:, None] + np.arange(ell + 1)[None, :]
    hankel = y[idx]
    _, s, vh = np.linalg.svd(hankel, full_matrices=False)
    return s, vh.T


def _poles_from_v(v: np.ndarray, dt: float, order: int) -> np.ndarray:
    vm = v[:, :order]
    v1, v2 = vm[:-1], vm[1:]
    z = np.linalg.eigvals(np.linalg.pinv(v1) @ v2)
    z = z[np.abs(z) > 1e-12]
    return np.log(z.astype(complex)) / dt


def _clean_poles(p: np.ndarray, dt: float) -> tuple[np.ndarray, int]:
    """Conjugate-closed stable poles: drop Nyquist (negative real z) poles, reflect unstable."""
    nyq = np.pi / dt
    p = p[np.abs(np.abs(p.imag) - nyq) > 1e-6 * nyq]
    reflected = int(np.sum(p.real >= 0))
    re = -np.abs(p.real)
    re = np.where(re == 0, -1e-6 * np.maximum(np.abs(p), 1e-3), re)
    p = re + 1j * p.imag
    scale = np.maximum(np.abs(p), 1e-300)
    real = p[np.abs(p.imag) <= 1e-9 * scale].real
    upper = p[p.imag > 1e-9 * scale]
    out = np.concatenate([real.astype(complex), upper, np.conj(upper)])
    return out, reflected


def band_edge_poles(poles: np.ndarray, w_max: float) -> np.ndarray:
    """Mask of the poles that model the end of the data band rather than the body.

    A pole ``p = -a + i b`` puts a resonance of half-width ``a`` at ``w = b`` into H(iw).
    When its centre lies in the top :data:`EDGE_FRACTION` of the data band or above
    (``b > (1 - EDGE_FRACTION) w_max``) and it is narrow (``a < EDGE_WIDTH w_max``), it fits
    the ringing that the end of the data (or its taper) leaves in K(t), not a feature of
    B(w) that the data resolve: such poles are lightly damped, force small steps on
    adaptive solvers, and are removed before the residues are fitted. Broad poles near
    ``w_max`` (which shape the high-frequency tail) are kept.

    Parameters
    ----------
    poles
        Complex poles (1/s).
    w_max
        Highest data frequency (rad/s).
    """
    p = np.asarray(poles, dtype=complex)
    return ((np.abs(p.imag) > (1.0 - EDGE_FRACTION) * w_max)
            & (np.abs(p.real) < EDGE_WIDTH * w_max))


def _basis(poles: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Real time-domain basis (columns) for the conjugate-closed pole set."""
    cols = []
    for p in poles:
        if p.imag == 0:
            cols.append(np.exp(p.real * t))
        elif p.imag > 0:
            e = np.exp(p.real * t)
            cols.append(e * np.cos(p.imag * t))
            cols.append(e * np.sin(p.imag * t))
    return np.stack(cols, axis=1) if cols else np.zeros((t.size, 0))


def _basis_freq(poles: np.ndarray, w: np.ndarray) -> np.ndarray:
    """Fourier transforms int_0^inf phi(t) e^{-iwt} dt of the columns of :func:`_basis`."""
    cols = []
    s = 1j * w
    for p in poles:
        if p.imag == 0:
            cols.append(1.0 / (s - p.real))
        elif p.imag > 0:
            a, b = 1.0 / (s - p), 1.0 / (s - np.conj(p))
            cols.append(0.5 * (a + b))
            cols.append((a - b) / 2j)
    return np.stack(cols, axis=1) if cols else np.zeros((w.size, 0), dtype=complex)


def _residues(poles: np.ndarray, coef: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Complex (poles, residues) from real basis coefficients (conjugate-closed)."""
    ps, rs = [], []
    k = 0
    for p in poles:
        if p.imag == 0:
            ps.append(complex(p.real))
            rs.append(complex(coef[k]))
            k += 1
        elif p.imag > 0:
            r = 0.5 * coef[k] - 0.5j * coef[k + 1]
            ps.extend([p, np.conj(p)])
            rs.extend([r, np.conj(r)])
            k += 2
    return np.array(ps, dtype=complex), np.array(rs, dtype=complex)


def _physical_constraints(poles: np.ndarray) -> np.ndarray:
    """Row c with c @ coef = 0 for B(0) = int_0^inf K dt = 0.

    It holds for any radiation kernel (B(w) -> 0 as w -> 0). Without it the sign of the fitted
    damping near w = 0 is arbitrary and the model is not passive there. (K'(0) = 0, which sets
    the sign of the damping far above w_max, is not imposed: it costs one residue, e.g. R² of a
    2.6 m float's heave K at order 4 drops from 0.99977 to 0.99934, and the passivity
    correction handles that band.)
    """
    return _basis_freq(poles, np.zeros(1)).real


def _lstsq_equality(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """argmin ||a x - b|| subject to c x = 0, through the null space of c."""
    _, sv, vh = np.linalg.svd(c)
    rank = int(np.sum(sv > 1e-12 * max(sv.max(), 1e-300)))
    null = vh[rank:].T
    if null.shape[1] == 0:
        return np.zeros(a.shape[1])
    y = np.linalg.lstsq(a @ null, b, rcond=None)[0]
    return null @ y


def _r2(data: np.ndarray, model: np.ndarray) -> float:
    ss_tot = float(np.sum((data - data.mean()) ** 2))
    ss_res = float(np.sum((data - model) ** 2))
    if ss_tot == 0.0:
        return 1.0 if ss_res == 0.0 else -np.inf
    return 1.0 - ss_res / ss_tot


def fit_pair(
    k: np.ndarray,
    dt: float,
    omega: np.ndarray,
    b_data: np.ndarray,
    a_data: np.ndarray,
    *,
    tolerance: float,
    max_order: int,
    refit: str = "time",
    zero_dc: bool = True,
    w_max: float | None = None,
    edge_fallback: bool = True,
) -> PairFit:
    """Fit one impulse response K(t) (samples k at t = n dt) with increasing order.

    Parameters
    ----------
    k
        K(n dt), n = 0..N-1 (N/m, N, N m).
    dt
        Sample interval (s).
    omega, b_data, a_data
        Data frequencies (rad/s), B(w) and A(w) - A_inf of the pair, for the R² of B and A.
    tolerance
        Required 1 - R² of K (see the module docstring).
    max_order
        Largest number of exponentials.
    refit
        ``"time"``: residues by least squares on K(t); ``"joint"``: on K(t) and, with equal
        weight per sample set, on H(iw) = B + i w (A - A_inf).
    zero_dc
        Constrain the residues so that ``int_0^inf K dt = B(0) = 0`` exactly (see
        :func:`_physical_constraints`).
    w_max
        Highest frequency of the data (rad/s): fits without the poles of
        :func:`band_edge_poles` are preferred (the lowest order of those that meets the
        tolerance). None keeps every stable pole.
    edge_fallback
        When no fit without band-edge poles meets the tolerance up to ``max_order``, take the
        lowest order that meets it with them (True), or never use them (False).
    """
    t = dt * np.arange(k.size)
    _, v = _pencil_svd(k, None)
    best: PairFit | None = None
    h_data = b_data + 1j * omega * a_data
    k_norm = np.linalg.norm(k) / np.sqrt(k.size)
    h_norm = np.linalg.norm(h_data) / np.sqrt(max(h_data.size, 1))
    def solve(poles: np.ndarray) -> np.ndarray:
        phi = _basis(poles, t)
        if refit == "joint" and h_norm > 0:
            phw = _basis_freq(poles, omega)
            lhs = np.vstack([phi / k_norm / np.sqrt(k.size),
                             phw.real / h_norm / np.sqrt(omega.size),
                             phw.imag / h_norm / np.sqrt(omega.size)])
            rhs = np.concatenate([k / k_norm / np.sqrt(k.size),
                                  h_data.real / h_norm / np.sqrt(omega.size),
                                  h_data.imag / h_norm / np.sqrt(omega.size)])
        else:
            lhs, rhs = phi, k
        return (_lstsq_equality(lhs, rhs, _physical_constraints(poles)) if zero_dc
                else np.linalg.lstsq(lhs, rhs, rcond=None)[0])

    def candidate(poles: np.ndarray, reflected: int, n_edge: int) -> PairFit:
        coef = solve(poles)
        h_fit = _basis_freq(poles, omega) @ coef
        r2_k = _r2(k, _basis(poles, t) @ coef)
        ps, rs = _residues(poles, coef)
        return PairFit(ps, rs, int(ps.size), r2_k, _r2(b_data, h_fit.real),
                       _r2(a_data, h_fit.imag / omega), (1 - r2_k) <= tolerance, reflected,
                       k.size, n_edge)

    def pencil_candidates(n: int) -> tuple[list[PairFit], list[PairFit]]:
        """Fits of the order-n pencil poles, and of the most energetic n of the 2n-pencil:
        without the band-edge poles, and (where there were any) with them."""
        sets = [(n, n)] + ([(2 * n, n)] if 2 * n <= n_max else [])
        free, with_edge = [], []
        for n_pencil, n_keep in sets:
            poles, reflected = _clean_poles(_poles_from_v(v, dt, n_pencil), dt)
            edge = (band_edge_poles(poles, w_max) if w_max is not None
                    else np.zeros(poles.size, dtype=bool))
            keep_edge = edge_fallback and bool(edge.any())
            for use, out in ((poles[~edge], free), (poles, with_edge if keep_edge else None)):
                if out is None or not use.size:
                    continue
                if n_pencil > n_keep:
                    # over-fit with twice the order, keep the poles that carry most of the
                    # energy (|r|^2 / 2|Re p|, the L2 norm of each mode): better for kernels
                    # with long ringing (multi-column semis) than the first n singular
                    # directions alone
                    use = _most_energetic(use, solve(use), n_keep)
                    if not use.size:
                        continue
                out.append(candidate(use, reflected, int(edge.sum()) if out is free else 0))
        return free, with_edge

    n_max = v.shape[1] - 1
    # lowest order meeting the tolerance without band-edge poles; failing that at every order,
    # the lowest order meeting it with them; failing that, the best score without them
    fallback: PairFit | None = None
    best_edge: PairFit | None = None
    for order in range(1, min(max_order, n_max) + 1):
        free, with_edge = pencil_candidates(order)
        if free:
            cand = max(free, key=lambda c: c.r2_k)
            if cand.converged:
                return cand
            if best is None or _score(cand) < _score(best):
                best = cand
        if with_edge:
            # (only built when edge_fallback is on)
            cand = max(with_edge, key=lambda c: c.r2_k)
            if cand.converged and fallback is None:
                fallback = cand
            if best_edge is None or _score(cand) < _score(best_edge):
                best_edge = cand
    if fallback is not None:
        return fallback
    best = best if best is not None else best_edge
    if best is None:
        raise FitError("matrix pencil found no stable pole for this impulse response")
    return best


def _most_energetic(poles: np.ndarray, coef: np.ndarray, order: int) -> np.ndarray:
    """The conjugate-closed subset of at most ``order`` poles with the largest mode energies."""
    ps, rs = _residues(poles, coef)
    energy = np.abs(rs) ** 2 / (2.0 * np.abs(ps.real))
    kept: list[complex] = []
    count = 0
    for idx in np.argsort(-energy):
        p = ps[idx]
        if p.imag < 0:
            continue
        m = 1 if p.imag == 0 else 2
        if count + m <= order:
            kept.append(p)
            count += m
    arr = np.array(kept, dtype=complex)
    return np.concatenate([arr, np.conj(arr[arr.imag > 0])])


def _score(f: PairFit) -> float:
    return max(1 - f.r2_k, 1 - f.r2_b, 0.1 * (1 - f.r2_a))


@one_blas_thread
def fit_radiation(
    hydro: xr.Dataset,
    *,
    dofs: Sequence[str] | None = None,
    tolerance: float = DEFAULT_TOLERANCE,
    max_order: int = 10,
    t_end: float | None = None,
    dt: float | None = None,
    method: str = "matrix_pencil",
    skip_threshold: float = 5e-2,
    enforce_passivity: bool = True,
    refit: str = "time",
    tail: str = "auto",
) -> RadiationFit:
    """Fit the radiation memory of HydroData with one state-space model (see module docstring).

    Parameters
    ----------
    hydro
        HydroData; ``radiation_damping``, ``added_mass``, ``added_mass_inf`` are used.
    dofs
        DOF labels to include (default: all).
    tolerance
        Required ``1 - R²`` of K(t) per pair (B and A are reported). The default 1e-5 is the
        loosest of 1e-3, 3e-4, 1e-4, 1e-5 that keeps the steady-state RAO of the fitted model
        within 0.5 % of the data's (``FrequencyDomainModel.from_system`` with
        ``radiation="fit"`` vs ``"data"``, i.e. the state-space path's error in steady state)
        on the OES sphere (heave 0.09 % at 1.45 rad/s; coupled surge/heave/pitch 0.09 %),
        the example buoy (surge/heave/pitch 0.37 %, worst surge at T = 8 s) and RM3 heave
        (0.13 %). R² of K is not monotone in the RAO error: the passivity correction can
        move a pair's A(w), B(w) by more than the fit did (sphere surge/pitch at 1e-4: 1.2 %,
        RM3 heave at 1e-4: 0.95 %, buoy surge at 3e-4: 1.5 %; at 1e-3 up to 1.6 % on the
        sphere, 3.6 % on the buoy). Cost at 1e-5 vs 1e-3 (states, fit time on 1 core):
        sphere heave 5 vs 4, sphere s/h/p 41 vs 39, buoy s/h/p 41 vs 30 (0.2 s), RM3 heave
        pair 35 vs 17 (0.3 s), IEA-15 6 DOF 98 vs 95 (0.2 s), RM3 all 12 DOFs 303 vs 183
        (13.5 s vs 2.9 s: its symmetrised damping data are themselves non-passive, -3.6 % at
        2.96 rad/s, so the correction is large and refits follow; pass 1e-3 when only a
        rough model is needed).
    max_order
        Largest number of poles per pair.
    t_end
        Length of the fitted K(t) window (s). Default: per pair, where the |K| envelope falls
        below 1e-3 of its peak (+20 %), at most pi / dw (beyond, the finite frequency step
        aliases K).
    dt
        Sample interval of K(t) (s). Default ``max(pi / (4 w_max), t_end / 400)``, at most
        ``pi / (2 w_max)`` (then the automatic window is 400 samples long).
    method
        ``"matrix_pencil"`` (the only method).
    skip_threshold
        Off-diagonal pairs with ``peak |K_ij| < skip_threshold * sqrt(peak |K_ii| peak |K_jj|)``
        are not fitted (no states), nor diagonal pairs below ``min(skip_threshold, 1e-3)`` of
        the largest diagonal of the same kind (translation / rotation), nor the couplings of a
        skipped diagonal. The default 5e-2 drops BEM noise: couplings that vanish by symmetry
        come out of panel codes at 0.1-2 % (the example buoy's Capytaine data: surge-heave
        0.6 %, heave-pitch 0.4 %, heave-roll 1.7 %), and fitting that noise costs ~10 lightly
        damped poles per pair; physical couplings are of order 10-100 % (surge-pitch 30-90 %,
        RM3 float-spar 50-120 %). Pass a smaller value (e.g. 1e-3) to keep weak real couplings.
        ``report.coupling_ratio`` gives the ratio per pair, ``attrs["skipped_pairs"]`` why each
        pair was skipped.
    enforce_passivity
        Correct a non-passive model by a minimal residue perturbation (FitError if that
        fails); with False, a non-passive model is returned with a PassivityWarning.
    refit
        ``"time"`` or ``"joint"`` (least squares also on B and A - A_inf), see :func:`fit_pair`.
    tail
        High-frequency tail treatment of :func:`floatsys.hydro.irf.radiation_irf`.

    Returns
    -------
    RadiationFit
        With ``report``: Dataset over (influenced_dof, radiating_dof) of ``order``, ``r2_K``,
        ``r2_B``, ``r2_A``, ``stable``, ``passive``, ``skipped``, ``converged``,
        ``reflected_poles``, ``t_fit`` (s, length of the fitted K window), ``coupling_ratio``,
        ``edge_poles`` (band-edge poles dropped, :func:`band_edge_poles`), ``edge_poles_kept``
        (those kept because no fit without them met the tolerance); attrs ``n_states``,
        ``passivity_margin``, ``passivity_iterations``, ``fit_time`` (s), ``tolerance``,
        ``dt`` (s), ``damping_asymmetry_max``, ``irf_report`` (what was done to the data),
        ``skip_threshold``, ``skipped_pairs`` (text: each skipped pair and why).

    Raises
    ------
    FitError
        A bad argument (the message names it), or a model that stays non-passive.
    """
    start_clock = time.perf_counter()
    if not isinstance(hydro, xr.Dataset) or any(
            v not in hydro for v in ("radiation_damping", "added_mass", "added_mass_inf")):
        raise FitError(f"fit_radiation: hydro={_short(hydro)} is not HydroData (an xarray "
                       "Dataset with radiation_damping, added_mass, added_mass_inf)")
    if method != "matrix_pencil":
        raise FitError(f"fit_radiation: method={method!r}; only 'matrix_pencil' is implemented")
    if refit not in ("time", "joint"):
        raise FitError(f"fit_radiation: refit={refit!r}; expected 'time' or 'joint'")
    tolerance = _real("tolerance", tolerance)
    if not (0 < tolerance < 1):
        raise FitError(f"fit_radiation: tolerance={tolerance!r} must be in (0, 1) (it is 1 - R²)")
    if isinstance(max_order, bool) or not isinstance(max_order, (int, np.integer)):
        raise FitError(f"fit_radiation: max_order={_short(max_order)} must be an integer >= 1")
    if max_order < 1:
        raise FitError(f"fit_radiation: max_order={max_order!r} must be >= 1")
    skip_threshold = _real("skip_threshold", skip_threshold)
    if not (0 <= skip_threshold < 1):
        raise FitError(f"fit_radiation: skip_threshold={skip_threshold!r} must be in [0, 1) "
                       "(a fraction of the diagonal kernels' peaks)")
    if not isinstance(enforce_passivity, (bool, np.bool_)):
        raise FitError(f"fit_radiation: enforce_passivity={_short(enforce_passivity)} must be "
                       "True or False")
    for name, value in (("t_end", t_end), ("dt", dt)):
        if value is not None:
            v = _real(name, value)
            if not (np.isfinite(v) and v > 0):
                raise FitError(f"fit_radiation: {name}={value!r} must be a positive finite "
                               "time (s)")
    t_end = None if t_end is None else float(t_end)
    dt = None if dt is None else float(dt)
    all_dofs = [str(d) for d in hydro["influenced_dof"].values]
    if isinstance(dofs, str):
        raise FitError(f"fit_radiation: dofs={dofs!r} must be a sequence of DOF labels, "
                       f"not a string; the data have {all_dofs}")
    dofs = list(all_dofs if dofs is None else dofs)
    if not dofs:
        raise FitError("fit_radiation: dofs is empty; name at least one DOF label")
    unknown = [d for d in dofs if d not in all_dofs]
    if unknown:
        raise FitError(f"fit_radiation: unknown DOFs {unknown}; the data have {all_dofs}")
    sub = hydro.sel(influenced_dof=dofs, radiating_dof=dofs)
    w = np.asarray(sub["omega"].values, dtype=float)
    w_max = float(w[-1])
    dw = float(np.median(np.diff(w))) if w.size > 1 else w_max
    t_cap = np.pi / dw
    t_long_end = t_cap if t_end is None else t_end
    if dt is None:
        dt = max(np.pi / (4.0 * w_max), t_long_end / MAX_SAMPLES)
        if dt > np.pi / (2.0 * w_max) and t_end is None:
            # keep the sampling Nyquist frequency above 2 w_max: shorten the window instead
            dt = np.pi / (2.0 * w_max)
            t_long_end = MAX_SAMPLES * dt
    t_long = dt * np.arange(int(np.floor(t_long_end / dt)) + 1)
    irf = radiation_irf(sub, t_long, tail=tail)
    k_all = irf.values
    b_raw = sub["radiation_damping"].values
    b_all = 0.5 * (b_raw + np.swapaxes(b_raw, 1, 2))
    a_raw = sub["added_mass"].values - sub["added_mass_inf"].values[None]
    a_all = 0.5 * (a_raw + np.swapaxes(a_raw, 1, 2))
    k_all = 0.5 * (k_all + np.swapaxes(k_all, 1, 2))
    b_peak = np.sqrt(np.abs(np.einsum("wii->wi", b_raw)).max(axis=0))
    b_scale = np.outer(b_peak, b_peak)
    asym = np.abs(b_raw - np.swapaxes(b_raw, 1, 2)).max(axis=0)
    asymmetry = float(np.max(np.where(b_scale > 0, asym / np.where(b_scale > 0, b_scale, 1), 0)))
    nd = len(dofs)
    peak = np.abs(k_all).max(axis=0)
    diag = np.diag(peak)
    kinds = ["rotation" if d.rsplit(".", 1)[-1] in ("roll", "pitch", "yaw") else "translation"
             for d in dofs]
    kind_max = {kd: max([diag[i] for i in range(nd) if kinds[i] == kd], default=0.0)
                for kd in set(kinds)}
    fits: dict[tuple[int, int], PairFit] = {}
    windows: dict[tuple[int, int], int] = {}
    skipped = np.ones((nd, nd), dtype=bool)
    ratio = coupling_ratio(peak, kinds)
    diag_threshold = min(skip_threshold, DIAGONAL_SKIP)
    skip_notes: list[str] = []
    # diagonal pairs first: an off-diagonal pair is negligible when one of its diagonals is
    order = [(i, i) for i in range(nd)] + [(i, j) for i in range(nd) for j in range(i + 1, nd)]
    for i, j in order:
        if i == j:
            negligible = diag[i] == 0 or diag[i] <= diag_threshold * kind_max[kinds[i]]
            why = f"{ratio[i, i]:.2g} of the largest {kinds[i]} diagonal <= {diag_threshold:g}"
        elif skipped[i, i] or skipped[j, j]:
            negligible, why = True, "a diagonal is negligible"
        else:
            negligible = peak[i, j] == 0 or ratio[i, j] < skip_threshold
            why = f"coupling {ratio[i, j]:.2g} < {skip_threshold:g}"
        if negligible:
            skip_notes.append(f"{dofs[i]}/{dofs[j]} ({why})")
            continue
        kij = k_all[:, i, j]
        n_use = kij.size
        if t_end is None:
            env = np.abs(kij)
            above = np.flatnonzero(env > DECAY_FRACTION * env.max())
            n_use = min(kij.size, max(int(1.2 * (above[-1] + 1)), 4 * max_order + 8))
        windows[(i, j)] = n_use
        fits[(i, j)] = fit_pair(
            kij[:n_use], dt, w, b_all[:, i, j], a_all[:, i, j],
            tolerance=tolerance, max_order=max_order, refit=refit, w_max=w_max,
        )
        skipped[i, j] = skipped[j, i] = False
    model = assemble(dofs, {p: (f.poles, f.residues) for p, f in fits.items()})
    iterations = 0
    if not model.is_passive:
        if enforce_passivity:
            model, iterations = make_passive(model)
        else:
            warn_not_passive(model)
    if iterations:
        met_before = {p for p, f in fits.items() if f.converged}
        _rescore(fits, model, k_all, dt, w, b_all, a_all, tolerance)
        # pairs that met the tolerance before the passivity correction but not after: refit
        # with a 10x tighter fit tolerance (higher order leaves room for the correction)
        lost = [p for p in met_before if not fits[p].converged and fits[p].order < max_order]
        # first without band-edge poles (unless the pair needed them already); pairs still
        # short after that may use them
        needs_edge = {p for p in lost if np.any(band_edge_poles(fits[p].poles, w_max))}
        for second in (False, True):
            if second:
                lost = [p for p in lost if p not in needs_edge]
                needs_edge = set(lost)
            if not lost:
                break
            for i, j in lost:
                fits[(i, j)] = fit_pair(
                    k_all[:windows[(i, j)], i, j], dt, w, b_all[:, i, j], a_all[:, i, j],
                    tolerance=tolerance / 10, max_order=max_order, refit=refit, w_max=w_max,
                    edge_fallback=(i, j) in needs_edge,
                )
            model = assemble(dofs, {p: (f.poles, f.residues) for p, f in fits.items()})
            more = 0
            if not model.is_passive:
                model, more = make_passive(model)
            iterations += more
            _rescore(fits, model, k_all, dt, w, b_all, a_all, tolerance)
            lost = [p for p in lost if not fits[p].converged]
    if enforce_passivity and iterations and not model.is_passive:
        # the correction stops when its own (refined) grid is passive; the check refines
        # around the new minima and may still find a violation: one more correction round
        model, more = make_passive(model)
        iterations += more
        _rescore(fits, model, k_all, dt, w, b_all, a_all, tolerance)
        if not model.is_passive:
            warn_not_passive(model)
    not_met = [f"{dofs[i]}/{dofs[j]} (1 - R2 of K {1 - f.r2_k:.2g})"
               for (i, j), f in fits.items() if not f.converged]
    if not_met:
        after = " (R2 of the passivity-corrected model)" if iterations else ""
        warnings.warn(
            f"fit_radiation: tolerance {tolerance:g} not met (max_order={max_order}) for "
            + ", ".join(not_met) + f"{after}; the best order was kept",
            FitWarning,
            stacklevel=3,  # the caller, past the one_blas_thread wrapper
        )
    report = _report(dofs, fits, skipped, model, tolerance, iterations, irf)
    report["coupling_ratio"] = (("influenced_dof", "radiating_dof"), ratio, {
        "long_name": "peak |K_ij| / sqrt(peak |K_ii| peak |K_jj|) (diagonal: peak |K_ii| / "
                     "largest peak of the same kind)"})
    report["edge_poles"] = (("influenced_dof", "radiating_dof"), np.array(
        [[fits[(min(a, b), max(a, b))].edge_poles if (min(a, b), max(a, b)) in fits else 0
          for b in range(nd)] for a in range(nd)]),
        {"long_name": "band-edge poles dropped (truncation ringing near w_max)"})
    report["edge_poles_kept"] = (("influenced_dof", "radiating_dof"), np.array(
        [[int(band_edge_poles(fits[(min(a, b), max(a, b))].poles, w_max).sum())
          if (min(a, b), max(a, b)) in fits else 0 for b in range(nd)] for a in range(nd)]),
        {"long_name": "band-edge poles in the fit (no fit without them met the tolerance)"})
    report.attrs["skip_threshold"] = skip_threshold
    report.attrs["skipped_pairs"] = "; ".join(skip_notes)
    report["t_fit"] = (("influenced_dof", "radiating_dof"),
                       np.array([[fits[(min(a, b), max(a, b))].n_samples * dt
                                  if (min(a, b), max(a, b)) in fits else 0.0
                                  for b in range(nd)] for a in range(nd)]),
                       {"units": "s", "long_name": "length of the fitted K(t) window"})
    report.attrs["dt"] = dt
    report.attrs["damping_asymmetry_max"] = asymmetry
    report.attrs["fit_time"] = time.perf_counter() - start_clock
    return model.with_report(report)


def _short(value: object) -> str:
    text = repr(value)
    return text if len(text) <= 40 else text[:37] + "..."


def _real(name: str, value: object) -> float:
    """A real number argument of fit_radiation (FitError naming it otherwise; NaN is kept
    for the range checks, which then fail)."""
    if isinstance(value, (bool, np.bool_)) or not isinstance(value, (int, float, np.number)):
        raise FitError(f"fit_radiation: {name}={_short(value)} must be a real number")
    out = float(value)
    if np.isnan(out):
        raise FitError(f"fit_radiation: {name}=nan is not a number")
    return out


def coupling_ratio(peak: np.ndarray, kinds: Sequence[str]) -> np.ndarray:
    """Relative size of each pair's kernel, the quantity the skip rule compares.

    Parameters
    ----------
    peak
        ``max_t |K_ij(t)|`` per pair (ndof x ndof).
    kinds
        ``"translation"`` or ``"rotation"`` per DOF.

    Returns
    -------
    numpy.ndarray
        Off-diagonal: ``peak_ij / sqrt(peak_ii peak_jj)`` (the correlation-like size of the
        coupling; 0 where a diagonal is 0); diagonal: ``peak_ii`` over the largest diagonal
        peak of the same kind.
    """
    d = np.diag(peak).astype(float)
    scale = np.sqrt(np.outer(d, d))
    out = np.where(scale > 0, peak / np.where(scale > 0, scale, 1.0), 0.0)
    for i, kind in enumerate(kinds):
        top = max(d[k] for k in range(d.size) if kinds[k] == kind)
        out[i, i] = d[i] / top if top > 0 else 0.0
    return out


def _pair_passivity(model: RadiationFit, pairs: list[tuple[int, int]]) -> np.ndarray:
    """Per pair: 2 Re H_ii >= 0, or the 2x2 block [[ii, ij], [ij, jj]] of 2 Re H is PSD."""
    nd = len(model.dofs)
    out = np.ones((nd, nd), dtype=bool)
    if model.n_states == 0:
        return out
    w = model.passivity_grid()
    g = model.frequency_response(w).real
    diag = np.einsum("wii->wi", g)
    top = np.maximum(diag.max(axis=0), 1e-300)
    for i, j in pairs:
        if i == j:
            ok = diag[:, i].min() >= -PAIR_PASSIVITY_TOL * top[i]
        else:
            sc = 1.0 / np.sqrt(np.array([top[i], top[j]]))
            sub = g[:, [i, j]][:, :, [i, j]] * np.outer(sc, sc)[None]
            ok = np.linalg.eigvalsh(sub)[:, 0].min() >= -PAIR_PASSIVITY_TOL
        out[i, j] = out[j, i] = bool(ok)
    return out


def _rescore(
    fits: dict[tuple[int, int], PairFit],
    model: RadiationFit,
    k_all: np.ndarray,
    dt: float,
    w: np.ndarray,
    b_all: np.ndarray,
    a_all: np.ndarray,
    tolerance: float,
) -> None:
    """Recompute the R² (and tolerance flag) of every pair from the final, corrected model."""
    h = model.frequency_response(w)
    n_max = max(f.n_samples for f in fits.values())
    k_model = model.impulse_response(dt * np.arange(n_max))
    for (i, j), f in fits.items():
        n = f.n_samples
        f.r2_k = _r2(k_all[:n, i, j], k_model[:n, i, j])
        f.r2_b = _r2(b_all[:, i, j], h[:, i, j].real)
        f.r2_a = _r2(a_all[:, i, j], h[:, i, j].imag / w)
        f.converged = (1 - f.r2_k) <= tolerance


def _report(
    dofs: list[str],
    fits: dict[tuple[int, int], PairFit],
    skipped: np.ndarray,
    model: RadiationFit,
    tolerance: float,
    iterations: int,
    irf: xr.DataArray,
) -> xr.Dataset:
    nd = len(dofs)
    order = np.zeros((nd, nd), dtype=int)
    r2 = {name: np.full((nd, nd), np.nan) for name in ("r2_K", "r2_B", "r2_A")}
    stable = np.ones((nd, nd), dtype=bool)
    converged = np.ones((nd, nd), dtype=bool)
    reflected = np.zeros((nd, nd), dtype=int)
    for (i, j), f in fits.items():
        for a, b in ((i, j), (j, i)):
            order[a, b] = f.order
            r2["r2_K"][a, b], r2["r2_B"][a, b], r2["r2_A"][a, b] = f.r2_k, f.r2_b, f.r2_a
            stable[a, b] = bool(np.all(f.poles.real < 0))
            converged[a, b] = f.converged
            reflected[a, b] = f.reflected
    passive = _pair_passivity(model, list(fits))
    pair = ("influenced_dof", "radiating_dof")
    ds = xr.Dataset(
        {
            "order": (pair, order, {"long_name": "number of poles"}),
            "r2_K": (pair, r2["r2_K"], {"long_name": "R² of K(t) on the fit window"}),
            "r2_B": (pair, r2["r2_B"], {"long_name": "R² of B(w) at the data frequencies"}),
            "r2_A": (pair, r2["r2_A"], {"long_name": "R² of A(w) - A_inf at the data frequencies"}),
            "stable": (pair, stable),
            "passive": (pair, passive, {"long_name": "Re of the pair's 1x1 or 2x2 block of H "
                                        "is positive semi-definite"}),
            "skipped": (pair, skipped, {"long_name": "negligible pair, not fitted"}),
            "converged": (pair, converged, {"long_name": "tolerance met"}),
            "reflected_poles": (pair, reflected, {"long_name": "unstable poles reflected"}),
        },
        coords={"influenced_dof": dofs, "radiating_dof": dofs},
        attrs={
            "n_states": model.n_states,
            "passivity_margin": model.passivity_margin,
            "passivity_iterations": iterations,
            "tolerance": tolerance,
            "irf_report": irf.attrs.get("report", ""),
        },
    )
    return ds
