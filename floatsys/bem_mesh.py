"""Rotation-symmetric panel mesh of the example buoy (hull and interior lid) for Capytaine.

The buoy is a body of revolution, so the mesh is one wedge of ``2 pi / n`` repeated ``n`` times
about the vertical axis (:class:`capytaine.RotationSymmetricMesh`): Capytaine then solves ``n``
systems of one wedge's size instead of one of the whole mesh, which makes fine meshes cheap.
The wedge is built from the meridian profile: bottom from the axis to the rim, side from the
bottom corner to the waterline; the lid is a disk at ``z_lid`` below the waterline. Bottom and
side panels are graded towards the sharp bottom corner, where the flow is singular: in the mesh
study this halves the difference to the twice finer mesh (pitch damping: 0.65 % instead of
1.2 % of its peak at 64 wedges, 41 -> 82 radial panels).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from floatsys.errors import ModelError

#: Panels per wavelength below which a frequency counts as unresolved by the mesh.
PANELS_PER_WAVELENGTH = 8.0


@dataclass(frozen=True)
class MeshSpec:
    """Panel counts of the rotation-symmetric buoy mesh.

    Attributes
    ----------
    n_around
        Wedges (panels around the circumference).
    n_radial
        Panels along the radius on the bottom and on the lid.
    n_vertical
        Panels on the side, bottom corner to waterline.
    grading
        Clustering of the bottom and side panels towards the sharp bottom corner, where the
        flow is singular: 0 = uniform, 1 = sine spacing (bottom ``r = R sin(pi u / 2)``, side
        likewise from the waterline down); values in between blend the two linearly. The lid
        is uniform.
    """

    n_around: int
    n_radial: int
    n_vertical: int
    grading: float = 0.5

    def __post_init__(self) -> None:
        for name in ("n_around", "n_radial", "n_vertical"):
            v = getattr(self, name)
            if not isinstance(v, (int, np.integer)) or isinstance(v, bool) or v < 2:
                raise ModelError(f"must be an integer >= 2, got {v!r}", owner="bem mesh",
                                 field=name)
        if self.n_around < 3:
            raise ModelError(f"must be at least 3, got {self.n_around}", owner="bem mesh",
                             field="n_around")
        if not (0.0 <= float(self.grading) <= 1.0):
            raise ModelError(f"must be in [0, 1], got {self.grading!r}", owner="bem mesh",
                             field="grading")

    def refined(self, factor: int = 2) -> MeshSpec:
        """The same mesh with ``factor`` times as many panels in every direction."""
        return MeshSpec(self.n_around * factor, self.n_radial * factor,
                        self.n_vertical * factor, self.grading)

    def describe(self) -> str:
        """One-line summary: counts and grading."""
        return (f"{self.n_around} around x ({self.n_radial} radial bottom + "
                f"{self.n_vertical} side + {self.n_radial} radial lid), grading {self.grading:g}")

    @property
    def panels_per_wedge(self) -> tuple[int, int]:
        """(hull, lid) panels in one wedge."""
        return self.n_radial + self.n_vertical, self.n_radial


def _graded(n: int, grading: float) -> np.ndarray:
    """n + 1 nodes on [0, 1], clustered towards 1 by ``grading`` (0: uniform, 1: sine)."""
    u = np.linspace(0.0, 1.0, n + 1)
    return (1.0 - grading) * u + grading * np.sin(0.5 * np.pi * u)


def buoy_meshes(radius: float, draft: float, spec: MeshSpec, lid_z: float) -> tuple[Any, Any]:
    """Hull (immersed part) and interior lid of the buoy as rotation-symmetric meshes.

    Parameters
    ----------
    radius, draft
        Cylinder radius and draft (m); the waterline is z = 0.
    spec
        Panel counts.
    lid_z
        Height of the lid (m), ``-draft < lid_z < 0``.

    Returns
    -------
    hull, lid
        ``capytaine.RotationSymmetricMesh`` objects with ``spec.n_around`` wedges.
    """
    import capytaine as cpt

    if not (-draft < lid_z < 0.0):
        raise ModelError(f"lid at z = {lid_z} m is not inside the hull (-{draft} .. 0)",
                         owner="bem mesh", field="lid_z")
    # bottom: axis -> rim, side: waterline -> bottom corner, both clustered at the corner
    r = radius * _graded(spec.n_radial, spec.grading)
    z = -draft * _graded(spec.n_vertical, spec.grading)[::-1]
    profile = np.array([(ri, 0.0, -draft) for ri in r] + [(radius, 0.0, zi) for zi in z[1:]])
    hull = cpt.RotationSymmetricMesh.from_profile_points(profile, n=spec.n_around,
                                                          name="buoy_hull")
    disk = np.array([(ri, 0.0, lid_z) for ri in np.linspace(0.0, radius, spec.n_radial + 1)])
    lid = cpt.RotationSymmetricMesh.from_profile_points(disk, n=spec.n_around, name="buoy_lid")
    return hull, lid


def max_panel_size(*meshes: Any) -> float:
    """Longest panel edge (m) over the given Capytaine meshes (symmetric ones are merged)."""
    longest = 0.0
    for mesh in meshes:
        full = mesh.merged() if hasattr(mesh, "merged") else mesh
        v = np.asarray(full.vertices)[np.asarray(full.faces)]  # (faces, 4, 3)
        edges = np.linalg.norm(v - np.roll(v, -1, axis=1), axis=2)
        longest = max(longest, float(edges.max()))
    return longest


def resolved_omega_max(panel_size: float, g: float,
                       panels_per_wavelength: float = PANELS_PER_WAVELENGTH) -> float:
    """Highest deep-water frequency (rad/s) with ``panels_per_wavelength`` panels per wavelength.

    ``lambda = 2 pi g / omega^2 >= panels_per_wavelength * panel_size``.
    """
    if not panel_size > 0:
        raise ModelError(f"panel size must be positive, got {panel_size}", owner="bem mesh",
                         field="panel_size")
    return math.sqrt(2.0 * math.pi * g / (panels_per_wavelength * panel_size))
