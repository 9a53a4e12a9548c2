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


def mesh_counts(geometry: BuoyGeometry, resolution: int) -> tuple[int, int, int]:
    """Panel counts (radial, circumferential, vertical) for ``resolution`` panels around.

    Panels are kept roughly square: their size is ``2 pi r / resolution`` on the side and bottom.
    """
    if resolution < 8:
        raise ModelError(f"must be at least 8 panels around, got {resolution}",
                         owner="bem", field="resolution")
    size = 2 * math.pi * geometry.radius / resolution
    n_radial = max(2, math.ceil(geometry.radius / size))
    n_vertical = max(2, math.ceil(geometry.draft / size))
    return n_radial, resolution, n_vertical


def buoy_body(geometry: BuoyGeometry = EXAMPLE_BUOY, *, resolution: int = 64,
              omega_lid: float = 12.0) -> Any:
    """The Capytaine ``FloatingBody`` of the buoy, 6 rigid DOFs about the origin, with a lid.

    Parameters
    ----------
    geometry
        The buoy dimensions.
    resolution
        Panels around the circumference (see :func:`mesh_counts`).
    omega_lid
        Highest frequency (rad/s) below which the lid must remove irregular frequencies.

    Returns
    -------
    capytaine.FloatingBody
        Hull mesh (immersed part) plus interior lid at the waterline plane below the surface.
    """
    import capytaine as cpt

    counts = mesh_counts(geometry, resolution)
    # A cylinder centred on the waterline with twice the draft, clipped at z = 0.
    hull = cpt.mesh_vertical_cylinder(length=2 * geometry.draft, radius=geometry.radius,
                                      center=(0.0, 0.0, 0.0), resolution=counts,
                                      name=f"{BUOY_NAME}_hull").immersed_part()
    lid = hull.generate_lid(z=hull.lowest_lid_position(omega_max=omega_lid))
    return cpt.FloatingBody(mesh=hull, lid_mesh=lid,
                            dofs=cpt.rigid_body_dofs(rotation_center=(0.0, 0.0, 0.0)),
                            center_of_mass=geometry.center_of_gravity, mass=geometry.mass,
                            name=BUOY_NAME)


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
    at_origin = cpt.FloatingBody(mesh=body.mesh, dofs=body.dofs, mass=body.mass,
                                 center_of_mass=(0.0, 0.0, 0.0), name=body.name)
    return np.asarray(at_origin.compute_hydrostatic_stiffness(rho=rho, g=g).values, dtype=float)


def run_buoy_bem(omegas: Sequence[float], *, geometry: BuoyGeometry = EXAMPLE_BUOY,
                 resolution: int = 64, rho: float = 1025.0, g: float = 9.81,
                 wave_directions: Sequence[float] = (0.0, math.pi),
                 n_jobs: int = 1, method: str = "indirect") -> xr.Dataset:
    """Solve the radiation and diffraction problems of the buoy with Capytaine.

    Parameters
    ----------
    omegas
        Finite frequencies (rad/s); omega = 0 and omega = inf are added.
    geometry, resolution
        See :func:`buoy_body`.
    rho, g
        Water density (kg/m^3) and gravity (m/s^2).
    wave_directions
        Headings (rad), 0 = towards +x.
    n_jobs
        Capytaine worker processes (1 on a shared machine).

    Returns
    -------
    xarray.Dataset
        Capytaine's dataset (its own names, SI, its phase convention), with the buoyancy-only
        hydrostatic stiffness and attributes ``hydrostatics_include_gravity = 0``,
        ``bem_runtime_s``, ``hull_panels``, ``lid_panels``, ``mesh_resolution``.
    """
    import capytaine as cpt

    w = np.asarray(omegas, dtype=float)
    if w.size == 0 or np.any(~np.isfinite(w)) or np.any(w <= 0):
        raise ModelError("frequencies must be finite and positive", owner="bem", field="omega")
    body = buoy_body(geometry, resolution=resolution, omega_lid=max(12.0, float(w.max())))
    grid = np.concatenate([[0.0], np.unique(w), [np.inf]])
    test = xr.Dataset(coords={
        "omega": grid,
        "wave_direction": np.asarray(wave_directions, dtype=float),
        "radiating_dof": list(body.dofs),
        "water_depth": [np.inf],
        "rho": [rho],
        "g": [g],
    })
    logger = logging.getLogger("capytaine")
    level = logger.level
    # Capytaine logs one warning per skipped diffraction problem at omega = 0 / inf (expected).
    logger.setLevel(logging.ERROR)
    start = time.perf_counter()
    try:
        ds = cpt.BEMSolver().fill_dataset(test, body, n_jobs=n_jobs, progress_bar=False,
                                          hydrostatics=True, method=method)
    finally:
        logger.setLevel(level)
    runtime = time.perf_counter() - start
    ds["hydrostatic_stiffness"] = (("influenced_dof", "radiating_dof"),
                                   buoyancy_stiffness(body, rho=rho, g=g))
    # (assigning variables may replace ds.attrs: evaluate before updating)
    notes = symmetrise_radiation(ds)
    ds.attrs.update(notes)
    ds.attrs.update({
        "hydrostatics_include_gravity": 0,
        "bem_runtime_s": round(runtime, 2),
        "hull_panels": int(body.mesh.nb_faces),
        "lid_panels": int(body.lid_mesh.nb_faces),
        "mesh_resolution": "radial, circumferential, vertical = "
                           + ", ".join(str(c) for c in mesh_counts(geometry, resolution)),
        "body_draft_m": geometry.draft,
        "lid_z_m": float(body.lid_mesh.vertices[:, 2].mean()),
    })
    return ds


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
