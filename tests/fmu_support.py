"""Helpers shared by the FMU tests: a reference integration, and fmpy instances whose log
messages are captured."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import casadi as ca
import numpy as np
from fmpy import extract, read_model_description
from fmpy.fmi1 import calloc, free
from fmpy.fmi2 import (
    FMU2Model,
    FMU2Slave,
    fmi2CallbackAllocateMemoryTYPE,
    fmi2CallbackFreeMemoryTYPE,
    fmi2CallbackFunctions,
    fmi2CallbackLoggerTYPE,
)


def reference(model: Any, tf: float, dt: float, *, p: np.ndarray | None = None,
              u: np.ndarray | None = None, tol: float = 1e-10) -> tuple[np.ndarray, np.ndarray]:
    """States on the grid 0, dt, ..., tf with CVODES; inputs ``u[k]`` held on [t_k, t_k+1).

    Returns (t, x) with x of shape (n_grid, nx).
    """
    n = round(tf / dt)
    t = np.arange(n + 1) * dt
    nu = len(model.inputs)
    tau, t0, xs = ca.SX.sym("tau"), ca.SX.sym("t0"), ca.SX.sym("x", len(model.states))
    us, ps = ca.SX.sym("u", nu), ca.SX.sym("p", len(model.parameters))
    # one interval [t_k, t_k + dt] with the input held, restarted at every step (like a master)
    dae = {"t": tau, "x": xs, "p": ca.vertcat(t0, us, ps), "ode": model.ode(t0 + tau, xs, us, ps)}
    F = ca.integrator("ref", "cvodes", dae, 0.0, dt, {"abstol": tol, "reltol": tol,
                                                      "max_num_steps": 100000})
    uu = np.zeros((n, nu)) if u is None else np.asarray(u, float).reshape(n, nu)
    pp = np.asarray(model.p0 if p is None else p, float)
    x = np.empty((n + 1, len(model.states)))
    x[0] = model.x0
    for k in range(n):
        x[k + 1] = np.asarray(F(x0=x[k], p=np.concatenate([[t[k]], uu[k], pp]))["xf"]).ravel()
    return t, x


class Logged:
    """An fmpy FMU instance (CS or ME) whose log messages land in ``self.messages``."""

    def __init__(self, fmu: str | Path, unzipdir: str | None = None, *, kind: str = "cs",
                 name: str = "instance", logging_on: bool = False) -> None:
        self.md = read_model_description(str(fmu))
        self.unzipdir = unzipdir or extract(str(fmu))
        self.messages: list[tuple[int, str]] = []
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        cls = FMU2Slave if kind == "cs" else FMU2Model
        ident = (self.md.coSimulation if kind == "cs" else self.md.modelExchange).modelIdentifier
        self.fmu = cls(guid=self.md.guid, unzipDirectory=self.unzipdir, modelIdentifier=ident,
                       instanceName=name)
        self._logger = fmi2CallbackLoggerTYPE(self._log)
        cb = fmi2CallbackFunctions()
        cb.logger = self._logger
        cb.allocateMemory = fmi2CallbackAllocateMemoryTYPE(calloc)
        cb.freeMemory = fmi2CallbackFreeMemoryTYPE(free)
        self._cb = cb
        self.fmu.instantiate(callbacks=cb, loggingOn=logging_on)

    def _log(self, env: Any, name: bytes, status: int, category: bytes, message: bytes) -> None:
        self.messages.append((status, message.decode()))

    def start(self, **params: float) -> None:
        """setupExperiment, set parameters, enter and exit initialisation."""
        self.fmu.setupExperiment(startTime=0.0)
        for k, v in params.items():
            self.fmu.setReal([self.vr[k]], [v])
        self.fmu.enterInitializationMode()
        self.fmu.exitInitializationMode()

    def get(self, *names: str) -> list[float]:
        return self.fmu.getReal([self.vr[n] for n in names])

    def errors(self) -> list[str]:
        return [m for s, m in self.messages if s >= 3]
