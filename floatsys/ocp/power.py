"""Power absorbed by a damper along a simulation, with the OCP's own definition.

The OCP measures the power of a damper of coefficient b as ``b (dF/db)^2``, where ``F`` is the
connection's force (``<pto>.force`` or ``<tether>.tension``) and the derivative is taken on the
system's ODE at the current state (``-v_rel`` for a PTO; the elongation rate times the slack
limit's slope for a tether). :func:`damper_power` evaluates the same quantity on a
``floatsys.simulate`` result, so a damping sweep by simulation and the OCP optimum are measured
alike.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np
import xarray as xr

from floatsys.errors import OCPError
from floatsys.ocp.problem import _connection_functions, _resolve_component


def damper_power(system: Any, results: xr.Dataset, damper: str, damping: float,
                 parameters: dict[str, float] | None = None) -> xr.DataArray:
    """Power absorbed by a damper (W) at every time of a results Dataset.

    Parameters
    ----------
    system
        The System that produced ``results``.
    results
        A ``floatsys.simulate`` result (``position`` and ``velocity`` of every body).
    damper
        PTO or tether name.
    damping
        The damping coefficient the run used (N s/m).
    parameters
        The other parameter overrides of the run.

    Returns
    -------
    xarray.DataArray
        ``b (dF/db)^2`` over ``time`` (W).
    """
    model = system.model("state_space")
    kind = _resolve_component(model, damper, "damper")
    names = [s.name for s in model.parameters]
    ic = names.index(f"{damper}.damping")
    p = np.asarray(model.parameter_vector({**(parameters or {}), f"{damper}.damping": damping}),
                   dtype=float)
    _, gain, _ = _connection_functions(model, damper, kind, ic)
    t = np.asarray(results["time"].values, dtype=float)
    x = np.zeros((len(model.states), t.size))
    mechanical = np.zeros(len(model.states), dtype=bool)
    for i, s in enumerate(model.states):
        body, _, dof = s.name.rpartition(".")
        var = "position"
        if dof.endswith("_velocity"):
            var, dof = "velocity", dof[: -len("_velocity")]
        if var in results and body in results["body"].values and dof in results["dof"].values:
            x[i] = results[var].sel(body=body, dof=dof).values
            mechanical[i] = True
    xs = ca.SX.sym("x", len(model.states))
    g_sym = gain(0.0, xs, ca.DM.zeros(len(model.inputs)), ca.DM(p))
    for i in np.flatnonzero(~mechanical):
        if ca.depends_on(g_sym, xs[int(i)]):
            raise OCPError(f"{damper}: its force depends on state {model.states[i].name!r}, "
                           "which the results do not hold")
    g = np.asarray(gain.map(t.size)(t[None, :], x, np.zeros((len(model.inputs), t.size)),
                                    np.repeat(p[:, None], t.size, axis=1))).ravel()
    return xr.DataArray(damping * g**2, coords={"time": t}, dims="time",
                        attrs={"units": "W", "long_name": f"power absorbed by the {damper} damper"})
