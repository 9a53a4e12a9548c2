"""WAMIT numeric set reader (.1 .3 .3fk .3sc .hst): agreement with the .out of the same run,
header/line-ending variants, and damaged copies made in tmp_path."""

from __future__ import annotations

import shutil
from pathlib import Path

import numpy as np
import pytest
from conftest import (
    HEMISPHERE_OUT,
    IEA15_NUMERIC,
    IEA15_OUT,
    RM3_NUMERIC,
    RM3_OUT,
    shared_file,
)

from floatsys.errors import HydroFileError, MissingDensityError, MissingHydroFileError
from floatsys.io import read_hydro
from floatsys.io.wamit import read_wamit_numeric, read_wamit_out
from floatsys.io.wamit_numeric import parse_excitation, parse_radiation

# See test_io_wamit_out.py: validate_hydro's symmetry limit rejects these real runs for now.
UNVALIDATED = {"validate": False}
#: The .out prints excitation phase in whole degrees: |X_out - X_3| <= sin(0.5 deg)|X| (+ the
#: 7-digit modulus).
PHASE_TOL = np.deg2rad(0.5) + 1e-6
#: The .out prints restoring coefficients with 5 significant digits (285.52 vs 2.855230E+02).
HST_RTOL = 5e-5
BEMIO_SPHERE = "WEC-Sim/examples/BEMIO/WAMIT/Sphere/sphere"  # 50 m depth, validates cleanly
MBARI = "mbari_wec_gz/buoy_description/models/mbari_wec_base/hydrodynamic_coeffs/mbari_snl"


def _assert_same_run(out, num):
    """The .out and the numeric files of one run hold the same data (to print precision)."""
    np.testing.assert_allclose(num["omega"].values, out["omega"].values, rtol=1e-6)
    for name in ("added_mass", "radiation_damping", "added_mass_inf"):
        np.testing.assert_allclose(num[name].values, out[name].values, rtol=1e-6, atol=0)
    if "added_mass_zero" in out:
        np.testing.assert_allclose(num["added_mass_zero"].values, out["added_mass_zero"].values,
                                   rtol=1e-6)
    xo, xn = out["excitation_force"].values, num["excitation_force"].values
    np.testing.assert_allclose(num["wave_direction"].values, out["wave_direction"].values)
    scale = np.abs(xn).max(axis=(0, 1))  # per DOF (forces and moments differ in unit)
    assert np.all(np.abs(xo - xn) <= PHASE_TOL * np.abs(xn) + 1e-6 * scale)
    co, cn = out["hydrostatic_stiffness"].values, num["hydrostatic_stiffness"].values
    diag = np.sqrt(np.abs(np.outer(np.diag(cn), np.diag(cn))))
    assert np.all(np.abs(co - cn) <= HST_RTOL * np.maximum(np.abs(cn), 1e-3 * diag) + 1e-12)


@pytest.fixture(scope="module")
def rm3_numeric():
    return read_wamit_numeric(shared_file(RM3_NUMERIC), rho=1000.0, **UNVALIDATED)


def test_rm3_numeric_matches_out(rm3_numeric):
    out = read_wamit_out(shared_file(RM3_OUT), rho=1000.0, **UNVALIDATED)
    _assert_same_run(out, rm3_numeric)
    assert rm3_numeric.sizes["influenced_dof"] == 12
    # Names, origins, g and depth come from rm3.out beside the numeric files.
    assert list(rm3_numeric["body"].values) == ["float", "spar"]
    np.testing.assert_allclose(rm3_numeric["body_origin"].values[:, 2], [-0.72, -21.29])
    assert rm3_numeric.attrs["g"] == 9.81 and rm3_numeric.attrs["g_source"] == "file (rm3.out)"
    # Body-body coupling is in the file and kept.
    a = rm3_numeric["added_mass"].values
    assert np.abs(a[:, 2, 8]).max() > 1e-3 * np.abs(a[:, 2, 2]).max()


def test_rm3_froude_krylov_plus_scattering_is_total(rm3_numeric):
    # .3 = .3fk + .3sc, each printed with 7 significant digits.
    tot = rm3_numeric["excitation_force"].values
    parts = rm3_numeric["froude_krylov_force"].values + rm3_numeric["diffraction_force"].values
    scale = np.abs(tot).max(axis=(0, 1))
    assert np.all(np.abs(tot - parts) <= 1e-6 * (np.abs(tot) + scale))


@pytest.mark.slow
def test_any_file_of_the_set_or_the_stem(rm3_numeric):
    base = shared_file(RM3_NUMERIC).with_suffix("")
    for path in (base, base.with_suffix(".3"), base.with_suffix(".hst"),
                 base.with_suffix(".3fk")):
        ds = read_wamit_numeric(path, rho=1000.0, **UNVALIDATED)
        np.testing.assert_array_equal(ds["added_mass"].values, rm3_numeric["added_mass"].values)


def test_iea15_numeric_matches_out():
    out = read_wamit_out(shared_file(IEA15_OUT), **UNVALIDATED)
    num = read_wamit_numeric(shared_file(IEA15_NUMERIC), rho=1025.0, g=9.80665, **UNVALIDATED)
    _assert_same_run(out, num)
    assert num.sizes["wave_direction"] == 37
    # No .out with the same stem: the body takes the file stem, deep water assumed and said so.
    assert list(num["body"].values) == [shared_file(IEA15_NUMERIC).name.split(".")[0]]
    assert np.isinf(num.attrs["water_depth"])
    assert "assumed" in num.attrs["water_depth_source"]
    assert num.attrs["hydrostatics_include_gravity"] == 0
    assert "assumed" in num.attrs["hydrostatics_gravity_basis"]


def test_iea15_numeric_needs_rho_and_g():
    path = shared_file(IEA15_NUMERIC)
    with pytest.raises(MissingDensityError) as err:
        read_wamit_numeric(path, g=9.80665)
    assert err.value.field == "rho"
    with pytest.raises(HydroFileError, match="g=") as err:
        read_wamit_numeric(path, rho=1025.0)
    assert err.value.field == "g"
    with pytest.raises(MissingDensityError):
        read_hydro(path)


def test_hemisphere_numeric_matches_out():
    out_path = shared_file(HEMISPHERE_OUT)
    out = read_wamit_out(out_path, rho=1000.0, **UNVALIDATED)
    num = read_wamit_numeric(out_path.with_suffix(".1"), rho=1000.0, **UNVALIDATED)
    _assert_same_run(out, num)
    assert "added_mass_zero" not in num


def test_read_hydro_dispatches_numeric():
    stem = shared_file(BEMIO_SPHERE + ".1").with_suffix("")
    ds = read_hydro(stem.with_suffix(".hst"), rho=1000.0)
    out = read_wamit_out(stem.with_suffix(".out"), rho=1000.0)
    _assert_same_run(out, ds)
    assert ds.attrs["water_depth"] == 50.0  # from sphere.out beside the files
    np.testing.assert_array_equal(read_hydro(stem, rho=1000.0)["added_mass"].values,
                                  ds["added_mass"].values)


def test_mbari_bemio_exports_parse_but_lack_hst():
    # BEMIO-made files: no header, phase in radians (ignored: Re/Im are used), no w = 0 row.
    first = shared_file(MBARI + ".1")
    rad = parse_radiation(first)
    assert rad.n == 6 and rad.period.size == 198 and rad.abar_zero is None
    assert rad.abar_inf is not None and rad.abar_inf[0, 0] == pytest.approx(0.25120)
    headings, xbar = parse_excitation(first.with_suffix(".3"), rad.period, rad.n)
    np.testing.assert_array_equal(headings, [0.0])
    assert xbar[0, 0, 2] == pytest.approx(5.46613) and xbar[0, 0, 0] == pytest.approx(0.00263j)
    with pytest.raises(MissingHydroFileError, match=r"mbari_snl\.hst") as err:
        read_wamit_numeric(first, rho=1025.0, g=9.81)
    assert err.value.file.endswith("mbari_snl.hst")


# ---------------------------------------------------------------------------------------------
# Variants and damaged copies of the hemisphere set (small: 200 periods, 1 body).


@pytest.fixture
def hemi(tmp_path):
    """A copy of the hemisphere .1/.3/.hst (no .out) in tmp_path; returns the stem."""
    src = shared_file(HEMISPHERE_OUT).with_suffix("")
    for suffix in (".1", ".3", ".hst"):
        shutil.copy(src.with_suffix(suffix), tmp_path / f"h{suffix}")
    return tmp_path / "h"


def _read(stem: Path):
    return read_wamit_numeric(stem, rho=1000.0, g=9.80665, **UNVALIDATED)


def _lines(path: Path) -> list[str]:
    return path.read_text().split("\n")


def _edit(path: Path, k: int, old: str, new: str) -> int:
    """Replace ``old`` by ``new`` on 0-based line k of ``path``; return the 1-based line."""
    lines = _lines(path)
    assert old in lines[k], (old, lines[k])
    lines[k] = lines[k].replace(old, new, 1)
    path.write_text("\n".join(lines))
    return k + 1


def test_headerless_and_crlf_variants_read_the_same(hemi):
    ref = _read(hemi)
    for suffix in (".1", ".3", ".hst"):
        p = hemi.with_suffix(suffix)
        lines = _lines(p)
        assert not lines[0].split()[0][0].isdigit()  # the real files have a header
        body = lines[1:]
        # no header, and a mix of CRLF and LF endings
        p.write_bytes(b"".join((ln + ("\r\n" if k % 3 else "\n")).encode()
                               for k, ln in enumerate(body)))
    ds = _read(hemi)
    for name in ("added_mass", "radiation_damping", "added_mass_inf", "hydrostatic_stiffness",
                 "excitation_force"):
        np.testing.assert_array_equal(ds[name].values, ref[name].values)


def test_baseline_copy_is_consistent_with_dimensionalisation(hemi):
    ds = _read(hemi)
    # .hst row "3 3 3.128583E+00": C33 = rho g L^2 Cbar; .1 PER = 0 row "3 3 1.039994E+00".
    assert float(ds["hydrostatic_stiffness"][2, 2]) == pytest.approx(1000 * 9.80665 * 3.128583)
    assert float(ds["added_mass_inf"][2, 2]) == pytest.approx(1000 * 1.039994)
    assert list(ds["body"].values) == ["h"]  # no .out beside the set: named after the stem


@pytest.mark.parametrize(
    ("suffix", "row", "old", "new", "field"),
    [
        (".1", 1, "5.817602E-01", "nan", "Abar"),
        (".1", 40, "E", "X", None),
        (".3", 10, "E+01", "E+0l", None),
        (".hst", 3, "0.000000E+00", "inf", "C"),
        (".3", 7, "E", "E 1.0 ", "columns"),
    ],
)
def test_bad_values_name_file_line_and_field(hemi, suffix, row, old, new, field):
    path = hemi.with_suffix(suffix)
    lines = _lines(path)
    k = row if old in lines[row] else next(i for i in range(row, len(lines)) if old in lines[i])
    line = _edit(path, k, old, new)
    with pytest.raises(HydroFileError) as err:
        _read(hemi)
    assert err.value.file == str(path) and err.value.line == line
    if field is not None:
        assert err.value.field == field
    else:
        assert err.value.field in ("PER", "BETA", "I", "J", "Abar", "Bbar", "Mod", "Pha",
                                   "Re(X)", "Im(X)")


def test_truncated_mid_line(hemi):
    p = hemi.with_suffix(".1")
    data = p.read_bytes()
    cut = data.index(b"\n", len(data) // 2) + 30  # 30 characters into a row
    p.write_bytes(data[:cut])
    line = data[:cut].count(b"\n") + 1
    with pytest.raises(HydroFileError) as err:
        _read(hemi)
    assert err.value.line == line and err.value.file == str(p)


def test_truncated_at_a_row_boundary(hemi):
    # Whole rows lost at the end: the last period lacks pairs the others have.
    p = hemi.with_suffix(".1")
    lines = _lines(p)
    p.write_text("\n".join(lines[:-4]) + "\n")
    with pytest.raises(HydroFileError, match="truncated") as err:
        _read(hemi)
    assert err.value.line == len(lines) - 4


def test_truncated_excitation(hemi):
    p = hemi.with_suffix(".3")
    lines = _lines(p)
    p.write_text("\n".join(lines[:-30]) + "\n")
    with pytest.raises(HydroFileError, match="truncated") as err:
        _read(hemi)
    assert err.value.file == str(p) and err.value.line is not None


def test_dof_index_out_of_range(hemi):
    # The .1 has 6 DOFs: a .hst row for DOF 7 cannot belong to it.
    p = hemi.with_suffix(".hst")
    line = _edit(p, 3, "     1     3", "     7     3")
    with pytest.raises(HydroFileError, match=r"1\.\.6") as err:
        _read(hemi)
    assert (err.value.line, err.value.field) == (line, "I")
    q = hemi.with_suffix(".1")
    line = _edit(q, 2, "     1     5", "     1   0.5")
    with pytest.raises(HydroFileError, match="integer") as err:
        _read(hemi)
    assert (err.value.line, err.value.field) == (line, "J")


def test_negative_and_unmatched_periods(hemi):
    line = _edit(hemi.with_suffix(".1"), 20, "1.256637E+02", "-3.00000E+00")
    with pytest.raises(HydroFileError, match="negative") as err:
        _read(hemi)
    assert (err.value.line, err.value.field) == (line, "PER")
    _edit(hemi.with_suffix(".1"), 20, "-3.00000E+00", "1.256637E+02")
    p3 = hemi.with_suffix(".3")
    line = _edit(p3, 1, "1.256637E+02", "1.256000E+02")
    with pytest.raises(HydroFileError, match="not among") as err:
        _read(hemi)
    assert (err.value.file, err.value.line, err.value.field) == (str(p3), line, "PER")


def test_corrupted_excitation_number(hemi):
    # A damaged Re column no longer agrees with the printed modulus.
    p = hemi.with_suffix(".3")
    lines = _lines(p)
    k = next(i for i, ln in enumerate(lines) if len(ln.split()) == 7 and ln.split()[2] == "3")
    toks = lines[k].split()
    line = _edit(p, k, toks[5], f"{2 * float(toks[5]):.6E}")
    with pytest.raises(HydroFileError, match="Mod") as err:
        _read(hemi)
    assert (err.value.line, err.value.field) == (line, "Mod")


def test_duplicate_row(hemi):
    p = hemi.with_suffix(".hst")
    lines = _lines(p)
    lines.insert(5, lines[4])
    p.write_text("\n".join(lines))
    with pytest.raises(HydroFileError, match="second row") as err:
        _read(hemi)
    assert err.value.line == 6


def test_empty_and_binary_files(hemi):
    p = hemi.with_suffix(".hst")
    p.write_bytes(b"")
    with pytest.raises(HydroFileError, match="no data rows") as err:
        _read(hemi)
    assert err.value.file == str(p) and err.value.line == 1
    q = hemi.with_suffix(".3")
    data = bytearray(q.read_bytes())
    data[5000:5010] = bytes(range(10))  # NUL and other control bytes in the middle
    q.write_bytes(bytes(data))
    with pytest.raises(HydroFileError, match="binary") as err:
        _read(hemi)
    assert err.value.file == str(q) and err.value.line == data[:5000].count(b"\n") + 1


@pytest.mark.parametrize("suffix", [".1", ".3", ".hst"])
def test_missing_companion_file(hemi, suffix):
    hemi.with_suffix(suffix).unlink()
    other = ".hst" if suffix != ".hst" else ".1"
    with pytest.raises(MissingHydroFileError, match=rf"h\{suffix}") as err:
        read_wamit_numeric(hemi.with_suffix(other), rho=1000.0, g=9.81)
    assert err.value.file == str(hemi.with_suffix(suffix))
    with pytest.raises(MissingHydroFileError):
        read_hydro(hemi.with_suffix(other), rho=1000.0, g=9.81)


def test_full_hst_cut_at_a_row_boundary_is_truncation(hemi):
    """WAMIT writes all 36 pairs of a body's .hst, zeros included: losing whole rows at the end
    leaves no damaged line, and the lost stiffness must not read as zero."""
    p = hemi.with_suffix(".hst")
    lines = [ln for ln in _lines(p) if ln.strip()]
    assert len(lines) == 37  # header + 6 x 6 pairs
    for keep in (19, 36):  # rows I = 1..3 only; all but (6,6)
        p.write_text("\n".join(lines[:keep]) + "\n")
        with pytest.raises(HydroFileError, match="truncated") as err:
            _read(hemi)
        assert (err.value.file, err.value.line, err.value.field) == (str(p), keep, "I")


def test_sparse_hst_keeps_unlisted_pairs_zero(hemi):
    """A .hst listing only its non-zero pairs (no complete row) is valid and reads the same."""
    ref = _read(hemi)
    p = hemi.with_suffix(".hst")
    lines = [ln for ln in _lines(p) if ln.strip()]
    p.write_text("\n".join([lines[0], *(ln for ln in lines[1:] if float(ln.split()[2]) != 0)]))
    ds = _read(hemi)
    np.testing.assert_array_equal(ds["hydrostatic_stiffness"].values,
                                  ref["hydrostatic_stiffness"].values)
    assert np.count_nonzero(ref["hydrostatic_stiffness"].values) > 0


def test_full_hst_of_fewer_bodies_than_the_radiation_file(hemi):
    from floatsys.io.wamit_numeric import parse_hydrostatics

    p = hemi.with_suffix(".hst")
    assert parse_hydrostatics(p, 6).shape == (6, 6)
    with pytest.raises(HydroFileError, match="1 body") as err:
        parse_hydrostatics(p, 12)
    assert err.value.file == str(p) and err.value.field == "I"


def test_radiation_file_with_only_a_limit_row(hemi):
    """Found by fuzzing: no finite period used to raise a bare ValueError (empty reshape)."""
    p = hemi.with_suffix(".1")
    p.write_text("  -1.000000E+00     1     1   1.000000E+00\n")
    with pytest.raises(HydroFileError, match="no finite period") as err:
        _read(hemi)
    assert (err.value.file, err.value.line, err.value.field) == (str(p), 1, "PER")
    with pytest.raises(HydroFileError, match="no finite period"):
        parse_radiation(p)


def test_incomplete_groups_of_no_groups_is_empty():
    from floatsys.io._wamit_common import incomplete_groups

    assert incomplete_groups(np.zeros((0, 6, 6), dtype=bool)).size == 0
    assert incomplete_groups(np.ones((3, 0), dtype=bool)).size == 0
    presence = np.ones((3, 2, 2), dtype=bool)
    presence[1, 0, 1] = False
    assert incomplete_groups(presence).tolist() == [1]
