"""Compile the FMU sources with the system C compiler and pack the archive."""

from __future__ import annotations

import os
import platform
import shlex
import shutil
import subprocess
import zipfile
from pathlib import Path

from floatsys.errors import FMUError

#: flags the FMU is built with; -fvisibility=hidden keeps every symbol but the FMI entry points
#: private, so two FMUs loaded into one process cannot clash
CFLAGS = ("-O2", "-fPIC", "-fvisibility=hidden", "-std=gnu99")
#: the CasADi-generated file is straight-line code whose size grows with the wave components
#: (irregular seas: tens of thousands of statements); -O1 compiles it in about 2/3 of the time
#: of -O2 for the same speed of these expressions
GENERATED_CFLAGS = ("-O1", "-fPIC", "-fvisibility=hidden", "-std=gnu99")


def platform_dirs(fmi_version: str) -> tuple[str, str]:
    """The ``binaries/<platform>`` folder name and the shared-library suffix of this machine."""
    system, machine = platform.system(), platform.machine().lower()
    arch = {"amd64": "x86_64", "arm64": "aarch64"}.get(machine, machine)
    if system == "Linux":
        return ("linux64" if fmi_version == "2.0" else f"{arch}-linux"), ".so"
    if system == "Darwin":
        return ("darwin64" if fmi_version == "2.0" else f"{arch}-darwin"), ".dylib"
    raise FMUError(f"building FMUs on {system} is not supported (Linux and macOS are)")


def compiler() -> list[str]:
    """The C compiler command: $CC, else cc/gcc/clang on PATH."""
    cc = os.environ.get("CC")
    if cc:
        return shlex.split(cc)
    for name in ("cc", "gcc", "clang"):
        if shutil.which(name):
            return [name]
    raise FMUError("no C compiler found: install gcc or clang, or set CC")


def compile_library(sources: list[Path], include_dir: Path, output: Path, objdir: Path, *,
                    generated: tuple[str, ...] = (), cflags: tuple[str, ...] = CFLAGS,
                    generated_cflags: tuple[str, ...] = GENERATED_CFLAGS,
                    objects: tuple[Path, ...] = ()) -> Path:
    """Compile ``sources`` into the shared library ``output``.

    Parameters
    ----------
    sources
        C files.
    include_dir
        Folder of the headers.
    output
        The shared library to write.
    objdir
        Folder for the object files.
    generated
        Names of the machine-generated files among ``sources`` (compiled with
        ``generated_cflags``).
    cflags, generated_cflags
        Compiler flags of the other files and of the generated ones.
    objects
        Object files compiled before, linked in as they are.

    Raises
    ------
    FMUError
        With the compiler's messages when compilation fails.
    """
    output.parent.mkdir(parents=True, exist_ok=True)
    objdir.mkdir(parents=True, exist_ok=True)
    linked = [str(o) for o in objects]
    for src in sources:
        flags = generated_cflags if src.name in generated else cflags
        obj = objdir / (src.stem + ".o")
        _run([*compiler(), *flags, f"-I{include_dir}", "-c", str(src), "-o", str(obj)])
        linked.append(str(obj))
    _run([*compiler(), "-shared", "-fvisibility=hidden", "-o", str(output), *linked, "-lm"])
    return output


def _run(cmd: list[str]) -> None:
    proc = subprocess.run(cmd, capture_output=True, text=True, check=False)
    if proc.returncode != 0:
        raise FMUError(f"C compilation failed ({' '.join(cmd)}):\n{proc.stderr.strip()}")


def pack(root: Path, fmu_path: Path) -> Path:
    """Zip the FMU tree ``root`` (modelDescription.xml, binaries/, sources/) into ``fmu_path``."""
    fmu_path.parent.mkdir(parents=True, exist_ok=True)
    tmp = fmu_path.with_name(fmu_path.name + ".tmp")
    with zipfile.ZipFile(tmp, "w", zipfile.ZIP_DEFLATED) as z:
        for f in sorted(root.rglob("*")):
            if f.is_file():
                z.write(f, f.relative_to(root).as_posix())
    os.replace(tmp, fmu_path)
    return fmu_path
