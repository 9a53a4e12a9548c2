"""A corpus of mutated hydro files, made in tmp_path from real files in ../shared/data.

Every case must either raise a :class:`floatsys.errors.FloatsysError` that names the file (and
the line, for line-oriented damage in text formats), or read *correctly*: equal to the
undamaged file, or, for "units off by rho", exactly rho times it (such a file is
syntactically valid, so it reads "correctly" by construction; see the plausibility test at the
end). Never another exception.

The readers' own tests (tests/test_io_*.py) already cover: truncation mid-line/at a row
boundary, bad tokens, DOF index out of range, duplicate rows, empty and binary numeric/.out
files, CRLF, missing companion files, missing/misshapen Capytaine and BEMIO variables and a
truncated NetCDF/HDF5. This corpus adds the other kinds of damage, on other files.
"""

from __future__ import annotations

import re
import shutil
import warnings
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from conftest import SHARED_DATA, TEST01_OUT

from floatsys.errors import FloatsysError, MissingDensityError
from floatsys.io import read_hydro

ELLIPSOID = "WEC-Sim/examples/BEMIO/WAMIT/Ellipsoid/ellipsoid"
CAPY_SPHERE = "WEC-Sim/examples/BEMIO/CAPYTAINE/sphere/outputs/sphere_hydrodynamics.nc"
BEMIO_SPHERE_H5 = "HydroChrono/demos/sphere/hydroData/sphere.h5"
RHO = 1025.0
#: Reader options per base file (TEST01 has no w = 0 / inf rows; the Capytaine sphere no inf).
OPTIONS: dict[str, dict[str, Any]] = {
    "out": {"rho": RHO, "require_limits": False},
    "num": {"rho": RHO, "g": 9.81},
    "nc": {"added_mass_inf": "highest"},
    "h5": {},
}
COMPARED = ("added_mass", "radiation_damping", "added_mass_inf", "hydrostatic_stiffness",
            "excitation_force")


@dataclass(frozen=True)
class Case:
    """One damaged file: how to make it and what reading it must give."""

    name: str
    base: str  # "out" | "num" | "nc" | "h5"
    mutate: Callable[[Path], Path]  # damages the copy in place, returns the path to read
    #: "error"; "either" (an error, or reads the same as the undamaged file); "same" (reads the
    #: same as the undamaged file, no error); "scaled" (reads
    #: factor x the undamaged file); "warns" (reads what the file says, with a warning that
    #: contains ``warning``)
    expect: str
    line: bool = False  # the error must carry a line number
    options: dict[str, Any] = field(default_factory=dict)
    factor: float = 1.0
    warning: str = ""
    same_on_common: bool = False  # "warns": equal to the undamaged file at the common omegas


# ----------------------------------------------------------------------------- text helpers

def _text(p: Path) -> str:
    return p.read_bytes().decode("latin-1")


def _put(p: Path, text: str) -> None:
    p.write_bytes(text.encode("latin-1"))


def _lines_edit(p: Path, fn: Callable[[list[str]], list[str]]) -> Path:
    _put(p, "\n".join(fn(_text(p).split("\n"))))
    return p


def _first_data_row(lines: list[str], pattern: str) -> int:
    rx = re.compile(pattern)
    return next(i for i, ln in enumerate(lines) if rx.match(ln))


_NUM = r"\s*-?\d\.\d+E[+-]\d\d"
OUT_AB_ROW = r"^\s+3\s+3\s+" + _NUM[3:] + r"\s+" + _NUM[3:] + r"\s*$"


def _replace_token(lines: list[str], row: int, col: int, new: str) -> list[str]:
    parts = lines[row].split()
    parts[col] = new
    lines[row] = "  " + "  ".join(parts)
    return lines


def out_truncate_half(p: Path) -> Path:
    data = p.read_bytes()
    p.write_bytes(data[: len(data) // 2])
    return p


def out_junk_appended(p: Path) -> Path:
    rng = np.random.default_rng(1)
    p.write_bytes(p.read_bytes() + rng.integers(0, 256, 4096, dtype=np.uint8).tobytes())
    return p


def cr_only(p: Path) -> Path:
    _put(p, _text(p).replace("\r\n", "\n").replace("\n", "\r"))
    return p


def mixed_endings(p: Path) -> Path:
    lines = _text(p).replace("\r\n", "\n").split("\n")
    _put(p, "".join(ln + ("\r\n" if i % 2 else "\n") for i, ln in enumerate(lines)))
    return p


def utf16(p: Path) -> Path:
    p.write_bytes(_text(p).encode("utf-16"))
    return p


def tabs(p: Path) -> Path:
    _put(p, re.sub(r"(?<=\S) {2,}(?=\S)", "\t", _text(p)))
    return p


def out_nul_in_row(p: Path) -> Path:
    def edit(lines: list[str]) -> list[str]:
        i = _first_data_row(lines, OUT_AB_ROW)
        lines[i] = lines[i][:12] + "\x00\x00\x00" + lines[i][15:]
        return lines
    return _lines_edit(p, edit)


def out_nan_added_mass(p: Path) -> Path:
    return _lines_edit(p, lambda ls: _replace_token(ls, _first_data_row(ls, OUT_AB_ROW), 2,
                                                    "NaN"))


def out_heave_damping_negated(p: Path) -> Path:
    # B33 < 0 at every period: radiation that adds energy (a sign error in a writer)
    def edit(lines: list[str]) -> list[str]:
        rx = re.compile(OUT_AB_ROW)
        for i, ln in enumerate(lines):
            if rx.match(ln):
                i_, j_, a, b = ln.split()
                lines[i] = f"     {i_}     {j_}   {a}  -{b}"
        return lines
    return _lines_edit(p, edit)


def out_gravity_garbled(p: Path) -> Path:
    _put(p, _text(p).replace("Gravity:     9.80665", "Gravity:     9.8O665", 1))
    return p


def out_drop_period_header(p: Path) -> Path:
    # the second "Wave period" header line is lost: its table would join the first period's
    def edit(lines: list[str]) -> list[str]:
        hits = [i for i, ln in enumerate(lines) if "Wave period (sec)" in ln]
        del lines[hits[1]]
        return lines
    return _lines_edit(p, edit)


# ----------------------------------------------------------------------------- numeric set

def _num(p: Path, suffix: str) -> Path:
    return p.with_suffix(suffix)


def _num_edit(suffix: str, fn: Callable[[list[str]], list[str]]) -> Callable[[Path], Path]:
    def mutate(p: Path) -> Path:
        _lines_edit(_num(p, suffix), fn)
        return p
    mutate.__name__ = fn.__name__
    return mutate


def _rows(lines: list[str], ncols: int) -> list[int]:
    return [i for i, ln in enumerate(lines) if len(ln.split()) == ncols]


def swap_per_abar(lines: list[str]) -> list[str]:
    for i in _rows(lines, 5)[:50]:
        per, a, b, abar, bbar = lines[i].split()
        lines[i] = f" {abar} {a} {b} {per} {bbar}"
    return lines


def swap_mod_pha(lines: list[str]) -> list[str]:
    for i in _rows(lines, 7)[:20]:
        c = lines[i].split()
        c[3], c[4] = c[4], c[3]
        lines[i] = "  " + "  ".join(c)
    return lines


def drop_limits(lines: list[str]) -> list[str]:
    return [ln for ln in lines if not (ln.split()[:1] and ln.split()[0] in
                                       ("-1.000000E+00", "0.000000E+00"))]


def nan_in_1(lines: list[str]) -> list[str]:
    return _replace_token(lines, _rows(lines, 5)[100], 3, "NaN")


def inf_in_3(lines: list[str]) -> list[str]:
    return _replace_token(lines, _rows(lines, 7)[30], 5, "Infinity")


def fortran_d_exponent(lines: list[str]) -> list[str]:
    return [ln.replace("E+", "D+").replace("E-", "D-") if i else ln
            for i, ln in enumerate(lines)]


def extra_column(lines: list[str]) -> list[str]:
    i = _rows(lines, 5)[10]
    lines[i] = lines[i] + "  9.999999E+00"
    return lines


def missing_pair(lines: list[str]) -> list[str]:
    # one (I, J) entry of one period is missing
    rows = _rows(lines, 5)
    del lines[rows[200]]
    return lines


def hst_half(lines: list[str]) -> list[str]:
    return lines[: 1 + (len(lines) - 1) // 2]


def hst_bad_dof(lines: list[str]) -> list[str]:
    return _replace_token(lines, 5, 1, "7")


def heading_garbled(lines: list[str]) -> list[str]:
    return _replace_token(lines, _rows(lines, 7)[3], 1, "0.0.0")


def header_binary(lines: list[str]) -> list[str]:
    lines[0] = "\x89PNG\x1a\x00\xff\xfe binary header"
    return lines


def scale_1_by_rho(lines: list[str]) -> list[str]:
    out = []
    for ln in lines:
        c = ln.split()
        if len(c) in (4, 5) and c[0][0] in "-0123456789":
            try:
                vals = [float(v) for v in c]
            except ValueError:
                out.append(ln)
                continue
            c = c[:3] + [f"{RHO * v:.6E}" for v in vals[3:]]
            ln = "  " + "  ".join(c)
        out.append(ln)
    return out


def only_zero_frequency_row(lines: list[str]) -> list[str]:
    return ["  -1.000000E+00     1     1   1.000000E+00"]


def num_cr_only(p: Path) -> Path:
    for s in (".1", ".3", ".hst"):
        cr_only(_num(p, s))
    return p


# ----------------------------------------------------------------------------- NetCDF / HDF5

def _nc_edit(fn: Callable[[Any], Any]) -> Callable[[Path], Path]:
    def mutate(p: Path) -> Path:
        import xarray as xr

        ds = xr.load_dataset(p)
        ds = fn(ds)
        p.unlink()
        ds.to_netcdf(p)
        return p
    mutate.__name__ = fn.__name__
    return mutate


def nc_nan(ds: Any) -> Any:
    am = ds["added_mass"].values.copy()
    am[10, 2, 2] = np.nan
    ds["added_mass"] = (ds["added_mass"].dims, am)
    return ds


def nc_transposed(ds: Any) -> Any:
    return ds.transpose(*reversed(list(ds["added_mass"].dims)), ...)


def nc_descending_omega(ds: Any) -> Any:
    return ds.isel(omega=slice(None, None, -1))


def nc_no_rho(ds: Any) -> Any:
    return ds.drop_vars("rho")


def nc_rho_text(ds: Any) -> Any:
    return ds.assign_coords(rho="one thousand")


def nc_negative_omega(ds: Any) -> Any:
    w = ds["omega"].values.copy()
    w[10] = -w[10]  # a row with finite data (the first three rows of this file are NaN)
    return ds.assign_coords(omega=w)


def nc_scaled_by_rho(ds: Any) -> Any:
    for v in ("added_mass", "radiation_damping"):
        ds[v] = ds[v] * RHO
    return ds


def nc_complex_dim3(ds: Any) -> Any:
    ex = ds["excitation_force"]
    data = np.concatenate([ex.values, ex.values[:1]], axis=ex.dims.index("complex"))
    ds = ds.drop_vars(["excitation_force", "diffraction_force", "Froude_Krylov_force",
                       "complex"])
    ds["excitation_force"] = (ex.dims, data)
    return ds


def nc_empty(p: Path) -> Path:
    p.write_bytes(b"")
    return p


def nc_is_hdf5_of_something_else(p: Path) -> Path:
    shutil.copyfile(SHARED_DATA / BEMIO_SPHERE_H5, p)
    return p


def _h5_edit(fn: Callable[[Any], None]) -> Callable[[Path], Path]:
    def mutate(p: Path) -> Path:
        import h5py

        with h5py.File(p, "r+") as f:
            fn(f)
        return p
    mutate.__name__ = fn.__name__
    return mutate


def h5_nan(f: Any) -> None:
    d = f["body1/hydro_coeffs/added_mass/all"]
    a = d[...]
    a[2, 2, 7] = np.nan
    d[...] = a


def h5_no_rho(f: Any) -> None:
    del f["simulation_parameters/rho"]


def h5_rho_text(f: Any) -> None:
    del f["simulation_parameters/rho"]
    f["simulation_parameters/rho"] = np.bytes_(b"1000 kg/m3")


def h5_duplicate_w(f: Any) -> None:
    d = f["simulation_parameters/w"]
    w = d[...]
    w[5] = w[4]
    d[...] = w


def h5_negative_depth(f: Any) -> None:
    f["simulation_parameters/water_depth"][...] = -50.0


def out_radiation_title_renamed(p: Path) -> Path:
    """The radiation tables' titles renamed: their rows belong to no table (was A = B = 0)."""
    _put(p, _text(p).replace("ADDED-MASS AND DAMPING", "ADDED MASS & DAMPING"))
    return p


def out_radiation_tables_absent(p: Path) -> Path:
    return _lines_edit(p, lambda ls: [ln for ln in ls if "ADDED-MASS" not in ln])


def _ulen(value: str) -> Callable[[Path], Path]:
    def mutate(p: Path) -> Path:
        _put(p, re.sub(r"(Length scale:\s+)\S+", lambda m: m.group(1) + value, _text(p)))
        return p
    mutate.__name__ = f"out_ulen_{value}"
    return mutate


def num_bom(p: Path) -> Path:
    """A UTF-8 byte-order mark before the header line: reads the same."""
    q = _num(p, ".1")
    q.write_bytes(b"\xef\xbb\xbf" + q.read_bytes())
    return p


def _inf_surge_row_first(lines: list[str]) -> list[str]:
    """Drop the header and put the A_inf surge row (PER 0, I = J = 1) first."""
    rows = lines[1:]
    k = next(i for i, ln in enumerate(rows)
             if ln.split()[:3] and float(ln.split()[0]) == 0.0 and ln.split()[1:3] == ["1", "1"])
    return [rows[k], *rows[:k], *rows[k + 1:]]


def num_bom_no_header(p: Path) -> Path:
    """No header, a BOM glued to the first data row, the A_inf surge one (it was dropped as a
    header: A_inf surge 0 instead of its value)."""
    q = _num(p, ".1")
    text = "\n".join(_inf_surge_row_first(_text(q).split("\n")))
    q.write_bytes(b"\xef\xbb\xbf" + text.encode("latin-1"))
    return p


def num_stray_character_first_row(p: Path) -> Path:
    """No header, one stray character before the first data row: an error at line 1."""
    def edit(lines: list[str]) -> list[str]:
        rows = _inf_surge_row_first(lines)
        return ["x" + rows[0].lstrip(), *rows[1:]]
    return _num_edit(".1", edit)(p)


def h5_wave_dir_text(f: Any) -> None:
    del f["simulation_parameters/wave_dir"]
    f["simulation_parameters/wave_dir"] = np.bytes_(b"0 deg")


def h5_text_file(p: Path) -> Path:
    p.write_text("this is not an HDF5 file\n")
    return p


def h5_empty(p: Path) -> Path:
    p.write_bytes(b"")
    return p


CASES = [
    Case("out-truncated-half", "out", out_truncate_half, "error", line=True),
    Case("out-binary-junk-appended", "out", out_junk_appended, "either"),
    Case("out-cr-only-line-endings", "out", cr_only, "either"),
    Case("out-mixed-line-endings", "out", mixed_endings, "either"),
    Case("out-utf16", "out", utf16, "either"),
    Case("out-tabs", "out", tabs, "either"),
    Case("out-nul-bytes-in-row", "out", out_nul_in_row, "error", line=True),
    Case("out-nan-added-mass", "out", out_nan_added_mass, "error", line=True),
    Case("out-heave-damping-negated", "out", out_heave_damping_negated, "warns",
         warning="negative"),
    Case("out-gravity-garbled", "out", out_gravity_garbled, "error", line=True),
    Case("out-period-header-lost", "out", out_drop_period_header, "error", line=True),
    Case("out-radiation-title-renamed", "out", out_radiation_title_renamed, "error",
         line=True),
    Case("out-radiation-tables-absent", "out", out_radiation_tables_absent, "error",
         line=True),
    Case("out-length-scale-zero", "out", _ulen("0.0"), "error", line=True),
    Case("out-length-scale-negative", "out", _ulen("-1.0"), "error", line=True),
    Case("num-bom-before-header", "num", num_bom, "same"),
    Case("num-bom-no-header", "num", num_bom_no_header, "same"),
    Case("num-stray-character-first-row", "num", num_stray_character_first_row, "error",
         line=True),
    Case("num-swapped-per-abar", "num", _num_edit(".1", swap_per_abar), "error", line=True),
    Case("num-swapped-mod-pha", "num", _num_edit(".3", swap_mod_pha), "error", line=True),
    Case("num-missing-limits", "num", _num_edit(".1", drop_limits), "error"),
    Case("num-nan", "num", _num_edit(".1", nan_in_1), "error", line=True),
    Case("num-infinity", "num", _num_edit(".3", inf_in_3), "error", line=True),
    Case("num-fortran-d-exponent", "num", _num_edit(".1", fortran_d_exponent), "either"),
    Case("num-extra-column", "num", _num_edit(".1", extra_column), "error", line=True),
    Case("num-missing-pair", "num", _num_edit(".1", missing_pair), "error"),
    Case("num-hst-half", "num", _num_edit(".hst", hst_half), "error"),
    Case("num-hst-dof-7", "num", _num_edit(".hst", hst_bad_dof), "error", line=True),
    Case("num-heading-garbled", "num", _num_edit(".3", heading_garbled), "error", line=True),
    Case("num-binary-header", "num", _num_edit(".1", header_binary), "either"),
    Case("num-cr-only-line-endings", "num", num_cr_only, "either"),
    Case("num-only-zero-frequency-row", "num", _num_edit(".1", only_zero_frequency_row),
         "error"),
    Case("num-units-off-by-rho", "num", _num_edit(".1", scale_1_by_rho), "scaled",
         factor=RHO),
    Case("nc-nan", "nc", _nc_edit(nc_nan), "warns", warning="dropped", same_on_common=True),
    Case("nc-dims-transposed", "nc", _nc_edit(nc_transposed), "either"),
    Case("nc-descending-omega", "nc", _nc_edit(nc_descending_omega), "either"),
    Case("nc-no-rho", "nc", _nc_edit(nc_no_rho), "error"),
    Case("nc-rho-text", "nc", _nc_edit(nc_rho_text), "error"),
    Case("nc-negative-omega", "nc", _nc_edit(nc_negative_omega), "error"),
    Case("nc-complex-dim-3", "nc", _nc_edit(nc_complex_dim3), "error"),
    Case("nc-units-off-by-rho", "nc", _nc_edit(nc_scaled_by_rho), "scaled", factor=RHO),
    Case("nc-empty", "nc", nc_empty, "error"),
    Case("nc-hdf5-of-another-format", "nc", nc_is_hdf5_of_something_else, "error"),
    Case("h5-nan", "h5", _h5_edit(h5_nan), "error"),
    Case("h5-no-rho", "h5", _h5_edit(h5_no_rho), "error"),
    Case("h5-rho-text", "h5", _h5_edit(h5_rho_text), "error"),
    Case("h5-duplicate-w", "h5", _h5_edit(h5_duplicate_w), "error"),
    # BEMIO's convention: depth <= 0 means infinite depth (io/bemio.py), so this reads
    Case("h5-negative-depth", "h5", _h5_edit(h5_negative_depth), "either"),
    Case("h5-wave-dir-text", "h5", _h5_edit(h5_wave_dir_text), "error"),
    Case("h5-text-file", "h5", h5_text_file, "error"),
    Case("h5-empty", "h5", h5_empty, "error"),
]
#: Cases that currently fail the contract in a reader this file does not own (see the report).
KNOWN: dict[str, str] = {
}


def _base_path(base: str) -> Path:
    rel = {"out": TEST01_OUT, "num": ELLIPSOID + ".1", "nc": CAPY_SPHERE,
           "h5": BEMIO_SPHERE_H5}[base]
    p = SHARED_DATA / rel
    if not p.exists():
        pytest.skip(f"verification data not present: {p}")
    return p


def _copy(base: str, tmp: Path) -> Path:
    src = _base_path(base)
    if base == "num":
        for s in (".1", ".3", ".hst"):
            shutil.copyfile(src.with_suffix(s), tmp / f"damaged{s}")
        return tmp / "damaged.1"
    dst = tmp / f"damaged{''.join(src.suffixes[-1:])}"
    shutil.copyfile(src, dst)
    dst.chmod(0o644)
    return dst


def _read(p: Path, base: str, extra: dict[str, Any], seen: list[str] | None = None) -> Any:
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        ds = read_hydro(p, **{**OPTIONS[base], **extra})
    if seen is not None:
        seen.extend(str(w.message) for w in caught)
    return ds


_BASELINES: dict[str, Any] = {}


def _baseline(base: str, tmp: Path) -> Any:
    if base not in _BASELINES:
        d = tmp / f"baseline-{base}"
        d.mkdir()
        _BASELINES[base] = _read(_copy(base, d), base, {})
    return _BASELINES[base]


def _same(ds: Any, ref: Any, factor: float) -> None:
    for var in COMPARED:
        if var not in ref:
            continue
        scale = factor if var in ("added_mass", "radiation_damping", "added_mass_inf") else 1.0
        a = ds[var].transpose(*ref[var].dims).values
        b = ref[var].values * scale
        np.testing.assert_allclose(a, b, rtol=1e-5, atol=1e-9 * np.abs(b).max(),
                                   err_msg=f"{var} read differently")


@pytest.mark.parametrize("case", [
    pytest.param(c, id=c.name, marks=[pytest.mark.xfail(strict=True, reason=KNOWN[c.name])]
                 if c.name in KNOWN else []) for c in CASES])
def test_damaged_file_gives_a_floatsys_error_or_reads_correctly(case: Case, tmp_path: Path):
    ref = _baseline(case.base, tmp_path)
    work = tmp_path / "case"
    work.mkdir()
    path = case.mutate(_copy(case.base, work))
    seen: list[str] = []
    try:
        ds = _read(path, case.base, case.options, seen)
    except FloatsysError as exc:
        assert case.expect in ("error", "either"), f"{case.name}: should read, got {exc}"
        msg = str(exc)
        assert path.name in msg or path.stem in msg, f"error does not name the file: {msg}"
        if case.line:
            line = getattr(exc, "line", None)
            assert line is not None and line >= 1, f"error has no line number: {msg}"
        return
    assert case.expect != "error", f"{case.name}: damaged file read without an error"
    if case.expect == "warns":
        assert any(case.warning in w and path.stem in w for w in seen), seen
        if case.same_on_common:
            common = np.intersect1d(ds["omega"].values, ref["omega"].values)
            assert common.size >= ds.sizes["omega"] - 1
            _same(ds.sel(omega=common), ref.sel(omega=common), 1.0)
        return
    _same(ds, ref, case.factor)


def test_corpus_size():
    assert len(CASES) >= 20
    assert len({c.name for c in CASES}) == len(CASES)
    assert {c.base for c in CASES} == {"out", "num", "nc", "h5"}


def test_units_off_by_rho_is_visible_in_the_added_mass_to_displaced_mass_ratio(tmp_path):
    """A file in the wrong units is valid syntax; what *can* flag it is physics: the heave
    added mass of a surface-piercing body is O(0.1 .. 2) times its displaced mass rho V, and
    a dimensional value read as nondimensional is rho (~1000) times too large."""
    ref = _baseline("num", tmp_path)
    work = tmp_path / "scaled"
    work.mkdir()
    path = _num_edit(".1", scale_1_by_rho)(_copy("num", work))
    bad = _read(path, "num", {})
    volume = 76.21  # ellipsoid displaced volume (m^3), ../shared/data/README.md case G
    label = f"{ref['body'].values[0]!s}.heave"

    def ratio(ds: Any) -> float:
        a33 = float(ds["added_mass_inf"].sel(influenced_dof=label, radiating_dof=label))
        return a33 / (ds.attrs["rho"] * volume)

    assert 0.05 < ratio(ref) < 5.0
    assert ratio(bad) > 100.0


def test_missing_density_is_its_own_error(tmp_path):
    work = tmp_path / "no-rho"
    work.mkdir()
    path = _h5_edit(h5_no_rho)(_copy("h5", work))
    with pytest.raises(MissingDensityError):
        _read(path, "h5", {})
