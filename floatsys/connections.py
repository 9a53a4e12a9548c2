"""Connections between bodies: tethers (spring/damper lines with slack) and linear PTOs.

Tether geometry: attachment points are body-fixed (body frame, relative to the body reference
point) and move with the body's full rotation ``R = Rz(yaw) Ry(pitch) Rx(roll)``
(:mod:`floatsys.kinematics`); a ground end (``body_b=None``) is a fixed point in global
coordinates. The line force acts along the straight line between the two points, equal and
opposite on the two bodies, with moments ``(R p) x F`` about each body reference point.

Slack: a line cannot push, and a slack line (shorter than its natural length, ``e < 0``)
carries no force, its damper included: the damper acts only while the line is taut. The raw line
force ``T = spring(e) + H(e) damper(e_dot) + force_input``, with ``H`` a C1 step of the
elongation (0 for ``e <= 0``, 1 for ``e >= eps_e``, ``s^2 (3 - 2 s)`` with ``s = e / eps_e``
between), becomes ``tension = T s (2 - s)`` with ``s = clip(T / w, 0, 1)``: exactly 0 for
``T <= 0`` (a slack line carries no force at all), exactly ``T`` for ``T >= w``, C1 between and
never above ``max(0, T)`` (the largest deficit is ``4 w / 27``, at ``T = w / 3``).

The smoothing is set by ``eps = <name>.slack_smoothing`` (m): 0 is the exact law
``max(0, spring + [e > 0] damper + force_input)``, larger is smoother. It is a width in force,
``w = eps min(k, k_cap)``, with ``k`` the line stiffness (the largest slope of a tabulated
spring) and ``k_cap = m g / 1 m`` the stiffness that carries the weight of the lighter connected
body at 1 m of elongation; ``eps_e = w / k`` is the matching band in elongation. For ordinary
lines (``k <= k_cap``) this is the band ``0 < e < eps`` in elongation; a stiffer line keeps the
force width ``eps / 1 m`` times that weight, so the force error stays a fixed small fraction of
the loads whatever ``k`` (a width ``k eps`` would give a 1e12 N/m line a band of 1e9 N and
hang the plate on the smoothing instead of the line). The law keeps the right-hand side
differentiable for the adaptive implicit solvers. ``force_input`` (e.g. a winch) is added before
the slack limit and is not gated by the step.

Parameters: a linear spring (``stiffness``) is the ODE parameter ``<name>.stiffness`` (N/m); a
tabulated spring (``spring_table``) is fixed and scaled by ``<name>.spring_scale`` (-, default 1).
Likewise ``<name>.damping`` (N s/m) or ``<name>.damper_scale`` for ``damper_table``.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from floatsys.conventions import DOF_NAMES
from floatsys.errors import ModelError
from floatsys.kinematics import rotation_matrix
from floatsys.validation import check_name_text, flag, refuse_bool

#: Attachment points farther than this from their body reference point are rejected (m).
MAX_ATTACHMENT_DISTANCE = 1e3
#: Elongation (m) at which a line of the capping stiffness ``k_cap`` carries the weight of the
#: lighter connected body (see the module notes on slack smoothing).
SMOOTHING_REFERENCE_LENGTH = 1.0


def _point(owner: str, name: str, value: Any) -> np.ndarray:
    refuse_bool(owner, name, value)
    try:
        p = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"expected 3 coordinates, got {value!r}", owner=owner,
                         field=name) from exc
    if p.shape != (3,):
        raise ModelError(f"expected 3 coordinates, got shape {p.shape}", owner=owner, field=name)
    if not np.all(np.isfinite(p)):
        raise ModelError(f"must be finite, got {p.tolist()}", owner=owner, field=name)
    return p


def _table(owner: str, name: str, value: Any) -> tuple[np.ndarray, np.ndarray]:
    refuse_bool(owner, name, value)
    try:
        x, y = (np.asarray(v, dtype=float) for v in value)
    except (TypeError, ValueError) as exc:
        raise ModelError("expected (x values, y values)", owner=owner, field=name) from exc
    if x.ndim != 1 or x.shape != y.shape or x.size < 2:
        raise ModelError(f"expected two 1-D arrays of the same length >= 2, got shapes "
                         f"{x.shape} and {y.shape}", owner=owner, field=name)
    if not (np.all(np.isfinite(x)) and np.all(np.isfinite(y))):
        raise ModelError("values must be finite", owner=owner, field=name)
    if np.any(np.diff(x) <= 0):
        raise ModelError("x values must be strictly ascending", owner=owner, field=name)
    return x, y


def piecewise_linear(x: Any, table: tuple[np.ndarray, np.ndarray]) -> Any:
    """Piecewise-linear interpolation of a table, extrapolated linearly beyond both ends.

    Written as ``y0 + s0 (x - x0) + sum_k (s_k - s_{k-1}) max(0, x - x_k)`` so it is a plain
    CasADi expression (differentiable almost everywhere, code-generates without lookups).

    Parameters
    ----------
    x
        CasADi scalar or float.
    table
        (breakpoints, values), breakpoints strictly ascending.
    """
    xs, ys = table
    slopes = np.diff(ys) / np.diff(xs)
    out = ys[0] + slopes[0] * (x - xs[0])
    for k in range(1, slopes.size):
        out = out + (slopes[k] - slopes[k - 1]) * ca.fmax(0, x - xs[k])
    return out


def _number(owner: str, name: str, value: Any) -> float:
    """``float(value)``, or a :class:`ModelError` naming the field for a non-number."""
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ModelError(f"expected a number, got {value!r}", owner=owner, field=name)
    try:
        return float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"expected a number, got {value!r}", owner=owner, field=name) from exc


def smooth_step(value: Any, width: Any) -> Any:
    """Unit step that ramps from 0 at ``value = 0`` to 1 at ``value = width``.

    ``s^2 (3 - 2 s)`` with ``s = clip(value / width, 0, 1)``: exactly 0 for ``value <= 0`` and 1
    for ``value >= width``, with a continuous derivative. Width 0 is the exact step
    (1 for ``value > 0``, 0 otherwise: a line at exactly its natural length is slack).
    """
    s = ca.fmin(ca.fmax(value / ca.fmax(width, 1e-300), 0), 1)
    return ca.if_else(width > 0, s**2 * (3 - 2 * s), ca.if_else(value > 0, 1, 0))


def smooth_max0(value: Any, width: Any) -> Any:
    """C1 ``max(0, value)`` with compact support: ``value s (2 - s)``, ``s = clip(value/width)``.

    Exactly 0 for ``value <= 0``, exactly ``value`` for ``value >= width`` and between the two
    (never above ``max(0, value)``, at most ``4 width / 27`` below it) in the band, with a
    continuous derivative (0 at ``value = 0``, 1 at ``value = width``). Width 0 is
    ``fmax(0, value)``.
    """
    s = ca.fmin(ca.fmax(value / ca.fmax(width, 1e-300), 0), 1)
    # the outer fmax turns the -0.0 of a negative value times s = 0 into 0.0
    return ca.if_else(width > 0, ca.fmax(value * s * (2 - s), 0), ca.fmax(value, 0))


def smoothing_stiffness_cap(masses: Sequence[float], g: float) -> float:
    """``k_cap`` (N/m): the stiffness that carries the lighter body's weight at 1 m.

    Parameters
    ----------
    masses
        Masses (kg) of the bodies a line connects (one for a ground line).
    g
        Gravity (m/s^2).
    """
    return float(min(masses)) * g / SMOOTHING_REFERENCE_LENGTH


@dataclass(frozen=True, eq=False)
class Tether:
    """A straight spring/damper line between two bodies, or a body and the ground.

    Parameters
    ----------
    name
        Unique connection name (prefix of its signals).
    body_a, point_a
        First body and attachment point (m, body frame).
    body_b, point_b
        Second body (``None``: ground) and attachment point (m, body frame; global if ground).
    stiffness
        Linear spring (N/m), the parameter ``<name>.stiffness``. Exclusive with ``spring_table``.
    damping
        Linear damper on the elongation rate (N s/m), the parameter ``<name>.damping``.
    spring_table
        (elongation m, force N) table, piecewise linear, extrapolated linearly.
    damper_table
        (elongation rate m/s, force N) table.
    natural_length
        Unstretched length (m); ``None``: attachment distance at the reference positions.
    slack
        ``True`` (a bool): the line cannot push and carries no force while slack, its damper
        included (smoothed, see module notes).
    slack_smoothing
        Default of the parameter ``<name>.slack_smoothing`` (m).
    """

    name: str
    body_a: str
    point_a: Any
    body_b: str | None
    point_b: Any
    stiffness: float | None = None
    damping: float = 0.0
    spring_table: Any = None
    damper_table: Any = None
    natural_length: float | None = None
    slack: bool = True
    slack_smoothing: float = 1e-3
    kind: str = field(default="tether", init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.name
        check_name_text("tether", n)
        if not isinstance(n, str) or not n or "." in n:
            raise ModelError(f"tether name must be a non-empty string without dots, got {n!r}",
                             owner=str(n), field="name")
        set_ = object.__setattr__
        for f in ("point_a", "point_b"):
            p = _point(n, f, getattr(self, f))
            body = self.body_a if f == "point_a" else self.body_b
            if body is not None and np.linalg.norm(p) > MAX_ATTACHMENT_DISTANCE:
                raise ModelError(f"attachment point {p.tolist()} m is {np.linalg.norm(p):.3g} m "
                                 f"from the reference point of {body!r} (limit "
                                 f"{MAX_ATTACHMENT_DISTANCE:g} m): body-frame coordinates "
                                 "expected", owner=n, field=f)
            set_(self, f, p)
        if (self.stiffness is None) == (self.spring_table is None):
            raise ModelError("give exactly one of stiffness (linear spring) or spring_table",
                             owner=n, field="stiffness")
        if self.stiffness is not None:
            k = _number(n, "stiffness", self.stiffness)
            if not np.isfinite(k) or k < 0:
                raise ModelError(f"must be finite and >= 0, got {self.stiffness!r}", owner=n,
                                 field="stiffness")
            set_(self, "stiffness", k)
        else:
            set_(self, "spring_table", _table(n, "spring_table", self.spring_table))
        if self.damper_table is not None:
            if self.damping:
                raise ModelError("give damping or damper_table, not both", owner=n,
                                 field="damping")
            set_(self, "damper_table", _table(n, "damper_table", self.damper_table))
        c = _number(n, "damping", self.damping)
        if not np.isfinite(c) or c < 0:
            raise ModelError(f"must be finite and >= 0, got {self.damping!r}", owner=n,
                             field="damping")
        set_(self, "damping", c)
        if self.natural_length is not None:
            length = _number(n, "natural_length", self.natural_length)
            if not np.isfinite(length) or length < 0:
                raise ModelError(f"must be finite and >= 0, got {self.natural_length!r}",
                                 owner=n, field="natural_length")
            set_(self, "natural_length", length)
        eps = _number(n, "slack_smoothing", self.slack_smoothing)
        if not np.isfinite(eps) or eps < 0:
            raise ModelError(f"must be finite and >= 0, got {self.slack_smoothing!r}", owner=n,
                             field="slack_smoothing")
        set_(self, "slack_smoothing", eps)
        set_(self, "slack", flag(n, "slack", self.slack))

    @property
    def bodies(self) -> tuple[str, ...]:
        """Names of the connected bodies (one for a ground tether)."""
        return (self.body_a,) if self.body_b is None else (self.body_a, self.body_b)

    def parameter_specs(self) -> list[tuple[str, float, str, str, float]]:
        """(name, default, unit, description, lower bound) of the ODE parameters of this line."""
        n = self.name
        specs = []
        if self.spring_table is None:
            specs.append((f"{n}.stiffness", self.stiffness, "N/m", "tether spring stiffness", 0.0))
        else:
            specs.append((f"{n}.spring_scale", 1.0, "1",
                          "scale factor of the tabulated spring force", 0.0))
        if self.damper_table is None:
            specs.append((f"{n}.damping", self.damping, "N s/m", "tether damping", 0.0))
        else:
            specs.append((f"{n}.damper_scale", 1.0, "1",
                          "scale factor of the tabulated damper force", 0.0))
        specs.append((f"{n}.slack_smoothing", self.slack_smoothing, "m",
                      "slack smoothing length (0 = exact max(0, T))", 0.0))
        return specs

    def reference_stiffness(self) -> float:
        """Largest spring slope (N/m) of a tabulated spring, used to scale the slack smoothing."""
        xs, ys = self.spring_table
        return float(np.max(np.abs(np.diff(ys) / np.diff(xs))))

    def attachment_global(self, x0: np.ndarray | None, position: Any, point: np.ndarray) -> Any:
        """Global position and lever arm of an attachment point.

        Parameters
        ----------
        x0
            Body reference position (m, global); ``None`` for the ground.
        position
            The body's 6-vector displacement (m, rad) or ``None`` for the ground.
        point
            Attachment point (body frame, or global for the ground).

        Returns
        -------
        (point_global, lever)
            CasADi 3-vectors; the lever arm is ``R p`` (zero for the ground).
        """
        if x0 is None:
            return ca.DM(point), ca.DM.zeros(3)
        rot = rotation_matrix(position[3], position[4], position[5])
        lever = ca.mtimes(rot, ca.DM(point))
        return ca.DM(x0) + position[:3] + lever, lever

    def forces(self, a: dict[str, Any], b: dict[str, Any] | None, params: dict[str, Any],
               force_input: Any, natural_length: float,
               stiffness_cap: float = np.inf) -> dict[str, Any]:
        """Line force on both bodies.

        Parameters
        ----------
        a, b
            Body states: ``{"x0": ndarray(3), "position": SX(6), "velocity": SX(6)}``;
            ``b`` is ``None`` for a ground end.
        params
            Parameter symbols by name.
        force_input
            Added to the raw line force (N) before the slack limit (not gated by the step).
        natural_length
            Unstretched length (m).
        stiffness_cap
            ``k_cap`` (N/m) of the slack smoothing (:func:`smoothing_stiffness_cap`); infinite
            keeps the width ``k eps``.

        Returns
        -------
        dict
            ``force_a``, ``force_b`` (6-vectors, global axes, about each reference point; the
            latter ``None`` for ground), ``tension`` (N), ``elongation`` (m),
            ``elongation_rate`` (m/s), ``damper_force`` (N, the damper's part of the raw line
            force, gated by the slack step).
        """
        pa, la = self.attachment_global(a["x0"], a["position"], self.point_a)
        va = a["velocity"][:3] + ca.cross(a["velocity"][3:], la)
        if b is None:
            pb, lb = self.attachment_global(None, None, self.point_b)
            vb = ca.DM.zeros(3)
        else:
            pb, lb = self.attachment_global(b["x0"], b["position"], self.point_b)
            vb = b["velocity"][:3] + ca.cross(b["velocity"][3:], lb)
        d = pb - pa
        # the tiny floor keeps the direction finite if the two points ever coincide
        length = ca.sqrt(ca.dot(d, d) + 1e-24)
        unit = d / length
        elong = length - natural_length
        rate = ca.dot(unit, vb - va)
        n = self.name
        if self.spring_table is None:
            k = params[f"{n}.stiffness"]
            spring = k * elong
            k_ref = k
        else:
            spring = params[f"{n}.spring_scale"] * piecewise_linear(elong, self.spring_table)
            k_ref = params[f"{n}.spring_scale"] * self.reference_stiffness()
        if self.damper_table is None:
            damper = params[f"{n}.damping"] * rate
        else:
            damper = params[f"{n}.damper_scale"] * piecewise_linear(rate, self.damper_table)
        if self.slack:
            eps = params[f"{n}.slack_smoothing"]
            k_s = ca.fmin(k_ref, stiffness_cap) if np.isfinite(stiffness_cap) else k_ref
            width = eps * k_s
            # the elongation band where the spring alone reaches the width (eps if k <= k_cap)
            band = ca.if_else(k_ref > k_s, width / ca.fmax(k_ref, 1e-300), eps)
            damper = smooth_step(elong, band) * damper
            tension = smooth_max0(spring + damper + force_input, width)
        else:
            tension = spring + damper + force_input
        f_a = tension * unit
        out: dict[str, Any] = {
            "force_a": ca.vertcat(f_a, ca.cross(la, f_a)),
            "force_b": None if b is None else ca.vertcat(-f_a, ca.cross(lb, -f_a)),
            "tension": tension,
            "elongation": elong,
            "elongation_rate": rate,
            "damper_force": damper,
        }
        return out

    def reference_length(self, x0_a: np.ndarray, x0_b: np.ndarray | None) -> float:
        """Attachment distance (m) with both bodies at their reference positions."""
        pa = x0_a + self.point_a
        pb = self.point_b if x0_b is None else x0_b + self.point_b
        return float(np.linalg.norm(pb - pa))


@dataclass(frozen=True, eq=False)
class LinearPTO:
    """Linear power take-off between one DOF of two bodies (or a body and the ground).

    Relative motion ``dx = x_a[dof_a] - x_b[dof_b]``, ``dv`` its rate; PTO force
    ``F = -(k dx + c dv) + force_input`` acts ``+F`` on ``a`` (along ``dof_a``) and ``-F`` on
    ``b``: a positive input pushes the bodies apart. Absorbed power ``P = -F dv`` (W), which is
    ``c dv^2`` for a passive damper (plus the reactive spring term ``k dx dv`` of zero mean and
    the work of the input).

    Parameters
    ----------
    name
        Unique name.
    body_a, dof_a
        First body and DOF (e.g. ``"heave"``).
    body_b, dof_b
        Second body (``None``: ground) and DOF (default: ``dof_a``).
    damping
        Default of ``<name>.damping`` (N s/m or N m s/rad), >= 0.
    stiffness
        Default of ``<name>.stiffness`` (N/m or N m/rad).
    """

    name: str
    body_a: str
    dof_a: str = "heave"
    body_b: str | None = None
    dof_b: str | None = None
    damping: float = 0.0
    stiffness: float = 0.0
    kind: str = field(default="pto", init=False, repr=False)

    def __post_init__(self) -> None:
        n = self.name
        check_name_text("PTO", n)
        if not isinstance(n, str) or not n or "." in n:
            raise ModelError(f"PTO name must be a non-empty string without dots, got {n!r}",
                             owner=str(n), field="name")
        if self.dof_b is None:
            object.__setattr__(self, "dof_b", self.dof_a)
        for f in ("dof_a", "dof_b"):
            if getattr(self, f) not in DOF_NAMES:
                raise ModelError(f"unknown DOF {getattr(self, f)!r}; expected one of "
                                 f"{list(DOF_NAMES)}", owner=n, field=f)
        for f in ("damping", "stiffness"):
            v = _number(n, f, getattr(self, f))
            if not np.isfinite(v):
                raise ModelError(f"must be finite, got {v}", owner=n, field=f)
            object.__setattr__(self, f, v)
        if self.damping < 0:
            raise ModelError(f"must be >= 0 (negative damping adds energy), got "
                             f"{self.damping:g}", owner=n, field="damping")

    @property
    def bodies(self) -> tuple[str, ...]:
        """Names of the connected bodies."""
        return (self.body_a,) if self.body_b is None else (self.body_a, self.body_b)

    def units(self) -> tuple[str, str, str]:
        """(displacement, velocity, force) units along the PTO axis."""
        rot = self.dof_a not in DOF_NAMES[:3]
        return ("rad", "rad/s", "N m") if rot else ("m", "m/s", "N")

    def parameter_specs(self) -> list[tuple[str, float, str, str, float]]:
        """(name, default, unit, description, lower bound) of the ODE parameters of this PTO."""
        rot = self.dof_a not in DOF_NAMES[:3]
        return [
            (f"{self.name}.damping", self.damping, "N m s/rad" if rot else "N s/m",
             "PTO damping", 0.0),
            (f"{self.name}.stiffness", self.stiffness, "N m/rad" if rot else "N/m",
             "PTO stiffness", -np.inf),
        ]

    def forces(self, a: dict[str, Any], b: dict[str, Any] | None, params: dict[str, Any],
               force_input: Any) -> dict[str, Any]:
        """PTO force on both bodies.

        Parameters
        ----------
        a, b
            Body states ``{"position": SX(6), "velocity": SX(6)}``; ``b`` ``None`` for ground.
        params
            Parameter symbols by name.
        force_input
            External PTO force (N or N m), positive pushes the bodies apart.

        Returns
        -------
        dict
            ``force_a``, ``force_b`` (6-vectors or ``None``), ``force``, ``power``,
            ``relative_displacement``, ``relative_velocity``.
        """
        ia, ib = DOF_NAMES.index(self.dof_a), DOF_NAMES.index(self.dof_b)
        dx = a["position"][ia] - (0 if b is None else b["position"][ib])
        dv = a["velocity"][ia] - (0 if b is None else b["velocity"][ib])
        force = -(params[f"{self.name}.stiffness"] * dx + params[f"{self.name}.damping"] * dv)
        force = force + force_input
        fa = ca.SX.zeros(6)
        fa[ia] = force
        fb = None
        if b is not None:
            fb = ca.SX.zeros(6)
            fb[ib] = -force
        return {"force_a": fa, "force_b": fb, "force": force, "power": -force * dv,
                "relative_displacement": dx, "relative_velocity": dv}


def check_connection_bodies(connection: Tether | LinearPTO, bodies: Sequence[str]) -> None:
    """Raise :class:`ModelError` if a connection names a body that is not in the system."""
    for f in ("body_a", "body_b"):
        b = getattr(connection, f)
        if b is None and f == "body_b":
            continue
        if b not in bodies:
            raise ModelError(f"unknown body {b!r}; the system has {list(bodies)}",
                             owner=connection.name, field=f)
    if connection.body_a == connection.body_b:
        raise ModelError(f"both ends are on body {connection.body_a!r}", owner=connection.name,
                         field="body_b")
