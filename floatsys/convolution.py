"""Reference path: radiation memory by direct convolution (the reference ``Mem_Radiation``).

The model is ``system.model(radiation="external")``: its ODE takes the memory integral
``mu(t) = int_0^t K(t - s) v(s) ds`` of the memory-DOF velocities as an input (force ``-mu``).
It is integrated with fixed-step RK4 at the output step ``dt``; the velocities of the accepted
steps are stored and ``mu`` at each RK4 stage is the trapezoidal rule over that history.

RK4 stage treatment (explicit, no extrapolation needed): a stage at ``t_s = t_k + c dt``
(c = 0, 1/2, 1) already has its own state ``x_s`` (from the previous stage) before its
derivative is evaluated, so the trapezoid runs over the stored samples ``v_0 .. v_k`` plus the
stage's own velocity ``v_s`` at ``t_s``:

    mu(t_s) = sum_j w_j K(t_s - t_j) v_j + (c dt / 2) K(0) v_s,

with ``w_j = dt`` inside, ``dt/2`` at ``t_0``, and ``dt/2 + c dt/2`` at ``t_k``. The history part
is one matrix-vector product per step (numpy BLAS); the ``K(0) v_s`` term and the four stages
are one compiled CasADi Function, so the Python loop does two calls per step. The error is
O(dt^2) from the trapezoid, so compare with the state-space path at small ``dt``.

The kernel ``K`` is the radiation impulse response of the system's hydro data
(``floatsys.radiation_irf``) for the memory DOFs, truncated at ``kernel_length`` seconds
(default 60 s, as WEC-Sim's BEMIO default ``radiationIRF(hydro, 60, ...)``; K of the example
buoy and of the OES sphere has decayed to < 1e-3 of K(0) well before 30 s).
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import casadi as ca
import numpy as np

from floatsys.errors import ModelError, SimulationError
from floatsys.solvers import Problem, progress_bar

#: Default kernel truncation (s).
KERNEL_LENGTH = 60.0

#: A kernel callable: times (nt,) -> K (nt, n_mem, n_mem), influenced x radiating.
Kernel = Callable[[np.ndarray], np.ndarray]


def hydro_kernel(hydro: Any, dofs: tuple[str, ...]) -> Kernel:
    """Kernel callable from HydroData: ``floatsys.radiation_irf`` restricted to ``dofs``."""
    from floatsys.hydro.irf import radiation_irf

    labels = [str(v) for v in hydro["influenced_dof"].values]
    missing = [d for d in dofs if d not in labels]
    if missing:
        raise ModelError(f"memory DOFs {missing} are not in the hydro data ({labels[:6]}...)",
                         owner="convolution", field="memory_dofs")

    def kernel(t: np.ndarray) -> np.ndarray:
        k = radiation_irf(hydro, t)
        k = k.sel(influenced_dof=list(dofs), radiating_dof=list(dofs))
        return np.asarray(k.transpose(k.dims[0], "influenced_dof", "radiating_dof").values)

    return kernel


def stage_kernels(kernel: Kernel, dt: float, kernel_length: float) -> np.ndarray:
    """``Kc[c, m] = dt * K(m dt + c dt / 2)`` for c = 0, 1, 2 and lags m = 0 .. W-1.

    Returns
    -------
    numpy.ndarray
        Shape (3, W, n, n), W = round(kernel_length / dt).
    """
    if not kernel_length > 0:
        raise ModelError(f"must be positive, got {kernel_length!r}", owner="simulate",
                         field="kernel_length")
    w = max(1, round(kernel_length / dt))
    t_half = 0.5 * dt * np.arange(2 * w + 1)  # 0, dt/2, ..., W dt
    k = np.asarray(kernel(t_half), dtype=float)
    if k.ndim != 3 or k.shape[0] != t_half.size or k.shape[1] != k.shape[2]:
        raise ModelError(f"kernel returned shape {k.shape}, expected ({t_half.size}, n, n)",
                         owner="convolution", field="kernel")
    kc = np.stack([k[c:c + 2 * w:2] for c in range(3)])  # c: offset c*dt/2
    return dt * kc


def _step_function(model: Any, dt: float, k0: np.ndarray) -> ca.Function:
    """``[w] -> [x_next]``: one RK4 step with the memory stages.

    ``w = [x; t; u; p; vec(H)]`` packed in one vector (one argument conversion per call is
    most of the per-step cost); ``H`` (n, 3) holds the history sums of the three stage times.
    """
    nx, nu, npar = model.x.numel(), model.u.numel(), model.p.numel()
    n = len(model.memory_dofs)
    w = ca.SX.sym("w", nx + 1 + nu + npar + 3 * n)
    x, t = w[:nx], w[nx]
    u, p = w[nx + 1:nx + 1 + nu], w[nx + 1 + nu:nx + 1 + nu + npar]
    h = ca.reshape(w[nx + 1 + nu + npar:], n, 3)
    iv = [int(i) for i in model.memory_velocity_index]
    k0m = ca.DM(k0)

    def mu(xs: ca.SX, c: float, col: int) -> ca.SX:
        return h[:, col] + (c * dt / 2) * ca.mtimes(k0m, xs[iv])

    k1 = model.ode(t, x, u, p, h[:, 0])
    x2 = x + dt / 2 * k1
    k2 = model.ode(t + dt / 2, x2, u, p, mu(x2, 0.5, 1))
    x3 = x + dt / 2 * k2
    k3 = model.ode(t + dt / 2, x3, u, p, mu(x3, 0.5, 1))
    x4 = x + dt * k3
    k4 = model.ode(t + dt, x4, u, p, mu(x4, 1.0, 2))
    # cse: stages 2 and 3 share their time, so their time-only terms are evaluated once
    return ca.Function("rk4_memory_step", [w],
                       [ca.cse(x + dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4))])


def integrate(
    model: Any, problem: Problem, kernel: Kernel, *, kernel_length: float = KERNEL_LENGTH
) -> tuple[np.ndarray, np.ndarray]:
    """Integrate the external-memory model with RK4 and the convolution history.

    Parameters
    ----------
    model
        ``OdeModel`` with ``radiation="external"``.
    problem
        The initial-value problem (its state is the external model's state).
    kernel
        Radiation impulse response, see :data:`Kernel`.
    kernel_length
        Kernel truncation (s).

    Returns
    -------
    states, mu
        States (nx, N + 1) and the memory integral mu (n_mem, N + 1) on the output grid.
    """
    dt, n_steps = problem.dt, problem.n_steps
    iv = np.asarray(model.memory_velocity_index, dtype=int)
    n = iv.size
    kc = stage_kernels(kernel, dt, kernel_length)  # (3, W, n, n), already times dt
    w = kc.shape[1]
    k0 = kc[0, 0] / dt
    # history matrix: H[c*n + i] = sum_{m, j} kc[c, m, i, j] v_{k-m, j}
    kmat = kc.transpose(0, 2, 1, 3).reshape(3 * n, w * n)
    # velocities stored newest-first in a reversed buffer, zero-padded past t_0:
    # hist[n_steps - k + m] = v_{k-m}
    hist = np.zeros((n_steps + 1 + w, n))
    step = _step_function(model, dt, k0)
    out = np.empty((problem.x0.size, n_steps + 1))
    mu_out = np.empty((n, n_steps + 1))
    x = problem.x0.astype(float)
    out[:, 0] = x
    half = np.array([0.0, 0.5, 1.0])

    def history(k: int) -> np.ndarray:
        start = n_steps - k
        hsum = (kmat @ hist[start:start + w].ravel()).reshape(3, n)
        # trapezoid end weights: newest sample (m = 0) and oldest (m = k, t_0)
        v_new = hist[start]
        corr0 = 0.5 * half - (0.5 if k > 0 else 1.0)
        hsum += corr0[:, None] * np.einsum("cij,j->ci", kc[:, 0], v_new)
        if 1 <= k < w:
            hsum -= 0.5 * np.einsum("cij,j->ci", kc[:, k], hist[start + k])
        return hsum.T  # (n, 3)

    bar = progress_bar(n_steps, problem.progress, "convolution")
    try:
        for k in range(n_steps):
            hist[n_steps - k] = x[iv]
            hk = history(k)
            mu_out[:, k] = hk[:, 0]
            packed = np.concatenate([x, problem.t[k:k + 1], problem.u[:, k], problem.p,
                                     hk.ravel(order="F")])
            x = step(packed).full().ravel()
            out[:, k + 1] = x
            if not np.all(np.isfinite(x)):
                raise SimulationError(f"convolution: non-finite state at t = "
                                      f"{problem.t[k + 1]:g} s")
            if k % 1000 == 999:
                bar.update(1000)
        hist[0] = x[iv]
        mu_out[:, n_steps] = history(n_steps)[:, 0]
        bar.update(n_steps % 1000)
    finally:
        bar.close()
    problem.stats.update({"n_steps": n_steps, "kernel_length_s": w * dt, "kernel_samples": w})
    return out, mu_out
