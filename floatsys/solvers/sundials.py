"""Adaptive integration with CasADi's SUNDIALS plugins (``cvodes`` and ``idas``).

The ODE is written in shifted time ``tau = t - t0`` with ``t0`` and the (held) inputs as extra
parameters, so one compiled integrator serves every output chunk. The states are scaled by
their ``Signal.nominal`` values, so one absolute tolerance means "``atol`` times the nominal
size" for every state (metres, radians and radiation states alike).

Inputs held per output step make the right-hand side discontinuous at every grid point; CVODES
must not step across those jumps (it fails its error test there), so with time-varying inputs
the integrator restarts at every output time (a ``mapaccum`` over one-step integrators, still
one C++ loop). With constant inputs the whole grid is one call.
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Iterator
from typing import Any

import casadi as ca
import numpy as np

from floatsys.errors import ModelError, SimulationError
from floatsys.solvers import Problem, jit_directory, jit_options, progress_bar

#: Number of progress updates for a chunked run with a progress bar.
PROGRESS_CHUNKS = 50
#: Counters summed over chunks in the statistics.
_COUNTERS = ("nsteps", "nfevals", "nlinsetups", "netfails", "nniters", "nncfails", "n_call_jacF")


def _nominal(model: Any) -> np.ndarray:
    nom = np.array([abs(float(s.nominal)) or 1.0 for s in model.states])
    return np.where(np.isfinite(nom) & (nom > 0), nom, 1.0)


def _shifted_dae(model: Any, nom: np.ndarray) -> tuple[dict[str, ca.SX], int]:
    nx, nu, npar = model.x.numel(), model.u.numel(), model.p.numel()
    tau = ca.SX.sym("tau")
    xs = ca.SX.sym("xs", nx)
    pa = ca.SX.sym("pa", npar + 1 + nu)
    p, t0, u = pa[:npar], pa[npar], pa[npar + 1:]
    xdot = model.ode(t0 + tau, xs * ca.DM(nom), u, p)
    return {"t": tau, "x": xs, "p": pa, "ode": xdot / ca.DM(nom)}, pa.numel()


def integrate(
    model: Any,
    problem: Problem,
    *,
    method: str,
    rtol: float,
    atol: float,
    options: dict[str, Any] | None = None,
) -> Iterator[tuple[int, ca.DM]]:
    """Integrate with ``cvodes`` or ``idas``, chunk by chunk.

    Parameters
    ----------
    model
        ``OdeModel`` with ``radiation="state_space"``.
    problem
        The initial-value problem; ``problem.stats`` receives the solver statistics.
    method
        ``"cvodes"`` or ``"idas"``.
    rtol, atol
        Relative tolerance, and absolute tolerance in units of each state's nominal value.
    options
        Extra CasADi integrator options (e.g. ``{"linear_multistep_method": "adams"}``).

    Yields
    ------
    k, states
        Chunk start index k and the states at ``t[k+1 : k+m+1]`` as a CasADi DM (nx, m),
        model units. Kept as DM: converting large DMs to numpy costs more than integrating.
    """
    nom = _nominal(model)
    dae, _ = _shifted_dae(model, nom)
    opts: dict[str, Any] = {"abstol": atol, "reltol": rtol, "max_num_steps": 100_000_000}
    opts.update(options or {})
    if opts.get("jit"):
        # compile the right-hand side and its Jacobian (needs a C compiler on PATH), in a
        # temporary folder (not the user's working directory)
        jit = jit_options(("-O2",))
        opts.setdefault("compiler", jit["compiler"])
        opts["jit_options"] = {**jit["jit_options"], **(opts.get("jit_options") or {})}
    dt, n = problem.dt, problem.n_steps
    nx = problem.x0.size
    unscale = ca.diag(ca.DM(nom))
    xs: Any = problem.x0 / nom

    def pa(k: int) -> np.ndarray:
        return np.concatenate([problem.p, [problem.t[k]], problem.u[:, k]])

    # chunk length: the whole grid in one call, unless inputs vary (restart every step) or a
    # progress bar wants updates
    per_bar = max(1, math.ceil(n / PROGRESS_CHUNKS)) if problem.progress else n
    built: dict[int, ca.Function] = {}

    setup = 0.0

    def integrator(m: int) -> ca.Function:
        nonlocal setup
        if m not in built:
            t_setup = time.perf_counter()
            # the integrator's jit writes its C source into the working directory whatever
            # the options say: build it from the private jit folder
            cwd = os.getcwd()
            try:
                if opts.get("jit"):
                    os.chdir(jit_directory())
                built[m] = ca.integrator(f"{method}_{m}", method, dae, 0.0,
                                         dt * np.arange(1, m + 1), opts)
            except RuntimeError as exc:
                msg = [ln for ln in str(exc).splitlines() if "option" in ln.lower()]
                raise ModelError(f"{method} rejected the options {sorted(opts)}: "
                                 f"{(msg or str(exc).splitlines())[-1].strip()}",
                                 owner="simulate", field="solver_options") from None
            finally:
                os.chdir(cwd)
            setup += time.perf_counter() - t_setup
        return built[m]

    mapped: dict[int, ca.Function] = {}

    def restarting(m: int) -> ca.Function:
        # m one-step integrations in one C++ loop, each restarted at its grid point
        if m not in mapped:
            one = integrator(1)
            x_sym = ca.MX.sym("xs", nx)
            p_sym = ca.MX.sym("pa", problem.p.size + 1 + problem.u.shape[0])
            step = ca.Function("step", [x_sym, p_sym], [one(x0=x_sym, p=p_sym)["xf"]])
            mapped[m] = step.mapaccum(f"{method}_restart_{m}", m)
        return mapped[m]

    stats = {key: 0 for key in _COUNTERS}
    bar = progress_bar(n, problem.progress, method)
    k = 0
    try:
        while k < n:
            m = min(per_bar, n - k)
            if problem.varying_inputs:
                pas = np.column_stack([pa(j) for j in range(k, k + m)])
                xs_chunk = restarting(m)(xs, pas)
            else:
                f = integrator(m)
                xs_chunk = f(x0=xs, p=pa(k))["xf"]
                st = f.stats()
                for key in _COUNTERS:
                    stats[key] += int(st.get(key, 0))
            xs = xs_chunk[:, -1]
            yield k, unscale @ xs_chunk
            k += m
            bar.update(m)
    except RuntimeError as exc:
        raise SimulationError(
            f"{method}: integration failed in the chunk starting at t = {problem.t[k]:g} s "
            f"(rtol={rtol:g}, atol={atol:g}): {str(exc).strip().splitlines()[-1]}"
        ) from exc
    finally:
        bar.close()
    if problem.varying_inputs:
        stats = {"restarts": n}
    stats["setup_time_s"] = setup
    problem.stats.update(stats)
