"""Force terms as CasADi expressions: weight, hydrostatics, excitation, drag, wind.

Every function returns a 6-vector (force in N, moment in N m) in global axes about the body
reference point, from the symbolic body state: ``position`` is the 6-vector displacement from
the reference position ``x0`` (m, rad; inactive DOFs zero), ``velocity`` its rate. Radiation
memory, connections and user forces are assembled in :mod:`floatsys.system`.

Gravity is counted once: the weight acts at the centre of gravity, whose lever arm turns with the
body, so the weight term carries the gravity part of the restoring moments (``-m g zG`` in
C44/C55, ``m g xG`` in C46, ``m g yG`` in C56). Hydrostatics is the buoyancy part only.
"""

from __future__ import annotations

import math
import warnings
from typing import Any

import casadi as ca
import numpy as np

from floatsys import wave_kernel
from floatsys.bodies import Body
from floatsys.errors import ModelError, ModelWarning
from floatsys.kinematics import rotation_matrix
from floatsys.reproducible import one_blas_thread


def weight(body: Body, position: Any, g: float) -> Any:
    """Weight ``-m g`` (global z) applied at the rotated centre of gravity.

    Parameters
    ----------
    body
        The body.
    position
        6-vector displacement (m, rad).
    g
        Gravity (m/s^2).
    """
    rot = rotation_matrix(position[3], position[4], position[5])
    lever = ca.mtimes(rot, ca.DM(body.xG))
    force = ca.DM([0.0, 0.0, -body.mass * g])
    return ca.vertcat(force, ca.cross(lever, force))


def formula_stiffness(body: Body, rho: float, g: float) -> np.ndarray:
    """Buoyancy restoring matrix of the reference ``F_HydroStatic`` (Newman 1977, p. 293).

    ``C33 = rho g S``, ``C44 = rho g (S22 + V zB)``, ``C55 = rho g (S11 + V zB)``,
    ``C46 = -rho g V xB``, ``C56 = -rho g V yB``. The gravity terms live in :func:`weight`.

    Returns
    -------
    numpy.ndarray
        6 x 6 (N/m, N, N m).
    """
    rg = rho * g
    v = body.displacement
    xb, yb, zb = body.xB
    c = np.zeros((6, 6))
    c[2, 2] = rg * body.S
    c[3, 3] = rg * (body.S22 + v * zb)
    c[4, 4] = rg * (body.S11 + v * zb)
    c[3, 5] = -rg * v * xb
    c[4, 5] = -rg * v * yb
    return c


def buoyancy_force(body: Body, rho: float, g: float, volume: float | None = None) -> np.ndarray:
    """Constant buoyancy at the reference position: ``rho g V`` up at ``xB``, moments ``xB x F``.

    The reference writes the moments with the opposite sign (``-rho g V yB``, ``+rho g V xB``);
    ``r x F`` is used here so that weight and buoyancy balance when ``xG`` and ``xB`` are on one
    vertical (the two agree whenever ``xB`` is on the z axis, as in every reference example).

    Parameters
    ----------
    volume
        Displaced volume (m^3); default ``body.displacement``.

    Returns
    -------
    numpy.ndarray
        6-vector (N, N m).
    """
    v = body.displacement if volume is None else volume
    f = np.array([0.0, 0.0, rho * g * v])
    return np.concatenate([f, np.cross(body.xB, f)])


def matrix_stiffness(body: Body, c_file: np.ndarray, include_gravity: Any, g: float,
                     source: str = "hydro data") -> np.ndarray:
    """Buoyancy-only restoring matrix from a hydro file's ``hydrostatic_stiffness`` block.

    When the file includes the gravity terms (``hydrostatics_include_gravity`` true) they are
    removed (the weight term supplies them, with this body's mass and CG); WAMIT ``.hst`` usually
    excludes them (CG at the origin). ``"unknown"`` is taken as excluded, with a warning.

    Returns
    -------
    numpy.ndarray
        6 x 6 (N/m, N, N m).
    """
    c = np.array(c_file, dtype=float, copy=True)
    if isinstance(include_gravity, str):
        warnings.warn(f"{source}: hydrostatics_include_gravity is {include_gravity!r}; body "
                      f"{body.name!r} takes the hydrostatic matrix as buoyancy only (WAMIT .hst "
                      "convention) and adds gravity through its weight", ModelWarning, stacklevel=3)
        include_gravity = False
    if include_gravity:
        mg = body.mass * g
        xg, yg, zg = body.xG
        c[3, 3] += mg * zg
        c[4, 4] += mg * zg
        c[3, 5] -= mg * xg
        c[4, 5] -= mg * yg
    return c


def drag(body: Body, velocity: Any, fluid_velocity: Any, rho: float) -> Any:
    """Viscous drag ``0.5 rho Cd A |u| u`` per direction (the reference ``F_Drag_Inc``).

    Parameters
    ----------
    velocity
        Body 6-vector velocity.
    fluid_velocity
        Fluid velocity (3, m/s) at the body reference point, or ``None`` for still water.
    rho
        Water density (kg/m^3).
    """
    u_rel = -velocity[:3] if fluid_velocity is None else fluid_velocity - velocity[:3]
    coef = ca.DM(0.5 * rho * body.drag_coefficient * body.drag_area)
    return ca.vertcat(coef * ca.fabs(u_rel) * u_rel, ca.DM.zeros(3))


def wind(body: Body, velocity: Any, speed: Any, direction: Any, rho_air: float) -> Any:
    """Wind drag ``0.5 rho_air CdW AreaW |U - v| (U - v)`` per translational direction.

    Parameters
    ----------
    speed, direction
        Wind speed (m/s) and direction (rad, 0 = blowing towards +x), symbols or floats.
    rho_air
        Air density (kg/m^3).
    """
    u_wind = ca.vertcat(speed * ca.cos(direction), speed * ca.sin(direction), 0)
    u_rel = u_wind - velocity[:3]
    coef = ca.DM(0.5 * rho_air * body.wind_drag_coefficient * body.wind_area)
    return ca.vertcat(coef * ca.fabs(u_rel) * u_rel, ca.DM.zeros(3))


def _constant(expr: Any) -> np.ndarray | None:
    """Numeric value of a CasADi expression without free symbols, else ``None``."""
    sx = ca.SX(expr)
    if ca.symvar(sx):
        return None
    return np.asarray(ca.evalf(sx).full(), dtype=float).ravel()


def _wrap_direction(beta: np.ndarray, grid: np.ndarray, owner: str) -> np.ndarray:
    """Map headings onto the data's heading range (mod 2 pi), or raise if they fall outside."""
    out = np.empty_like(beta)
    lo, hi = grid.min(), grid.max()
    tol = 1e-6
    for i, b in enumerate(beta):
        cands = b + 2 * np.pi * np.arange(-3, 4)
        ok = cands[(cands >= lo - tol) & (cands <= hi + tol)]
        if ok.size == 0:
            raise ModelError(f"wave direction {np.degrees(b):.4g} deg is outside the headings of "
                             f"the hydro data ({np.degrees(lo):.4g}..{np.degrees(hi):.4g} deg)",
                             owner=owner, field="excitation_force")
        out[i] = np.clip(ok[0], lo, hi)
    return out


def excitation_coefficients(omega: np.ndarray, beta: np.ndarray, w_grid: np.ndarray,
                            b_grid: np.ndarray, x_data: np.ndarray, owner: str) -> np.ndarray:
    """Excitation X(w_i, b_i) for fixed components, by linear interpolation (numpy).

    Frequencies outside the data range take the end values (reported in a warning).

    Parameters
    ----------
    omega, beta
        Component frequencies (rad/s) and headings (rad).
    w_grid, b_grid
        Data frequencies and headings.
    x_data
        Complex (n_omega, n_dir, n_dof).

    Returns
    -------
    numpy.ndarray
        Complex (n_components, n_dof).
    """
    outside = (omega < w_grid[0] * (1 - 1e-9)) | (omega > w_grid[-1] * (1 + 1e-9))
    if np.any(outside):
        warnings.warn(f"{owner}: {int(outside.sum())} of {omega.size} wave components lie outside "
                      f"the excitation data ({w_grid[0]:.4g}..{w_grid[-1]:.4g} rad/s); their "
                      "excitation takes the value at the nearest end", ModelWarning, stacklevel=3)
    w = np.clip(omega, w_grid[0], w_grid[-1])
    b = _wrap_direction(beta, b_grid, owner)
    # interpolate in omega for every heading, then linearly in heading
    n_dof = x_data.shape[2]
    per_dir = np.empty((w.size, b_grid.size, n_dof), dtype=complex)
    for j in range(b_grid.size):
        for k in range(n_dof):
            per_dir[:, j, k] = (np.interp(w, w_grid, x_data[:, j, k].real)
                                + 1j * np.interp(w, w_grid, x_data[:, j, k].imag))
    if b_grid.size == 1:
        return per_dir[:, 0, :]
    order = np.argsort(b_grid)
    out = np.empty((w.size, n_dof), dtype=complex)
    for i in range(w.size):
        for k in range(n_dof):
            out[i, k] = (np.interp(b[i], b_grid[order], per_dir[i, order, k].real)
                         + 1j * np.interp(b[i], b_grid[order], per_dir[i, order, k].imag))
    return out


def excitation_interpolant(name: str, w_grid: np.ndarray, b_grid: np.ndarray,
                           x_data: np.ndarray) -> ca.Function:
    """CasADi linear interpolant ``(w, b) -> [Re X; Im X]`` (2 n_dof) over the hydro grid.

    With one heading it is 1-D in omega (the heading argument is ignored). Arguments are
    clamped to the grid (no extrapolation).
    """
    n_dof = x_data.shape[2]
    w = ca.SX.sym("w")
    b = ca.SX.sym("b")
    if b_grid.size == 1:
        vals = np.concatenate([x_data[:, 0, :].real, x_data[:, 0, :].imag], axis=1)  # (nw, 2n)
        interp = ca.interpolant(name + "_interp", "linear", [w_grid], vals.ravel(order="C"))
        expr = interp(ca.fmin(ca.fmax(w, w_grid[0]), w_grid[-1]))
    else:
        order = np.argsort(b_grid)
        data = x_data[:, order, :]
        vals = np.concatenate([data.real, data.imag], axis=2)  # (nw, nb, 2n)
        # CasADi wants the first grid dimension fastest: value index = iw + nw * ib
        flat = np.transpose(vals, (1, 0, 2)).reshape(-1, 2 * n_dof)
        interp = ca.interpolant(name + "_interp", "linear", [w_grid, b_grid[order]],
                                flat.ravel(order="C"))
        expr = interp(ca.vertcat(ca.fmin(ca.fmax(w, w_grid[0]), w_grid[-1]),
                                 ca.fmin(ca.fmax(b, b_grid[order][0]), b_grid[order][-1])))
    return ca.Function(name, [w, b], [ca.reshape(expr, 2 * n_dof, 1)])


def excitation_superposition(t: Any, components: tuple[Any, ...], ramp: Any, w_grid: np.ndarray,
                             b_grid: np.ndarray, x_data: np.ndarray, owner: str,
                             use_kernel: bool = True) -> Any:
    """Wave excitation ``ramp(t) sum_i Re(X(w_i, b_i) a_i e^{i(w_i t + phi_i)})``.

    Fixed frequencies/headings: X precomputed in numpy; symbolic ones (e.g. a regular wave with
    the period as a parameter): a CasADi linear interpolant of Re/Im X over the hydro grid.
    Amplitudes and phases may be symbolic either way.

    Parameters
    ----------
    t
        Time symbol (s).
    components
        ``(omega, amplitude, phase, direction, wavenumber)`` CasADi vectors of the wave.
    ramp
        Ramp factor (expression of t).
    w_grid, b_grid, x_data
        Hydro excitation data of the influenced DOFs: complex (n_omega, n_dir, n_dof).
    owner
        Name for messages.
    use_kernel
        With fixed frequencies, headings and phases and at least ``KERNEL_MIN_COMPONENTS``
        components, sum in one kernel Function call (:mod:`floatsys.wave_kernel`); ``False``
        unrolls the sum into the expression.

    Returns
    -------
    casadi.SX
        n_dof vector.
    """
    omega, amp, phase, beta = (ca.SX(c) for c in components[:4])
    n_comp = omega.numel()
    n_dof = x_data.shape[2]
    if n_comp == 0:
        return ca.SX.zeros(n_dof)
    w_num, b_num = _constant(omega), _constant(beta)
    arg = omega * t + phase
    cos_, sin_ = ca.cos(arg), ca.sin(arg)
    if w_num is not None and b_num is not None:
        x = excitation_coefficients(w_num, np.broadcast_to(b_num, w_num.shape).copy(), w_grid,
                                    b_grid, x_data, owner)
        phase_num = _constant(phase)
        if use_kernel and n_comp >= wave_kernel.KERNEL_MIN_COMPONENTS and phase_num is not None:
            # one kernel call with the coefficients as data (floatsys.wave_kernel)
            fn = wave_kernel.excitation_kernel(w_num, x, phase_num)
            return ramp * fn(t, amp)
        re, im = ca.DM(x.real.T), ca.DM(x.imag.T)  # (n_dof, n_comp)
        return ramp * (ca.mtimes(re, amp * cos_) - ca.mtimes(im, amp * sin_))
    f = excitation_interpolant(f"{owner}_excitation", w_grid, b_grid, x_data)
    total = ca.SX.zeros(n_dof)
    for i in range(n_comp):
        bi = beta[i] if beta.numel() == n_comp else beta[0]
        reim = f(omega[i], bi)
        total += amp[i] * (reim[:n_dof] * cos_[i] - reim[n_dof:] * sin_[i])
    return ramp * total


# ------------------------------------------------------------------------------------------
# time tables: wave terms precomputed in numpy, embedded as interpolants in t
# ------------------------------------------------------------------------------------------

#: Error constant of :func:`time_table` for a sinusoid of frequency w sampled at dt: the
#: maximum error is about ``TABLE_ERROR_CONSTANT * (w dt)^3`` times its amplitude (measured:
#: 0.16, 0.08, 0.055 at w dt = 0.1, 0.2, 0.3; the bound uses the largest).
TABLE_ERROR_CONSTANT = 0.17
#: Default relative error target of the tables (of the largest term of each channel).
TABLE_TOLERANCE = 1e-4
#: Time samples per block in :func:`sum_components` (two small complex exponentials per block
#: and one matrix product instead of n_components x n_times cosines).
_BLOCK = 512


def table_step(omega: np.ndarray, weights: np.ndarray, tol: float = TABLE_TOLERANCE) -> float:
    """Grid step (s) of a time table of ``sum_i Re(c_i e^{i w_i t})`` for a relative error ``tol``.

    The error of each component is about ``TABLE_ERROR_CONSTANT (w_i dt)^3 |c_i|``. With
    random phases, errors and signal both add in quadrature, so the ratio of their RMS,
    ``C sqrt(sum (|c_i| (w_i dt)^3)^2) / sqrt(sum |c_i|^2)``, is held below ``tol`` for every
    channel (for one component: its error relative to its amplitude).

    Parameters
    ----------
    omega
        Component frequencies (rad/s), shape (n,).
    weights
        ``|c_i|`` per component and channel, shape (n, n_channels).
    tol
        Relative error target.
    """
    w = np.abs(np.asarray(omega, dtype=float))
    a2 = np.abs(np.asarray(weights, dtype=float)).reshape(w.size, -1) ** 2
    total = a2.sum(axis=0)
    keep = total > 0
    if w.size == 0 or not np.any(keep) or w.max() == 0:
        return math.inf
    # RMS-weighted w^6 per channel: dt = (tol / C)^(1/3) / <w^6>^(1/6)
    w6 = (a2[:, keep] * w[:, None] ** 6).sum(axis=0) / total[keep]
    return float((tol / TABLE_ERROR_CONSTANT) ** (1.0 / 3.0) / w6.max() ** (1.0 / 6.0))


@one_blas_thread
def sum_components(omega: np.ndarray, coeffs: np.ndarray, t: np.ndarray) -> np.ndarray:
    """``F[n, j] = Re(sum_i coeffs[i, j] e^{i w_i t_n})`` on a uniform grid ``t`` (numpy).

    ``t_n = T_b + tau_m`` (block start plus offset), so ``e^{i w t_n}`` factors and each block
    of times is one complex matrix product; every exponential is computed directly (no
    recurrence, no drift over long runs).

    Parameters
    ----------
    omega
        (n,) rad/s.
    coeffs
        Complex (n, n_channels).
    t
        Uniform times (s), (N,).

    Returns
    -------
    numpy.ndarray
        (N, n_channels).
    """
    omega = np.asarray(omega, dtype=float)
    coeffs = np.asarray(coeffs, dtype=complex).reshape(omega.size, -1)
    t = np.asarray(t, dtype=float)
    out = np.zeros((t.size, coeffs.shape[1]))
    if omega.size == 0 or t.size == 0:
        return out
    dt = float(t[1] - t[0]) if t.size > 1 else 1.0
    m = min(_BLOCK, t.size)
    tau = dt * np.arange(m)
    inner = np.exp(1j * np.outer(omega, tau))  # (n, m)
    starts = t[0] + dt * m * np.arange(math.ceil(t.size / m))
    outer = np.exp(1j * np.outer(starts, omega))  # (n_blocks, n)
    for j in range(coeffs.shape[1]):
        block = (outer * coeffs[:, j]) @ inner  # (n_blocks, m)
        out[:, j] = block.real.ravel()[: t.size]
    return out


def time_table(name: str, dt: float, values: np.ndarray, t: Any) -> Any:
    """CasADi expression of ``t`` interpolating ``values`` sampled at ``0, dt, 2 dt, ...``.

    Linear interpolation corrected by the interpolated second difference,
    ``L[F](t) - s (dt - s) / 2 L[F''](t)`` with ``s`` the time since the last sample: continuous,
    error ``~ TABLE_ERROR_CONSTANT (w dt)^3`` for a sinusoid (linear alone: ``(w dt)^2 / 8``).
    Equidistant lookup (constant time). ``t`` is clamped to the table (values held beyond).

    Parameters
    ----------
    name
        Interpolant name.
    dt
        Sample step (s).
    values
        (N, n_channels) samples, N >= 2.

    Returns
    -------
    casadi.SX
        n_channels column.
    """
    values = np.asarray(values, dtype=float)
    if values.ndim == 1:
        values = values[:, None]
    n, nch = values.shape
    f2 = np.zeros_like(values)
    if n >= 3:
        f2[1:-1] = (values[2:] - 2.0 * values[1:-1] + values[:-2]) / dt**2
        f2[0], f2[-1] = f2[1], f2[-2]
    grid = dt * np.arange(n)
    data = np.concatenate([values, f2], axis=1)
    interp = ca.interpolant(name, "linear", [grid], data.ravel(order="C"),
                            {"lookup_mode": ["exact"]})
    tc = ca.fmin(ca.fmax(t, 0.0), grid[-1])
    r = interp(tc)
    s = tc - ca.floor(tc / dt) * dt
    return r[:nch] - 0.5 * s * (dt - s) * r[nch:]
