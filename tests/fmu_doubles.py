"""A small System-like test double for the FMU tests: a heave buoy with one radiation state.

Not product code: it has exactly the attributes the System contract gives an OdeModel (ode and
output Functions of (t, x, u, p), Signals, x0/p0), so the FMU exporter can be tested before and
independently of floatsys.system.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import casadi as ca
import numpy as np


@dataclass(frozen=True)
class Sig:
    name: str
    unit: str
    description: str
    start: float = 0.0
    nominal: float = 1.0
    lower: float = -math.inf
    upper: float = math.inf


class HeaveBuoy:
    """m z'' = -c z - b_pto z' - C_r r + F_wave(t) + F_in;  r' = a r + z' (1 radiation state)."""

    name = "heave_buoy"
    radiation = "state_space"

    def __init__(self, *, z0: float = 0.1) -> None:
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", 3)
        u = ca.SX.sym("u", 1)
        p = ca.SX.sym("p", 4)
        m, c, a_r, c_r = 2.0e4, 1.5e5, -1.2, 4.0e3
        amp, period, damping, smooth = p[0], p[1], p[2], p[3]
        w = 2 * ca.pi / period
        ramp = 0.5 * (1 - ca.cos(ca.pi * ca.fmin(t / 20.0, 1.0)))
        eta = ramp * amp * ca.cos(w * t)
        f_exc = 1.2e5 * eta
        z, v, r = x[0], x[1], x[2]
        # a soft one-sided mooring spring, smoothed like the slack tethers of the real System
        stretch = z + 0.05
        tension = 2.0e4 * 0.5 * (stretch + ca.sqrt(stretch**2 + smooth**2))
        f_pto = -damping * v
        acc = (-c * z + f_pto - c_r * r + f_exc + u[0] - tension + 2.0e4 * 0.05) / m
        xdot = ca.vertcat(v, acc, a_r * r + v)
        y = ca.vertcat(z, v, acc, eta, tension, -f_pto * v)
        self.t, self.x, self.u, self.p, self.f_mem = t, x, u, p, None
        self.ode = ca.Function("ode", [t, x, u, p], [xdot])
        self.output = ca.Function("output", [t, x, u, p], [y])
        self.states = [
            Sig("Buoy.heave", "m", "Heave displacement", z0, 1.0),
            Sig("Buoy.heave_velocity", "m/s", "Heave velocity", 0.0, 1.0),
            Sig("radiation.z1", "1", "Radiation state", 0.0, 1.0),
        ]
        self.inputs = [Sig("Buoy.heave.force_input", "N", "External heave force")]
        self.parameters = [
            Sig("wave.amplitude", "m", "Wave amplitude", 0.5, 1.0, 0.0, 30.0),
            Sig("wave.period", "s", "Wave period", 6.0, 6.0, 0.1, 100.0),
            Sig("pto.damping", "N s/m", "PTO damping", 1.0e4, 1.0e4, 0.0, math.inf),
            Sig("tether.slack_smoothing", "m", "Slack smoothing length", 0.01, 0.01, 1e-6, 1.0),
        ]
        self.outputs = [
            Sig("Buoy.heave", "m", "Heave displacement"),
            Sig("Buoy.heave_velocity", "m/s", "Heave velocity"),
            Sig("Buoy.heave_acceleration", "m/s^2", "Heave acceleration"),
            Sig("eta", "m", "Wave elevation at the origin"),
            Sig("tether.tension", "N", "Mooring tension"),
            Sig("pto.power", "W", "Absorbed power"),
        ]
        self.x0 = np.array([s.start for s in self.states])
        self.p0 = np.array([s.start for s in self.parameters])

    def model(self, radiation: str = "state_space") -> HeaveBuoy:
        return self

    def index(self, kind: str, name: str) -> int:
        group = {"state": self.states, "input": self.inputs, "parameter": self.parameters,
                 "output": self.outputs}[kind]
        return [s.name for s in group].index(name)


class StiffOscillator:
    """x'' = -w0^2 x - 2 zeta w0 x' + cos(t) with w0 = 1e4 rad/s: the Rosenbrock matrix
    I/(h g) - J then needs row interchanges (|w0^2| >> 1/(h g)), which exercises the general
    pivoting LU path of the embedded solver."""

    name = "stiff_oscillator"
    radiation = "state_space"

    def __init__(self) -> None:
        t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 2), ca.SX.sym("u", 1), ca.SX.sym("p", 1)
        w0, zeta = 1.0e4, 0.5
        xdot = ca.vertcat(x[1], -w0**2 * x[0] - 2 * zeta * w0 * x[1] + p[0] * ca.cos(t) + u[0])
        self.t, self.x, self.u, self.p, self.f_mem = t, x, u, p, None
        self.ode = ca.Function("ode", [t, x, u, p], [xdot])
        self.output = ca.Function("output", [t, x, u, p], [x])
        self.states = [Sig("mass.heave", "m", "Position", 1e-3, 1e-4),
                       Sig("mass.heave_velocity", "m/s", "Velocity", 0.0, 1.0)]
        self.inputs = [Sig("mass.heave.force_input", "m/s^2", "Input acceleration")]
        self.parameters = [Sig("forcing", "m/s^2", "Forcing amplitude", 1.0e3, 1.0)]
        self.outputs = [Sig("mass.heave", "m", "Position"),
                        Sig("mass.heave_velocity", "m/s", "Velocity")]
        self.x0 = np.array([s.start for s in self.states])
        self.p0 = np.array([s.start for s in self.parameters])

    def model(self, radiation: str = "state_space") -> StiffOscillator:
        return self


class BlowUp:
    """x' = x^2, x(0) = 1: the solution leaves every bound at t = 1 (the solver must fail
    cleanly, with a message, not crash or hang)."""

    name = "blow_up"
    radiation = "state_space"

    def __init__(self) -> None:
        t, x, u, p = ca.SX.sym("t"), ca.SX.sym("x", 1), ca.SX.sym("u", 0), ca.SX.sym("p", 0)
        self.t, self.x, self.u, self.p, self.f_mem = t, x, u, p, None
        self.ode = ca.Function("ode", [t, x, u, p], [x**2])
        self.output = ca.Function("output", [t, x, u, p], [x])
        self.states = [Sig("body.heave", "m", "Position", 1.0, 1.0)]
        self.inputs: list[Sig] = []
        self.parameters: list[Sig] = []
        self.outputs = [Sig("body.heave", "m", "Position")]
        self.x0 = np.array([1.0])
        self.p0 = np.zeros(0)

    def model(self, radiation: str = "state_space") -> BlowUp:
        return self
