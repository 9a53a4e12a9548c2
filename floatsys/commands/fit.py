"""``floatsys fit FILE``: fit the radiation state space of a hydro file and print the report."""

from __future__ import annotations

import argparse
from pathlib import Path
from typing import Any

import numpy as np

from floatsys.preflight import check_outputs


def add_parser(subparsers: Any) -> argparse.ArgumentParser:
    """Register the ``fit`` sub-command and return its parser."""
    p = subparsers.add_parser(
        "fit",
        help="fit the radiation memory (state space) and print the fit report",
        description="Fit B(w) and A(w) - A_inf of every DOF pair with a state-space model "
        "(matrix-pencil poles moved by vector fitting, only poles the data show), make it "
        "passive and print the per-pair report: order (and the unreduced fit's), the in-band "
        "errors, the largest pole, the smallest damping ratio and whether the tolerance is met.",
    )
    p.add_argument("file", help="hydro file: WAMIT .out / numeric set, Capytaine .nc, BEMIO .h5")
    p.add_argument("--rho", type=float, default=None, help="water density (kg/m^3)")
    p.add_argument("--g", type=float, default=None, help="gravity (m/s^2)")
    # defaults are fit_radiation's own (None = not given), so the CLI cannot drift from them
    p.add_argument("--tolerance", type=float, default=None,
                   help="largest in-band error of B and of A per pair, relative to the pair's "
                   "damping and added-mass scales (default: fit_radiation's, 0.01)")
    p.add_argument("--band", type=float, default=None, metavar="W",
                   help="upper end of the error band (rad/s; default: 90 %% of where the "
                   "data end)")
    p.add_argument("--max-order", type=int, default=None,
                   help="largest order per pair (default: fit_radiation's)")
    p.add_argument("--skip-threshold", type=float, default=None,
                   help="do not fit couplings with peak |K_ij| below this fraction of "
                   "sqrt(peak K_ii peak K_jj) (default: fit_radiation's)")
    p.add_argument("--no-passivity", action="store_true",
                   help="do not correct a non-passive fit (warn instead)")
    p.add_argument("--ss", metavar="OUT.ss", default=None,
                   help="also write the model as an OpenFAST HydroDyn .ss file")
    p.add_argument("--plot", metavar="OUT.png", default=None,
                   help="plot K(t), B(w), A(w) - A_inf, data vs fit, for the diagonal pairs")
    return p


def run(args: argparse.Namespace) -> int:
    """Run ``floatsys fit``; returns the exit code."""
    from floatsys.commands.hydro import read_hydro_cli
    from floatsys.hydro.prony import fit_radiation
    from floatsys.io.dispatch import read_hydro

    check_outputs("fit", ss=args.ss, plot=args.plot)
    hydro = read_hydro_cli(read_hydro, args.file, rho=args.rho, g=args.g)
    given = {"tolerance": args.tolerance, "max_order": args.max_order,
             "skip_threshold": args.skip_threshold, "band": args.band}
    fit = fit_radiation(hydro, enforce_passivity=not args.no_passivity,
                        **{k: v for k, v in given.items() if v is not None})
    print(f"{args.file}: radiation state-space fit")
    print(fit.report.attrs.get("irf_report", ""))
    print()
    print(fit.report_table())
    if args.ss:
        from floatsys.io.openfast_ss import write_ss

        print(f"wrote {write_ss(fit, args.ss)}")
    if args.plot:
        print(f"wrote {plot_fit(hydro, fit, args.plot)}")
    return 0


def _pair_units(dof_label: str) -> tuple[str, str, str]:
    """Units of K(t), B(w) and A(w) of a diagonal pair (``"buoy.heave"``): translation or
    rotation."""
    if dof_label.rpartition(".")[2] in ("surge", "sway", "heave"):
        return "N/m", "N s/m", "kg"
    return "N m", "N m s", "kg m^2"


def plot_fit(hydro: Any, fit: Any, path: str | Path) -> Path:
    """Plot data vs fit of K(t), B(w), A(w) - A_inf for the fitted diagonal pairs."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from floatsys.hydro.irf import radiation_irf

    dofs = [d for k, d in enumerate(fit.dofs) if not bool(fit.report["skipped"].values[k, k])]
    w = hydro["omega"].values
    t = np.linspace(0.0, min(60.0, np.pi / float(np.median(np.diff(w)))), 801)
    k_data = radiation_irf(hydro, t).sel(influenced_dof=dofs, radiating_dof=dofs).values
    k_fit = fit.restrict(dofs).impulse_response(t)
    h_fit = fit.restrict(dofs).frequency_response(w)
    sub = hydro.sel(influenced_dof=dofs, radiating_dof=dofs)
    b = sub["radiation_damping"].values
    a = sub["added_mass"].values - sub["added_mass_inf"].values[None]
    fig, axes = plt.subplots(len(dofs), 3, figsize=(13, 2.6 * max(len(dofs), 1)), squeeze=False)
    for r, d in enumerate(dofs):
        ax = axes[r]
        ax[0].plot(t, k_data[:, r, r], "k", label="data")
        order = int(fit.report["order"].sel(influenced_dof=d, radiating_dof=d))
        ax[0].plot(t, k_fit[:, r, r], "r--", label=f"fit (order {order})")
        ax[1].plot(w, b[:, r, r], "k", w, h_fit[:, r, r].real, "r--")
        ax[2].plot(w, a[:, r, r], "k", w, h_fit[:, r, r].imag / w, "r--")
        k_unit, b_unit, a_unit = _pair_units(d)
        ax[0].set_ylabel(f"{d}\nK ({k_unit})")
        ax[1].set_ylabel(f"B ({b_unit})")
        ax[2].set_ylabel(f"A - A_inf ({a_unit})")
        ax[0].legend(fontsize=7)
        for a_ in ax:
            a_.grid(True, alpha=0.3)
    axes[0][0].set_title("radiation impulse response K(t)")
    axes[0][1].set_title("radiation damping B(w)")
    axes[0][2].set_title("added mass A(w) - A_inf")
    axes[-1][0].set_xlabel("t (s)")
    axes[-1][1].set_xlabel("omega (rad/s)")
    axes[-1][2].set_xlabel("omega (rad/s)")
    fig.tight_layout()
    out = Path(path)
    fig.savefig(out, dpi=110)
    plt.close(fig)
    return out
