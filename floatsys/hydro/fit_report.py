"""The printable table of a radiation fit report (per pair: order, in-band errors, checks)."""

from __future__ import annotations

import numpy as np
import xarray as xr


def _yes(report: xr.Dataset, name: str, a: int, b: int) -> str:
    if name not in report:
        return "-"
    return "yes" if bool(report[name].values[a, b]) else "NO"


def report_table(report: xr.Dataset) -> str:
    """Format a fit report Dataset (per pair: order, R² of K, B, A; stable; skipped)."""
    lines = [
        f"{'influenced':>16s} {'radiating':>16s} {'order':>5s} {'R2_K':>9s} {'R2_B':>9s} "
        f"{'R2_A':>9s} {'stable':>6s} {'passive':>7s} {'met':>4s}"
    ]
    dofs_i = [str(v) for v in report["influenced_dof"].values]
    dofs_j = [str(v) for v in report["radiating_dof"].values]
    skipped = 0
    for a, di in enumerate(dofs_i):
        for b, dj in enumerate(dofs_j):
            if b < a:
                continue
            if bool(report["skipped"].values[a, b]):
                skipped += 1
                continue
            lines.append(
                f"{di:>16s} {dj:>16s} {int(report['order'].values[a, b]):5d} "
                f"{report['r2_K'].values[a, b]:9.6f} {report['r2_B'].values[a, b]:9.6f} "
                f"{report['r2_A'].values[a, b]:9.6f} "
                f"{'yes' if report['stable'].values[a, b] else 'NO':>6s} "
                f"{_yes(report, 'passive', a, b):>7s} "
                f"{'yes' if report['converged'].values[a, b] else 'no':>4s}"
            )
    at = report.attrs
    iters = at.get("passivity_iterations", 0)
    corrected = f" (after {iters} correction iterations)" if iters else ""
    lines.append(
        f"pairs fitted: {len(lines) - 1} (j >= i; K_ji = K_ij reuses the fit), negligible pairs "
        f"skipped: {skipped}; states: {at.get('n_states', '?')}; passivity margin: "
        f"{at.get('passivity_margin', float('nan')):.3g}"
        f"{corrected}; tolerance {at.get('tolerance', float('nan')):g} (1 - R2); "
        f"fit time {at.get('fit_time', float('nan')):.3f} s"
    )
    if "coupling_ratio" in report:
        # couplings skipped as noise (fitted diagonals); the ones above 1e-3 are named
        skip, ratio = report["skipped"].values, report["coupling_ratio"].values
        noise = [(a, b) for a in range(len(dofs_i)) for b in range(a + 1, len(dofs_j))
                 if skip[a, b] and not skip[a, a] and not skip[b, b]]
        named = [f"{dofs_i[a]}/{dofs_j[b]} {ratio[a, b]:.2g}" for a, b in noise
                 if ratio[a, b] >= 1e-3]
        if noise:
            lines.append(
                f"couplings skipped as noise (peak |K_ij| / sqrt(peak K_ii K_jj) < "
                f"{at.get('skip_threshold', float('nan')):g}): {len(noise)}"
                + (f"; above 1e-3: {', '.join(named)}" if named else ""))
    if "edge_poles" in report:
        n_edge = int(np.triu(report["edge_poles"].values).sum())
        kept = (int(np.triu(report["edge_poles_kept"].values).sum())
                if "edge_poles_kept" in report else 0)
        if n_edge or kept:
            lines.append(f"band-edge poles dropped (truncation ringing near w_max): {n_edge}; "
                         f"kept where the tolerance needs them: {kept}")
    return "\n".join(lines)
