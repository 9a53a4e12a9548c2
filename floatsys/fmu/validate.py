"""Check an FMU with fmpy's validator and, when installed, fmutool (fmu-manipulation-toolbox)."""

from __future__ import annotations

import shutil
import subprocess
from pathlib import Path

from floatsys.errors import FMUError


def fmpy_problems(fmu: str | Path) -> list[str]:
    """Problems fmpy finds in the FMU's modelDescription (empty list: none)."""
    from fmpy.validation import validate_fmu

    return [str(p) for p in validate_fmu(str(fmu))]


def fmutool_available() -> bool:
    """Whether the ``fmutool`` command (package fmu-manipulation-toolbox) is on PATH."""
    return shutil.which("fmutool") is not None


def fmutool_problems(fmu: str | Path) -> list[str]:
    """Errors and warnings of ``fmutool -input FMU -check`` (empty list: none).

    Raises
    ------
    FMUError
        When fmutool is not installed or cannot run.
    """
    exe = shutil.which("fmutool")
    if exe is None:
        raise FMUError("fmutool is not installed (pip install fmu-manipulation-toolbox)")
    proc = subprocess.run([exe, "-input", str(fmu), "-check"], capture_output=True, text=True,
                          check=False)
    lines = (proc.stdout + proc.stderr).splitlines()
    problems = [ln.strip() for ln in lines
                if any(tag in ln for tag in ("ERROR", "WARNING", "FATAL", "CRITICAL"))]
    if proc.returncode != 0 and not problems:
        problems.append(f"fmutool exited with status {proc.returncode}")
    return problems


def validate(fmu: str | Path, *, fmutool: bool | None = None) -> list[str]:
    """Every problem fmpy (and fmutool, if ``fmutool`` or installed) report for ``fmu``.

    Parameters
    ----------
    fmu
        Path of the ``.fmu``.
    fmutool
        True: require fmutool; False: skip it; None: use it when installed.

    Returns
    -------
    list of str
        Problems, each prefixed with the checker that found it; empty when the FMU is clean.
    """
    problems = [f"fmpy: {p}" for p in fmpy_problems(fmu)]
    if fmutool or (fmutool is None and fmutool_available()):
        problems += [f"fmutool: {p}" for p in fmutool_problems(fmu)]
    return problems
