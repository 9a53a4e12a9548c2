"""Drives an exported FMU binary through misuse, in its own process (run by
tests/test_fmu_hardening.py): a crash of the FMU then kills this process, not pytest.

    python fmu_misuse_driver.py VERSION FMU UNZIPDIR SCENARIO

prints one JSON object per case on stdout, flushed as each case ends, so the last line before
a crash names the case that crashed it. Scenarios: ``state_fields`` (one corrupted field of a
serialised state per case, and the same in an in-memory state), ``state_fuzz`` (random byte
edits of a serialised state), ``call_fuzz`` (random call sequences), ``rk4_cap``,
``set_checks``, ``free_twice``, ``null_args``.
"""

from __future__ import annotations

import ctypes
import json
import math
import struct
import sys
from ctypes import byref, c_char, c_double, c_int, c_size_t, c_uint, c_void_p
from pathlib import Path
from typing import Any

import numpy as np
from fmpy import read_model_description
from fmpy.fmi1 import FMICallException

sys.path.insert(0, str(Path(__file__).parent))
from fmu_support import Logged

DT = 0.1
GUID_LEN = 48  # FSYS_GUID_LEN of fsys_core.h


def emit(**record: Any) -> None:
    print(json.dumps(record, default=str), flush=True)


def state_struct(nx: int, nu: int, np_: int) -> type[ctypes.Structure]:
    """The layout of ``fsys_data`` (fsys_core.h) for these sizes."""
    a = lambda n: max(n, 1)  # noqa: E731  (FSYS_A)

    class Data(ctypes.Structure):
        _fields_ = [("magic", c_uint), ("version", c_uint), ("size", c_uint), ("nx", c_uint),
                    ("nu", c_uint), ("np", c_uint), ("guid", c_char * GUID_LEN),
                    ("t", c_double), ("x", c_double * a(nx)), ("u", c_double * a(nu)),
                    ("p", c_double * a(np_)), ("x_start", c_double * a(nx)),
                    ("rtol", c_double), ("atol", c_double), ("rk4_step", c_double),
                    ("method", c_int), ("mode", c_int), ("is_me", c_int), ("h", c_double),
                    ("stats", c_double * 4)]

    return Data


def set_field(d: ctypes.Structure, field: str, value: Any) -> None:
    name, _, index = field.partition("[")
    if index:
        getattr(d, name)[int(index.rstrip("]"))] = value
    elif name == "guid":
        d.guid = value.encode()
    else:
        setattr(d, name, value)


class Fmu:
    """The few calls the scenarios need, for FMI 2.0 (fmpy + raw ctypes) or FMI 3.0."""

    def __init__(self, version: str, fmu: str, where: str, kind: str = "cs") -> None:
        self.version = version
        self.md = read_model_description(fmu)
        self.vr = {v.name: v.valueReference for v in self.md.modelVariables}
        self.messages: list[tuple[int, str]] = []
        lib_path = next(p for p in Path(where, "binaries").rglob("*")
                        if p.suffix in (".so", ".dylib", ".dll"))
        self.lib = ctypes.CDLL(str(lib_path))  # the same handle fmpy opens: one registry
        if version == "2.0":
            self.logged = Logged(fmu, where, kind=kind)
            self.messages = self.logged.messages
            self.fmu = self.logged.fmu
        else:
            from fmpy.fmi3 import FMU3Model, FMU3Slave

            cls, part = (FMU3Slave, self.md.coSimulation) if kind == "cs" else (
                FMU3Model, self.md.modelExchange)
            self.fmu = cls(guid=self.md.guid, unzipDirectory=where,
                           modelIdentifier=part.modelIdentifier)
            self.fmu.instantiate(logMessage=self._log)
        self.component = self.fmu.component

    def _log(self, env: Any, status: int, category: bytes, message: bytes) -> None:
        self.messages.append((status, message.decode(errors="replace")))

    def errors_since(self, n: int) -> list[str]:
        return [m for s, m in self.messages[n:] if s >= 3]

    def start(self) -> None:
        if self.version == "2.0":
            self.logged.start()
        else:
            self.fmu.enterInitializationMode()
            self.fmu.exitInitializationMode()

    def call(self, fn: str, *args: Any) -> tuple[bool, list[str]]:
        """(ok, error messages logged by the call)."""
        n = len(self.messages)
        try:
            getattr(self, fn)(*args)
            ok = True
        except FMICallException:
            ok = False
        return ok, self.errors_since(n)

    def call_op(self, op: Any) -> tuple[bool, list[str]]:
        """call() for a bound callable."""
        n = len(self.messages)
        try:
            op()
            ok = True
        except FMICallException:
            ok = False
        return ok, self.errors_since(n)

    # thin, version-neutral wrappers
    def step(self, t: float, h: float) -> None:
        self.fmu.doStep(t, h)

    def set_real(self, name: str, value: float) -> None:
        if self.version == "2.0":
            self.fmu.setReal([self.vr[name]], [value])
        else:
            self.fmu.setFloat64([self.vr[name]], [value])

    def get_real(self, name: str) -> float:
        if self.version == "2.0":
            return self.fmu.getReal([self.vr[name]])[0]
        return self.fmu.getFloat64([self.vr[name]])[0]

    def set_int(self, name: str, value: int) -> None:
        if self.version == "2.0":
            self.fmu.setInteger([self.vr[name]], [value])
        else:
            self.fmu.setInt32([self.vr[name]], [value])

    def get_int(self, name: str) -> int:
        if self.version == "2.0":
            return self.fmu.getInteger([self.vr[name]])[0]
        return self.fmu.getInt32([self.vr[name]])[0]

    def get_state(self) -> Any:
        return self.fmu.getFMUstate() if self.version == "2.0" else self.fmu.getFMUState()

    def set_state(self, state: Any) -> None:
        if self.version == "2.0":
            self.fmu.setFMUstate(state)
        else:
            self.fmu.setFMUState(state)

    def serialize(self, state: Any) -> bytes:
        if self.version == "2.0":
            return self.fmu.serializeFMUstate(state)
        return self.fmu.serializeFMUState(state)

    def deserialize(self, blob: bytes) -> Any:
        if self.version == "2.0":
            return self.fmu.deSerializeFMUstate(blob)
        return self.fmu.deserializeFMUState(blob)

    def restore(self, blob: bytes) -> None:
        self.set_state(self.deserialize(blob))

    def free_raw(self) -> None:
        f = self.lib.fmi2FreeInstance if self.version == "2.0" else self.lib.fmi3FreeInstance
        f.argtypes, f.restype = [c_void_p], None
        f(self.component)


def _prepared(version: str, fmu: str, where: str) -> tuple[Fmu, bytes, type[ctypes.Structure]]:
    f = Fmu(version, fmu, where)
    f.start()
    for k in range(5):
        f.step(k * DT, DT)
    blob = f.serialize(f.get_state())
    magic, layout, size, nx, nu, np_ = struct.unpack_from("6I", blob, 0)
    data = state_struct(nx, nu, np_)
    emit(case="layout", size=len(blob), size_field=size, mirror=ctypes.sizeof(data),
         magic=magic, layout=layout, nx=nx, nu=nu, np=np_)
    return f, blob, data


#: (field, value, text the error must contain); the instance is Co-Simulation
BAD_FIELDS: list[tuple[str, Any, str]] = [
    ("magic", 0, "not an FMU state"), ("version", 1, "not an FMU state"),
    ("size", 7, "not an FMU state"), ("nx", 4, "another FMU"), ("np", 0, "another FMU"),
    ("guid", "{00000000-0000-0000-0000-000000000000}", "another FMU"),
    ("is_me", 1, "Model Exchange"), ("is_me", 7, "is_me"),
    ("mode", 99, "mode = 99"), ("mode", -1, "mode = -1"), ("mode", 3, "mode = 3"),
    ("method", 99, "solver.method = 99"), ("method", -2, "solver.method"),
    ("rtol", -1.0, "solver.rtol"), ("rtol", 0.0, "solver.rtol"), ("rtol", math.nan, "solver.rtol"),
    ("atol", 2.0, "solver.atol"), ("rk4_step", 0.0, "solver.rk4_step"),
    ("rk4_step", math.inf, "solver.rk4_step"), ("t", math.nan, "time"),
    ("h", -1.0, "next step size"), ("h", math.inf, "next step size"),
    ("stats[1]", -5.0, "stats[1]"), ("x[0]", math.inf, "x[0]"),
    ("x_start[2]", math.nan, "x_start[2]"), ("u[0]", math.nan, "u[0]"),
    ("p[1]", 0.0, "wave.period"), ("p[0]", math.nan, "wave.amplitude"),
    ("p[2]", -1.0, "pto.damping"),
]
#: valid edits and the variable that shows them: they prove the mirror layout right
GOOD_FIELDS: list[tuple[str, Any, str]] = [
    ("rtol", 1e-5, "solver.rtol"), ("p[2]", 2.5e4, "pto.damping"),
    ("rk4_step", 0.005, "solver.rk4_step"), ("x_start[0]", 0.3, "Buoy.heave_start"),
]


def state_fields(version: str, fmu: str, where: str) -> None:
    f, blob, data = _prepared(version, fmu, where)
    t_state = 5 * DT
    for field, value, text in BAD_FIELDS:
        d = data.from_buffer_copy(blob)
        set_field(d, field, value)
        ok, errs = f.call("deserialize", bytes(d))
        # a rejected state leaves the instance as it was: it steps on
        step_ok, _ = f.call("step", t_state, DT)
        f.restore(blob)
        # the same field in an in-memory state, restored with set_state
        st = f.get_state()
        set_field(data.from_address(st.value), field, value)
        set_ok, set_errs = f.call("set_state", st)
        after_ok, _ = f.call("step", t_state, DT)
        f.restore(blob)
        emit(case=f"bad {field}={value}", text=text, accepted=ok, errors=errs,
             step_after=step_ok, set_accepted=set_ok, set_errors=set_errs, set_step_after=after_ok)
    for field, value, name in GOOD_FIELDS:
        d = data.from_buffer_copy(blob)
        set_field(d, field, value)
        ok, errs = f.call("restore", bytes(d))
        emit(case=f"good {field}={value}", accepted=ok, errors=errs, want=value,
             got=f.get_real(name) if ok else None)
        f.restore(blob)
    d = data.from_buffer_copy(blob)
    d.method = 1
    ok, errs = f.call("restore", bytes(d))
    emit(case="good method=1", accepted=ok, errors=errs, want=1, got=f.get_int("solver.method"))
    for extra in (-1, 1):
        b = blob[:extra] if extra < 0 else blob + b"\0"
        ok, errs = f.call("deserialize", b)
        emit(case=f"blob length {len(b)}", text="bytes, expected", accepted=ok, errors=errs,
             step_after=True, set_accepted=False, set_errors=["n/a"], set_step_after=True)


SPECIAL_DOUBLES = [math.nan, math.inf, -math.inf, -1.0, 0.0, 1.0, 1e308, 5e-324, -1e-300, 0.5]
SPECIAL_INTS = [-1, 0, 1, 2, 3, 5, 6, 99, 2**31 - 1, -(2**31)]


def state_fuzz(version: str, fmu: str, where: str, n: int = 400, seed: int = 10) -> None:
    f, blob, data = _prepared(version, fmu, where)
    rng = np.random.default_rng(seed)
    rejected = accepted = silent = 0
    for k in range(n):
        b = bytearray(blob)
        kind = k % 3
        if kind == 0:
            for _ in range(int(rng.integers(1, 5))):
                b[int(rng.integers(len(b)))] = int(rng.integers(256))
        elif kind == 1:
            off = 8 * int(rng.integers(len(b) // 8))
            struct.pack_into("d", b, off, SPECIAL_DOUBLES[int(rng.integers(len(SPECIAL_DOUBLES)))])
        else:
            off = 4 * int(rng.integers(len(b) // 4))
            struct.pack_into("i", b, off, SPECIAL_INTS[int(rng.integers(len(SPECIAL_INTS)))])
        print(json.dumps({"running": k}), flush=True)
        ok, errs = f.call("restore", bytes(b))
        if not ok:
            rejected += 1
            silent += not errs
            continue
        accepted += 1
        # whatever was accepted must be usable: every call returns a status, errors say why
        t = data.from_buffer_copy(bytes(b)).t
        for call in (("step", t, DT), ("get_real", "Buoy.heave"), ("step", t + DT, DT)):
            ok, errs = f.call(*call)
            silent += (not ok) and not errs
        f.restore(blob)
    emit(case="fuzz", n=n, rejected=rejected, accepted=accepted, silent_errors=silent)


def rk4_cap(version: str, fmu: str, where: str) -> None:
    f = Fmu(version, fmu, where)
    f.set_int("solver.method", 1)
    f.set_real("solver.rk4_step", 1e-9)
    f.start()
    ok, errs = f.call("step", 0.0, 100.0)
    emit(case="rk4 1e-9 over 100 s", accepted=ok, errors=errs)
    f.set_real("solver.rk4_step", 0.01)  # tunable: the instance goes on with a sane step
    ok2, errs2 = f.call("step", 0.0, DT)
    emit(case="rk4 0.01 after the refusal", accepted=ok2, errors=errs2)
    # the same reached through a restored state (valid fields, absurd combination)
    blob = f.serialize(f.get_state())
    _, _, _, nx, nu, np_ = struct.unpack_from("6I", blob, 0)
    d = state_struct(nx, nu, np_).from_buffer_copy(blob)
    d.rk4_step = 1e-12
    f.restore(bytes(d))
    ok3, errs3 = f.call("step", DT, 1.0)
    emit(case="rk4 1e-12 from a restored state", accepted=ok3, errors=errs3)


def set_checks(version: str, fmu: str, where: str) -> None:
    f = Fmu(version, fmu, where)
    cases: list[tuple[str, str, Any]] = [
        ("set_real", "solver.rtol", -1.0), ("set_real", "solver.rtol", 0.0),
        ("set_real", "solver.rtol", 1.0), ("set_real", "solver.atol", -1e-9),
        ("set_real", "solver.rk4_step", 0.0), ("set_real", "solver.rk4_step", -1.0),
        ("set_real", "solver.rk4_step", math.nan), ("set_real", "solver.rk4_step", math.inf),
        ("set_int", "solver.method", 99), ("set_int", "solver.method", -1),
    ]
    for fn, name, value in cases:
        ok, errs = f.call(fn, name, value)
        emit(case=f"{name}={value}", accepted=ok, errors=errs, name=name)
    f.start()
    emit(case="defaults kept", rtol=f.get_real("solver.rtol"), method=f.get_int("solver.method"),
         accepted=True, errors=[], name="")


def free_twice(version: str, fmu: str, where: str) -> None:
    f = Fmu(version, fmu, where)
    f.start()
    f.step(0.0, DT)
    # an FMU state freed through one copy of its pointer, then through another
    name = "fmi2FreeFMUstate" if version == "2.0" else "fmi3FreeFMUState"
    free_state = _raw(f.lib, name, c_void_p, c_void_p)
    st = f.get_state()
    copy = c_void_p(st.value)
    first = free_state(f.component, byref(st))
    n = len(f.messages)
    second = free_state(f.component, byref(copy))
    emit(case="state freed twice", accepted=True, first=first, second=second,
         errors=f.errors_since(n))
    f.free_raw()
    emit(case="first free", accepted=True)
    f.free_raw()
    emit(case="second free", accepted=True)
    foreign = ctypes.create_string_buffer(4096)  # not an instance of this library
    free = f.lib.fmi2FreeInstance if version == "2.0" else f.lib.fmi3FreeInstance
    free.argtypes, free.restype = [c_void_p], None
    free(ctypes.addressof(foreign))
    free(None)
    emit(case="foreign and NULL pointers", accepted=True)
    g = Fmu(version, fmu, where)  # the library still works
    g.start()
    g.step(0.0, DT)
    emit(case="new instance after", accepted=True, heave=g.get_real("Buoy.heave"))
    g.free_raw()


def _raw(lib: Any, name: str, *argtypes: Any) -> Any:
    fn = getattr(lib, name)
    fn.argtypes, fn.restype = list(argtypes), c_int
    return fn


#: the FMU-state functions' names in each version
STATE_FNS = {
    "2.0": {"size": "fmi2SerializedFMUstateSize", "ser": "fmi2SerializeFMUstate",
            "deser": "fmi2DeSerializeFMUstate", "get": "fmi2GetFMUstate",
            "set": "fmi2SetFMUstate"},
    "3.0": {"size": "fmi3SerializedFMUStateSize", "ser": "fmi3SerializeFMUState",
            "deser": "fmi3DeserializeFMUState", "get": "fmi3GetFMUState",
            "set": "fmi3SetFMUState"},
}
V, INT, Z, D = c_void_p, c_int, c_size_t, c_double


def null_args(version: str, fmu: str, where: str) -> None:
    f = Fmu(version, fmu, where)
    f.start()
    c, lib = f.component, f.lib
    st = f.get_state()
    vr = (c_uint * 1)(f.vr["solver.method"])
    n = STATE_FNS[version]
    pre = "fmi2" if version == "2.0" else "fmi3"
    calls: list[tuple[str, Any, Any]] = [
        ("SetDebugLogging categories", f, lambda: _raw(lib, f"{pre}SetDebugLogging", V, INT, Z, V)(
            c, 1, 2, None)),
        ("SerializedStateSize size", f, lambda: _raw(lib, n["size"], V, V, V)(c, st, None)),
        ("SerializeState buffer", f, lambda: _raw(lib, n["ser"], V, V, V, Z)(c, st, None, 10**6)),
        ("DeserializeState buffer", f, lambda: _raw(lib, n["deser"], V, V, Z, V)(
            c, None, 100, byref(c_void_p()))),
        ("DeserializeState out", f, lambda: _raw(lib, n["deser"], V, V, Z, V)(
            c, ctypes.create_string_buffer(100), 100, None)),
        ("GetFMUstate out", f, lambda: _raw(lib, n["get"], V, V)(c, None)),
        ("SetFMUstate NULL", f, lambda: _raw(lib, n["set"], V, V)(c, None)),
    ]
    if version == "2.0":
        me = Fmu(version, fmu, where, kind="me")
        me.start()  # event mode
        m = me.component
        calls += [
            ("GetInteger value", f, lambda: _raw(lib, "fmi2GetInteger", V, V, Z, V)(
                c, vr, 1, None)),
            ("SetInteger value", f, lambda: _raw(lib, "fmi2SetInteger", V, V, Z, V)(
                c, vr, 1, None)),
            ("GetRealStatus value", f, lambda: _raw(lib, "fmi2GetRealStatus", V, INT, V)(
                c, 2, None)),
            ("GetBooleanStatus value", f, lambda: _raw(lib, "fmi2GetBooleanStatus", V, INT, V)(
                c, 4, None)),
            ("DoStep on NULL instance", None, lambda: _raw(lib, "fmi2DoStep", V, D, D, INT)(
                None, 0.0, 0.1, 0)),
            ("ME NewDiscreteStates info", me, lambda: _raw(lib, "fmi2NewDiscreteStates", V, V)(
                m, None)),
            ("ME EnterContinuousTimeMode", me, lambda: _raw(lib, "fmi2EnterContinuousTimeMode",
                                                            V)(m)),
            ("ME CompletedIntegratorStep outs", me, lambda: _raw(
                lib, "fmi2CompletedIntegratorStep", V, INT, V, V)(m, 0, None, None)),
            ("ME SetContinuousStates x", me, lambda: _raw(lib, "fmi2SetContinuousStates", V, V, Z)(
                m, None, 3)),
            ("ME GetContinuousStates x", me, lambda: _raw(lib, "fmi2GetContinuousStates", V, V, Z)(
                m, None, 3)),
            ("ME GetDerivatives dx", me, lambda: _raw(lib, "fmi2GetDerivatives", V, V, Z)(
                m, None, 3)),
            ("ME GetNominals", me, lambda: _raw(lib, "fmi2GetNominalsOfContinuousStates", V, V, Z)(
                m, None, 3)),
        ]
    else:
        me = Fmu(version, fmu, where, kind="me")
        me.start()  # event mode
        m = me.component
        calls += [
            ("ME UpdateDiscreteStates outs", me, lambda: _raw(
                lib, "fmi3UpdateDiscreteStates", V, V, V, V, V, V, V)(
                m, None, None, None, None, None, None)),
            ("ME EnterContinuousTimeMode", me, lambda: _raw(lib, "fmi3EnterContinuousTimeMode",
                                                            V)(m)),
            ("ME CompletedIntegratorStep outs", me, lambda: _raw(
                lib, "fmi3CompletedIntegratorStep", V, INT, V, V)(m, 0, None, None)),
            ("ME SetContinuousStates x", me, lambda: _raw(lib, "fmi3SetContinuousStates", V, V, Z)(
                m, None, 3)),
            ("ME GetContinuousStates x", me, lambda: _raw(lib, "fmi3GetContinuousStates", V, V, Z)(
                m, None, 3)),
            ("ME GetDerivatives dx", me, lambda: _raw(
                lib, "fmi3GetContinuousStateDerivatives", V, V, Z)(m, None, 3)),
            ("ME GetNominals", me, lambda: _raw(lib, "fmi3GetNominalsOfContinuousStates", V, V, Z)(
                m, None, 3)),
            ("GetNumberOfContinuousStates", f, lambda: _raw(
                lib, "fmi3GetNumberOfContinuousStates", V, V)(c, None)),
            ("GetNumberOfEventIndicators", f, lambda: _raw(
                lib, "fmi3GetNumberOfEventIndicators", V, V)(c, None)),
            ("DoStep on NULL instance", None, lambda: _raw(lib, "fmi3DoStep", V, D, D, INT, V, V, V,
                                                           V)(None, 0.0, 0.1, 0, None, None,
                                                              None, None)),
        ]
    for name, owner, call in calls:
        k = len(owner.messages) if owner is not None else 0
        status = call()
        emit(case=name, status=status, errors=owner.errors_since(k) if owner else [],
             expects_message=owner is not None and "EnterContinuousTimeMode" not in name)


#: values a fuzzed call draws its arguments from (no step long enough to take seconds)
FUZZ_VALUES = [0.0, 0.1, 1.0, 5.0, -0.1, 1e-12, 1e-9, 0.01, 1e3, -1e300, math.nan, math.inf]


def call_fuzz(version: str, fmu: str, where: str, n: int = 600, seed: int = 11) -> None:
    """Random sequences of FMI calls with random arguments: each returns a status, no error
    goes without a message, and the instance can always be reset and run again."""
    f = Fmu(version, fmu, where)
    rng = np.random.default_rng(seed)
    names = [v.name for v in f.md.modelVariables if v.type in ("Real", "Float64")]
    pick = lambda seq: seq[int(rng.integers(len(seq)))]  # noqa: E731
    fm = f.fmu
    state: list[Any] = []

    def enter() -> None:
        if version == "2.0":
            fm.setupExperiment(startTime=0.0)
            fm.enterInitializationMode()
        else:
            fm.enterInitializationMode()

    ops = {
        "enter": enter,
        "exit": fm.exitInitializationMode,
        "step": lambda: f.step(pick(FUZZ_VALUES + [0.0] * 4), pick([0.1, 0.5, *FUZZ_VALUES])),
        "set_real": lambda: f.set_real(pick(names), pick(FUZZ_VALUES)),
        "get_real": lambda: f.get_real(pick(names)),
        "set_int": lambda: f.set_int("solver.method", pick([0, 1, 2, -1, 99])),
        "terminate": fm.terminate,
        "reset": fm.reset,
        "get_state": lambda: state.append(f.get_state()),
        "set_state": lambda: f.set_state(pick(state)) if state else None,
        "round_trip": lambda: f.restore(f.serialize(f.get_state())),
    }
    keys = list(ops)
    silent = errors = 0
    for k in range(n):
        op = pick(keys)
        print(json.dumps({"running": k, "op": op}), flush=True)
        ok, errs = f.call_op(ops[op])
        errors += not ok
        silent += (not ok) and not errs
    fm.reset()
    f.start()
    f.step(0.0, DT)
    emit(case="call fuzz", n=n, errors=errors, silent_errors=silent,
         heave=f.get_real("Buoy.heave"))


SCENARIOS = {"call_fuzz": call_fuzz, "state_fields": state_fields, "state_fuzz": state_fuzz,
             "rk4_cap": rk4_cap, "set_checks": set_checks, "free_twice": free_twice,
             "null_args": null_args}

if __name__ == "__main__":
    version, fmu, where, scenario = sys.argv[1:5]
    SCENARIOS[scenario](version, fmu, where)
    emit(case="done")
