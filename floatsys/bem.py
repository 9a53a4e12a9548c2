"""Run Capytaine (3.0) for the reference example buoy and write ``wamit_results/buoy/``.

The body is the truncated vertical cylinder of the reference single-body example (manual of the
TD_xxx toolkit): diameter 2.5 m, mass 2050 kg, displacement 2.0 m^3, centre of gravity
(0, 0, -0.38) m. The manual's "draft 0.8 m" contradicts its own displacement (a 2.5 m cylinder of
draft 0.8 m displaces 3.93 m^3), so the draft here is the one that gives the stated displacement:
``2.0 / (pi 1.25^2) = 0.4074 m``. The rotation centre (and the body origin of the results) is the
origin, on the axis at the still waterline. Deep water.

Capytaine's diffraction problems are undefined at omega = 0 and omega = inf; those two rows carry
only radiation results (the limits ``added_mass_zero`` / ``added_mass_inf``). An interior lid at
:meth:`capytaine.Mesh.lowest_lid_position` removes the irregular frequencies (a 2.5 m cylinder has
its first one near 5.3 rad/s otherwise).

The mesh is rotation-symmetric (:mod:`floatsys.bem_mesh`), so Capytaine solves one small system
per wedge; :mod:`floatsys.bem_engine` supplies the FFT matrix-vector product that makes this
cheap for hundreds of wedges. :mod:`floatsys.bem_study` compares a mesh with the twice finer one.
"""

from __future__ import annotations

import logging
import math
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import xarray as xr

from floatsys.bem_mesh import MeshSpec, buoy_meshes, max_panel_size, resolved_omega_max
from floatsys.errors import ModelError

#: Body name used for the DOF labels (``"buoy.heave"``).
BUOY_NAME = "buoy"


@dataclass(frozen=True)
class BuoyGeometry:
    """The example buoy: a truncated vertical cylinder floating upright.

    Attributes
    ----------
    radius
        Cylinder radius (m).
    displacement
        Displaced volume (m^3); sets the draft.
    mass
        Mass (kg), used only for Capytaine's inertia matrix stored with the results.
    center_of_gravity
        Centre of gravity (m) relative to the origin on the axis at the waterline.
    """

    radius: float = 1.25
    displacement: float = 2.0
    mass: float = 2050.0
    center_of_gravity: tuple[float, float, float] = field(default=(0.0, 0.0, -0.38))

    @property
    def draft(self) -> float:
        """Draft (m) that gives the stated displacement: V / (pi r^2)."""
        return self.displacement / (math.pi * self.radius**2)


EXAMPLE_BUOY = BuoyGeometry()


#: Default mesh of ``floatsys bem``: 128 wedges (rim arc 0.061 m: resolves omega <= 11.2 rad/s
#: at 8 panels per wavelength), 41 radial and 14 side panels in sine spacing towards the bottom
#: corner. The mesh study (wamit_results/buoy/README.md) compares it with the twice finer mesh.
DEFAULT_MESH = MeshSpec(128, 41, 14, grading=1.0)


def buoy_body(geometry: BuoyGeometry = EXAMPLE_BUOY, *, mesh: MeshSpec = DEFAULT_MESH,
              omega_lid: float = 12.0) -> Any:
    """The Capytaine ``FloatingBody`` of the buoy, 6 rigid DOFs about the origin, with a lid.

    Parameters
    ----------
    geometry
        The buoy dimensions.
    mesh
        Panel counts of the rotation-symmetric mesh (:class:`floatsys.bem_mesh.MeshSpec`).
    omega_lid
        Highest frequency (rad/s) below which the lid must remove irregular frequencies; the lid
        sits at Capytaine's ``lowest_lid_position(omega_lid)``.

    Returns
    -------
    capytaine.FloatingBody
        Hull (immersed part) and interior lid, both ``RotationSymmetricMesh``.
    """
    import capytaine as cpt

    # The lid height depends on the hull only; a provisional lid is needed to build the pair.
    hull, _ = buoy_meshes(geometry.radius, geometry.draft, mesh, -0.5 * geometry.draft)
    lid_z = float(hull.lowest_lid_position(omega_max=omega_lid))
    hull, lid = buoy_meshes(geometry.radius, geometry.draft, mesh, lid_z)
    return cpt.FloatingBody(mesh=hull, lid_mesh=lid,
                            dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=geometry.center_of_gravity, mass=geometry.mass,
                            name=BUOY_NAME)


def merged_body(body: Any) -> Any:
    """The same body on plain (non-symmetric) meshes: Capytaine 3.0's hydrostatics need it."""
    import capytaine as cpt

    lid = body.lid_mesh.merged() if body.lid_mesh is not None else None
    return cpt.FloatingBody(mesh=body.mesh.merged(), lid_mesh=lid, dofs=body.dofs,
                            center_of_mass=body.center_of_mass, mass=body.mass, name=body.name)


def omega_grid(omega_min: float = 0.02, omega_max: float = 12.0, n_omega: int = 160,
               *, dense_below: float = 6.0) -> np.ndarray:
    """Frequencies (rad/s): two thirds of the points below ``dense_below``, the rest above.

    The dense part resolves the heave resonance (about 3.5 rad/s) and the damping peak; the
    sparse part reaches the high frequencies that the radiation IRF needs.
    """
    if not (0 < omega_min < omega_max) or not np.isfinite(omega_max):
        raise ModelError(f"need 0 < omega_min < omega_max < inf, got {omega_min}, {omega_max}",
                         owner="bem", field="omega")
    if n_omega < 2:
        raise ModelError(f"need at least 2 frequencies, got {n_omega}", owner="bem",
                         field="n_omega")
    if omega_max <= dense_below or n_omega < 6:
        return np.linspace(omega_min, omega_max, n_omega)
    n_low = round(2 * n_omega / 3)
    low = np.linspace(omega_min, dense_below, n_low, endpoint=False)
    high = np.linspace(dense_below, omega_max, n_omega - n_low)
    return np.concatenate([low, high])


def buoyancy_stiffness(body: Any, *, rho: float, g: float) -> np.ndarray:
    """Hydrostatic stiffness (6x6, SI) of the wetted surface only, without the m g zG term.

    Capytaine adds ``-m g zG`` to C44/C55 when the body has a mass; floatsys applies weight as its
    own force (and WAMIT's ``.hst`` with the CG at the origin excludes it too), so the stored
    matrix is the buoyancy part: C33 = rho g S, C44 = rho g (S22 + V zB), ...
    """
    import capytaine as cpt

    # Same hull, centre of mass moved to the rotation centre: the m g zG term vanishes.
    at_origin = cpt.FloatingBody(mesh=merged_body(body).mesh, dofs=body.dofs, mass=body.mass,
                                 center_of_mass=(0.0, 0.0, 0.0), name=body.name)
    return np.asarray(at_origin.compute_hydrostatic_stiffness(rho=rho, g=g).values, dtype=float)


def _hydrostatics(ds: xr.Dataset, body: Any, *, rho: float, g: float) -> xr.Dataset:
    """Add Capytaine's hydrostatics variables (computed on the merged mesh) to ``ds``."""
    from capytaine.io.xarray import compute_hydrostatics_dataset

    hs = compute_hydrostatics_dataset(merged_body(body), rho=rho, g=g)
    hs = hs.assign_coords(radiating_dof=ds.coords["radiating_dof"].to_index(),
                          influenced_dof=ds.coords["influenced_dof"].to_index())
    hs = hs.drop_vars([c for c in ("rho", "g") if c in hs.coords])
    attrs = dict(ds.attrs)
    out = xr.merge([ds, hs], compat="no_conflicts", join="outer")
    out.attrs = attrs
    out["hydrostatic_stiffness"] = (("influenced_dof", "radiating_dof"),
                                    buoyancy_stiffness(body, rho=rho, g=g))
    return out


def run_buoy_bem(omegas: Sequence[float], *, geometry: BuoyGeometry = EXAMPLE_BUOY,
                 mesh: MeshSpec = DEFAULT_MESH, rho: float = 1025.0, g: float = 9.81,
                 wave_directions: Sequence[float] = (0.0, math.pi),
                 dofs: Sequence[str] | None = None, n_jobs: int = 1, method: str = "direct",
                 limits: bool = True, post_process: bool = True) -> xr.Dataset:
    """Solve the radiation and diffraction problems of the buoy with Capytaine.

    Parameters
    ----------
    omegas
        Finite frequencies (rad/s), each resolved by the mesh (at least
        :data:`floatsys.bem_mesh.PANELS_PER_WAVELENGTH` panels per wavelength, else
        :class:`~floatsys.errors.ModelError` before any solve).
    geometry, mesh
        See :func:`buoy_body`.
    rho, g
        Water density (kg/m^3) and gravity (m/s^2).
    wave_directions
        Headings (rad), 0 = towards +x.
    dofs
        Radiating DOFs (Capytaine names, e.g. ``["Surge", "Heave", "Pitch"]``); default all six.
    n_jobs
        Capytaine worker processes (1 on a shared machine).
    method
        Capytaine's BEM formulation: ``"direct"`` (default: converges faster with panel size
        for this sharp-cornered hull, see the mesh study) or ``"indirect"``.
    limits
        Also solve omega = 0 and omega = inf (radiation only).
    post_process
        Add hydrostatics, symmetrise A and B and zero the negative diagonal damping that lies
        within :data:`NEGATIVE_DAMPING_TOLERANCE` of its peak (see
        :func:`clip_small_negative_damping`); the mesh study turns this off.

    Returns
    -------
    xarray.Dataset
        Capytaine's dataset (its own names, SI, its phase convention), with the buoyancy-only
        hydrostatic stiffness and attributes ``hydrostatics_include_gravity = 0``,
        ``bem_runtime_s``, ``bem_cpu_s``, ``hull_panels``, ``lid_panels``, ``mesh``,
        ``max_panel_size_m``, ``resolved_omega_max``.
    """
    import capytaine as cpt

    from floatsys.bem_engine import fft_circulant_engine

    w = np.asarray(omegas, dtype=float)
    if w.size == 0 or np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise ModelError("frequencies must be finite and positive", owner="bem", field="omega")
    body = buoy_body(geometry, mesh=mesh, omega_lid=max(12.0, float(w.max())))
    size = max_panel_size(body.mesh, body.lid_mesh)
    w_res = resolved_omega_max(size, g)
    if w.max() > w_res * (1 + 1e-9):
        raise ModelError(f"omega = {w.max():.4g} rad/s is above {w_res:.4g} rad/s, the highest "
                         f"frequency the mesh resolves ({mesh.describe()}: panels up to "
                         f"{size:.4f} m, 8 per wavelength)", owner="bem", field="omega")
    grid = np.unique(w)
    if limits:
        grid = np.concatenate([[0.0], grid, [np.inf]])
    test = xr.Dataset(coords={
        "omega": grid,
        "wave_direction": np.asarray(wave_directions, dtype=float),
        "radiating_dof": list(body.dofs) if dofs is None else list(dofs),
        "water_depth": [np.inf],
        "rho": [rho],
        "g": [g],
    })
    logger = logging.getLogger("capytaine")
    level = logger.level
    # Capytaine logs one warning per skipped diffraction problem at omega = 0 / inf (expected)
    # and one when the lid's normals are turned downwards (by design).
    logger.setLevel(logging.ERROR)
    start, cpu = time.perf_counter(), time.process_time()
    try:
        solver = cpt.BEMSolver(engine=fft_circulant_engine())
        ds = solver.fill_dataset(test, body, n_jobs=n_jobs, progress_bar=False,
                                 hydrostatics=False, method=method)
    finally:
        logger.setLevel(level)
    runtime, cpu = time.perf_counter() - start, time.process_time() - cpu
    notes: dict[str, str] = {}
    if post_process:
        ds = _hydrostatics(ds, body, rho=rho, g=g)
        # (assigning variables may replace ds.attrs: evaluate before updating)
        notes = symmetrise_radiation(ds)
        notes.update(clip_small_negative_damping(ds))
    ds.attrs.update(notes)
    ds.attrs.update({
        "hydrostatics_include_gravity": 0,
        "bem_runtime_s": round(runtime, 2),
        "bem_cpu_s": round(cpu, 2),
        "hull_panels": int(body.mesh.nb_faces),
        "lid_panels": int(body.lid_mesh.nb_faces),
        "mesh": "rotation-symmetric, " + mesh.describe(),
        "max_panel_size_m": round(size, 5),
        "resolved_omega_max": round(w_res, 4),
        "body_draft_m": geometry.draft,
        "lid_z_m": float(body.lid_mesh.wedge.vertices[:, 2].mean()),
    })
    return ds


#: Negative diagonal damping up to this fraction of the DOF's peak is mesh noise of a
#: coefficient that is physically >= 0 near a zero (pitch near 6.5 rad/s): set to 0.
NEGATIVE_DAMPING_TOLERANCE = 0.01


def clip_small_negative_damping(ds: xr.Dataset) -> dict[str, str]:
    """Zero the negative diagonal damping within 1 % of its peak, in place; say what was done.

    Exact potential flow gives B_ii >= 0 (radiated power). Values below -1 % of the peak are
    left alone (they are a real defect of the data, and the reader reports them).
    """
    da = ds["radiation_damping"].transpose("omega", "influenced_dof", "radiating_dof")
    b = da.values.copy()
    dofs = [str(d) for d in da["influenced_dof"].values]
    parts = []
    for i, dof in enumerate(dofs):
        col = b[:, i, i]
        finite = np.isfinite(col)
        peak = np.abs(col[finite]).max() if finite.any() else 0.0
        neg = finite & (col < 0) & (col >= -NEGATIVE_DAMPING_TOLERANCE * peak)
        if peak > 0 and neg.any():
            parts.append(f"{dof}: {int(neg.sum())} values, worst {col[neg].min():.3g} "
                         f"({100 * -col[neg].min() / peak:.2g} % of peak)")
            b[neg, i, i] = 0.0
    ds["radiation_damping"] = (da.dims, b)
    return {"radiation_damping_negative_clipped":
            "; ".join(parts) + " set to 0" if parts else "none"}


def symmetrise_radiation(ds: xr.Dataset) -> dict[str, str]:
    """Replace Capytaine's A and B by their symmetric parts, in place; return what was changed.

    The panel method's A and B are not exactly symmetric; for this buoy the surge-pitch coupling
    (a small term: pitch about a point on the waterline of a shallow cylinder) differs from its
    transpose by up to ~25 % of sqrt(B11 B55) at 64 panels around, converging only linearly with
    panel size. Exact potential flow gives symmetric matrices, so the symmetric part is the
    better estimate; the largest asymmetry found is kept in the returned attributes (and thus in
    the NetCDF) so the treatment is never silent.
    """
    notes: dict[str, str] = {}
    for name in ("added_mass", "radiation_damping"):
        da = ds[name].transpose("omega", "influenced_dof", "radiating_dof")
        a = da.values
        if list(da["influenced_dof"].values) != list(da["radiating_dof"].values):
            raise ModelError("influenced and radiating DOFs differ", owner="bem", field=name)
        sym = 0.5 * (a + np.swapaxes(a, 1, 2))
        # Per pair, relative to the pair's diagonal scale over all frequencies; a floor at
        # 1e-3 of the largest diagonal keeps DOFs with ~zero coefficients (yaw of an
        # axisymmetric body) from dominating.
        peak = np.nanmax(np.abs(np.einsum("kii->ki", a)), axis=0)
        scale = np.maximum(np.sqrt(peak[:, None] * peak[None, :]), 1e-3 * peak.max())
        rel = np.nan_to_num(np.abs(a - np.swapaxes(a, 1, 2)) / scale)
        k, i, j = np.unravel_index(int(np.argmax(rel)), rel.shape)
        dofs = [str(d) for d in da["influenced_dof"].values]
        notes[f"{name}_symmetrised"] = (
            f"max |X_ij - X_ji| / sqrt(max|X_ii| max|X_jj|) = {rel[k, i, j]:.3g} at "
            f"{dofs[i]}-{dofs[j]}, omega = {float(da['omega'].values[k]):.4g} rad/s; "
            "replaced by (X + X^T)/2")
        ds[name] = (da.dims, sym)
    return notes


def export_capytaine_nc(ds: xr.Dataset, path: str | os.PathLike[str]) -> Path:
    """Write Capytaine's dataset with its own NetCDF export (atomic: temp file + os.replace)."""
    import capytaine as cpt

    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
    try:
        cpt.export_dataset(str(tmp), ds, format="netcdf")
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()
    return path


def write_buoy_results(ds: xr.Dataset, out_dir: str | os.PathLike[str],
                       stem: str = BUOY_NAME) -> list[Path]:
    """Write ``<stem>.nc`` (Capytaine's dataset) and ``<stem>.1 .3 .hst`` (WAMIT numeric).

    The WAMIT files are made from the NetCDF as read back by
    :func:`floatsys.io.capytaine.read_capytaine_nc`, so both describe the same HydroData.

    Returns
    -------
    list of Path
        The files written.
    """
    from floatsys.io.capytaine import read_capytaine_nc
    from floatsys.io.wamit_writer import write_wamit_numeric

    out = Path(out_dir)
    nc = export_capytaine_nc(ds, out / f"{stem}.nc")
    hydro = read_capytaine_nc(nc)
    return [nc, *write_wamit_numeric(hydro, out / stem)]
