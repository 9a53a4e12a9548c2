"""Mesh study of the buoy's BEM run: a mesh against the one twice as fine in every direction.

For surge, heave and pitch the diagonal added mass, radiation damping and the modulus of the
excitation force (heading 0) are computed on both meshes at the same frequencies; the measure
is ``max_w |c_mesh(w) - c_fine(w)| / max_w |c_fine(w)|`` per coefficient, i.e. relative to the
coefficient's peak over the band (damping and added mass cross or approach zero, so a pointwise
relative difference would be meaningless there).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import xarray as xr

from floatsys.bem import DEFAULT_MESH, EXAMPLE_BUOY, BuoyGeometry, run_buoy_bem
from floatsys.bem_mesh import MeshSpec

#: Frequencies of the study (rad/s): 0.2 .. 8 in steps of 0.3.
STUDY_OMEGAS = tuple(float(w) for w in np.round(np.arange(0.2, 8.0 + 1e-9, 0.3), 6))
#: DOFs and quantities compared.
STUDY_DOFS = ("Surge", "Heave", "Pitch")
QUANTITIES = ("A", "B", "|X|")
#: Acceptance: largest difference relative to the peak.
TOLERANCE = 0.01


@dataclass(frozen=True)
class MeshStudy:
    """Result of :func:`mesh_study`.

    Attributes
    ----------
    mesh, fine
        The two meshes.
    omegas
        Frequencies (rad/s).
    rel_diff
        ``{(dof, quantity): (max relative difference, omega at which it occurs, peak)}``.
    cpu_s
        CPU seconds of the two BEM runs.
    panels
        Hull + lid panels of the two meshes.
    """

    mesh: MeshSpec
    fine: MeshSpec
    omegas: tuple[float, ...]
    rel_diff: dict[tuple[str, str], tuple[float, float, float]]
    cpu_s: tuple[float, float]
    panels: tuple[int, int]

    @property
    def worst(self) -> float:
        """Largest relative difference over all coefficients."""
        return max(v[0] for v in self.rel_diff.values())

    @property
    def passed(self) -> bool:
        """True when every coefficient is within :data:`TOLERANCE`."""
        return self.worst <= TOLERANCE

    def table(self) -> str:
        """Markdown table: one row per DOF, one column per quantity."""
        lines = [f"Mesh {self.mesh.describe()} ({self.panels[0]} panels) vs "
                 f"{self.fine.describe()} ({self.panels[1]} panels), "
                 f"{len(self.omegas)} frequencies {min(self.omegas):g}..{max(self.omegas):g} "
                 "rad/s; max |difference| / peak of the fine mesh (at rad/s):", "",
                 "| DOF | " + " | ".join(q.replace("|", "\\|") for q in QUANTITIES) + " |",
                 "|---|" + "---|" * len(QUANTITIES)]
        for dof in STUDY_DOFS:
            cells = []
            for q in QUANTITIES:
                rel, w, _ = self.rel_diff[(dof, q)]
                cells.append(f"{100 * rel:.2f} % ({w:g})")
            lines.append(f"| {dof} | " + " | ".join(cells) + " |")
        lines += ["", f"worst {100 * self.worst:.2f} % (tolerance {100 * TOLERANCE:g} %): "
                  + ("PASS" if self.passed else "FAIL")
                  + f"; CPU {self.cpu_s[0]:.0f} s + {self.cpu_s[1]:.0f} s"]
        return "\n".join(lines)


def _coefficients(ds: xr.Dataset) -> dict[tuple[str, str], np.ndarray]:
    out = {}
    for dof in STUDY_DOFS:
        out[(dof, "A")] = ds["added_mass"].sel(radiating_dof=dof, influenced_dof=dof).values
        out[(dof, "B")] = ds["radiation_damping"].sel(radiating_dof=dof,
                                                      influenced_dof=dof).values
        x = ds["excitation_force"].sel(influenced_dof=dof, wave_direction=0.0)
        out[(dof, "|X|")] = np.abs(x.values)
    return out


def mesh_study(mesh: MeshSpec = DEFAULT_MESH, omegas: Sequence[float] = STUDY_OMEGAS, *,
               geometry: BuoyGeometry = EXAMPLE_BUOY, rho: float = 1025.0, g: float = 9.81,
               method: str = "direct") -> MeshStudy:
    """Run ``mesh`` and ``mesh.refined(2)`` at ``omegas`` and compare (see the module doc).

    Parameters
    ----------
    mesh
        The mesh under test.
    omegas
        Frequencies (rad/s), resolved by ``mesh``.
    geometry, rho, g, method
        As in :func:`floatsys.bem.run_buoy_bem`.

    Returns
    -------
    MeshStudy
    """
    fine = mesh.refined(2)
    runs = [run_buoy_bem(omegas, geometry=geometry, mesh=m, rho=rho, g=g,
                         wave_directions=(0.0,), dofs=STUDY_DOFS, method=method,
                         limits=False, post_process=False) for m in (mesh, fine)]
    coarse_c, fine_c = (_coefficients(ds) for ds in runs)
    w = np.asarray(runs[1]["omega"].values, dtype=float)
    rel: dict[tuple[str, str], tuple[float, float, float]] = {}
    for key, ref in fine_c.items():
        peak = float(np.abs(ref).max())
        diff = np.abs(coarse_c[key] - ref)
        k = int(np.argmax(diff))
        rel[key] = (float(diff[k]) / peak if peak > 0 else math.inf, float(w[k]), peak)
    return MeshStudy(mesh=mesh, fine=fine, omegas=tuple(float(x) for x in w), rel_diff=rel,
                     cpu_s=(float(runs[0].attrs["bem_cpu_s"]), float(runs[1].attrs["bem_cpu_s"])),
                     panels=tuple(int(ds.attrs["hull_panels"] + ds.attrs["lid_panels"])
                                  for ds in runs))
