"""floatsys.bem (coarse Capytaine smoke run), the WAMIT numeric writer, ``floatsys bem``.

The full-resolution run that made wamit_results/buoy is not repeated here (minutes of CPU);
its files are checked by reading them back.
"""

from __future__ import annotations

import math
import warnings
from importlib.util import find_spec

import numpy as np
import pytest
from conftest import OES_SPHERE_H5, REPO, shared_file

from floatsys.bem import EXAMPLE_BUOY, buoy_body, omega_grid, run_buoy_bem, write_buoy_results
from floatsys.bem_engine import fft_block_circulant, fft_circulant_engine
from floatsys.bem_mesh import MeshSpec, max_panel_size, resolved_omega_max
from floatsys.cli import main
from floatsys.errors import ModelError
from floatsys.hydro.data import make_hydro
from floatsys.io import read_hydro
from floatsys.io.capytaine import read_capytaine_nc
from floatsys.io.wamit_writer import write_wamit_numeric

pytestmark = pytest.mark.slow  # not in the fast tier (-m "not slow")

#: The Capytaine runs need the ``bem`` extra (not in ``test``: Capytaine 3.0 pins pandas < 3).
_no_capytaine = pytest.mark.skipif(
    find_spec("capytaine") is None,
    reason="capytaine not installed: pip install -e '.[bem]' (Capytaine 3.0 requires pandas < 3)")


def needs_capytaine(fn):
    """A Capytaine run: skipped without the bem extra, and not in the fast tier."""
    return pytest.mark.slow(_no_capytaine(fn))

RHO, G = 1025.0, 9.81
H = "buoy.heave"
#: Waterplane area of the 32-gon inscribed in the 1.25 m circle, relative to the circle.
POLYGON_32 = 32 / (2 * math.pi) * math.sin(2 * math.pi / 32)
COARSE = MeshSpec(32, 14, 5, grading=0.0)


@pytest.fixture(scope="module")
def coarse(tmp_path_factory):
    """A 32-wedge run at three frequencies (a few s on one core)."""
    out = tmp_path_factory.mktemp("bem")
    ds = run_buoy_bem([0.3, 2.0, 3.5], mesh=COARSE, rho=RHO, g=G)
    files = write_buoy_results(ds, out)
    return ds, files, out


def test_geometry_draft_from_displacement():
    assert EXAMPLE_BUOY.draft == pytest.approx(2.0 / (math.pi * 1.25**2))
    assert EXAMPLE_BUOY.draft == pytest.approx(0.4074, abs=1e-4)
    assert MeshSpec(96, 41, 14, 0.0).refined(2) == MeshSpec(192, 82, 28, grading=0.0)
    with pytest.raises(ModelError, match="n_around"):
        MeshSpec(2, 10, 10)
    with pytest.raises(ModelError, match="grading"):
        MeshSpec(16, 10, 10, grading=1.5)


def test_rotation_symmetric_mesh_geometry():
    """Wedge mesh: closed hull of the right area and volume, lid inside, panel size, resolution."""
    body = buoy_body(mesh=MeshSpec(48, 10, 4, grading=0.0))
    hull, lid = body.mesh, body.lid_mesh
    assert type(hull).__name__ == "RotationSymmetricMesh" and hull.n == 48
    assert (hull.nb_faces, lid.nb_faces) == (48 * 14, 48 * 10)
    polygon = 48 / (2 * math.pi) * math.sin(2 * math.pi / 48)
    area = math.pi * 1.25**2 * polygon + 2 * 48 * 1.25 * math.sin(math.pi / 48) * EXAMPLE_BUOY.draft
    assert float(hull.merged().faces_areas.sum()) == pytest.approx(area, rel=1e-9)
    assert body.volume == pytest.approx(math.pi * 1.25**2 * polygon * EXAMPLE_BUOY.draft, rel=1e-6)
    normals = hull.wedge.faces_normals
    assert np.all(normals[:10, 2] < -0.99) and np.all(normals[10:, 0] > 0.99)
    assert -EXAMPLE_BUOY.draft < float(lid.wedge.vertices[:, 2].mean()) < 0
    # longest edge: the rim arc 2 r sin(pi / n), longer than 1.25 / 10 and draft / 4
    size = max_panel_size(hull, lid)
    assert size == pytest.approx(2 * 1.25 * math.sin(math.pi / 48), rel=1e-9)
    w = resolved_omega_max(size, G)
    assert 2 * math.pi * G / w**2 == pytest.approx(8 * size)
    with pytest.raises(ModelError, match="resolves"):
        run_buoy_bem([w * 1.01], mesh=MeshSpec(48, 10, 4, grading=0.0))


def test_fft_block_circulant_product_equals_dense():
    from capytaine.tools.block_circulant_matrices import BlockCirculantMatrix

    rng = np.random.default_rng(3)
    blocks = rng.normal(size=(7, 4, 4)) + 1j * rng.normal(size=(7, 4, 4))
    x = rng.normal(size=28) + 1j * rng.normal(size=28)
    dense = np.asarray(BlockCirculantMatrix(blocks))
    np.testing.assert_allclose(fft_block_circulant(blocks) @ x, dense @ x, rtol=1e-12,
                               atol=1e-12 * np.abs(dense @ x).max())


def test_fft_engine_solves_as_capytaine_default():
    import capytaine as cpt

    body = buoy_body(mesh=MeshSpec(16, 6, 3, grading=0.0))
    pbs = [cpt.RadiationProblem(body=body, omega=2.0, radiating_dof="Surge"),
           cpt.DiffractionProblem(body=body, omega=2.0, wave_direction=0.3)]
    ref = cpt.BEMSolver().solve_all(pbs, progress_bar=False)
    new = cpt.BEMSolver(engine=fft_circulant_engine()).solve_all(pbs, progress_bar=False)
    for r, n in zip(ref, new, strict=True):
        for dof in ("Surge", "Heave", "Pitch"):
            assert n.forces[dof] == pytest.approx(r.forces[dof], rel=1e-10, abs=1e-9)


def test_omega_grid_dense_below_6():
    w = omega_grid(0.02, 12.0, 160)
    assert w.size == 160 and w[0] == 0.02 and w[-1] == 12.0
    assert np.all(np.diff(w) > 0)
    assert np.sum(w < 6.0) == round(2 * 160 / 3)
    assert np.diff(w[w < 6]).max() < np.diff(w[w > 6]).min()
    with pytest.raises(ModelError):
        omega_grid(1.0, 0.5, 10)


@needs_capytaine
def test_coarse_run_reads_back(coarse):
    ds, files, out = coarse
    assert [f.name for f in files] == ["buoy.nc", "buoy.1", "buoy.3", "buoy.3fk", "buoy.3sc",
                                       "buoy.hst"]
    assert ds.attrs["capytaine_version"].startswith("3.")
    h = read_capytaine_nc(out / "buoy.nc")
    assert h.attrs["rho"] == RHO and h.attrs["g"] == G and np.isinf(h.attrs["water_depth"])
    assert h.attrs["hydrostatics_include_gravity"] == 0
    np.testing.assert_allclose(h["omega"].values, [0.3, 2.0, 3.5])
    assert np.degrees(h["wave_direction"].values).tolist() == [0.0, 180.0]
    # hydrostatics of the polygonal mesh: C33 = rho g S, V = S T
    s_mesh = math.pi * 1.25**2 * POLYGON_32
    c33 = float(h["hydrostatic_stiffness"].sel(influenced_dof=H, radiating_dof=H))
    assert c33 == pytest.approx(RHO * G * s_mesh, rel=1e-6)
    assert float(h["displaced_volume"][0]) == pytest.approx(s_mesh * EXAMPLE_BUOY.draft,
                                                            rel=1e-6)
    np.testing.assert_allclose(h["center_of_gravity"].values[0], [0, 0, -0.38])
    # limits: A33(0) > A33(w) at the resonance > 0, and A_inf from the omega = inf solve
    a0 = float(h["added_mass_zero"].sel(influenced_dof=H, radiating_dof=H))
    ainf = float(h["added_mass_inf"].sel(influenced_dof=H, radiating_dof=H))
    assert a0 > ainf > 0
    # heave excitation at 0.3 rad/s (kT = 0.004): close to C33, phase lead small and positive
    x3 = complex(h["excitation_force"].sel(omega=0.3, wave_direction=0.0, influenced_dof=H))
    assert x3.real == pytest.approx(c33, rel=0.02)
    assert 0 < np.angle(x3) < np.radians(2.0)
    # heading pi mirrors surge: X1(pi) = -X1(0) for an axisymmetric body (to 1e-4: the
    # generated lid mesh is not exactly mirror-symmetric)
    x1 = h["excitation_force"].sel(influenced_dof="buoy.surge", omega=2.0).values
    assert abs(x1[1] + x1[0]) < 1e-4 * abs(x1[0])
    # the symmetrisation is recorded, never silent
    assert "replaced by (X + X^T)/2" in ds.attrs["radiation_damping_symmetrised"]


@needs_capytaine
def test_capytaine_heave_damping_near_resonance_is_physical(coarse):
    _, _, out = coarse
    h = read_capytaine_nc(out / "buoy.nc")
    b33 = float(h["radiation_damping"].sel(omega=3.5, influenced_dof=H, radiating_dof=H))
    x3 = abs(complex(h["excitation_force"].sel(omega=3.5, wave_direction=0.0,
                                               influenced_dof=H)))
    # Haskind relation, deep water (Newman): B33 = k/(8 pi rho g Cg) int_0^2pi |X3(beta)|^2 dbeta
    # = k |X3|^2 / (4 rho g Cg) for an axisymmetric body, Cg = g / (2 w). The radiation and
    # diffraction solutions of one mesh satisfy it to the discretisation error, which is
    # first order in panel size here: 12 % at 32 panels around, 4 % at 64 (measured).
    k = 3.5**2 / G
    b_haskind = k * x3**2 / (4 * RHO * G * (G / (2 * 3.5)))
    assert b33 == pytest.approx(b_haskind, rel=0.15)


def _synthetic(asym: bool = True):
    w = np.array([0.5, 1.0, 2.0])
    n = 6
    rng = np.random.default_rng(1)
    base = rng.uniform(1.0, 2.0, (n, n))
    a = np.stack([np.diag(np.full(n, 1000.0 * (1 + k))) + base for k in range(3)])
    if asym:
        a[:, 0, 4] += 50.0  # WAMIT (1,5) differs from (5,1): exposes the I/J order
    b = 0.5 * a
    x = (rng.normal(size=(3, 2, n)) + 1j * rng.normal(size=(3, 2, n))) * 1e4
    c = np.diag([0, 0, 5e4, 2e4, 2e4, 0.0])
    c[2, 4] = 123.0
    return make_hydro(body_names=["b"], omega=w, added_mass=a, radiation_damping=b,
                      added_mass_inf=a[-1] * 0.9, added_mass_zero=a[0] * 1.1,
                      excitation_force=x, wave_direction=np.array([0.0, np.pi / 2]),
                      hydrostatic_stiffness=c, rho=RHO, g=G, water_depth=np.inf,
                      source="synthetic", validate=False)


def test_writer_format_nondimensional_and_wamit_order(tmp_path):
    h = _synthetic()
    files = write_wamit_numeric(h, tmp_path / "syn")
    assert [f.name for f in files] == ["syn.1", "syn.3", "syn.hst"]
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")]  # no temp leftovers
    lines = (tmp_path / "syn.1").read_text().splitlines()
    first = lines[0].split()
    assert len(first) == 4 and float(first[0]) == -1.0  # header-less; PER = -1 first
    rows = [ln.split() for ln in lines]
    lim0 = {(int(r[1]), int(r[2])): float(r[3]) for r in rows if float(r[0]) == -1.0}
    liminf = {(int(r[1]), int(r[2])): float(r[3]) for r in rows if float(r[0]) == 0.0}
    assert lim0[(1, 5)] == pytest.approx(h["added_mass_zero"].values[0, 4] / RHO, rel=1e-6)
    assert liminf[(5, 1)] == pytest.approx(h["added_mass_inf"].values[4, 0] / RHO, rel=1e-6)
    per1 = [r for r in rows if len(r) == 5 and np.isclose(float(r[0]), 2 * np.pi / 1.0)]
    d = {(int(r[1]), int(r[2])): (float(r[3]), float(r[4])) for r in per1}
    assert len(d) == 36
    assert d[(1, 5)][0] == pytest.approx(h["added_mass"].values[1, 0, 4] / RHO, rel=1e-6)
    assert d[(1, 5)][0] != pytest.approx(d[(5, 1)][0], rel=1e-3)
    assert d[(3, 3)][1] == pytest.approx(h["radiation_damping"].values[1, 2, 2] / (RHO * 1.0),
                                         rel=1e-6)
    three = np.loadtxt(tmp_path / "syn.3")
    assert three.shape == (3 * 2 * 6, 7)
    r = three[(np.isclose(three[:, 0], 2 * np.pi / 2.0)) & (three[:, 1] == 90.0)
              & (three[:, 2] == 3)][0]
    x = h["excitation_force"].values[2, 1, 2] / (RHO * G)
    assert r[3] == pytest.approx(abs(x), rel=1e-6)
    assert r[4] == pytest.approx(np.degrees(np.angle(x)), abs=1e-4)
    assert r[5] + 1j * r[6] == pytest.approx(x, rel=1e-6)
    hst = np.loadtxt(tmp_path / "syn.hst")
    assert hst.shape == (36, 3)
    assert hst[(hst[:, 0] == 3) & (hst[:, 1] == 5), 2][0] == pytest.approx(123.0 / (RHO * G),
                                                                            rel=1e-6)


def test_round_trip_through_wamit_numeric_reader(tmp_path):
    wamit = pytest.importorskip("floatsys.io.wamit",
                                reason="floatsys.io.wamit (WAMIT reader) not importable yet")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        src = make_hydro(**{k: v for k, v in _synthetic_kwargs().items()})
        write_wamit_numeric(src, tmp_path / "rt")
        back = wamit.read_wamit_numeric(tmp_path / "rt", rho=RHO, g=G)
    for name in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero",
                 "hydrostatic_stiffness"):
        np.testing.assert_allclose(back[name].values, src[name].values, rtol=1e-6,
                                   atol=1e-6 * np.abs(src[name].values).max())
    np.testing.assert_allclose(back["excitation_force"].values, src["excitation_force"].values,
                               rtol=2e-6, atol=1e-6 * np.abs(src["excitation_force"].values).max())
    np.testing.assert_allclose(back["wave_direction"].values, src["wave_direction"].values)


def _synthetic_kwargs():
    h = _synthetic(asym=False)
    return dict(body_names=["b"], omega=h["omega"].values, added_mass=h["added_mass"].values,
                radiation_damping=h["radiation_damping"].values,
                added_mass_inf=h["added_mass_inf"].values,
                added_mass_zero=h["added_mass_zero"].values,
                excitation_force=h["excitation_force"].values,
                wave_direction=h["wave_direction"].values,
                hydrostatic_stiffness=h["hydrostatic_stiffness"].values, rho=RHO, g=G,
                water_depth=np.inf, source="synthetic")


def test_round_trip_of_real_data_bemio_sphere(tmp_path):
    wamit = pytest.importorskip("floatsys.io.wamit",
                                reason="floatsys.io.wamit (WAMIT reader) not importable yet")
    from floatsys.io.bemio import read_bemio_h5

    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        src = read_bemio_h5(shared_file(OES_SPHERE_H5))
        write_wamit_numeric(src, tmp_path / "sphere")
        back = wamit.read_wamit_numeric(tmp_path / "sphere.1", rho=1000.0, g=9.81)
    for name in ("added_mass", "radiation_damping", "added_mass_inf"):
        np.testing.assert_allclose(back[name].values, src[name].values, rtol=1e-6,
                                   atol=1e-6 * np.abs(src[name].values).max())
    np.testing.assert_allclose(back["excitation_force"].values, src["excitation_force"].values,
                               rtol=1e-6, atol=1e-6 * np.abs(src["excitation_force"].values).max())


@needs_capytaine
def test_cli_bem_coarse(tmp_path, capsys):
    rc = main(["bem", "--coarse", "--out", str(tmp_path)])
    assert rc == 0
    out = capsys.readouterr().out
    assert "Capytaine 3." in out and "wrote" in out
    for name in ("buoy.nc", "buoy.1", "buoy.3", "buoy.hst", "buoy.provenance.json"):
        assert (tmp_path / name).is_file()


@needs_capytaine
def test_cli_bem_never_overwrites_without_force(tmp_path, capsys):
    from floatsys.commands.bem import DEFAULT_OUT

    # the default is a new folder, not the tracked data the models read
    assert DEFAULT_OUT.resolve() != (REPO / "wamit_results" / "buoy").resolve()
    (tmp_path / "buoy.1").write_text("keep me\n")
    rc = main(["bem", "--coarse", "--out", str(tmp_path)])
    assert rc == 1
    err = capsys.readouterr().err
    assert "would overwrite buoy.1" in err and "--force" in err
    assert (tmp_path / "buoy.1").read_text() == "keep me\n"
    rc = main(["bem", "--coarse", "--out", str(tmp_path / "new" / "dir"), "--force"])
    assert rc == 0 and (tmp_path / "new" / "dir" / "buoy.nc").is_file()


def test_mesh_study_compares_a_mesh_with_the_twice_finer_one():
    from floatsys.bem_study import QUANTITIES, STUDY_DOFS, mesh_study

    study = mesh_study(MeshSpec(24, 8, 3, grading=1.0), omegas=[1.0, 2.5])
    assert study.fine == MeshSpec(48, 16, 6, grading=1.0)
    assert study.panels == (24 * 19, 48 * 38)
    assert set(study.rel_diff) == {(d, q) for d in STUDY_DOFS for q in QUANTITIES}
    # 24 wedges are within 15 % of 48 (measured 8.7 %, pitch damping; peak-normalised); a
    # mix-up of DOFs or of the two runs would give O(1)
    assert 0 < study.worst < 0.15
    assert study.passed == (study.worst <= 0.01)
    table = study.table()
    assert "| Pitch |" in table and "\\|X\\|" in table and ("PASS" in table or "FAIL" in table)


def test_committed_buoy_results_read_back():
    import xarray as xr

    nc = REPO / "wamit_results" / "buoy" / "buoy.nc"
    if not nc.is_file():
        pytest.skip("wamit_results/buoy/buoy.nc not generated yet (python -m floatsys bem)")
    stem = nc.with_suffix("")
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # shipped data: read with no warning at all
        h = read_capytaine_nc(nc)
        num = read_hydro(stem.with_name("buoy.1"), rho=RHO, g=G)
    w = h["omega"].values
    # irregular seas of Tp 4..14 s need 0.4 w_p .. 5 w_p = 0.18 .. 7.9 rad/s (floatsys.waves)
    assert h.sizes["omega"] >= 100 and w[0] <= 0.18 and w[-1] >= 7.9
    with xr.open_dataset(nc) as raw:
        attrs = dict(raw.attrs)
    # every frequency written is resolved: 8 panels (longest edge) per wavelength
    assert 2 * math.pi * G / w[-1] ** 2 >= 8 * float(attrs["max_panel_size_m"]) * (1 - 1e-4)
    assert attrs["method"] == "direct" and "rotation-symmetric" in attrs["mesh"]
    # no negative diagonal damping (surge .. pitch), the radiated power is >= 0
    b = np.einsum("kii->ki", h["radiation_damping"].values)[:, :5]
    assert b.min() >= 0.0
    c33 = float(h["hydrostatic_stiffness"].sel(influenced_dof=H, radiating_dof=H))
    assert c33 == pytest.approx(RHO * G * math.pi * 1.25**2, rel=0.01)
    for suffix in (".1", ".3", ".hst"):
        assert stem.with_name(stem.name + suffix).is_file()
    total = sum(p.stat().st_size for p in nc.parent.iterdir())
    assert total < 2 * 1024 * 1024
    # the WAMIT numeric form holds the same numbers (7 significant digits in the text files)
    for name in ("added_mass", "radiation_damping", "added_mass_inf", "added_mass_zero",
                 "hydrostatic_stiffness", "excitation_force"):
        ref = h[name].values
        np.testing.assert_allclose(num[name].values, ref, rtol=2e-6,
                                   atol=2e-6 * np.abs(ref).max())
