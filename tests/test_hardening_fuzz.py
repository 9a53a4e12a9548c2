"""Property-based fuzzing of the hydro readers (hypothesis, bounded to run in seconds).

Property: reading a damaged file either raises a FloatsysError that names the file, or returns
HydroData that satisfy the schema (finite ascending omega > 0, finite coefficients). Nothing
else: no IndexError, UnicodeDecodeError, KeyError, numpy or h5py traceback.
"""

from __future__ import annotations

import itertools
import shutil
import warnings
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SHARED_DATA, TEST01_OUT
from hypothesis import HealthCheck, event, given, settings
from hypothesis import strategies as st

from floatsys.errors import FloatsysError
from floatsys.io import read_hydro

CAPY_SPHERE = "WEC-Sim/examples/BEMIO/CAPYTAINE/sphere/outputs/sphere_hydrodynamics.nc"
FUZZ = settings(max_examples=40, deadline=None, derandomize=True,
                suppress_health_check=[HealthCheck.too_slow])
_counter = itertools.count()


def _shared(rel: str) -> Path:
    p = SHARED_DATA / rel
    if not p.exists():
        pytest.skip(f"verification data not present: {p}")
    return p


@pytest.fixture(scope="module")
def work(tmp_path_factory: pytest.TempPathFactory) -> Path:
    return tmp_path_factory.mktemp("fuzz")


@pytest.fixture(scope="module")
def out_lines() -> list[str]:
    return _shared(TEST01_OUT).read_bytes().decode("latin-1").split("\n")


@pytest.fixture(scope="module")
def numeric_set(work: Path) -> dict[str, list[str]]:
    """A small valid WAMIT numeric set (3 periods) written from TEST01 by floatsys' writer."""
    from floatsys.io.wamit_writer import write_wamit_numeric

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        hydro = read_hydro(_shared(TEST01_OUT), rho=1000.0, require_limits=False)
    d = work / "numeric-base"
    d.mkdir()
    files = write_wamit_numeric(hydro, d / "t01")
    return {f.suffix: f.read_text().split("\n") for f in files}


def check_contract(path: Path, note: bool = True, **options: Any) -> str:
    """Read ``path``; assert the fuzzing property; return "error" or "read" (``note``: record
    the outcome in the hypothesis statistics, ``--hypothesis-show-statistics``)."""
    try:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            ds = read_hydro(path, **options)
    except FloatsysError as exc:
        msg = str(exc)
        assert path.name in msg or path.stem in msg, f"error does not name the file: {msg}"
        if note:
            event(f"error {type(exc).__name__}")
        return "error"
    w = ds["omega"].values
    assert w.size >= 1 and np.all(np.isfinite(w)) and np.all(w > 0)
    assert np.all(np.diff(w) > 0)
    for var in ("added_mass", "radiation_damping", "added_mass_inf", "hydrostatic_stiffness",
                "excitation_force"):
        assert np.all(np.isfinite(ds[var].values)), f"{var} has non-finite values"
    if note:
        event("read")
    return "read"


#: One edit of a text file: (kind, position 0..1, payload).
EDIT = st.tuples(
    st.sampled_from(["delete", "duplicate", "swap", "token", "junk", "truncate", "blank"]),
    st.floats(0.0, 1.0),
    st.one_of(st.text(max_size=12), st.sampled_from(["NaN", "inf", "-1", "1e400", "0", "7",
                                                     "1.0D+00", "--", "\x00", "\t"])),
)


def apply_edits(lines: list[str], edits: list[tuple[str, float, str]]) -> str:
    lines = list(lines)
    for kind, pos, payload in edits:
        if not lines:
            break
        i = min(int(pos * len(lines)), len(lines) - 1)
        if kind == "delete":
            del lines[i]
        elif kind == "duplicate":
            lines.insert(i, lines[i])
        elif kind == "swap" and i + 1 < len(lines):
            lines[i], lines[i + 1] = lines[i + 1], lines[i]
        elif kind == "token":
            parts = lines[i].split()
            if parts:
                parts[int(pos * 997) % len(parts)] = payload
                lines[i] = "  " + "  ".join(parts)
        elif kind == "junk":
            lines.insert(i, payload)
        elif kind == "truncate":
            text = "\n".join(lines)
            return text[: int(pos * len(text))]
        elif kind == "blank":
            lines[i] = ""
    return "\n".join(lines)


def _fresh(work: Path, name: str) -> Path:
    d = work / f"case{next(_counter)}"
    d.mkdir()
    return d / name


@pytest.mark.slow
@FUZZ
@given(edits=st.lists(EDIT, min_size=1, max_size=4))
def test_fuzzed_wamit_out(work, out_lines, edits):
    p = _fresh(work, "fuzz.out")
    p.write_bytes(apply_edits(out_lines, edits).encode("utf-8", "surrogatepass"))
    check_contract(p, rho=1000.0, require_limits=False)


@FUZZ
@given(which=st.sampled_from([".1", ".3", ".hst"]),
       edits=st.lists(EDIT, min_size=1, max_size=4))
def test_fuzzed_wamit_numeric(work, numeric_set, which, edits):
    p = _fresh(work, "t01.1")
    for suffix, lines in numeric_set.items():
        text = apply_edits(lines, edits) if suffix == which else "\n".join(lines)
        p.with_suffix(suffix).write_bytes(text.encode("utf-8", "surrogatepass"))
    check_contract(p, rho=1000.0, g=9.81)


ROW = st.tuples(st.one_of(st.sampled_from([-1.0, 0.0]), st.floats(allow_nan=True,
                                                                   allow_infinity=True)),
                st.integers(-1, 8), st.integers(-1, 8),
                st.floats(allow_nan=True, allow_infinity=True),
                st.floats(allow_nan=True, allow_infinity=True))


@FUZZ
@given(rows=st.lists(ROW, min_size=0, max_size=30))
def test_generated_radiation_rows(work, numeric_set, rows):
    p = _fresh(work, "gen.1")
    p.write_text("\n".join(f"{a:.6E} {i:5d} {j:5d} {x:.6E} {y:.6E}" for a, i, j, x, y in rows))
    for suffix in (".3", ".hst"):
        p.with_suffix(suffix).write_text("\n".join(numeric_set[suffix]))
    check_contract(p, rho=1000.0, g=9.81)


@FUZZ
@given(suffix=st.sampled_from([".out", ".1", ".nc", ".h5", ".hst"]),
       data=st.binary(max_size=2048))
def test_random_bytes(work, suffix, data):
    p = _fresh(work, f"junk{suffix}")
    p.write_bytes(data)
    if suffix in (".1", ".hst"):
        for s in (".1", ".3", ".hst"):
            if not p.with_suffix(s).exists():
                p.with_suffix(s).write_bytes(data)
    check_contract(p, rho=1000.0, g=9.81)


@pytest.fixture(scope="module")
def capytaine_ds():
    import xarray as xr

    return xr.load_dataset(_shared(CAPY_SPHERE))


@FUZZ
@given(var=st.sampled_from(["added_mass", "radiation_damping", "excitation_force",
                            "hydrostatic_stiffness", "omega", "rho", "g", "water_depth"]),
       pos=st.floats(0.0, 1.0),
       value=st.one_of(st.floats(allow_nan=True, allow_infinity=True),
                       st.sampled_from([0.0, -1.0, 1e300]),
                       st.text(max_size=6)))
@pytest.mark.slow
def test_fuzzed_capytaine_values(work, capytaine_ds, var, pos, value):
    ds = capytaine_ds.copy(deep=True)
    arr = ds[var].values.copy()
    if isinstance(value, str):
        # text for a numeric variable: the variable is lost (a text rho/g is the corpus case
        # nc-rho-text, a known bare ValueError, so it is not fuzzed again here)
        if var != "omega":
            ds = ds.drop_vars(var)
    else:
        flat = arr.reshape(-1)
        flat[min(int(pos * flat.size), flat.size - 1)] = value
        if var == "omega":
            ds = ds.assign_coords(omega=flat.reshape(arr.shape))
        elif var in ds.coords:
            ds = ds.assign_coords({var: flat.reshape(arr.shape)})
        else:
            ds[var] = (ds[var].dims, flat.reshape(arr.shape))
    p = _fresh(work, "fuzz.nc")
    ds.to_netcdf(p)
    check_contract(p, added_mass_inf="highest")


def test_fuzz_fixture_baselines_read(work, numeric_set):
    """The unmutated inputs read (so the fuzzing starts from valid files)."""
    p = _fresh(work, "t01.1")
    for suffix, lines in numeric_set.items():
        p.with_suffix(suffix).write_text("\n".join(lines))
    assert check_contract(p, note=False, rho=1000.0, g=9.81) == "read"
    q = _fresh(work, "test01.out")
    shutil.copyfile(_shared(TEST01_OUT), q)
    assert check_contract(q, note=False, rho=1000.0, require_limits=False) == "read"
