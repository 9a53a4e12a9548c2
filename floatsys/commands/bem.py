"""``floatsys bem``: the example buoy's hydrodynamics with Capytaine.

Writes into ``bem_results/buoy/`` by default (a new folder: the tracked data the models use,
``wamit_results/buoy/``, is only rewritten with ``--out wamit_results/buoy --force``); an
existing output file is never overwritten without ``--force``.
"""

from __future__ import annotations

import argparse
import json
import math
import os
import platform
import shlex
import sys
from pathlib import Path
from typing import Any

from floatsys.preflight import check_outputs

#: Output of ``floatsys bem`` without ``--out`` (not the tracked ``wamit_results/buoy``).
DEFAULT_OUT = Path("bem_results") / "buoy"
#: Files a run writes into ``--out``.
OUTPUT_FILES = ("buoy.nc", "buoy.1", "buoy.3", "buoy.3fk", "buoy.3sc", "buoy.hst",
                "buoy.provenance.json")
_DEFAULT_MESH_TEXT = "128,41,14"


def _mesh_arg(text: str) -> Any:
    from floatsys.bem_mesh import MeshSpec

    try:
        around, radial, side = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"--mesh {text!r}: expected three integers AROUND,RADIAL,SIDE") from None
    try:
        return MeshSpec(around, radial, side, grading=1.0)
    except Exception as exc:
        raise argparse.ArgumentTypeError(f"--mesh {text!r}: {exc}") from None


def add_parser(subparsers: argparse._SubParsersAction) -> argparse.ArgumentParser:
    """Register ``floatsys bem``."""
    p = subparsers.add_parser(
        "bem",
        help="compute the example buoy's hydrodynamics with Capytaine",
        description="Run Capytaine for the reference example buoy (2.5 m cylinder, "
                    "displacement 2.0 m^3, draft 0.4074 m, deep water) and write buoy.nc "
                    "(Capytaine's dataset), buoy.1 .3 .3fk .3sc .hst (WAMIT numeric) and "
                    "buoy.provenance.json.",
    )
    p.add_argument("--out", type=Path, default=DEFAULT_OUT,
                   help=f"output directory, created if needed (default {DEFAULT_OUT}; the "
                   "models' data are wamit_results/buoy)")
    p.add_argument("--force", action="store_true",
                   help="overwrite existing output files (e.g. --out wamit_results/buoy "
                   "--force to regenerate the tracked data)")
    p.add_argument("--mesh", type=_mesh_arg, default=None, metavar="AROUND,RADIAL,SIDE",
                   help="rotation-symmetric mesh: wedges around, radial panels on the bottom "
                        "and lid, panels on the side; bottom and side in sine spacing towards "
                        "the corner (default "
                        f"{_DEFAULT_MESH_TEXT})")
    p.add_argument("--mesh-study", action="store_true",
                   help="compare the mesh with the one twice as fine (surge, heave, pitch; "
                        "0.2..8 rad/s), print the table and write nothing; exit 1 above 1 %%")
    p.add_argument("--omega-min", type=float, default=0.02, help="lowest frequency, rad/s")
    p.add_argument("--omega-max", type=float, default=None,
                   help="highest frequency, rad/s (default: the highest the mesh resolves "
                        "with 8 panels per wavelength, rounded down to 0.1 rad/s)")
    p.add_argument("--n-omega", type=int, default=120,
                   help="number of finite frequencies (2/3 of them below 6 rad/s)")
    p.add_argument("--rho", type=float, default=1025.0, help="water density, kg/m^3")
    p.add_argument("--g", type=float, default=9.81, help="gravity, m/s^2")
    p.add_argument("--n-jobs", type=int, default=1, help="Capytaine worker processes")
    p.add_argument("--coarse", action="store_true",
                   help="smoke run: mesh 32,14,5, 4 frequencies 0.5..3.5 rad/s")
    return p


def run(args: argparse.Namespace) -> int:
    """Run the BEM, write the files, print what was written."""
    if not args.mesh_study:
        check_out(args.out, args.force)
        check_outputs("bem", out_dir=args.out)
    try:
        import capytaine
    except ImportError as exc:
        from floatsys.errors import FloatsysError

        raise FloatsysError("floatsys bem needs Capytaine: pip install 'floatsys[bem]' "
                            f"(from a clone: pip install -e '.[bem]'); {exc}") from exc

    from floatsys.bem import DEFAULT_MESH, omega_grid, run_buoy_bem, write_buoy_results
    from floatsys.bem_mesh import MeshSpec

    os.environ.setdefault("OMP_NUM_THREADS", "1")
    mesh = args.mesh or DEFAULT_MESH
    if args.mesh_study:
        from floatsys.bem_study import mesh_study

        study = mesh_study(mesh, rho=args.rho, g=args.g)
        print(study.table())
        return 0 if study.passed else 1
    if args.coarse:
        mesh, omegas = MeshSpec(32, 14, 5, grading=1.0), omega_grid(0.5, 3.5, 4)
    else:
        omegas = omega_grid(args.omega_min, _omega_max(args, mesh), args.n_omega)
    Path(args.out).mkdir(parents=True, exist_ok=True)
    ds = run_buoy_bem(omegas, mesh=mesh, rho=args.rho, g=args.g, n_jobs=args.n_jobs)
    files = write_buoy_results(ds, args.out)
    provenance = {
        "command": " ".join(["floatsys bem", *(shlex.quote(a) for a in sys.argv[2:])])
        if len(sys.argv) > 1 and sys.argv[1] == "bem" else "floatsys bem (called from Python)",
        "capytaine_version": capytaine.__version__,
        "python": platform.python_version(),
        "mesh": ds.attrs["mesh"],
        "max_panel_size_m": ds.attrs["max_panel_size_m"],
        "resolved_omega_max": ds.attrs["resolved_omega_max"],
        "hull_panels": ds.attrs["hull_panels"],
        "lid_panels": ds.attrs["lid_panels"],
        "lid_z_m": ds.attrs["lid_z_m"],
        "draft_m": ds.attrs["body_draft_m"],
        "n_omega_finite": int(omegas.size),
        "omega_min": float(omegas.min()),
        "omega_max": float(omegas.max()),
        "rho": args.rho,
        "g": args.g,
        "bem_runtime_s": ds.attrs["bem_runtime_s"],
        "bem_cpu_s": ds.attrs["bem_cpu_s"],
        "method": ds.attrs.get("method", "direct"),
        "omp_num_threads": os.environ.get("OMP_NUM_THREADS"),
        "files": [f.name for f in files],
    }
    prov = Path(args.out) / "buoy.provenance.json"
    tmp = prov.with_name(prov.name + ".tmp")
    tmp.write_text(json.dumps(provenance, indent=1) + "\n")
    os.replace(tmp, prov)
    print(f"Capytaine {capytaine.__version__}: {ds.attrs['hull_panels']} hull + "
          f"{ds.attrs['lid_panels']} lid panels, {omegas.size} frequencies + 0 and inf, "
          f"{ds.attrs['bem_runtime_s']:.1f} s wall, {ds.attrs['bem_cpu_s']:.1f} s CPU")
    for f in [*files, prov]:
        print(f"wrote {f} ({f.stat().st_size / 1024:.0f} kB)")
    return 0


def check_out(out: Path, force: bool) -> None:
    """Refuse, before any work, to overwrite output files without ``--force``.

    Raises
    ------
    floatsys.errors.HydroFileError
        ``out`` is a file, or holds files a run writes and ``force`` is False.
    """
    from floatsys.errors import HydroFileError

    out = Path(out)
    if out.exists() and not out.is_dir():
        raise HydroFileError("--out: exists and is not a directory", file=out)
    present = [n for n in OUTPUT_FILES if (out / n).exists()]
    if present and not force:
        raise HydroFileError(f"--out: would overwrite {', '.join(present)}; pass --force to "
                             "replace them, or choose another --out", file=out)


def _omega_max(args: argparse.Namespace, mesh: Any) -> float:
    """``--omega-max`` or the highest frequency the mesh resolves, rounded down to 0.1 rad/s."""
    from floatsys.bem import buoy_body
    from floatsys.bem_mesh import max_panel_size, resolved_omega_max

    body = buoy_body(mesh=mesh)
    w_res = resolved_omega_max(max_panel_size(body.mesh, body.lid_mesh), args.g)
    return args.omega_max if args.omega_max is not None else math.floor(10 * w_res) / 10
