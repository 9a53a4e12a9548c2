"""The multibody system as ONE symbolic CasADi ODE with named signals.

Equations (all free bodies' active DOFs ``q`` stacked, Cummins form with fitted memory)::

    (M + A_inf) q'' = F_total(t, q, q', z, u, p)
    z' = A z + B q'_mem                       (radiation="state_space")

``M + A_inf`` is constant (linear hydrodynamics: the mass matrix does not turn with the body),
so its inverse is computed once in numpy; the state derivative is ``[q'; Minv F; A z + B v]``.
Force kinds (each an output ``<body>.<dof>.force_<kind>``, global axes, about the body
reference point): excitation, radiation (memory only, ``-C z`` or ``-f_mem``; the added mass
at infinity is on the left-hand side), hydrostatic, weight, drag, wind, tether, pto and
``user:<name>``. See ``docs/architecture.md`` for the signal names and
:mod:`floatsys.forces` / :mod:`floatsys.connections` for each law.

Hydro bodies are linked by name (``Body.hydro_body``); :attr:`System.hydro` is the effective
dataset: the linked bodies only, renamed to the system's body names (so DOF labels such as
``"float.heave"`` index both the ODE signals and the data) and, with ``coupling=False``, with
the body-to-body blocks of A, B, A_inf, C and K(t) set to zero.

Excitation modes: ``"superposition"`` sums the frequency-domain excitation over the wave
components (exact for the wave model, wave parameters stay ODE parameters); ``"irf"`` convolves
the excitation IRF with the elevation history, precomputed in numpy on a fine time grid over
``[0, excitation_horizon]`` (elevation known ahead, so the non-causal kernel is fine) and
embedded as a linear interpolant in t: the excitation then uses the wave parameters' default
values (changing ``wave.*`` parameters still changes ``eta`` and drag, not the excitation).
The data's excitation is relative to the wave at the global origin with each body where the
BEM run put it (``body_origin``); a body whose ``x0`` lies elsewhere horizontally sees the wave
phase-shifted by ``k (dx cos b + dy sin b)`` (an array of copies of one BEM body).

States are displacements from each body's reference position ``x0`` (translations in m,
roll/pitch/yaw in rad as the Euler angles of :mod:`floatsys.kinematics`, used with their full
rotation for tether attachments and the CG lever arm) and their rates. Gravity is counted once,
in the weight term (its lever arm turns with the body); hydrostatics is buoyancy only (the
reference formula, or the file's matrix with any gravity part removed). Radiation modes:
``model("state_space")``, ``model("external")`` (memory integral given as ``f_mem``, for the
convolution reference path) and ``model("none")`` (no memory force, e.g. free-decay checks
against ``C / (M + A_inf)``).
"""

from __future__ import annotations

import difflib
import math
import warnings
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

import casadi as ca
import numpy as np

from floatsys.bodies import Body
from floatsys.connections import (
    LinearPTO,
    Tether,
    check_connection_bodies,
    smoothing_stiffness_cap,
)
from floatsys.conventions import DOF_FORCE_UNITS, DOF_NAMES, DOF_POSITION_UNITS
from floatsys.errors import ModelError, ModelWarning
from floatsys.forces import (
    TABLE_TOLERANCE,
    buoyancy_force,
    drag,
    excitation_coefficients,
    excitation_superposition,
    formula_stiffness,
    matrix_stiffness,
    sum_components,
    table_step,
    time_table,
    weight,
    wind,
)
from floatsys.kinematics import rotation_matrix
from floatsys.validation import check_name_text, number, refuse_bool
from floatsys.wave_checks import check_wave, excitation_band, period_limits

RADIATION_MODES = ("state_space", "external", "none")
EXCITATION_MODES = ("superposition", "irf", "none")
FORCE_KINDS = ("excitation", "radiation", "hydrostatic", "weight", "drag", "wind", "tether", "pto")
SIGNAL_KINDS = ("state", "input", "parameter", "output")


class SignalNotFoundError(ModelError, KeyError):
    """A signal name that the model does not have (also a ``KeyError``)."""

    def __str__(self) -> str:  # KeyError would quote the message
        return ModelError.__str__(self)


@dataclass(frozen=True)
class Signal:
    """A named scalar of the ODE: state, input, parameter or output.

    Parameters
    ----------
    name
        e.g. ``"buoy.heave"``, ``"tether.tension"``, ``"wave.period"``.
    unit
        SI unit string.
    description
        One line.
    start
        Default value (parameters: the value; states: the initial condition).
    nominal
        Scale for solvers / optimal control.
    lower, upper
        Bounds.
    """

    name: str
    unit: str
    description: str
    start: float = 0.0
    nominal: float = 1.0
    lower: float = -math.inf
    upper: float = math.inf


def _velocity_unit(dof: str) -> str:
    return "m/s" if DOF_POSITION_UNITS[dof] == "m" else "rad/s"


def _acceleration_unit(dof: str) -> str:
    return "m/s^2" if DOF_POSITION_UNITS[dof] == "m" else "rad/s^2"


def _nominal(value: float) -> float:
    return abs(value) if value and math.isfinite(value) else 1.0


@dataclass(eq=False)
class ForceContext:
    """What a user force function sees (``System.add_force``).

    Attributes
    ----------
    t
        Time symbol (s).
    position, velocity
        Per body name: 6-vector displacement from ``x0`` (m; roll, pitch, yaw in rad, the
        Euler angles of :mod:`floatsys.kinematics`) and its rate (inactive DOFs and fixed
        bodies are zero). Helpers: :meth:`point_position`, :meth:`point_velocity`,
        :meth:`point_force` for body-fixed points.
    x0
        Per body name: reference position (m, numpy).
    p
        Parameter symbols by name (``ctx.p["tether.damping"]``, user parameters too).
    u
        Input symbols by name.
    wave
        The wave kinematics as CasADi expressions (``floatsys.waves.SymbolicWave``).
    bodies
        The :class:`Body` objects by name.
    rho, g
        Water density (kg/m^3) and gravity (m/s^2).
    """

    t: Any
    position: dict[str, Any]
    velocity: dict[str, Any]
    x0: dict[str, np.ndarray]
    p: dict[str, Any]
    u: dict[str, Any]
    wave: Any
    bodies: dict[str, Body]
    rho: float
    g: float

    def global_position(self, body: str) -> Any:
        """Global position of a body's reference point (m, 3-vector)."""
        return ca.DM(self.x0[body]) + self.position[body][:3]

    def point_position(self, body: str, point: Sequence[float]) -> Any:
        """Global position (m) of a body-fixed point (m, body frame), full rotation."""
        return self.global_position(body) + self.lever(body, point)

    def point_velocity(self, body: str, point: Sequence[float]) -> Any:
        """Velocity (m/s) of a body-fixed point: ``v + omega x (R p)``."""
        vel = self.velocity[body]
        return vel[:3] + ca.cross(vel[3:], self.lever(body, point))

    def lever(self, body: str, point: Sequence[float]) -> Any:
        """``R p``: a body-fixed point relative to the reference point, in global axes (m)."""
        pos = self.position[body]
        rot = rotation_matrix(pos[3], pos[4], pos[5])
        return ca.mtimes(rot, ca.DM(np.asarray(point, dtype=float).reshape(3, 1)))

    def point_force(self, body: str, point: Sequence[float], force: Any) -> Any:
        """6-vector of a force (N, global axes) at a body-fixed point: ``[F; (R p) x F]``."""
        force = ca.vertcat(*[force[i] for i in range(3)])
        return ca.vertcat(force, ca.cross(self.lever(body, point), force))


class OdeModel:
    """One compiled form of the system ODE (see the module docstring and the system contract).

    Attributes
    ----------
    radiation
        ``"state_space"``, ``"external"`` (memory force ``-f_mem`` given from outside, e.g. the
        convolution reference path) or ``"none"`` (no radiation memory).
    t, x, u, p, f_mem
        The CasADi symbols (``f_mem`` only for ``"external"``: the memory integral mu, order
        of ``memory_dofs``).
    ode, output
        ``ode(t, x, u, p[, f_mem]) -> xdot``, ``output(t, x, u, p[, f_mem]) -> y``.
    states, inputs, parameters, outputs
        Lists of :class:`Signal`.
    x0, p0
        Default initial state and parameter values.
    memory_dofs, memory_velocity_index
        DOF labels whose velocities drive the radiation memory and their indices in ``x``.
    radiation_fit
        The state-space model used (``None`` unless ``"state_space"``).
    """

    def __init__(self, *, radiation: str, t: Any, x: Any, u: Any, p: Any, f_mem: Any,
                 ode: ca.Function, output: ca.Function, states: list[Signal],
                 inputs: list[Signal], parameters: list[Signal], outputs: list[Signal],
                 memory_dofs: tuple[str, ...], memory_velocity_index: np.ndarray,
                 radiation_fit: Any) -> None:
        self.radiation = radiation
        self.t, self.x, self.u, self.p, self.f_mem = t, x, u, p, f_mem
        self.ode, self.output = ode, output
        self.states, self.inputs = states, inputs
        self.parameters, self.outputs = parameters, outputs
        self.memory_dofs = memory_dofs
        self.memory_velocity_index = memory_velocity_index
        self.radiation_fit = radiation_fit
        self.x0 = np.array([s.start for s in states], dtype=float)
        self.p0 = np.array([s.start for s in parameters], dtype=float)
        self._index = {k: {s.name: i for i, s in enumerate(lst)} for k, lst in
                       zip(SIGNAL_KINDS, (states, inputs, parameters, outputs), strict=True)}

    def __repr__(self) -> str:
        return (f"OdeModel(radiation={self.radiation!r}, {len(self.states)} states, "
                f"{len(self.inputs)} inputs, {len(self.parameters)} parameters, "
                f"{len(self.outputs)} outputs)")

    def index(self, kind: str, name: str) -> int:
        """Position of a named signal.

        Parameters
        ----------
        kind
            ``"state"``, ``"input"``, ``"parameter"`` or ``"output"``.
        name
            Signal name.

        Raises
        ------
        SignalNotFoundError
            Unknown name (the message lists close matches).
        """
        if kind not in self._index:
            raise ModelError(f"unknown signal kind {kind!r}; expected one of {SIGNAL_KINDS}",
                             owner="system", field="kind")
        table = self._index[kind]
        if name not in table:
            close = difflib.get_close_matches(name, list(table), n=3)
            hint = f"; did you mean {', '.join(close)}?" if close else ""
            raise SignalNotFoundError(f"no {kind} named {name!r}{hint}", owner="system",
                                      field=name)
        return table[name]

    index_of = index

    def _vector(self, kind: str, base: np.ndarray, values: Mapping[str, float]) -> np.ndarray:
        out = np.array(base, dtype=float, copy=True)
        for name, value in values.items():
            out[self.index(kind, name)] = number(self.__class__.__name__, name, value,
                                                 finite=False)
        return out

    def parameter_vector(self, values: Mapping[str, float] | None = None, /,
                         **kw: float) -> np.ndarray:
        """``p0`` with named overrides, e.g. ``parameter_vector({"tether.damping": 2e4})``."""
        return self._vector("parameter", self.p0, {**(values or {}), **kw})

    def initial_state(self, values: Mapping[str, float] | None = None, /,
                      **kw: float) -> np.ndarray:
        """``x0`` with named overrides, e.g. ``initial_state({"buoy.heave": 0.5})``."""
        return self._vector("state", self.x0, {**(values or {}), **kw})


@dataclass
class _UserForce:
    name: str
    fn: Callable[[ForceContext], Mapping[str, Any]]


@dataclass
class _Radiation:
    """State-space radiation restricted to the memory DOFs, in their order."""

    fit: Any
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray


@dataclass(eq=False)
class _Build:
    """Symbols and expressions shared while assembling one OdeModel."""

    t: Any
    p: dict[str, Any]
    u: dict[str, Any]
    p_vec: Any
    p0: np.ndarray
    position: dict[str, Any] = field(default_factory=dict)
    velocity: dict[str, Any] = field(default_factory=dict)
    forces: dict[str, dict[str, Any]] = field(default_factory=dict)
    tables: dict[str, Any] | None = None
    extra_outputs: list[tuple[Signal, Any]] = field(default_factory=list)


class System:
    """Bodies, hydrodynamics, waves and connections assembled into one CasADi ODE.

    Parameters
    ----------
    bodies
        The bodies (unique names).
    hydro
        HydroData for the bodies with ``hydro_body`` (``floatsys.read_hydro``).
    radiation_fit
        A :class:`~floatsys.hydro.statespace.RadiationFit` covering the active DOFs of the hydro
        bodies (labels in the data's or the system's body names). ``None``: fitted with
        ``floatsys.fit_radiation`` on first use of ``model("state_space")`` when the data have
        radiation damping.
    wave
        A ``floatsys.waves`` wave; ``None``: still water (``NoWave()``).
    tethers, ptos
        Connections.
    rho, g
        Water density (kg/m^3) and gravity (m/s^2); default: the hydro data's. Required
        without hydro data. Must agree with the data.
    rho_air
        Air density (kg/m^3).
    wind_speed, wind_direction
        Defaults of the parameters ``wind.speed`` (m/s) and ``wind.direction`` (rad, 0 =
        blowing towards +x).
    excitation
        ``"superposition"``, ``"irf"`` or ``"none"`` (module docstring).
    coupling
        Keep body-to-body hydrodynamic coupling (A_inf off-diagonal blocks, radiation and
        hydrostatic coupling); ``False`` drops it (WEC-Sim's default).
    excitation_horizon, excitation_dt, excitation_irf_window
        For ``excitation="irf"``: the force is precomputed on ``[0, excitation_horizon]``
        (held at its last value beyond) with step ``min(excitation_dt, pi / (4 w_max))``, from
        the kernel on ``[-window, window]`` (s).
    name
        System name.
    """

    def __init__(self, bodies: Sequence[Body], *, hydro: Any = None, radiation_fit: Any = None,
                 wave: Any = None, tethers: Iterable[Tether] = (),
                 ptos: Iterable[LinearPTO] = (), rho: float | None = None,
                 g: float | None = None, rho_air: float = 1.225, wind_speed: float = 0.0,
                 wind_direction: float = 0.0, excitation: str = "superposition",
                 coupling: bool = True, excitation_horizon: float = 3600.0,
                 excitation_dt: float = 0.05, excitation_irf_window: float = 60.0,
                 name: str = "system") -> None:
        check_name_text("system", name)
        if not isinstance(name, str) or not name.strip():
            raise ModelError(f"must be a non-empty string, got {name!r}", owner="System",
                             field="name")
        self.name = name
        self.bodies: list[Body] = list(bodies)
        if not self.bodies:
            raise ModelError("a system needs at least one body", owner=self.name,
                             field="bodies")
        for b in self.bodies:
            if not isinstance(b, Body):
                raise ModelError(f"expected floatsys.Body objects, got {type(b).__name__}",
                                 owner=self.name, field="bodies")
        names = [b.name for b in self.bodies]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ModelError(f"body names are not unique: {dup}", owner=self.name,
                             field="bodies")
        self._body = {b.name: b for b in self.bodies}
        from floatsys.waves import NoWave, Wave

        if wave is None:
            wave = NoWave()
        if not isinstance(wave, Wave):
            raise ModelError(f"expected a floatsys wave (RegularWave, IrregularWave, ...) or "
                             f"None, got {wave!r}", owner=self.name, field="wave")
        self.wave = wave
        self.tethers: list[Tether] = self._connection_list(tethers, Tether, "tethers")
        self.ptos: list[LinearPTO] = self._connection_list(ptos, LinearPTO, "ptos")
        conn_names = [c.name for c in (*self.tethers, *self.ptos)]
        dup = sorted({n for n in conn_names if conn_names.count(n) > 1})
        clash = sorted(set(conn_names) & set(names))
        if dup or clash:
            raise ModelError(f"connection names must be unique and differ from body names: "
                             f"{dup + clash}", owner=self.name, field="tethers")
        for c in (*self.tethers, *self.ptos):
            check_connection_bodies(c, names)
        for pto in self.ptos:
            for body, fld in ((pto.body_a, "dof_a"), (pto.body_b, "dof_b")):
                if body is None or self._body[body].fixed:
                    continue
                if getattr(pto, fld) not in self._body[body].active_dofs:
                    raise ModelError(f"{getattr(pto, fld)!r} is not an active DOF of {body!r} "
                                     f"({list(self._body[body].active_dofs)})", owner=pto.name,
                                     field=fld)
        if excitation not in EXCITATION_MODES:
            raise ModelError(f"must be one of {EXCITATION_MODES}, got {excitation!r}",
                             owner=self.name, field="excitation")
        self.excitation = excitation
        if not isinstance(coupling, bool | np.bool_):
            raise ModelError(f"expected True or False, got {coupling!r}", owner=self.name,
                             field="coupling")
        self.coupling = bool(coupling)
        self.rho_air = self._real("rho_air", rho_air, nonnegative=True)
        self.wind_speed = self._real("wind_speed", wind_speed)
        self.wind_direction = self._real("wind_direction", wind_direction)
        self.excitation_horizon = self._real("excitation_horizon", excitation_horizon,
                                             positive=True)
        self.excitation_dt = self._real("excitation_dt", excitation_dt, positive=True)
        self.excitation_irf_window = self._real("excitation_irf_window",
                                                excitation_irf_window, positive=True)
        if hydro is not None:
            import xarray as xr

            if not isinstance(hydro, xr.Dataset):
                raise ModelError(f"expected HydroData (an xarray.Dataset from "
                                 f"floatsys.read_hydro) or None, got {hydro!r}; read a file "
                                 f"with floatsys.read_hydro(path)", owner=self.name,
                                 field="hydro")
        if radiation_fit is not None and not all(
                hasattr(radiation_fit, a) for a in ("dofs", "A", "B", "C", "restrict")):
            raise ModelError(f"expected a RadiationFit (floatsys.fit_radiation) or None, got "
                             f"{radiation_fit!r}", owner=self.name, field="radiation_fit")
        self.hydro = self._link_hydro(hydro)
        self.rho, self.g = self._densities(rho, g)
        check_wave(self.wave, self._excitation_hydro(), self.name)
        self._radiation_fit_given = radiation_fit
        self._user_forces: list[_UserForce] = []
        self._user_parameters: list[Signal] = []
        self._models: dict[str, OdeModel] = {}
        self._tabulated: dict[str, tuple[float, OdeModel]] = {}
        self._fit_cache: _Radiation | None = None
        self._check_mass_matrix()

    def __repr__(self) -> str:
        return (f"System({self.name!r}, bodies={[b.name for b in self.bodies]}, "
                f"tethers={[t.name for t in self.tethers]}, ptos={[p.name for p in self.ptos]}, "
                f"wave={type(self.wave).__name__}, excitation={self.excitation!r}, "
                f"coupling={self.coupling})")

    # ------------------------------------------------------------------ set-up helpers
    def _real(self, key: str, value: Any, *, positive: bool = False,
              nonnegative: bool = False) -> float:
        """A finite real number (ModelError naming ``key`` otherwise)."""
        refuse_bool(self.name, key, value)
        try:
            v = float(value)
        except (TypeError, ValueError):
            raise ModelError(f"expected a number, got {value!r}", owner=self.name,
                             field=key) from None
        if isinstance(value, bool) or not math.isfinite(v):
            raise ModelError(f"must be a finite number, got {value!r}", owner=self.name,
                             field=key)
        if positive and v <= 0:
            raise ModelError(f"must be positive, got {value!r}", owner=self.name, field=key)
        if nonnegative and v < 0:
            raise ModelError(f"must be >= 0, got {value!r}", owner=self.name, field=key)
        return v

    def _connection_list(self, items: Any, kind: type, key: str) -> list[Any]:
        try:
            out = list(items)
        except TypeError:
            raise ModelError(f"expected a list of {kind.__name__}, got {items!r}",
                             owner=self.name, field=key) from None
        for c in out:
            if not isinstance(c, kind):
                raise ModelError(f"expected {kind.__name__} objects, got {c!r}",
                                 owner=self.name, field=key)
        return out

    def _densities(self, rho: float | None, g: float | None) -> tuple[float, float]:
        out = []
        for key, given in (("rho", rho), ("g", g)):
            data = None if self.hydro is None else float(self.hydro.attrs[key])
            if given is None:
                if data is None:
                    raise ModelError(f"{key} is required (no hydro data to take it from)",
                                     owner=self.name, field=key)
                value = data
            else:
                value = self._real(key, given, positive=True)
                if data is not None and abs(value - data) > 1e-9 * data:
                    raise ModelError(f"{key}={value:g} differs from the hydro data's {data:g}; "
                                     f"re-read the data with read_hydro(path, {key}=...)",
                                     owner=self.name, field=key)
            out.append(value)
        return out[0], out[1]

    def _link_hydro(self, hydro: Any) -> Any:
        linked = [b for b in self.bodies if b.hydro_body is not None]
        if not linked:
            return None
        if hydro is None:
            raise ModelError(f"hydro_body={linked[0].hydro_body!r} but the system has no hydro "
                             "data", owner=linked[0].name, field="hydro_body")
        from floatsys.hydro.data import body_names, rename_bodies

        available = body_names(hydro)
        seen: dict[str, str] = {}
        for b in linked:
            if b.hydro_body not in available:
                raise ModelError(f"no body {b.hydro_body!r} in the hydro data ({available})",
                                 owner=b.name, field="hydro_body")
            if b.hydro_body in seen:
                raise ModelError(f"hydro body {b.hydro_body!r} is already linked to "
                                 f"{seen[b.hydro_body]!r}", owner=b.name, field="hydro_body")
            seen[b.hydro_body] = b.name
            for dof in b.active_dofs:
                if f"{b.hydro_body}.{dof}" not in list(hydro["influenced_dof"].values):
                    raise ModelError(f"the hydro data have no DOF {b.hydro_body}.{dof}",
                                     owner=b.name, field="active_dofs")
        labels = [f"{b.hydro_body}.{d}" for b in linked for d in DOF_NAMES]
        sub = hydro.sel(influenced_dof=labels, radiating_dof=labels,
                        body=[b.hydro_body for b in linked])
        sub = rename_bodies(sub, {b.hydro_body: b.name for b in linked})
        if not self.coupling:
            sub = sub.copy(deep=True)
            owner = np.array([str(lbl).rpartition(".")[0] for lbl in sub["influenced_dof"].values])
            cross = owner[:, None] != owner[None, :]
            for var in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero",
                        "hydrostatic_stiffness", "radiation_irf"):
                if var in sub:
                    da = sub[var]
                    mask = cross
                    for _ in range(da.ndim - 2):
                        mask = mask[None]
                    sub[var] = da.where(~mask, 0.0)
            sub.attrs["coupling"] = "dropped"
        return sub

    def _body_labels(self, body: Body) -> list[str]:
        return [body.label(d) for d in DOF_NAMES]

    @property
    def dofs(self) -> list[str]:
        """Labels of the DOFs with states (active DOFs of free bodies), in state order."""
        return [b.label(d) for b in self.bodies for d in b.free_dofs]

    def _memory_dofs(self, radiation: str) -> tuple[str, ...]:
        if radiation == "none" or self.hydro is None:
            return ()
        dofs = tuple(b.label(d) for b in self.bodies if b.hydro_body is not None
                     for d in b.free_dofs)
        if not dofs:
            return ()
        b = self.hydro["radiation_damping"].sel(influenced_dof=list(dofs),
                                                radiating_dof=list(dofs)).values
        return dofs if np.any(b != 0) else ()

    def added_mass_inf(self) -> np.ndarray:
        """6N x 6N infinite-frequency added mass of all bodies (coupling per ``coupling``)."""
        n = len(self.bodies)
        a = np.zeros((6 * n, 6 * n))
        hydro_labels = [] if self.hydro is None else list(self.hydro["influenced_dof"].values)
        for i, bi in enumerate(self.bodies):
            for j, bj in enumerate(self.bodies):
                blk = slice(6 * i, 6 * i + 6), slice(6 * j, 6 * j + 6)
                if i == j and bi.added_mass_inf is not None:
                    a[blk] = bi.added_mass_inf
                elif bi.hydro_body is not None and bj.hydro_body is not None:
                    li, lj = self._body_labels(bi), self._body_labels(bj)
                    if li[0] in hydro_labels and lj[0] in hydro_labels:
                        a[blk] = self.hydro["added_mass_inf"].sel(influenced_dof=li,
                                                                  radiating_dof=lj).values
        return a

    def mass_matrix(self) -> np.ndarray:
        """``M + A_inf`` restricted to the DOFs with states (kg, kg m, kg m^2)."""
        n = len(self.bodies)
        m = np.zeros((6 * n, 6 * n))
        for i, b in enumerate(self.bodies):
            m[6 * i:6 * i + 6, 6 * i:6 * i + 6] = b.mass_matrix()
        m += self.added_mass_inf()
        idx = self._state_dof_index()
        return m[np.ix_(idx, idx)]

    def _state_dof_index(self) -> np.ndarray:
        return np.array([6 * i + DOF_NAMES.index(d) for i, b in enumerate(self.bodies)
                         for d in b.free_dofs], dtype=int)

    def _check_mass_matrix(self) -> None:
        m = self.mass_matrix()
        if m.size == 0:
            return
        eig = np.linalg.eigvalsh(0.5 * (m + m.T))
        if eig.min() <= 1e-12 * max(eig.max(), 1e-300):
            raise ModelError(f"M + A_inf of the active DOFs is not positive definite (smallest "
                             f"eigenvalue {eig.min():.4g}); check mass, inertia and added mass",
                             owner=self.name, field="mass_matrix")

    def stiffness_matrix(self) -> np.ndarray:
        """6N x 6N buoyancy restoring matrix (formula or file per body; gravity in the weight)."""
        n = len(self.bodies)
        c = np.zeros((6 * n, 6 * n))
        src = "hydro data" if self.hydro is None else self.hydro.attrs.get("source", "hydro data")
        for i, bi in enumerate(self.bodies):
            rows = slice(6 * i, 6 * i + 6)
            if bi.hydrostatics == "formula":
                c[rows, rows] = formula_stiffness(bi, self.rho, self.g)
            elif bi.hydrostatics == "matrix":
                include = self.hydro.attrs.get("hydrostatics_include_gravity", "unknown")
                if not isinstance(include, str):
                    include = bool(include)
                for j, bj in enumerate(self.bodies):
                    if bj.hydrostatics != "matrix" or (i != j and not self.coupling):
                        continue
                    blk = self.hydro["hydrostatic_stiffness"].sel(
                        influenced_dof=self._body_labels(bi),
                        radiating_dof=self._body_labels(bj)).values
                    cols = slice(6 * j, 6 * j + 6)
                    c[rows, cols] = (matrix_stiffness(bi, blk, include, self.g, src)
                                     if i == j else blk)
        return c

    def _buoyancy(self, body: Body) -> np.ndarray:
        if body.hydrostatics == "none":
            return np.zeros(6)
        if body.hydrostatics == "matrix" and body.displacement == 0:
            warnings.warn(f"{body.name}: no displaced volume (Body.displacement = 0, none in the "
                          "hydro data): the constant buoyancy is set to balance the weight at "
                          "the reference position (rho V = m)", ModelWarning, stacklevel=4)
            return buoyancy_force(body, self.rho, self.g, volume=body.mass / self.rho)
        return buoyancy_force(body, self.rho, self.g)

    # ------------------------------------------------------------------ extensibility
    def add_parameter(self, name: str, value: float, unit: str = "1",
                      description: str = "", lower: float = -math.inf,
                      upper: float = math.inf) -> Signal:
        """Declare a user parameter (an ODE parameter, visible as ``ctx.p[name]``).

        Returns
        -------
        Signal
        """
        for text, what in ((name, "name"), (unit, "unit"), (description, "description")):
            check_name_text("parameter", text, what)
        v = number(name, "value", value)
        if not name or any(s.name == name for s in self._user_parameters):
            raise ModelError("empty or duplicate parameter name", owner=name, field="name")
        sig = Signal(name, unit, description or "user parameter", v, _nominal(v), lower, upper)
        self._user_parameters.append(sig)
        self._models.clear()
        self._tabulated.clear()
        return sig

    def add_force(self, name: str, fn: Callable[[ForceContext], Mapping[str, Any]]) -> None:
        """Add a user force (the reference ``add_Force_fcn``).

        Parameters
        ----------
        name
            Force name; outputs ``<body>.<dof>.force_user:<name>``.
        fn
            ``fn(ctx) -> {body_name: 6-vector}`` (CasADi expressions of ``ctx``, N and N m,
            global axes about the body reference point); see :class:`ForceContext`.
        """
        check_name_text("user force", name)
        if not name or "." in name or any(f.name == name for f in self._user_forces):
            raise ModelError("user force names must be unique, non-empty, without dots",
                             owner=str(name), field="name")
        if not callable(fn):
            raise ModelError("expected a callable fn(ctx)", owner=name, field="fn")
        self._user_forces.append(_UserForce(name, fn))
        self._models.clear()
        self._tabulated.clear()

    # ------------------------------------------------------------------ signals
    def _state_signals(self) -> list[Signal]:
        pos, vel = [], []
        for b in self.bodies:
            for d in b.free_dofs:
                pos.append(Signal(b.label(d), DOF_POSITION_UNITS[d],
                                  f"{d} displacement of {b.name} from its reference position"))
                vel.append(Signal(f"{b.label(d)}_velocity", _velocity_unit(d),
                                  f"{d} velocity of {b.name}"))
        return pos + vel

    def _parameter_signals(self) -> list[Signal]:
        out: list[Signal] = []
        for c in (*self.tethers, *self.ptos):
            for name, value, unit, desc, lower in c.parameter_specs():
                out.append(Signal(name, unit, desc, value, _nominal(value), lower))
        for wp in self.wave.parameters():
            lower, upper = wp.lower, wp.upper
            if wp.name == "wave.period":  # a regular wave: inside the excitation data
                lower, upper = period_limits(excitation_band(self._excitation_hydro()))
            out.append(Signal(wp.name, wp.unit, wp.description, wp.value, _nominal(wp.value),
                              lower, upper))
        out.append(Signal("wind.speed", "m/s", "wind speed", self.wind_speed,
                          _nominal(self.wind_speed), 0.0))
        out.append(Signal("wind.direction", "rad", "wind direction (0 = towards +x)",
                          self.wind_direction))
        out.extend(self._user_parameters)
        names = [s.name for s in out]
        dup = sorted({n for n in names if names.count(n) > 1})
        if dup:
            raise ModelError(f"parameter names are not unique: {dup}", owner=self.name,
                             field="parameters")
        return out

    def _input_signals(self) -> list[Signal]:
        out = []
        for b in self.bodies:
            for d in b.free_dofs:
                out.append(Signal(f"{b.label(d)}.force_input", DOF_FORCE_UNITS[d],
                                  f"external {d} force on {b.name} (global axes)"))
        for pto in self.ptos:
            out.append(Signal(f"{pto.name}.force_input", pto.units()[2],
                              "external PTO force (positive pushes the bodies apart)"))
        for tet in self.tethers:
            out.append(Signal(f"{tet.name}.force_input", "N",
                              "force added to the line force before the slack limit"))
        return out

    # ------------------------------------------------------------------ radiation
    def _radiation(self, memory_dofs: tuple[str, ...]) -> _Radiation:
        if self._fit_cache is not None:
            return self._fit_cache
        from floatsys.hydro.statespace import RadiationFit

        fit = self._radiation_fit_given
        if fit is None:
            from floatsys.hydro.prony import fit_radiation

            fit = fit_radiation(self.hydro, dofs=list(memory_dofs))
        else:
            rename = {f"{b.hydro_body}.{d}": b.label(d) for b in self.bodies
                      if b.hydro_body is not None for d in DOF_NAMES}
            labels = tuple(rename.get(d, d) for d in fit.dofs)
            missing = [d for d in memory_dofs if d not in labels]
            if missing:
                raise ModelError(f"the radiation fit does not cover the active hydro DOFs "
                                 f"{missing} (it has {list(fit.dofs)})", owner=self.name,
                                 field="radiation_fit")
            report = getattr(fit, "report", None)
            if report is not None:
                report = report.assign_coords(influenced_dof=list(labels),
                                              radiating_dof=list(labels))
            fit = RadiationFit(dofs=labels, A=fit.A, B=fit.B, C=fit.C, report=report,
                               blocks=getattr(fit, "blocks", ()))
        if not self.coupling:
            parts = []
            for b in self.bodies:
                own = [d for d in memory_dofs if d.rpartition(".")[0] == b.name]
                if own:
                    parts.append(fit.restrict(own))
            a = _block_diag([f.A for f in parts])
            bm = _block_diag([f.B for f in parts])
            cm = _block_diag([f.C for f in parts])
            report = fit.report
            if report is not None:
                # the cross-body pairs of the report describe terms that are dropped here
                report = report.sel(influenced_dof=list(memory_dofs),
                                    radiating_dof=list(memory_dofs))
            fit = RadiationFit(dofs=memory_dofs, A=a, B=bm, C=cm, report=report)
        else:
            fit = fit.restrict(list(memory_dofs))
        self._fit_cache = _Radiation(fit, fit.A, fit.B, fit.C)
        return self._fit_cache

    @property
    def fitted_radiation(self) -> Any:
        """The radiation state space the state-space model uses (a
        :class:`~floatsys.hydro.statespace.RadiationFit`), or ``None`` before that model is
        built or when no DOF has radiation memory."""
        return None if self._fit_cache is None else self._fit_cache.fit

    # ------------------------------------------------------------------ model
    def model(self, radiation: str = "state_space", *,
              wave_table: float | None = None) -> OdeModel:
        """The ODE in one radiation form, built once and cached.

        Parameters
        ----------
        radiation
            ``"state_space"`` (fitted memory states), ``"external"`` (memory integral as the
            extra argument ``f_mem``) or ``"none"``.
        wave_table
            ``None`` (default): the wave terms are the exact sums over the wave components,
            with the wave parameters live (FMU, optimal control). A horizon (s): the wave
            terms with the wave parameters at their defaults are precomputed on ``[0,
            wave_table]`` (see :meth:`wave_tables`): the excitation (superposition mode) and
            the elevation output ``eta``; the drag kinematics stay exact at the moving body
            point and follow the ``wave.*`` parameters, the tables do not. A cached tabulated
            model with a longer horizon is reused.
        """
        if radiation not in RADIATION_MODES:
            raise ModelError(f"must be one of {RADIATION_MODES}, got {radiation!r}",
                             owner=self.name, field="radiation")
        from floatsys.waves import NoWave

        if wave_table is None or isinstance(self.wave, NoWave):
            if radiation not in self._models:
                self._models[radiation] = self._build(radiation)
            return self._models[radiation]
        try:
            horizon = float(wave_table)
        except (TypeError, ValueError):
            horizon = math.nan
        if not math.isfinite(horizon) or horizon <= 0:
            raise ModelError(f"must be a positive horizon (s), got {wave_table!r}",
                             owner=self.name, field="wave_table")
        cached = self._tabulated.get(radiation)
        if cached is None or cached[0] < horizon:
            self._tabulated[radiation] = (horizon, self._build(radiation, horizon))
        return self._tabulated[radiation][1]

    def _build(self, radiation: str, horizon: float | None = None) -> OdeModel:
        memory_dofs = self._memory_dofs(radiation)
        rad = self._radiation(memory_dofs) if (radiation == "state_space" and memory_dofs) \
            else None
        states = self._state_signals()
        if rad is not None:
            states += [Signal(f"radiation.z{i}", "1", "radiation memory state")
                       for i in range(rad.A.shape[0])]
        inputs = self._input_signals()
        parameters = self._parameter_signals()
        nq = len(self.dofs)
        t = ca.SX.sym("t")
        x = ca.SX.sym("x", len(states))
        u = ca.SX.sym("u", len(inputs))
        p = ca.SX.sym("p", len(parameters))
        f_mem = ca.SX.sym("f_mem", len(memory_dofs)) if radiation == "external" else None
        psym = {s.name: p[i] for i, s in enumerate(parameters)}
        usym = {s.name: u[i] for i, s in enumerate(inputs)}
        bld = _Build(t=t, p=psym, u=usym, p_vec=p,
                     p0=np.array([s.start for s in parameters], dtype=float))
        if horizon is not None:
            bld.tables = self._table_expressions(t, horizon)
        q, v = x[:nq], x[nq:2 * nq]
        k = 0
        for b in self.bodies:
            pos, vel = ca.SX.zeros(6), ca.SX.zeros(6)
            for d in b.free_dofs:
                pos[DOF_NAMES.index(d)] = q[k]
                vel[DOF_NAMES.index(d)] = v[k]
                k += 1
            bld.position[b.name], bld.velocity[b.name] = pos, vel
            bld.forces[b.name] = {kind: ca.SX.zeros(6) for kind in FORCE_KINDS}
        wave_params = {wp.name: psym[wp.name] for wp in self.wave.parameters()}
        sym_wave = self.wave.symbolic(wave_params)
        self._body_forces(bld, sym_wave)
        self._excitation(bld, sym_wave)
        mem_vel_index = np.array([nq + self.dofs.index(d) for d in memory_dofs], dtype=int)
        zdot = ca.SX.zeros(0)
        if memory_dofs:
            vmem = ca.vertcat(*[x[i] for i in mem_vel_index])
            if rad is not None:
                z = x[2 * nq:]
                mu = ca.mtimes(ca.DM(rad.C), z)
                zdot = ca.mtimes(ca.DM(rad.A), z) + ca.mtimes(ca.DM(rad.B), vmem)
            else:
                mu = f_mem
            for i, label in enumerate(memory_dofs):
                body, _, dof = label.rpartition(".")
                bld.forces[body]["radiation"][DOF_NAMES.index(dof)] = -mu[i]
        self._connections(bld)
        user_kinds = self._user(bld, sym_wave)
        # totals and accelerations
        total = {}
        for b in self.bodies:
            f = ca.SX.zeros(6)
            for kind_force in bld.forces[b.name].values():
                f += kind_force
            for d in b.free_dofs:
                f[DOF_NAMES.index(d)] += usym[f"{b.label(d)}.force_input"]
            total[b.name] = f
        f_q = ca.vertcat(*[total[b.name][DOF_NAMES.index(d)] for b in self.bodies
                           for d in b.free_dofs]) if nq else ca.SX.zeros(0)
        minv = np.linalg.inv(self.mass_matrix()) if nq else np.zeros((0, 0))
        qdd = ca.mtimes(ca.DM(minv), f_q) if nq else ca.SX.zeros(0)
        xdot = ca.vertcat(v, qdd, zdot)
        outputs, y = self._outputs(bld, qdd, sym_wave, user_kinds)
        args = [t, x, u, p] + ([f_mem] if f_mem is not None else [])
        names = ["t", "x", "u", "p"] + (["f_mem"] if f_mem is not None else [])
        ode = ca.Function("ode", args, [xdot], names, ["xdot"])
        output = ca.Function("output", args, [y], names, ["y"])
        return OdeModel(radiation=radiation, t=t, x=x, u=u, p=p, f_mem=f_mem, ode=ode,
                        output=output, states=states, inputs=inputs, parameters=parameters,
                        outputs=outputs, memory_dofs=memory_dofs,
                        memory_velocity_index=mem_vel_index,
                        radiation_fit=None if rad is None else rad.fit)

    def _body_forces(self, bld: _Build, sym_wave: Any) -> None:
        from floatsys.waves import NoWave

        still = isinstance(self.wave, NoWave)
        c_all = self.stiffness_matrix()
        pos_all = ca.vertcat(*[bld.position[b.name] for b in self.bodies])
        f_hs = -ca.mtimes(ca.DM(c_all), pos_all)
        for i, b in enumerate(self.bodies):
            forces = bld.forces[b.name]
            pos, vel = bld.position[b.name], bld.velocity[b.name]
            forces["weight"] = weight(b, pos, self.g)
            if b.hydrostatics != "none":
                forces["hydrostatic"] = f_hs[6 * i:6 * i + 6] + ca.DM(self._buoyancy(b))
            if np.any(b.drag_area * b.drag_coefficient):
                fluid = None
                if not (still or b.drag_in_still_water):
                    # exact at the moving point: the bodies drift (surge ~ 17 m in 600 s for
                    # the example buoy), so a table at x0 with a first-order correction would
                    # be off by k dx ~ 1 rad
                    xg = ca.DM(b.x0) + pos[:3]
                    fluid = sym_wave.velocity(bld.t, xg[0], xg[1], xg[2])
                forces["drag"] = drag(b, vel, fluid, self.rho)
            if np.any(b.wind_area * b.wind_drag_coefficient):
                forces["wind"] = wind(b, vel, bld.p["wind.speed"], bld.p["wind.direction"],
                                      self.rho_air)

    def _excitation(self, bld: _Build, sym_wave: Any) -> None:
        from floatsys.waves import NoWave

        if self.excitation == "none" or self.hydro is None or isinstance(self.wave, NoWave):
            return
        w_grid = self.hydro["omega"].values
        b_grid = self.hydro["wave_direction"].values
        origins = dict(zip(self.hydro["body"].values.tolist(),
                           self.hydro["body_origin"].values, strict=True))
        comps = sym_wave.components()
        if self.excitation == "superposition":
            self._check_direction(comps, b_grid, bld)
        for b in self.bodies:
            if b.hydro_body is None:
                continue
            labels = self._body_labels(b)
            # X is relative to the wave at the global origin with the body where the BEM run
            # put it; a body placed elsewhere sees the wave shifted by its horizontal offset
            dx, dy = b.x0[:2] - origins[b.name][:2]
            if self.excitation == "superposition":
                omega, amp, phase, beta, k = comps
                if dx or dy:
                    phase = phase - k * (dx * ca.cos(beta) + dy * ca.sin(beta))
                xdata = self.hydro["excitation_force"].sel(influenced_dof=labels).values
                f = excitation_superposition(bld.t, (omega, amp, phase, beta, k),
                                             sym_wave.ramp(bld.t), w_grid, b_grid, xdata,
                                             b.name, sym_wave.use_kernels)
                if bld.tables is not None:
                    # tabulated for the DOFs with states; the others (outputs only, not in
                    # the ODE) keep the exact sum
                    chan = bld.tables["_channels"]
                    f = ca.vertcat(*[chan.get(f"{b.name}.excitation.{d}", f[i])
                                     for i, d in enumerate(DOF_NAMES)])
            else:
                f = self._excitation_irf(bld.t, labels, (float(dx), float(dy)))
            bld.forces[b.name]["excitation"] = f

    def _excitation_hydro(self) -> Any:
        """The hydro data whose excitation the wave drives (``None`` if none does)."""
        used = self.excitation != "none" and any(b.hydro_body is not None for b in self.bodies)
        return self.hydro if used else None

    def _check_direction(self, comps: Any, b_grid: np.ndarray, bld: _Build) -> None:
        """With a single heading in the data, every wave direction must be that heading."""
        if b_grid.size != 1 or comps.direction.shape[0] == 0:
            return
        beta = ca.SX(comps.direction)
        beta_num = np.asarray(ca.Function("b", [bld.p_vec], [beta])(bld.p0)).ravel()
        diff = np.angle(np.exp(1j * (beta_num - b_grid[0])))
        if np.any(np.abs(diff) > 1e-6):
            raise ModelError(f"the hydro data have the single heading "
                             f"{np.degrees(b_grid[0]):.4g} deg but the wave travels at "
                             f"{np.degrees(beta_num[np.argmax(np.abs(diff))]):.4g} deg",
                             owner=self.name, field="wave")

    def _excitation_irf(self, t: Any, labels: list[str], offset: tuple[float, float]) -> Any:
        from scipy.signal import fftconvolve

        from floatsys.hydro.irf import excitation_irf

        beta = np.asarray(self.wave.components().direction, dtype=float)
        if beta.size == 0:
            return ca.SX.zeros(len(labels))
        if np.ptp(np.angle(np.exp(1j * beta))) > 1e-9:
            raise ModelError("excitation='irf' needs a long-crested wave (one direction)",
                             owner=self.name, field="excitation")
        b_grid = self.hydro["wave_direction"].values
        diff = np.abs(np.angle(np.exp(1j * (b_grid - beta[0]))))
        if diff.min() > 1e-6:
            raise ModelError(f"excitation='irf' needs the wave heading "
                             f"{np.degrees(beta[0]):.4g} deg in the hydro data (it has "
                             f"{np.degrees(b_grid).round(3).tolist()} deg)", owner=self.name,
                             field="excitation")
        w_max = float(self.hydro["omega"].values[-1])
        dt = min(self.excitation_dt, math.pi / (4.0 * w_max))
        n_k = math.ceil(self.excitation_irf_window / dt)
        tau = dt * np.arange(-n_k, n_k + 1)
        sub = self.hydro.isel(wave_direction=[int(np.argmin(diff))]).sel(influenced_dof=labels)
        kernel = excitation_irf(sub, tau).values[:, 0, :]  # (n_tau, n_dof)
        grid = dt * np.arange(math.ceil(self.excitation_horizon / dt) + 1)
        # elevation on [-window, horizon + window]; zero before t = 0 (the reference pads zeros)
        t_eta = dt * np.arange(-n_k, grid.size + n_k)
        eta = np.where(t_eta >= 0.0, self.wave.elevation(t_eta, *offset), 0.0)
        # F(t_n) = sum_k K(tau_k) eta(t_n - tau_k) dt  (rectangle rule on the uniform grid)
        force = np.stack([fftconvolve(eta, kernel[:, j], mode="valid") * dt
                          for j in range(len(labels))], axis=1)
        force = force[: grid.size]
        body = labels[0].rpartition(".")[0]
        return time_table(f"{body}_excitation_irf", dt, force, t)

    # ------------------------------------------------------------------ wave tables
    def wave_table_channels(self) -> tuple[np.ndarray, list[str], np.ndarray]:
        """The wave terms as sums of components: ``F_j(t) = ramp(t) Re(sum_i c_ij e^{i w_i t})``.

        Channels (wave parameters at their defaults): ``"eta"`` (elevation at the origin, m)
        and ``"<body>.excitation.<dof>"`` (superposition excitation, N or N m) for each DOF
        with states of each hydro body. Channels that are zero for every component are left
        out. The drag kinematics are not tabulated: they depend on where the body has moved.

        Returns
        -------
        omega, names, coeffs
            Frequencies (n,), channel names, complex coefficients (n, n_channels).
        """
        c = self.wave.components()
        omega = np.asarray(c.omega, dtype=float)
        base = c.amplitude * np.exp(1j * c.phase)
        cb, sb = np.cos(c.direction), np.sin(c.direction)
        names, cols = ["eta"], [base]
        hydro_ok = (self.excitation == "superposition" and self.hydro is not None)
        if hydro_ok:
            w_grid = self.hydro["omega"].values
            b_grid = self.hydro["wave_direction"].values
            origins = dict(zip(self.hydro["body"].values.tolist(),
                               self.hydro["body_origin"].values, strict=True))
        for b in self.bodies:
            if hydro_ok and b.hydro_body is not None:
                labels = self._body_labels(b)
                xdata = self.hydro["excitation_force"].sel(influenced_dof=labels).values
                x = excitation_coefficients(omega, np.broadcast_to(c.direction, omega.shape)
                                            .copy(), w_grid, b_grid, xdata, b.name)
                dx, dy = b.x0[:2] - origins[b.name][:2]
                shift = np.exp(-1j * c.wavenumber * (dx * cb + dy * sb))
                for j, d in enumerate(DOF_NAMES):
                    if d in b.free_dofs:
                        names.append(f"{b.name}.excitation.{d}")
                        cols.append(base * shift * x[:, j])
        coeffs = np.stack(cols, axis=1) if omega.size else np.zeros((0, len(cols)), complex)
        keep = [j for j in range(len(names)) if j == 0 or np.any(np.abs(coeffs[:, j]) > 0)]
        return omega, [names[j] for j in keep], coeffs[:, keep]

    def wave_tables(self, horizon: float, tol: float = TABLE_TOLERANCE,
                    channels: Sequence[str] | None = None) -> tuple[float, list[str], np.ndarray]:
        """Channels of :meth:`wave_table_channels` sampled on ``[0, horizon]`` (numpy).

        The step follows :func:`floatsys.forces.table_step` for ``tol`` (relative error of
        :func:`floatsys.forces.time_table`), at most ``horizon / 2``.

        Parameters
        ----------
        horizon
            End of the table (s).
        tol
            Relative error target.
        channels
            Names to keep (default: all).

        Returns
        -------
        dt, names, values
            Step (s), channel names, values (N, n_channels).
        """
        omega, names, coeffs = self.wave_table_channels()
        if channels is not None:
            keep = [j for j, n in enumerate(names) if n in set(channels)]
            names, coeffs = [names[j] for j in keep], coeffs[:, keep]
        dt = min(table_step(omega, np.abs(coeffs), tol), horizon / 2.0)
        t = dt * np.arange(math.ceil(horizon / dt) + 1)
        values = sum_components(omega, coeffs, t) * self.wave.ramp(t)[:, None]
        return dt, names, values

    def _table_expressions(self, t: Any, horizon: float) -> dict[str, Any]:
        # two tables: the forces (in the ODE) and eta (an output only, with no high-frequency
        # roll-off, so it needs the finer step)
        _, names, _ = self.wave_table_channels()
        chan: dict[str, Any] = {}
        for label, group in (("forces", [n for n in names if n != "eta"]), ("eta", ["eta"])):
            if not group:
                continue
            dt, got, values = self.wave_tables(horizon, channels=group)
            expr = time_table(f"wave_table_{label}", dt, values, t)
            chan.update({n: expr[j] for j, n in enumerate(got)})
        return {"eta": chan["eta"], "_channels": chan}

    def _connections(self, bld: _Build) -> None:
        def state(name: str | None) -> dict[str, Any] | None:
            if name is None:
                return None
            return {"x0": self._body[name].x0, "position": bld.position[name],
                    "velocity": bld.velocity[name]}

        for tet in self.tethers:
            length = tet.natural_length
            if length is None:
                xb = None if tet.body_b is None else self._body[tet.body_b].x0
                length = tet.reference_length(self._body[tet.body_a].x0, xb)
            cap = smoothing_stiffness_cap([self._body[b].mass for b in tet.bodies], self.g)
            out = tet.forces(state(tet.body_a), state(tet.body_b), bld.p,
                             bld.u[f"{tet.name}.force_input"], length, stiffness_cap=cap)
            bld.forces[tet.body_a]["tether"] += out["force_a"]
            if tet.body_b is not None:
                bld.forces[tet.body_b]["tether"] += out["force_b"]
            bld.extra_outputs += [
                (Signal(f"{tet.name}.tension", "N", "line tension (>= 0 when slack)"),
                 out["tension"]),
                (Signal(f"{tet.name}.elongation", "m", "line length minus natural length"),
                 out["elongation"]),
                (Signal(f"{tet.name}.elongation_rate", "m/s", "rate of the elongation"),
                 out["elongation_rate"]),
                (Signal(f"{tet.name}.damper_power", "W",
                        "power absorbed by the line's damper: (tension - taut spring force) "
                        "x elongation rate"),
                 self._tether_damper_force(tet, out, bld.p, bld.u[f"{tet.name}.force_input"])
                 * out["elongation_rate"]),
            ]
        for pto in self.ptos:
            out = pto.forces(state(pto.body_a), state(pto.body_b), bld.p,
                             bld.u[f"{pto.name}.force_input"])
            bld.forces[pto.body_a]["pto"] += out["force_a"]
            if pto.body_b is not None:
                bld.forces[pto.body_b]["pto"] += out["force_b"]
            du, vu, fu = pto.units()
            bld.extra_outputs += [
                (Signal(f"{pto.name}.force", fu, "PTO force on body_a (on body_b: opposite)"),
                 out["force"]),
                (Signal(f"{pto.name}.power", "W", "power absorbed by the PTO, -F dv"),
                 out["power"]),
                (Signal(f"{pto.name}.relative_displacement", du, "x_a - x_b along the PTO"),
                 out["relative_displacement"]),
                (Signal(f"{pto.name}.relative_velocity", vu, "v_a - v_b along the PTO"),
                 out["relative_velocity"]),
            ]

    @staticmethod
    def _tether_damper_force(tet: Tether, out: Mapping[str, Any], p: Mapping[str, Any],
                             force_input: Any) -> Any:
        """The force the tether's damper carries (N): the tension minus the taut spring force.

        While the line is taut and its tension unclipped this is the damper law itself
        (``c * rate``). When strong damping on retraction clips the tension to 0, the damper
        carries the spring force back (``-spring(e)``: it absorbs the spring's stored energy);
        a slack line (``e <= 0``) carries nothing. So the damper power
        ``H(e) (T - spring(e) - input) * rate`` lies between 0 and ``c rate^2`` (up to the slack
        smoothing), and its mean over a window is the line's mechanical power ``T rate`` up to
        the change of the stored spring energy. ``H`` is the tether's C1 slack step
        (:func:`smooth_step`).
        """
        from floatsys.connections import piecewise_linear, smooth_step

        elong = out["elongation"]
        if tet.spring_table is None:
            spring = p[f"{tet.name}.stiffness"] * elong
        else:
            spring = p[f"{tet.name}.spring_scale"] * piecewise_linear(elong, tet.spring_table)
        if not tet.slack:
            return out["tension"] - spring - force_input
        # gated by the slack step, so a slack line's smoothing residue of tension is not counted
        step = smooth_step(elong, p[f"{tet.name}.slack_smoothing"])
        return step * (out["tension"] - spring - force_input)

    def _user(self, bld: _Build, sym_wave: Any) -> list[str]:
        kinds = []
        for uf in self._user_forces:
            kind = f"user:{uf.name}"
            kinds.append(kind)
            for b in self.bodies:
                bld.forces[b.name][kind] = ca.SX.zeros(6)
            ctx = ForceContext(t=bld.t, position=dict(bld.position),
                               velocity=dict(bld.velocity),
                               x0={b.name: b.x0.copy() for b in self.bodies}, p=dict(bld.p),
                               u=dict(bld.u), wave=sym_wave, bodies=dict(self._body),
                               rho=self.rho, g=self.g)
            result = uf.fn(ctx)
            if not isinstance(result, Mapping):
                raise ModelError("a user force must return {body_name: 6-vector}",
                                 owner=uf.name, field="fn")
            for body, vec in result.items():
                if body not in self._body:
                    raise ModelError(f"unknown body {body!r}; the system has "
                                     f"{list(self._body)}", owner=uf.name, field="fn")
                vec = ca.SX(vec) if not isinstance(vec, np.ndarray) else ca.SX(ca.DM(vec))
                if vec.numel() != 6:
                    raise ModelError(f"force on {body!r} has {vec.numel()} components, "
                                     "expected 6", owner=uf.name, field="fn")
                bld.forces[body][kind] += ca.reshape(vec, 6, 1)
        return kinds

    def _outputs(self, bld: _Build, qdd: Any, sym_wave: Any,
                 user_kinds: list[str]) -> tuple[list[Signal], Any]:
        sigs: list[Signal] = []
        exprs: list[Any] = []
        k = 0
        for b in self.bodies:
            acc = ca.SX.zeros(6)
            for d in b.free_dofs:
                acc[DOF_NAMES.index(d)] = qdd[k]
                k += 1
            for i, d in enumerate(DOF_NAMES):
                sigs += [Signal(b.label(d), DOF_POSITION_UNITS[d], f"{d} of {b.name}"),
                         Signal(f"{b.label(d)}_velocity", _velocity_unit(d),
                                f"{d} velocity of {b.name}"),
                         Signal(f"{b.label(d)}_acceleration", _acceleration_unit(d),
                                f"{d} acceleration of {b.name}")]
                exprs += [bld.position[b.name][i], bld.velocity[b.name][i], acc[i]]
        sigs.append(Signal("eta", "m", "wave elevation at the origin"))
        exprs.append(sym_wave.elevation(bld.t, 0.0, 0.0) if bld.tables is None
                     else bld.tables["eta"])
        for b in self.bodies:
            for kind in (*FORCE_KINDS, *user_kinds):
                f = bld.forces[b.name][kind]
                for i, d in enumerate(DOF_NAMES):
                    sigs.append(Signal(f"{b.label(d)}.force_{kind}", DOF_FORCE_UNITS[d],
                                       f"{kind} {d} force on {b.name}"))
                    exprs.append(f[i])
        for sig, expr in bld.extra_outputs:
            sigs.append(sig)
            exprs.append(expr)
        return sigs, ca.vertcat(*[ca.SX(e) for e in exprs])

    # ------------------------------------------------------------------ shortcuts
    @property
    def ode(self) -> ca.Function:
        """``model("state_space").ode``."""
        return self.model().ode

    @property
    def output(self) -> ca.Function:
        """``model("state_space").output``."""
        return self.model().output

    @property
    def states(self) -> list[Signal]:
        """States of ``model("state_space")``."""
        return self.model().states

    @property
    def inputs(self) -> list[Signal]:
        """Inputs of ``model("state_space")``."""
        return self.model().inputs

    @property
    def parameters(self) -> list[Signal]:
        """Parameters of ``model("state_space")``."""
        return self.model().parameters

    @property
    def outputs(self) -> list[Signal]:
        """Outputs of ``model("state_space")``."""
        return self.model().outputs

    @property
    def x0(self) -> np.ndarray:
        """Default initial state of ``model("state_space")``."""
        return self.model().x0

    @property
    def p0(self) -> np.ndarray:
        """Default parameters of ``model("state_space")``."""
        return self.model().p0

    def index(self, kind: str, name: str) -> int:
        """``model("state_space").index(kind, name)``."""
        return self.model().index(kind, name)

    index_of = index

    def parameter_vector(self, values: Mapping[str, float] | None = None, /,
                         **kw: float) -> np.ndarray:
        """``model("state_space").parameter_vector(...)``."""
        return self.model().parameter_vector(values, **kw)

    def initial_state(self, values: Mapping[str, float] | None = None, /,
                      **kw: float) -> np.ndarray:
        """``model("state_space").initial_state(...)``."""
        return self.model().initial_state(values, **kw)

    def body(self, name: str) -> Body:
        """The body with this name."""
        if name not in self._body:
            raise ModelError(f"unknown body {name!r}; the system has {list(self._body)}",
                             owner=self.name, field="bodies")
        return self._body[name]


def _block_diag(mats: list[np.ndarray]) -> np.ndarray:
    rows = sum(m.shape[0] for m in mats)
    cols = sum(m.shape[1] for m in mats)
    out = np.zeros((rows, cols))
    r = c = 0
    for m in mats:
        out[r:r + m.shape[0], c:c + m.shape[1]] = m
        r += m.shape[0]
        c += m.shape[1]
    return out
