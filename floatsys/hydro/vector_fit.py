"""Pole relocation by vector fitting (Gustavsen & Semlyen 1999) on frequency-domain data.

Given starting poles ``a_n`` and samples ``f(iw_k)``, one iteration solves the linear least
squares ``sum_n c_n / (s - a_n) - f(s) sum_n d_n / (s - a_n) ~ f(s)`` (real and imaginary
parts weighted separately) and moves the poles to the zeros of
``sigma(s) = 1 + sum_n d_n / (s - a_n)``: the eigenvalues of ``diag(a) - 1 d^T`` (the
complex diagonal realisation of the sum). Unstable zeros are reflected. The fit of the residues
is left to the caller (it adds the zero-frequency constraint). Used by
:func:`floatsys.hydro.pairfit.fit_pair` to place the poles where the in-band error of
``B(w)`` and ``A(w) - A_inf`` is smallest, rather than where K(t)'s samples put them.
"""

from __future__ import annotations

import numpy as np

from floatsys.hydro.pencil import basis_freq, complex_residues, conjugate_closed

#: Relocation iterations (the poles of smooth radiation data settle in 2-4).
ITERATIONS = 4


def relocate_poles(
    poles: np.ndarray,
    omega: np.ndarray,
    f: np.ndarray,
    weight_re: np.ndarray,
    weight_im: np.ndarray,
    iterations: int = ITERATIONS,
) -> np.ndarray:
    """Vector-fitting pole relocation.

    Parameters
    ----------
    poles
        Conjugate-closed starting poles (1/s).
    omega
        Frequencies (rad/s) of the samples.
    f
        Complex samples ``f(i omega)`` (here ``B + i w (A - A_inf)``, N s/m or the pair's unit).
    weight_re, weight_im
        Least-squares weights of the real and imaginary parts per frequency (1 / the unit of f).
    iterations
        Number of relocation steps.

    Returns
    -------
    numpy.ndarray
        Stable, conjugate-closed poles (1/s), as many as given. The starting poles come back
        unchanged when a step is singular (too few frequencies for the order).
    """
    p = conjugate_closed(poles)
    n = p.size
    if n == 0 or 2 * omega.size < 2 * n:
        return p
    for _ in range(iterations):
        phi = basis_freq(p, omega)
        fphi = f[:, None] * phi
        lhs = np.vstack([np.hstack([phi.real, -fphi.real]) * weight_re[:, None],
                         np.hstack([phi.imag, -fphi.imag]) * weight_im[:, None]])
        rhs = np.concatenate([f.real * weight_re, f.imag * weight_im])
        x, *_ = np.linalg.lstsq(lhs, rhs, rcond=None)
        if not np.all(np.isfinite(x)):
            break
        ps, rs = complex_residues(p, x[n:])
        z = np.linalg.eigvals(np.diag(ps) - np.ones((ps.size, 1)) @ rs[None, :])
        new = conjugate_closed(z)
        if new.size != n or not np.all(np.isfinite(new)):
            break
        p = new
    return p
