"""Size of an OCP before it is built: decision variables and a memory estimate, refused early.

``floatsys ocp two_body --dt 1e-6`` once grew to 13-20 GB before the kernel killed it. The
transcription's size is known from the horizon, the interval length and the number of states,
so a problem that cannot fit is refused at once with the estimate and the option to change.

Memory model (an upper-side estimate, checked against the resident size of the two-body
collocation NLPs): IPOPT's KKT matrix of a banded collocation NLP holds about
``(d + 1) * nx`` nonzeros per row of the constraint Jacobian and the Hessian; MUMPS' factor
about twice that with fill-in; CasADi keeps the expression graphs and work vectors. 8 bytes
per nonzero and a factor 6 over the Jacobian's size cover those.
"""

from __future__ import annotations

import math
import os

from floatsys.errors import OCPError

#: Largest number of decision variables accepted.
MAX_VARIABLES = 1_000_000
#: Bytes per KKT nonzero times the overhead factor of the memory model.
BYTES_PER_NONZERO = 8 * 6


def machine_memory() -> float:
    """Physical memory of the machine (bytes); 8 GiB when it cannot be read."""
    try:
        return float(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        return 8.0 * 2**30


def problem_size(n_states: int, n_intervals: int, transcription: str, degree: int,
                 time_varying: bool) -> tuple[int, float]:
    """Decision variables and estimated peak memory (bytes) of a transcription.

    Parameters
    ----------
    n_states
        States of the ODE.
    n_intervals
        Intervals of the grid.
    transcription
        ``"collocation"``, ``"multiple_shooting"`` or ``"single_shooting"``.
    degree
        Collocation degree.
    time_varying
        One control per interval (else one for the horizon).

    Returns
    -------
    (int, float)
        Number of variables and bytes.
    """
    n_c = n_intervals if time_varying else 1
    if transcription == "collocation":
        n_var = n_states * (n_intervals + 1) + n_states * n_intervals * degree + n_c
        band = (degree + 1) * n_states
    elif transcription == "multiple_shooting":
        n_var = n_states * (n_intervals + 1) + n_c
        band = 2 * n_states
    else:
        n_var = n_states + n_c
        # the dense sensitivities of the chained intervals
        band = n_var
    return int(n_var), float(BYTES_PER_NONZERO) * n_var * band


def check_size(n_states: int, horizon: float, dt: float, transcription: str, degree: int,
               time_varying: bool) -> tuple[int, float]:
    """Refuse a transcription above :data:`MAX_VARIABLES` or half the machine's memory.

    Parameters
    ----------
    n_states
        States of the ODE.
    horizon, dt
        Horizon and interval length (s).
    transcription, degree, time_varying
        As :func:`problem_size`.

    Returns
    -------
    (int, float)
        Variables and estimated bytes, when accepted.

    Raises
    ------
    OCPError
        Naming ``dt`` / ``horizon`` with the estimate.
    """
    if not (math.isfinite(dt) and dt > 0):
        raise OCPError(f"dt: {dt!r} s must be positive")
    if not (math.isfinite(horizon) and horizon > 0):
        raise OCPError(f"horizon: {horizon!r} s must be positive")
    n_intervals = max(2, round(horizon / dt))
    n_var, memory = problem_size(n_states, n_intervals, transcription, degree, time_varying)
    limit = machine_memory() / 2
    if n_var > MAX_VARIABLES or memory > limit:
        need = max(n_var / MAX_VARIABLES, memory / limit)
        raise OCPError(
            f"dt, horizon: {horizon:g} s in intervals of {dt:g} s is {n_intervals:,} intervals, "
            f"{n_var:,} decision variables ({n_states} states, {transcription}) and about "
            f"{memory / 2**30:.1f} GiB (limits: {MAX_VARIABLES:,} variables, half the machine's "
            f"{2 * limit / 2**30:.0f} GiB); use a dt about {need:.3g} x larger or a shorter "
            f"horizon")
    return n_var, memory
