"""The FMU's compiled core loaded in-process (ctypes): a whole run in one C call.

The library is built from the sources :func:`floatsys.fmu.export.export_fmu` generates (the same
CasADi C code, core and embedded solvers) plus ``templates/fsys_batch.c``, so its results are
those of the FMU's Co-Simulation interface stepped at ``dt`` with the inputs held over each step
- without a co-simulation master in the loop. The core is compiled with ``-DFSYS_NATIVE``: it
then evaluates the model as :func:`floatsys.fmu.codegen.generate_native_casadi` writes it, with
the parameter-only part computed once per run and the time-only part once per distinct time;
each operation is the same, so the numbers are the FMU's bit for bit.
"""

from __future__ import annotations

import ctypes
from collections.abc import Mapping
from importlib import resources
from pathlib import Path
from typing import Any

import numpy as np

from floatsys.errors import FMUError, SimulationError
from floatsys.fmu import build, codegen
from floatsys.fmu.export import FMUOptionError, _model_of, _number, export_fmu
from floatsys.fmu.variables import METHODS

#: flags of the in-process library. It is built on this machine for this machine (the FMU
#: beside it keeps the portable build.CFLAGS), so it may use the host's instruction set;
#: -ffp-contract=off keeps the rounding of every operation (no fused multiply-add), so the
#: results stay those of the FMU bit for bit. Measured on the 3 h single_body run (RK4,
#: dt = 0.1 s, hoisted model): 0.075 s with the FMU's flags, 0.067 s with these. The generated
#: file stays at -O1: -O2 ran no faster (single_body regular 0.074 vs 0.075 s; irregular sea of
#: 300 components 0.752 vs 0.747 s per 1080 s) and took 19.9 s instead of 12.3 s to compile
#: in the irregular sea.
NATIVE_CFLAGS = ("-O3", "-march=native", "-ffp-contract=off", "-fPIC", "-fvisibility=hidden",
                 "-std=gnu99", "-DFSYS_NATIVE")
NATIVE_GENERATED_CFLAGS = ("-O1", "-march=native", "-ffp-contract=off", "-fPIC",
                           "-fvisibility=hidden", "-std=gnu99")
#: the host-specific flags, dropped when the compiler rejects them (older clang on arm64)
HOST_FLAGS = ("-march=native",)


def _compile(sources: list[Path], src: Path, lib: Path, obj: Path,
             objects: tuple[Path, ...]) -> Path:
    generated = (f"{codegen.NATIVE_STEM}.c",)
    try:
        return build.compile_library(sources, src, lib, obj, generated=generated,
                                     cflags=NATIVE_CFLAGS,
                                     generated_cflags=NATIVE_GENERATED_CFLAGS, objects=objects)
    except FMUError as exc:
        if "march" not in str(exc).partition("\n")[2]:  # the compiler's messages
            raise
    drop = [f for f in NATIVE_CFLAGS if f not in HOST_FLAGS]
    drop_gen = [f for f in NATIVE_GENERATED_CFLAGS if f not in HOST_FLAGS]
    return build.compile_library(sources, src, lib, obj, generated=generated,
                                 cflags=tuple(drop), generated_cflags=tuple(drop_gen),
                                 objects=objects)


class NativeModel:
    """A system compiled once, run many times from Python.

    Parameters
    ----------
    system
        A :class:`floatsys.System`.
    build_dir
        Build folder (default ``fmu_build/<name>-native``); the FMU of the same sources is
        written there too (``model.fmu``).
    """

    def __init__(self, system: Any, *, build_dir: str | Path | None = None) -> None:
        self.model = _model_of(system)
        name = str(getattr(system, "name", None) or "floatsys_model")
        root = Path(build_dir) if build_dir is not None else Path("fmu_build") / f"{name}-native"
        export_fmu(system, root / "model.fmu", build_dir=root)
        src = root / "fmu" / "sources"
        batch = resources.files("floatsys.fmu") / "templates" / "fsys_batch.c"
        (src / "fsys_batch.c").write_text(batch.read_text())
        codegen.generate_native_casadi(self.model, src)
        _, suffix = build.platform_dirs("2.0")
        # the FMU's object of its CasADi file (fsys_jac of the Rosenbrock solver; the largest
        # file, tens of seconds to compile in irregular seas) is linked in as it is
        lib = _compile([src / f"{codegen.NATIVE_STEM}.c", src / "fsys_core.c",
                        src / "fsys_batch.c"], src, root / "native" / f"libfsys{suffix}",
                       root / "native" / "obj", (root / "obj" / f"{codegen.CASADI_STEM}.o",))
        self._lib = ctypes.CDLL(str(lib))
        f = self._lib.fsys_batch_run
        dp = ctypes.POINTER(ctypes.c_double)
        f.argtypes = [dp, dp, dp, ctypes.c_int, ctypes.c_double, ctypes.c_long, dp,
                      ctypes.POINTER(ctypes.c_int), ctypes.c_int, dp, dp, ctypes.c_char_p,
                      ctypes.c_int]
        f.restype = ctypes.c_int
        self._run = f
        self.outputs = [s.name for s in self.model.outputs]
        run = dict(getattr(system, "run_defaults", None) or {})
        self.x0 = np.asarray(self.model.initial_state(run["x0"]) if run.get("x0")
                             else self.model.x0, float)

    def run(self, *, tf: float, dt: float, parameters: Mapping[str, float] | None = None,
            inputs: Mapping[str, Any] | None = None, outputs: list[str] | None = None,
            solver: str = "rosenbrock", rtol: float = 1e-7, atol: float = 1e-9,
            rk4_step: float = 0.01) -> tuple[np.ndarray, dict[str, np.ndarray]]:
        """Run from 0 to ``tf`` with outputs every ``dt``.

        Parameters
        ----------
        tf, dt
            End time and output (= input hold) step, s; ``tf`` a whole number of steps.
        parameters
            Overrides, ``name -> value``.
        inputs
            ``name -> constant or array`` of one value per step (``tf/dt`` values, held).
        outputs
            Output names (default: all).
        solver, rtol, atol, rk4_step
            As the FMU parameters ``solver.*``.

        Returns
        -------
        t, values
            Times (s) and ``output name -> array`` (SI).
        """
        tf, dt = _number("tf", tf), _number("dt", dt)
        n = round(tf / dt)
        if abs(n * dt - tf) > 1e-9 * tf:
            raise FMUOptionError(f"tf = {tf} is not a whole number of steps dt = {dt}")
        if solver not in METHODS:
            raise FMUOptionError(f"solver {solver!r}: use one of {sorted(METHODS)}")
        p = np.array(self.model.p0, float)
        for k, v in (parameters or {}).items():
            p[self.model.index("parameter", k)] = float(v)
        u = None
        if inputs:
            u = np.zeros((n, len(self.model.inputs)))
            for k, v in inputs.items():
                u[:, self.model.index("input", k)] = np.broadcast_to(np.asarray(v, float), (n,))
        names = self.outputs if outputs is None else list(outputs)
        idx = np.array([self.outputs.index(o) if o in self.outputs else -1 for o in names],
                       dtype=np.intc)
        unknown = [o for o in names if o not in self.outputs]
        if unknown:
            raise FMUOptionError(f"outputs: unknown {unknown}")
        y = np.empty((len(names), n + 1))  # one contiguous row per output
        stats = np.zeros(4)
        tol = np.array([_number("rtol", rtol, below=1.0), _number("atol", atol, below=1.0),
                        _number("rk4_step", rk4_step)])
        msg = ctypes.create_string_buffer(512)
        dp = ctypes.POINTER(ctypes.c_double)

        def ptr(a: np.ndarray | None) -> Any:
            return None if a is None else np.ascontiguousarray(a).ctypes.data_as(dp)

        u_c = None if u is None else np.ascontiguousarray(u)
        status = self._run(ptr(p), ptr(self.x0), ptr(tol), METHODS[solver], dt, n, ptr(u_c),
                           idx.ctypes.data_as(ctypes.POINTER(ctypes.c_int)), len(names),
                           ptr(y), ptr(stats), msg, len(msg))
        self.stats = dict(zip(("accepted", "rejected", "ode_evaluations", "jacobians"),
                              stats.tolist(), strict=True))
        if status != 0:
            raise SimulationError(f"native run failed: {msg.value.decode()}")
        return np.arange(n + 1) * dt, {nm: y[j] for j, nm in enumerate(names)}
