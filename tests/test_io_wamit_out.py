"""WAMIT .out reader: real files (skipped when ../shared/data is absent) and damaged copies."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest
from conftest import (
    HEMISPHERE_OUT,
    IEA15_OUT,
    OES_SPHERE_OUT,
    RM3_OUT,
    TEST01_OUT,
    shared_file,
)

from floatsys.errors import HydroFileError, MissingDensityError, MissingHydroFileError
from floatsys.hydro.data import HydroDataWarning
from floatsys.io import read_hydro
from floatsys.io.wamit import read_wamit_out

# validate_hydro's 5 % symmetry limit rejects several real WAMIT runs (RM3: float sway/roll
# A(2,4) vs A(4,2) differ by ~30 % in the file itself); those cases are read unvalidated until
# the limit is settled (requested in the report of issue 2).
UNVALIDATED = {"validate": False}


def _pair(ds, var, i, j, **sel):
    return float(ds[var].sel(influenced_dof=i, radiating_dof=j, **sel))


@pytest.fixture(scope="module")
def sphere():
    return read_wamit_out(shared_file(OES_SPHERE_OUT), rho=1000.0)


def test_oes_sphere_limits_and_hydrostatics(sphere):
    # Values printed in the file (nondimensional, ULEN = 1): A33bar(inf) = 130.877 (printed
    # 1.308768E+02), A33bar(0) = 217.51, C33bar = 78.531.
    assert _pair(sphere, "added_mass_inf", "sphere.heave", "sphere.heave") / 1000 == (
        pytest.approx(130.8768, rel=1e-6))
    assert _pair(sphere, "added_mass_zero", "sphere.heave", "sphere.heave") / 1000 == (
        pytest.approx(217.5092, rel=1e-6))
    assert _pair(sphere, "hydrostatic_stiffness", "sphere.heave", "sphere.heave") == (
        pytest.approx(1000 * 9.81 * 78.531, rel=1e-9))
    assert sphere.attrs["g"] == 9.81 and sphere.attrs["rho"] == 1000.0
    assert np.isinf(sphere.attrs["water_depth"])
    assert list(sphere["body"].values) == ["sphere"]
    np.testing.assert_allclose(sphere["body_origin"].values, [[0.0, 0.0, -2.0]])
    assert float(sphere["displaced_volume"][0]) == pytest.approx(261.724)
    assert sphere.attrs["hydrostatics_include_gravity"] == 0
    assert sphere.attrs["excitation_phase_resolution_deg"] == 1.0
    assert sphere.sizes["omega"] == 240
    assert np.all(np.diff(sphere["omega"].values) > 0)


def test_oes_sphere_added_mass_scaling(sphere):
    # A = rho L^k Abar; the first finite period T = 125.66 s prints A33bar = 2.187970E+02,
    # A15bar = 2.618929E+02 (k = 4) and A55bar = 5.237598E+02 (k = 5).
    w0 = float(sphere["omega"][0])
    assert w0 == pytest.approx(2 * np.pi / 125.6637, rel=1e-6)
    for i, j, bar in (("heave", "heave", 218.7970), ("surge", "pitch", 261.8929),
                      ("pitch", "pitch", 523.7598)):
        a = _pair(sphere, "added_mass", f"sphere.{i}", f"sphere.{j}", omega=w0)
        assert a == pytest.approx(1000 * bar, rel=1e-6)
    b = _pair(sphere, "radiation_damping", "sphere.heave", "sphere.heave", omega=w0)
    assert b == pytest.approx(1000 * w0 * 0.7833665, rel=1e-6)


def test_oes_sphere_long_wave_excitation_and_phase(sphere):
    # exp(+i w t): in long waves the heave force tends to C33 (real, positive) and the surge
    # force leads the elevation by 90 degrees (fluid acceleration) for a wave towards +x.
    x = sphere["excitation_force"].isel(wave_direction=0, omega=0)
    c33 = _pair(sphere, "hydrostatic_stiffness", "sphere.heave", "sphere.heave")
    x3 = complex(x.sel(influenced_dof="sphere.heave"))
    assert abs(x3 / c33 - 1) < 2e-3  # k R = 1.3e-3 at T = 125 s
    assert np.angle(complex(x.sel(influenced_dof="sphere.surge")), deg=True) == (
        pytest.approx(90.0, abs=0.5))


def test_oes_sphere_haskind_relation(sphere):
    # Deep water, axisymmetric body: B33 = w^3 |X3|^2 / (2 rho g^3). This ties the B (rho w)
    # and X (rho g) scalings together. The mesh resolves it to 1e-3 below 5 rad/s.
    w = sphere["omega"].values
    keep = w < 5.0
    b33 = sphere["radiation_damping"].values[keep, 2, 2]
    x3 = np.abs(sphere["excitation_force"].values[keep, 0, 2])
    rho, g = sphere.attrs["rho"], sphere.attrs["g"]
    np.testing.assert_allclose(b33, w[keep] ** 3 * x3**2 / (2 * rho * g**3), rtol=2e-3)


def test_oes_sphere_keeps_haskind_beside_diffraction(sphere):
    assert "haskind_excitation_force" in sphere
    xd = sphere["excitation_force"].values
    xh = sphere["haskind_excitation_force"].values
    assert xh.shape == xd.shape
    # Two routes to the same force. Each phase is printed to the nearest degree, so they may
    # differ by up to 1 degree (1.75 % of |X|), plus the mesh error (0.2 % below 5 rad/s).
    low = sphere["omega"].values < 5.0
    scale = np.abs(xd[low]).max(axis=0)
    assert np.all(np.abs(xd[low] - xh[low]).max(axis=0) <= (np.deg2rad(1.0) + 2e-3) * scale)


def test_rho_is_required_when_not_printed():
    path = shared_file(OES_SPHERE_OUT)
    with pytest.raises(MissingDensityError, match="rho=") as err:
        read_wamit_out(path)
    assert err.value.file == str(path) and err.value.field == "rho"
    assert isinstance(err.value, ValueError)
    with pytest.raises(MissingDensityError):
        read_hydro(path)


def test_read_hydro_dispatches_out(sphere):
    ds = read_hydro(shared_file(OES_SPHERE_OUT), rho=1000.0)
    np.testing.assert_array_equal(ds["added_mass"].values, sphere["added_mass"].values)
    assert "WAMIT .out" in ds.attrs["source"]


def test_rm3_two_bodies_with_coupling():
    ds = read_wamit_out(shared_file(RM3_OUT), rho=1000.0, **UNVALIDATED)
    assert list(ds["body"].values) == ["float", "spar"]
    assert ds.sizes["influenced_dof"] == 12 and ds.sizes["omega"] == 260
    np.testing.assert_allclose(ds["body_origin"].values[:, 2], [-0.72, -21.29])
    np.testing.assert_allclose(ds["displaced_volume"].values, [725.834, 886.691])
    # Hydrodynamic coupling between the bodies is kept (file: A(3,9) at T = 314 s).
    w0 = float(ds["omega"].min())
    a39 = _pair(ds, "added_mass", "float.heave", "spar.heave", omega=w0)
    assert a39 != 0.0
    c = ds["hydrostatic_stiffness"].values
    assert c[2, 2] == pytest.approx(1000 * 9.81 * 285.52)
    assert c[8, 8] == pytest.approx(1000 * 9.81 * 28.238)
    assert np.all(c[:6, 6:] == 0) and np.all(c[6:, :6] == 0)
    assert ds.attrs["g"] == 9.81


def test_iea15_multi_heading_crlf_and_printed_density():
    path = shared_file(IEA15_OUT)
    ds = read_wamit_out(path, **UNVALIDATED)
    assert ds.attrs["rho"] == 1025.0 and ds.attrs["rho_source"].startswith("file")
    assert ds.attrs["g"] == 9.80665 and ds.attrs["water_depth"] == 200.0
    assert ds.sizes["wave_direction"] == 37
    np.testing.assert_allclose(np.rad2deg(ds["wave_direction"].values), np.arange(-180, 181, 10))
    assert ds.sizes["omega"] == 100
    assert list(ds["body"].values) == ["semi"]
    # A33bar(0) = 2.627505E+04 and A33bar(inf) = 2.421631E+04 in the file.
    assert _pair(ds, "added_mass_zero", "semi.heave", "semi.heave") == (
        pytest.approx(1025 * 2.627505e4, rel=1e-6))
    assert _pair(ds, "added_mass_inf", "semi.heave", "semi.heave") == (
        pytest.approx(1025 * 2.421631e4, rel=1e-6))
    # (4,6) is printed, (6,4) is zero in WAMIT's restoring matrix.
    c = ds["hydrostatic_stiffness"].values
    assert c[3, 5] == pytest.approx(1025 * 9.80665 * -9.0830) and c[5, 3] == 0.0
    # The caller's rho overrides the printed one; nondimensional data scale with it.
    ds2 = read_wamit_out(path, rho=1000.0, **UNVALIDATED)
    np.testing.assert_allclose(ds2["added_mass"].values * 1.025, ds["added_mass"].values)
    assert ds2.attrs["rho_in_file"] == 1025.0


def test_hemisphere_has_no_zero_frequency_row():
    ds = read_wamit_out(shared_file(HEMISPHERE_OUT), rho=1000.0, **UNVALIDATED)
    assert "added_mass_zero" not in ds
    assert _pair(ds, "added_mass_inf", "sphere.heave", "sphere.heave") == (
        pytest.approx(1000 * 1.039994, rel=1e-6))
    assert ds.sizes["omega"] == 200


def test_test01_without_limits():
    path = shared_file(TEST01_OUT)
    with pytest.raises(HydroFileError, match="infinite-frequency") as err:
        read_wamit_out(path, rho=1000.0)
    assert err.value.field == "added_mass_inf"
    with pytest.warns(HydroDataWarning, match="no infinite-frequency limit"):
        ds = read_wamit_out(path, rho=1000.0, require_limits=False, **UNVALIDATED)
    assert ds.sizes["omega"] == 3
    np.testing.assert_array_equal(ds["added_mass_inf"].values, ds["added_mass"].values[-1])
    assert ds.attrs["added_mass_inf_source"].startswith("substitute")
    w = 2 * np.pi / 8.971402
    assert _pair(ds, "added_mass", "test01.heave", "test01.heave", omega=ds["omega"][0]) == (
        pytest.approx(1000 * 2.488326, rel=1e-6))
    assert float(ds["omega"][0]) == pytest.approx(w, rel=1e-6)
    assert "haskind_excitation_force" in ds


# ---------------------------------------------------------------------------------------------
# Damaged copies of a small real file (the hemisphere .out, 200 periods).


@pytest.fixture
def hemi_lines():
    return shared_file(HEMISPHERE_OUT).read_text().split("\n")


def _write(tmp_path: Path, lines: list[str] | bytes, name="damaged.out") -> Path:
    p = tmp_path / name
    if isinstance(lines, bytes):
        p.write_bytes(lines)
    else:
        p.write_text("\n".join(lines))
    return p


def _line_of(lines: list[str], text: str, nth: int = 0) -> int:
    hits = [k for k, ln in enumerate(lines) if text in ln]
    return hits[nth]


def _read(p: Path):
    return read_wamit_out(p, rho=1000.0, **UNVALIDATED)


def test_damaged_copy_baseline_reads(tmp_path, hemi_lines):
    ds = _read(_write(tmp_path, hemi_lines))
    assert ds.sizes["omega"] == 200


def test_truncated_mid_line(tmp_path, hemi_lines):
    k = _line_of(hemi_lines, "ADDED-MASS AND DAMPING", 150) + 5  # a data row of period 151
    cut = [*hemi_lines[:k], hemi_lines[k][:25]]
    with pytest.raises(HydroFileError) as err:
        _read(_write(tmp_path, cut))
    assert err.value.line == k + 1 and err.value.field == "B(I,J)"


def test_truncated_between_blocks(tmp_path, hemi_lines):
    # Cut just after the last period's radiation table: its excitation block is missing.
    k = _line_of(hemi_lines, "DIFFRACTION EXCITING", 199)
    with pytest.raises(HydroFileError, match="truncated") as err:
        _read(_write(tmp_path, hemi_lines[:k]))
    assert err.value.field == "excitation" and err.value.line is not None


def test_truncated_inside_radiation_table(tmp_path, hemi_lines):
    k = _line_of(hemi_lines, "ADDED-MASS AND DAMPING", 199) + 6
    with pytest.raises(HydroFileError, match="truncated") as err:
        _read(_write(tmp_path, hemi_lines[:k]))
    assert err.value.line == k


@pytest.mark.parametrize(
    ("old", "new", "field"),
    [("1.044520E+00", "NaN", "A(I,J)"), ("1.321209E-11", "1.3x1209E-11", "B(I,J)"),
     ("7.958441E-04", "abc", "Mod"), ("1.044520E+00", "1.044520E+00 7.0", "columns")],
)
def test_bad_token_names_line_and_field(tmp_path, hemi_lines, old, new, field):
    k = next(i for i, ln in enumerate(hemi_lines) if old in ln)
    lines = list(hemi_lines)
    lines[k] = lines[k].replace(old, new, 1)
    with pytest.raises(HydroFileError) as err:
        _read(_write(tmp_path, lines))
    assert (err.value.line, err.value.field) == (k + 1, field)
    assert err.value.file == str(tmp_path / "damaged.out")


def test_dof_index_out_of_range(tmp_path, hemi_lines):
    k = _line_of(hemi_lines, "ADDED-MASS AND DAMPING", 3) + 3
    lines = list(hemi_lines)
    lines[k] = lines[k].replace("     1     1", "     7     1", 1)
    with pytest.raises(HydroFileError, match=r"1\.\.6") as err:
        _read(_write(tmp_path, lines))
    assert (err.value.line, err.value.field) == (k + 1, "I")


def test_bad_header_value(tmp_path, hemi_lines):
    k = _line_of(hemi_lines, "Gravity:")
    lines = list(hemi_lines)
    lines[k] = lines[k].replace("9.80665", "9.8O665")
    with pytest.raises(HydroFileError) as err:
        _read(_write(tmp_path, lines))
    assert (err.value.line, err.value.field) == (k + 1, "Gravity")


def test_empty_and_binary_files(tmp_path):
    with pytest.raises(HydroFileError, match="no 'Wave period'") as err:
        _read(_write(tmp_path, b""))
    assert err.value.line == 1
    junk = bytes(np.random.default_rng(7).integers(0, 256, 4000, dtype=np.uint8))
    with pytest.raises(HydroFileError, match="binary") as err:
        _read(_write(tmp_path, junk))
    assert err.value.line is not None


def test_crlf_copy_reads_the_same(tmp_path, hemi_lines):
    ref = _read(_write(tmp_path, hemi_lines, "lf.out"))
    mixed = b"".join((ln + ("\r\n" if k % 2 else "\n")).encode() for k, ln in
                     enumerate(hemi_lines))
    ds = _read(_write(tmp_path, mixed, "mixed.out"))
    np.testing.assert_array_equal(ds["added_mass"].values, ref["added_mass"].values)
    np.testing.assert_array_equal(ds["excitation_force"].values, ref["excitation_force"].values)


def test_missing_file(tmp_path):
    with pytest.raises(MissingHydroFileError):
        read_wamit_out(tmp_path / "nothing.out", rho=1000.0)
    with pytest.raises(MissingHydroFileError):
        read_hydro(tmp_path / "nothing.out", rho=1000.0)


def test_no_warning_for_clean_file_with_limits(sphere):
    # The sphere has both limits: no substitution warning from the reader.
    with warnings.catch_warnings():
        warnings.filterwarnings("error", message=".*no infinite-frequency limit.*")
        read_wamit_out(shared_file(OES_SPHERE_OUT), rho=1000.0)


def test_length_scale_exponents(tmp_path, hemi_lines):
    # ULEN = 2 instead of 1: A, B scale as L^3 / L^4 / L^5 by DOF kinds, X as L^2 (forces) and
    # L^3 (moments), C as L^2 (3,3), L^3 (3,5), L^4 (rotation pairs) — WAMIT manual ch. 4.
    ref = _read(_write(tmp_path, hemi_lines, "l1.out"))
    k = _line_of(hemi_lines, "Length scale:")
    lines = list(hemi_lines)
    lines[k] = lines[k].replace("Length scale:        1.00000", "Length scale:        2.00000")
    ds = _read(_write(tmp_path, lines, "l2.out"))
    assert ds.attrs["ulen"] == 2.0
    for var in ("added_mass", "radiation_damping"):
        r = ds[var].values / np.where(ref[var].values == 0, np.nan, ref[var].values)
        assert np.nanmax(np.abs(r[:, 0, 0] - 8)) < 1e-12  # surge-surge
        assert np.nanmax(np.abs(r[:, 0, 4] - 16)) < 1e-12  # surge-pitch
        assert np.nanmax(np.abs(r[:, 4, 4] - 32)) < 1e-12  # pitch-pitch
    dofs = [0, 2, 4]  # surge, heave, pitch (sway and roll are zero for this body)
    x = ds["excitation_force"].values[..., dofs] / ref["excitation_force"].values[..., dofs]
    assert np.allclose(x[..., :2], 4) and np.allclose(x[..., 2], 8)
    c, c_ref = ds["hydrostatic_stiffness"].values, ref["hydrostatic_stiffness"].values
    assert c[2, 2] == pytest.approx(4 * c_ref[2, 2]) and c[4, 4] == pytest.approx(16 * c_ref[4, 4])


def test_body_names_from_geometry_files():
    # mbari.out lists BuoyDraft5cm.gdf and HeaveCone5cm.GDF; the buoy origin is above the SWL.
    ds = read_wamit_out(shared_file("WEC-Sim_Applications/Cable/hydroData/mbari.out"),
                        rho=1025.0, **UNVALIDATED)
    assert list(ds["body"].values) == ["BuoyDraft5cm", "HeaveCone5cm"]
    np.testing.assert_allclose(ds["body_origin"].values[:, 2], [0.10, -29.95])
    assert ds.attrs["g"] == 9.80665


def test_body_name_sanitising():
    from floatsys.io._wamit_common import body_names_from_files

    assert body_names_from_files(["C:\\runs\\my buoy.v2.gdf", "spar.GDF"], 2) == ["my_buoy", "spar"]
    assert body_names_from_files(["float.gdf", "float.gdf"], 2) == ["float_1", "float_2"]
    assert body_names_from_files(["...gdf"], 1) == ["body1"]
    assert body_names_from_files(None, 2) == ["body1", "body2"]
    assert body_names_from_files(["a.gdf"], 2) == ["body1", "body2"]  # count mismatch


def test_haskind_only_file_uses_haskind(tmp_path, sphere):
    # A run that printed only the Haskind excitation: that one is used, and said so.
    text = shared_file(OES_SPHERE_OUT).read_text()
    p = tmp_path / "haskind_only.out"
    p.write_text(text.replace("DIFFRACTION EXCITING FORCES AND MOMENTS", "(not printed)"))
    ds = read_wamit_out(p, rho=1000.0)
    assert ds.attrs["excitation_source"].startswith("haskind")
    assert "haskind_excitation_force" not in ds
    np.testing.assert_array_equal(ds["excitation_force"].values,
                                  sphere["haskind_excitation_force"].values)


def test_cut_inside_a_skipped_block_is_truncation(tmp_path):
    """test01 lists 3 periods in its POTEN table; a cut inside period 1's drift forces (a block
    the reader skips) leaves 1 complete period and must not read as a 1-period file."""
    data = shared_file(TEST01_OUT).read_bytes()
    lines = data.decode("latin-1").split("\n")
    second = _line_of(lines, "Wave period", 1)
    drift = _line_of(lines, "DRIFT FORCES (Pressure Integration)", 0)
    assert drift < second
    for cut in (lines[: drift + 4], lines[:second], data[: len(data) // 2]):
        p = _write(tmp_path, cut)
        with pytest.raises(HydroFileError, match="truncated") as err:
            read_wamit_out(p, rho=1000.0, require_limits=False, **UNVALIDATED)
        text = p.read_bytes().decode("latin-1").split("\n")
        last = max(k for k, ln in enumerate(text) if ln.strip()) + 1  # where the file ends
        assert (err.value.file, err.value.line, err.value.field) == (str(p), last,
                                                                     "Wave period")
        assert "2.0064" in str(err.value)  # the first period that is missing


def test_period_table_matches_the_blocks_of_every_shipped_out(sphere):
    """The rule behind the truncation check: -1 (infinite), 0 (zero) and each finite period
    of the POTEN table have one 'Wave period' block."""
    from floatsys.io.wamit_out import parse_out

    for rel in (OES_SPHERE_OUT, RM3_OUT, TEST01_OUT, HEMISPHERE_OUT):
        co, header = parse_out(shared_file(rel))
        announced = np.array(header.announced_periods)
        n_limits = (co.abar_inf is not None) + (co.abar_zero is not None)
        assert announced.size == co.period.size + n_limits
        np.testing.assert_allclose(np.sort(announced[announced > 0]), np.sort(co.period),
                                   atol=6e-5)


def test_file_without_period_table_is_not_checked_against_it(tmp_path):
    lines = shared_file(TEST01_OUT).read_text().split("\n")
    k = _line_of(lines, "Period       Time")
    p = _write(tmp_path, lines[:k] + lines[k + 4:])
    ds = read_wamit_out(p, rho=1000.0, require_limits=False, **UNVALIDATED)
    assert ds.sizes["omega"] == 3
