"""Rigid bodies: mass properties, hydrostatic geometry, drag and wind data, hydro link, DOFs.

A :class:`Body` is the floatsys form of the reference toolkit's ``RigidBody``. All vectors are in
the body frame relative to the body reference point, except ``x0`` (the reference/equilibrium
position of that point in global coordinates). Values are SI (kg, m, m^2, m^3, m^4, kg m^2).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from floatsys.conventions import DOF_NAMES, ROTATIONAL_DOFS
from floatsys.errors import ModelError
from floatsys.kinematics import skew
from floatsys.validation import check_name_text, flag, refuse_bool

HYDROSTATICS_MODES = ("formula", "matrix", "none")


def _vector(owner: str, name: str, value: Any, n: int, *, nonnegative: bool = False) -> np.ndarray:
    refuse_bool(owner, name, value)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"expected {n} numbers, got {value!r}", owner=owner, field=name) from exc
    if arr.ndim == 0:
        raise ModelError(f"expected {n} numbers, got a scalar {value!r}", owner=owner, field=name)
    if arr.shape != (n,):
        raise ModelError(f"expected shape ({n},), got {arr.shape}", owner=owner, field=name)
    if not np.all(np.isfinite(arr)):
        raise ModelError(f"must be finite, got {arr.tolist()}", owner=owner, field=name)
    if nonnegative and np.any(arr < 0):
        raise ModelError(f"must not be negative, got {arr.tolist()}", owner=owner, field=name)
    return arr


def _matrix(owner: str, name: str, value: Any, n: int) -> np.ndarray:
    refuse_bool(owner, name, value)
    try:
        arr = np.array(value, dtype=float)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"expected a {n}x{n} matrix, got {value!r}", owner=owner,
                         field=name) from exc
    if arr.shape != (n, n):
        raise ModelError(f"expected shape ({n}, {n}), got {arr.shape}", owner=owner, field=name)
    if not np.all(np.isfinite(arr)):
        raise ModelError("must be finite", owner=owner, field=name)
    return arr


def _scalar(owner: str, name: str, value: Any, *, positive: bool = False,
            nonnegative: bool = False) -> float:
    refuse_bool(owner, name, value)
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"expected a number, got {value!r}", owner=owner, field=name) from exc
    if not np.isfinite(v):
        raise ModelError(f"must be finite, got {v}", owner=owner, field=name)
    if positive and v <= 0:
        raise ModelError(f"must be positive, got {v:g}", owner=owner, field=name)
    if nonnegative and v < 0:
        raise ModelError(f"must not be negative, got {v:g}", owner=owner, field=name)
    return v


def _dof_names(owner: str, value: Any) -> tuple[str, ...]:
    """``active_dofs`` as a tuple of names: one name, or an iterable of names."""
    if isinstance(value, str):
        return (value,)
    try:
        active = tuple(value)
    except TypeError as exc:
        raise ModelError(f"expected a sequence of DOF names from {list(DOF_NAMES)}, got "
                         f"{value!r}", owner=owner, field="active_dofs") from exc
    return active


@dataclass(frozen=True, eq=False)
class Body:
    """A rigid body (the reference ``RigidBody``).

    Parameters
    ----------
    name
        Unique body name (letters, digits, ``_``, ``-``; no dots: it prefixes signal names).
    mass
        Mass (kg), positive.
    inertia
        3 x 3 inertia tensor about the centre of gravity in body axes (kg m^2), symmetric
        positive definite. May be omitted (``None``) only when no rotational DOF is active.
    xG, xB
        Centre of gravity and centre of buoyancy (m, body frame, relative to the reference point).
    S
        Waterplane area (m^2).
    S11, S22
        Second moments of the waterplane area about the x and y axes (m^4).
    displacement
        Displaced volume at equilibrium (m^3).
    x0
        Reference (equilibrium) position of the body reference point, global coordinates (m).
    drag_area, drag_coefficient
        Projected submerged areas (m^2) and drag coefficients (-) in x, y, z.
    wind_area, wind_drag_coefficient
        Projected areas above water (m^2) and wind drag coefficients (-) in x, y, z.
    added_mass_inf
        6 x 6 infinite-frequency added mass about the reference point (kg, kg m, kg m^2). ``None``:
        taken from the hydro data when ``hydro_body`` is set, zero otherwise. Given explicitly,
        it overrides the hydro data (as the reference does for the plate). BEM matrices are
        used as given (their small asymmetry is reported by the hydro reader); the system
        checks that ``M + A_inf`` is positive definite.
    hydro_body
        Name of this body in the system's HydroData (e.g. ``"body1"``); ``None``: no BEM data
        (no excitation or radiation).
    fixed
        (bool) A fixed body has no states; it stays at ``x0`` (it can still anchor tethers).
    active_dofs
        DOFs that move, e.g. ``("surge", "heave", "pitch")``; the others are held at zero.
    hydrostatics
        ``"formula"``: the reference ``F_HydroStatic`` from ``S, S11, S22, displacement, xB``;
        ``"matrix"``: the hydro file's ``hydrostatic_stiffness``; ``"none"``. ``None`` (default):
        ``"matrix"`` for a body with ``hydro_body``, ``"formula"`` otherwise. In every mode the
        gravity part of the restoring moment (``-m g zG`` in C44/C55, ``m g xG`` in C46, ...) is
        carried by the weight term (the CG lever arm turns with the body), never by hydrostatics.
    drag_in_still_water
        (bool) Compute drag with still water even when a wave is present (deeply submerged bodies,
        the reference ``F_Drag_Inc(..., 0)``).
    """

    name: str
    mass: float
    inertia: Any = None
    xG: Any = (0.0, 0.0, 0.0)
    xB: Any = (0.0, 0.0, 0.0)
    S: float = 0.0
    S11: float = 0.0
    S22: float = 0.0
    displacement: float = 0.0
    x0: Any = (0.0, 0.0, 0.0)
    drag_area: Any = (0.0, 0.0, 0.0)
    drag_coefficient: Any = (0.0, 0.0, 0.0)
    wind_area: Any = (0.0, 0.0, 0.0)
    wind_drag_coefficient: Any = (0.0, 0.0, 0.0)
    added_mass_inf: Any = None
    hydro_body: str | None = None
    fixed: bool = False
    active_dofs: Sequence[str] = DOF_NAMES
    hydrostatics: str | None = None
    drag_in_still_water: bool = False

    def __post_init__(self) -> None:
        name = self.name
        check_name_text("body", name)
        if not isinstance(name, str) or not name or "." in name or not all(
            c.isalnum() or c in "_-" for c in name
        ):
            raise ModelError(f"body name must be a non-empty string of letters, digits, '_' or "
                             f"'-' (no dots), got {name!r}", owner=str(name), field="name")
        set_ = object.__setattr__
        set_(self, "mass", _scalar(name, "mass", self.mass, positive=True))
        set_(self, "fixed", flag(name, "fixed", self.fixed))
        set_(self, "drag_in_still_water",
             flag(name, "drag_in_still_water", self.drag_in_still_water))
        active = _dof_names(name, self.active_dofs)
        unknown = [d for d in active if d not in DOF_NAMES]
        if unknown:
            raise ModelError(f"unknown DOF names {unknown}; expected some of {list(DOF_NAMES)}",
                             owner=name, field="active_dofs")
        if len(set(active)) != len(active):
            raise ModelError(f"repeated DOF names in {list(active)}", owner=name,
                             field="active_dofs")
        set_(self, "active_dofs", tuple(d for d in DOF_NAMES if d in active))
        if self.inertia is None:
            rot = [d for d in self.active_dofs if d in ROTATIONAL_DOFS]
            if rot and not self.fixed:
                raise ModelError(f"inertia is required when rotational DOFs {rot} are active",
                                 owner=name, field="inertia")
            set_(self, "inertia", np.zeros((3, 3)))
        else:
            inertia = _matrix(name, "inertia", self.inertia, 3)
            scale = max(np.abs(inertia).max(), 1e-300)
            if np.abs(inertia - inertia.T).max() > 1e-9 * scale:
                raise ModelError("inertia tensor is not symmetric", owner=name, field="inertia")
            eig = np.linalg.eigvalsh(0.5 * (inertia + inertia.T))
            if eig.min() <= 0:
                raise ModelError(f"inertia tensor is not positive definite (eigenvalues "
                                 f"{np.array2string(eig, precision=4)} kg m^2)", owner=name,
                                 field="inertia")
            set_(self, "inertia", inertia)
        for vec in ("xG", "xB", "x0"):
            set_(self, vec, _vector(name, vec, getattr(self, vec), 3))
        for vec in ("drag_area", "drag_coefficient", "wind_area", "wind_drag_coefficient"):
            set_(self, vec, _vector(name, vec, getattr(self, vec), 3, nonnegative=True))
        for sc in ("S", "S11", "S22", "displacement"):
            set_(self, sc, _scalar(name, sc, getattr(self, sc), nonnegative=True))
        if self.added_mass_inf is not None:
            a_inf = _matrix(name, "added_mass_inf", self.added_mass_inf, 6)
            set_(self, "added_mass_inf", a_inf)
        if self.hydro_body is not None and not isinstance(self.hydro_body, str):
            raise ModelError(f"expected a body name in the hydro data, got {self.hydro_body!r}",
                             owner=name, field="hydro_body")
        mode = self.hydrostatics
        if mode is None:
            mode = "matrix" if self.hydro_body is not None else "formula"
        if mode not in HYDROSTATICS_MODES:
            raise ModelError(f"must be one of {HYDROSTATICS_MODES}, got {mode!r}", owner=name,
                             field="hydrostatics")
        if mode == "matrix" and self.hydro_body is None:
            raise ModelError("hydrostatics='matrix' needs hydro_body (the matrix comes from the "
                             "hydro data)", owner=name, field="hydrostatics")
        set_(self, "hydrostatics", mode)

    # ------------------------------------------------------------------ derived quantities
    @property
    def free_dofs(self) -> tuple[str, ...]:
        """DOFs that have states: ``active_dofs`` of a free body, none of a fixed one."""
        return () if self.fixed else self.active_dofs

    def label(self, dof: str) -> str:
        """Signal label ``"<body>.<dof>"``."""
        return f"{self.name}.{dof}"

    def mass_matrix(self) -> np.ndarray:
        """6 x 6 rigid-body mass matrix about the reference point (the reference ``MassMatrix``).

        ``[[m I, -m [xG]x], [m [xG]x, I_G - m [xG]x [xG]x]]`` with ``[a]x`` the cross-product
        matrix; the lower-right block is the parallel-axis theorem.

        Returns
        -------
        numpy.ndarray
            Shape (6, 6): kg, kg m, kg m^2.
        """
        m = self.mass
        s = skew(self.xG)
        out = np.zeros((6, 6))
        out[:3, :3] = m * np.eye(3)
        out[:3, 3:] = -m * s
        out[3:, :3] = m * s
        out[3:, 3:] = self.inertia - m * s @ s
        return out

    # ------------------------------------------------------------------ construction helper
    @classmethod
    def from_hydro(cls, hydro: Any, body: str, **kw: Any) -> Body:
        """Make a body linked to ``body`` in a HydroData set, taking what the data provide.

        From the data (unless given in ``kw``): ``added_mass_inf`` (the body's 6 x 6 self
        block), ``displacement`` (``displaced_volume``), ``xB`` (``center_of_buoyancy``), ``x0``
        (``body_origin``). ``mass="equilibrium"`` sets ``mass = rho * displacement``. The name
        defaults to ``body``; ``hydrostatics`` defaults to ``"matrix"``.

        Parameters
        ----------
        hydro
            HydroData dataset (``floatsys.read_hydro``).
        body
            Body name in the data.
        **kw
            Any :class:`Body` field.

        Returns
        -------
        Body
        """
        names = [str(b) for b in hydro["body"].values]
        owner = str(kw.get("name", body))
        if body not in names:
            raise ModelError(f"no body {body!r} in the hydro data (it has {names})",
                             owner=owner, field="hydro_body")
        labels = [f"{body}.{d}" for d in DOF_NAMES]
        kw.setdefault("name", body)
        kw.setdefault("hydro_body", body)
        kw.setdefault("hydrostatics", "matrix")
        if kw.get("added_mass_inf") is None:
            kw["added_mass_inf"] = hydro["added_mass_inf"].sel(
                influenced_dof=labels, radiating_dof=labels).values
        ib = names.index(body)
        if "displacement" not in kw and "displaced_volume" in hydro:
            kw["displacement"] = float(hydro["displaced_volume"].values[ib])
        if "xB" not in kw and "center_of_buoyancy" in hydro:
            kw["xB"] = hydro["center_of_buoyancy"].values[ib]
        if "x0" not in kw and "body_origin" in hydro:
            kw["x0"] = hydro["body_origin"].values[ib]
        if isinstance(kw.get("mass"), str):
            if kw["mass"] != "equilibrium":
                raise ModelError(f"mass must be a number or 'equilibrium', got {kw['mass']!r}",
                                 owner=owner, field="mass")
            if not kw.get("displacement"):
                raise ModelError("mass='equilibrium' needs the displaced volume (not in the "
                                 "data: give displacement=)", owner=owner, field="mass")
            kw["mass"] = float(hydro.attrs["rho"]) * kw["displacement"]
        return cls(**kw)
