"""The assembled radiation state space (``RadiationFit``) and its passivity check/enforcement.

Contract (docs/architecture.md): ``z' = A z + B v`` with ``v`` the velocities of ``dofs``;
``C z`` approximates the memory integral ``mu(t) = int_0^t K(t - s) v(s) ds`` and the radiation
memory force is ``-C z``. ``frequency_response(omega) = C (i w I - A)^-1 B``, which approximates
``B(w) + i w (A(w) - A_inf)``; ``impulse_response(t) = C e^{A t} B`` approximates ``K(t)``.

Fits made by :func:`floatsys.hydro.prony.fit_radiation` are built from SISO blocks in real
modal form (one block per fitted (influenced, radiating) channel: a 1x1 block per real pole,
a 2x2 rotation block per complex pair), so A is block diagonal and every block has a single
input and a single output. A symmetric pair K_ij = K_ji (i != j) is realised by two copies of
the same block, one driven by v_j feeding output i and one driven by v_i feeding output j; the
2x2 transfer matrix [[0, h], [h, 0]] has McMillan degree 2 n, so no realisation of the coupling
alone is leaner.
"""

from __future__ import annotations

import warnings
from collections.abc import Sequence
from dataclasses import dataclass, field, replace

import numpy as np
import scipy.linalg as sla
import xarray as xr

from floatsys.errors import FitError, FloatsysWarning

#: Number of log-spaced frequencies of the passivity check (plus pole frequencies).
PASSIVITY_GRID_POINTS = 1500
#: A model whose scaled margin is above -PASSIVITY_TOL counts as passive (round-off level).
PASSIVITY_TOL = 1e-9


class PassivityWarning(FloatsysWarning):
    """The radiation model is not passive (it can add energy) and was not corrected."""


@dataclass(frozen=True)
class Block:
    """One SISO channel of the assembled model: states ``start:stop``, input ``radiating``
    (index into ``dofs``), output ``influenced``; ``pair`` names the fitted pair it realises."""

    influenced: int
    radiating: int
    start: int
    stop: int
    pair: tuple[int, int]


def modal_realisation(
    poles: np.ndarray, residues: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Real modal-form realisation of ``h(s) = sum_k r_k / (s - p_k)``.

    Parameters
    ----------
    poles, residues
        Complex arrays; complex poles must come with their conjugates (and conjugate residues),
        so that the impulse response ``sum r_k e^{p_k t}`` is real.

    Returns
    -------
    A, B, C
        Real matrices (n x n, n x 1, 1 x n) with ``C e^{A t} B = sum_k r_k e^{p_k t}``.
    """
    poles = np.asarray(poles, dtype=complex)
    residues = np.asarray(residues, dtype=complex)
    a_rows: list[np.ndarray] = []
    b_rows: list[float] = []
    c_vals: list[float] = []
    for p, r in zip(poles, residues, strict=True):
        if abs(p.imag) <= 1e-12 * max(abs(p), 1e-300):
            a_rows.append(np.array([[p.real]]))
            b_rows.append(1.0)
            c_vals.append(r.real)
        elif p.imag > 0:
            # xi' = p xi + v, output 2 Re(r xi) with xi = x + i y
            a_rows.append(np.array([[p.real, -p.imag], [p.imag, p.real]]))
            b_rows.extend([1.0, 0.0])
            c_vals.extend([2.0 * r.real, -2.0 * r.imag])
    a = sla.block_diag(*a_rows) if a_rows else np.zeros((0, 0))
    return a, np.array(b_rows).reshape(-1, 1), np.array(c_vals).reshape(1, -1)


@dataclass(eq=False)
class RadiationFit:
    """Assembled MIMO radiation state space (see the module docstring for the contract).

    Attributes
    ----------
    dofs
        DOF labels ``"<body>.<dof>"`` of the inputs (velocities) and outputs (memory terms).
    A, B, C
        State matrices: (nz x nz), (nz x ndof), (ndof x nz). ``C`` carries the SI units of K.
    report
        Per-pair fit report (``xarray.Dataset`` over influenced_dof x radiating_dof) or None.
    blocks
        The SISO blocks (empty for a model read from a file with another structure).
    """

    dofs: tuple[str, ...]
    A: np.ndarray
    B: np.ndarray
    C: np.ndarray
    report: xr.Dataset | None = None
    blocks: tuple[Block, ...] = ()
    _margin: tuple[float, float] | None = field(default=None, repr=False, compare=False)

    def __post_init__(self) -> None:
        self.dofs = tuple(str(d) for d in self.dofs)
        self.A = np.asarray(self.A, dtype=float)
        self.B = np.asarray(self.B, dtype=float)
        self.C = np.asarray(self.C, dtype=float)
        nz, nd = self.A.shape[0], len(self.dofs)
        if self.A.shape != (nz, nz) or self.B.shape != (nz, nd) or self.C.shape != (nd, nz):
            raise FitError(
                f"RadiationFit: inconsistent shapes A {self.A.shape}, B {self.B.shape}, "
                f"C {self.C.shape} for {nd} DOFs"
            )

    @property
    def n_states(self) -> int:
        """Number of radiation states."""
        return int(self.A.shape[0])

    @property
    def stable(self) -> bool:
        """True when every eigenvalue of A has a negative real part."""
        return self.n_states == 0 or bool(self.eigenvalues().real.max() < 0)

    def eigenvalues(self) -> np.ndarray:
        """Poles of the model (1/s): eigenvalues of A (block by block when A is blocked)."""
        if not self.blocks:
            return np.linalg.eigvals(self.A)
        return np.concatenate([np.linalg.eigvals(self.A[b.start:b.stop, b.start:b.stop])
                               for b in self.blocks])

    def frequency_response(self, omega: np.ndarray) -> np.ndarray:
        """``H(i w) = C (i w I - A)^-1 B`` ~ ``B(w) + i w (A(w) - A_inf)``, (n_omega, ndof, ndof).

        Parameters
        ----------
        omega
            Frequencies (rad/s).
        """
        w = np.atleast_1d(np.asarray(omega, dtype=float))
        nd = len(self.dofs)
        if self.n_states == 0:
            return np.zeros((w.size, nd, nd), dtype=complex)
        if self.blocks:
            return self._blockwise_response(w)
        lam, v = np.linalg.eig(self.A)
        if np.linalg.cond(v) < 1e8:
            cv = self.C @ v
            vb = np.linalg.solve(v, self.B)
            d = 1.0 / (1j * w[:, None] - lam[None, :])
            return np.einsum("ik,wk,kj->wij", cv, d, vb)
        # defective or badly conditioned (companion forms): Hessenberg + solve per frequency
        h, q = sla.hessenberg(self.A, calc_q=True)
        qb = q.T @ self.B
        cq = self.C @ q
        eye = np.eye(self.n_states)
        out = np.empty((w.size, nd, nd), dtype=complex)
        for k, wk in enumerate(w):
            out[k] = cq @ np.linalg.solve(1j * wk * eye - h, qb)
        return out

    def _blockwise_response(self, w: np.ndarray) -> np.ndarray:
        nd = len(self.dofs)
        out = np.zeros((w.size, nd, nd), dtype=complex)
        for blk in self.blocks:
            s = slice(blk.start, blk.stop)
            out[:, blk.influenced, blk.radiating] += _siso_response(
                self.A[s, s], self.B[s, blk.radiating], self.C[blk.influenced, s], w
            )
        return out

    def impulse_response(self, t: np.ndarray) -> np.ndarray:
        """``K(t) = C e^{A t} B``, shape (n_t, ndof, ndof) (N/m, N, N m per pair).

        Parameters
        ----------
        t
            Times (s), >= 0.
        """
        t = np.atleast_1d(np.asarray(t, dtype=float))
        nd = len(self.dofs)
        if self.n_states == 0:
            return np.zeros((t.size, nd, nd))
        if self.blocks:
            out = np.zeros((t.size, nd, nd))
            for blk in self.blocks:
                sl = slice(blk.start, blk.stop)
                lam_b, v_b = np.linalg.eig(self.A[sl, sl])
                weights = (self.C[blk.influenced, sl] @ v_b) * np.linalg.solve(
                    v_b, self.B[sl, blk.radiating])
                out[:, blk.influenced, blk.radiating] += (
                    np.exp(lam_b[None, :] * t[:, None]) @ weights).real
            return out
        lam, v = np.linalg.eig(self.A)
        if np.linalg.cond(v) < 1e8:
            cv = self.C @ v
            vb = np.linalg.solve(v, self.B)
            e = np.exp(lam[None, :] * t[:, None])
            return np.einsum("ik,tk,kj->tij", cv, e, vb).real
        return np.stack([self.C @ sla.expm(self.A * tk) @ self.B for tk in t])

    def restrict(self, dofs: Sequence[str]) -> RadiationFit:
        """The model for a subset of the DOFs, without the states that served only the others.

        States are grouped by the connected components of A's sparsity pattern; a component
        is kept when a kept DOF drives it and it feeds a kept DOF.
        """
        missing = [d for d in dofs if d not in self.dofs]
        if missing:
            raise FitError(
                f"RadiationFit.restrict: unknown DOFs {missing}; the model has {list(self.dofs)}"
            )
        cols = [self.dofs.index(d) for d in dofs]
        keep = np.zeros(self.n_states, dtype=bool)
        for comp in state_components(self.A):
            driven = np.any(self.B[np.ix_(comp, cols)] != 0)
            feeds = np.any(self.C[np.ix_(cols, comp)] != 0)
            if driven and feeds:
                keep[comp] = True
        idx = np.flatnonzero(keep)
        new_index = -np.ones(self.n_states, dtype=int)
        new_index[idx] = np.arange(idx.size)
        blocks = []
        for blk in self.blocks:
            if blk.influenced in cols and blk.radiating in cols and keep[blk.start]:
                start = int(new_index[blk.start])
                blocks.append(
                    Block(
                        cols.index(blk.influenced),
                        cols.index(blk.radiating),
                        start,
                        start + blk.stop - blk.start,
                        (cols.index(blk.pair[0]), cols.index(blk.pair[1])),
                    )
                )
        report = None
        if self.report is not None:
            report = self.report.sel(influenced_dof=list(dofs), radiating_dof=list(dofs))
        return RadiationFit(
            dofs=tuple(dofs),
            A=self.A[np.ix_(idx, idx)],
            B=self.B[np.ix_(idx, cols)],
            C=self.C[np.ix_(cols, idx)],
            report=report,
            blocks=tuple(blocks),
        )

    def passivity(self, omega: np.ndarray | None = None) -> tuple[float, float]:
        """Worst scaled passivity margin and the frequency where it occurs.

        The model is passive iff ``G(w) = H(iw) + H(iw)^H >= 0`` for all w. G is scaled by
        ``S G S`` with ``S = diag(1 / sqrt(max_w G_ii))`` (dimensionless, same inertia), and the
        margin is ``min_w lambda_min / max_w lambda_max``: negative means energy can be created.

        Parameters
        ----------
        omega
            Frequencies to check (rad/s); default: w = 0, a dense log grid around the poles and
            the poles' imaginary parts.
        """
        w = self.passivity_grid() if omega is None else np.asarray(omega, dtype=float)
        g, scale = self._scaled_hermitian(w)
        if g is None:
            return 0.0, 0.0
        lam = np.linalg.eigvalsh(g)
        top = float(lam[:, -1].max())
        if omega is None:
            # a minimum can fall between grid points: resolve each local minimum on a sub-grid,
            # scaled as the main grid (its own diagonal maxima could differ, or vanish)
            w_fine = _refine_minima(w, lam[:, 0])
            if w_fine.size:
                g_fine, _ = self._scaled_hermitian(w_fine, scale)
                w = np.concatenate([w, w_fine])
                lam = np.concatenate([lam, np.linalg.eigvalsh(g_fine)])
        lo = lam[:, 0]
        k = int(np.argmin(lo))
        return (float(lo[k] / top) if top > 0 else float(lo[k])), float(w[k])

    @property
    def passivity_margin(self) -> float:
        """Worst scaled min-eigenvalue of H + H^H relative to its max (see :meth:`passivity`)."""
        if self._margin is None:
            self._margin = self.passivity()
        return self._margin[0]

    @property
    def is_passive(self) -> bool:
        """True when :attr:`passivity_margin` is above -1e-9 (round-off)."""
        return self.passivity_margin >= -PASSIVITY_TOL

    def passivity_grid(self) -> np.ndarray:
        """Frequencies (rad/s) of the default passivity check."""
        if self.n_states == 0:
            return np.array([0.0])
        lam = self.eigenvalues()
        mag = np.abs(lam)
        lo, hi = max(mag.min(), 1e-6) * 1e-3, mag.max() * 1e2
        grid = np.geomspace(lo, hi, PASSIVITY_GRID_POINTS)
        extra = np.abs(lam.imag[lam.imag > 0])
        return np.unique(np.concatenate([[0.0], grid, extra, extra * 0.99, extra * 1.01]))

    def _scaled_hermitian(
        self, w: np.ndarray, scale: np.ndarray | None = None
    ) -> tuple[np.ndarray | None, np.ndarray]:
        """``S G(w) S`` over the DOFs with a positive scale, and the scale ``S`` (diagonal).

        ``scale`` (from an earlier call) fixes ``S``; by default ``S_ii = 1 / sqrt(max_w G_ii)``
        on ``w``, zero for DOFs whose G_ii is never positive there.
        """
        h = self.frequency_response(w)
        g = h + np.conj(np.swapaxes(h, 1, 2))
        if scale is None:
            d = np.einsum("wii->wi", g).real.max(axis=0)
            scale = np.where(d > 0, 1.0 / np.sqrt(np.where(d > 0, d, 1.0)), 0.0)
        active = scale > 0
        if not np.any(active):
            return None, scale
        g = g[:, active][:, :, active] * np.outer(scale[active], scale[active])[None]
        return g, scale

    def report_table(self) -> str:
        """The fit report as a printable table."""
        if self.report is None:
            return (f"radiation state space: {len(self.dofs)} DOFs, {self.n_states} states, "
                    f"passivity margin {self.passivity_margin:.3g} (no fit report)")
        return report_table(self.report)

    def with_report(self, report: xr.Dataset) -> RadiationFit:
        """A copy with another report."""
        return replace(self, report=report)


def _siso_response(a: np.ndarray, b: np.ndarray, c: np.ndarray, w: np.ndarray) -> np.ndarray:
    lam, v = np.linalg.eig(a)
    cv = c @ v
    vb = np.linalg.solve(v, b)
    return ((cv * vb)[None, :] / (1j * w[:, None] - lam[None, :])).sum(axis=1)


def state_components(a: np.ndarray) -> list[np.ndarray]:
    """Groups of coupled states: connected components of the sparsity graph of A."""
    from scipy.sparse import csr_matrix
    from scipy.sparse.csgraph import connected_components

    n = a.shape[0]
    if n == 0:
        return []
    adj = csr_matrix((a != 0) | (a.T != 0))
    ncomp, labels = connected_components(adj, directed=False)
    return [np.flatnonzero(labels == k) for k in range(ncomp)]


def assemble(
    dofs: Sequence[str],
    pair_models: dict[tuple[int, int], tuple[np.ndarray, np.ndarray]],
    report: xr.Dataset | None = None,
) -> RadiationFit:
    """Assemble SISO pair fits into one MIMO model.

    Parameters
    ----------
    dofs
        DOF labels.
    pair_models
        ``{(i, j): (poles, residues)}`` for i <= j (indices into ``dofs``); K_ji = K_ij.

    Returns
    -------
    RadiationFit
        States ordered by radiating DOF (all blocks driven by v_0 first, ...), as in the
        HydroDyn ``.ss`` layout.
    """
    nd = len(dofs)
    channels: list[tuple[int, int, tuple[int, int]]] = []
    for (i, j) in pair_models:
        channels.append((i, j, (i, j)))
        if i != j:
            channels.append((j, i, (i, j)))
    channels.sort(key=lambda c: (c[1], c[0]))
    a_blocks, blocks = [], []
    b_cols: list[tuple[int, np.ndarray]] = []
    c_rows: list[tuple[int, np.ndarray]] = []
    start = 0
    for out, inp, pair in channels:
        a, b, c = modal_realisation(*pair_models[pair])
        n = a.shape[0]
        if n == 0:
            continue
        a_blocks.append(a)
        b_cols.append((inp, b[:, 0]))
        c_rows.append((out, c[0]))
        blocks.append(Block(out, inp, start, start + n, pair))
        start += n
    nz = start
    a_full = sla.block_diag(*a_blocks) if a_blocks else np.zeros((0, 0))
    b_full = np.zeros((nz, nd))
    c_full = np.zeros((nd, nz))
    for blk, (inp, b), (out, c) in zip(blocks, b_cols, c_rows, strict=True):
        b_full[blk.start:blk.stop, inp] = b
        c_full[out, blk.start:blk.stop] = c
    return RadiationFit(tuple(dofs), a_full, b_full, c_full, report=report, blocks=tuple(blocks))


def enforce_passivity(
    fit: RadiationFit, *, max_iter: int = 50, overshoot: float = 0.1, keep_dc: bool = True
) -> tuple[RadiationFit, int]:
    """Make a block-structured fit passive by the smallest residue (C) perturbation.

    ``G = H + H^H = 2 Re H`` is block diagonal over the groups of coupled DOFs and linear in
    the residues (the C entries). At each iteration, every frequency of the check grid (refined
    around the minima) where a group's scaled ``lambda_min`` is negative gives a linear
    constraint ``u^T S G(w; C + dC) S u >= -overshoot * lambda_min`` (u: its eigenvector, S the
    fixed diagonal scaling); the perturbation minimises
    ``sum_pairs ||dK_ij||^2_L2 / (||K_ii||_L2 ||K_jj||_L2)`` subject to them (the L2 norms are
    exact through each block's controllability Gramian), a least-distance problem solved by
    NNLS. Poles are kept.

    With ``keep_dc`` (default), the perturbation also satisfies the linear equalities
    ``Re dH_ij(0) = -dC_b A_b^-1 B_b = 0`` per pair: the zero-frequency damping
    ``B_ij(0) = int_0^inf K_ij dt`` is left as fitted (zero for :func:`fit_radiation`'s
    fits), otherwise the correction puts a spurious damping on slow drift motions.

    Parameters
    ----------
    fit
        Block-structured model (from :func:`assemble`).
    max_iter
        Largest number of linearised correction steps.
    overshoot
        Each step aims past zero by this fraction of the violation.
    keep_dc
        Keep each pair's ``Re H(0)`` unchanged (see above).

    Returns
    -------
    RadiationFit, int
        The corrected model and the number of iterations used.

    Raises
    ------
    FitError
        The model has no block structure, or stays non-passive after ``max_iter`` iterations
        (the message gives the remaining violation).
    """
    if fit.n_states and not fit.blocks:
        raise FitError("enforce_passivity: the model has no block structure (read from a file?)")
    pairs = sorted({blk.pair for blk in fit.blocks})
    if not pairs:
        return fit, 0
    rep = {p: next(b for b in fit.blocks if b.pair == p) for p in pairs}
    grams, norms = {}, {}
    for p, blk in rep.items():
        s = slice(blk.start, blk.stop)
        a, b, c = fit.A[s, s], fit.B[s, blk.radiating:blk.radiating + 1], fit.C[blk.influenced, s]
        wc = sla.solve_continuous_lyapunov(a, -b @ b.T)
        grams[p] = 0.5 * (wc + wc.T)
        norms[p] = max(float(c @ grams[p] @ c), 1e-300)
    offsets, n_par = {}, 0
    for p in pairs:
        offsets[p] = n_par
        n_par += rep[p].stop - rep[p].start
    # perturbations are measured as y = Q^(1/2) dc, Q the Gram (L2 norm of dK per pair)
    q_inv_half = np.zeros((n_par, n_par))
    for p in pairs:
        o, n = offsets[p], rep[p].stop - rep[p].start
        # absolute change of K_ij in units of the diagonals (as S G S): a noisy small coupling
        # is then cheaper to correct than a large diagonal kernel
        i, j = p
        q = grams[p] / np.sqrt(norms.get((i, i), norms[p]) * norms.get((j, j), norms[p]))
        lam_q, vec_q = np.linalg.eigh(q)
        lam_q = np.maximum(lam_q, 1e-12 * lam_q.max())
        q_inv_half[o:o + n, o:o + n] = (vec_q / np.sqrt(lam_q)) @ vec_q.T
    w_grid = fit.passivity_grid()
    modal = {}
    for p, blk in rep.items():
        sl = slice(blk.start, blk.stop)
        lam_b, v_b = np.linalg.eig(fit.A[sl, sl])
        modal[p] = (lam_b, v_b, np.linalg.solve(v_b, fit.B[sl, blk.radiating]))

    def psi_of(w: np.ndarray) -> dict:
        # Re (i w I - A_b)^-1 B_b per pair: H_ij = C_b . psi (A and B stay fixed)
        return {p: ((v_b[None] * (vb / (1j * w[:, None] - lam_b[None]))[:, None, :])
                    .sum(axis=2).real) for p, (lam_b, v_b, vb) in modal.items()}

    psi = psi_of(w_grid)
    nd = len(fit.dofs)
    cvec = np.zeros(n_par)
    for p, blk in rep.items():
        cvec[offsets[p]:offsets[p] + blk.stop - blk.start] = fit.C[blk.influenced,
                                                                   blk.start:blk.stop]
    # the steps y live in the null space of the zero-frequency rows: Re H_ij(0) = int K_ij dt
    # stays what the fit made it (B(0) = 0 for fit_radiation), so a slow drift is not damped
    null_y = np.eye(n_par)
    if keep_dc:
        psi0 = psi_of(np.zeros(1))
        e_dc = np.zeros((len(pairs), n_par))
        for row, p in enumerate(pairs):
            e_dc[row, offsets[p]:offsets[p] + psi0[p].shape[1]] = psi0[p][0]
        null_y = _null_space(e_dc @ q_inv_half)
    groups = _coupled_groups(nd, pairs)

    def re_h(psi_w: dict, c: np.ndarray) -> np.ndarray:
        n_w = next(iter(psi_w.values())).shape[0]
        out = np.zeros((n_w, nd, nd))
        for p in pairs:
            i, j = p
            out[:, i, j] = psi_w[p] @ c[offsets[p]:offsets[p] + psi_w[p].shape[1]]
            out[:, j, i] = out[:, i, j]
        return out

    # G = 2 Re H (symmetric model), scaled once by its diagonal maxima (dimensionless)
    d0 = 2.0 * np.einsum("wii->wi", re_h(psi, cvec)).max(axis=0)
    sc = np.where(d0 > 0, 1.0 / np.sqrt(np.where(d0 > 0, d0, 1.0)), 0.0)

    def group_eigs(psi_w: dict, c: np.ndarray) -> list[tuple[np.ndarray, np.ndarray, np.ndarray]]:
        g = 2.0 * re_h(psi_w, c) * np.outer(sc, sc)[None]
        return [(idx, *np.linalg.eigh(g[:, idx][:, :, idx])) for idx in groups]

    lo_min, w_worst = 0.0, 0.0
    exit_tol = 0.1 * PASSIVITY_TOL  # stricter than is_passive, so the result passes the check
    for it in range(max_iter + 1):
        eig = group_eigs(psi, cvec)
        scale = max(float(lam[:, -1].max()) for _, lam, _ in eig)
        # minima between grid points join the grid, so the constraints see them
        lo_all = np.min(np.stack([lam[:, 0] for _, lam, _ in eig]), axis=0)
        w_fine = _refine_minima(w_grid, lo_all)
        if w_fine.size:
            psi_fine = psi_of(w_fine)
            lo_fine = np.min(np.stack([lam[:, 0] for _, lam, _ in group_eigs(psi_fine, cvec)]),
                             axis=0)
            new = lo_fine < -exit_tol * scale
            if np.any(new):
                w_grid = np.concatenate([w_grid, w_fine[new]])
                order = np.argsort(w_grid, kind="stable")
                w_grid = w_grid[order]
                psi = {p: np.vstack([psi[p], v[new]])[order] for p, v in psi_fine.items()}
                eig = group_eigs(psi, cvec)
                lo_all = np.min(np.stack([lam[:, 0] for _, lam, _ in eig]), axis=0)
        lo_min = float(lo_all.min()) / scale
        w_worst = float(w_grid[int(np.argmin(lo_all))])
        if lo_min >= -exit_tol:
            c_new = fit.C.copy()
            for blk in fit.blocks:
                o = offsets[blk.pair]
                c_new[blk.influenced, blk.start:blk.stop] = cvec[o:o + blk.stop - blk.start]
            return replace(fit, C=c_new, _margin=None), it
        if it == max_iter:
            break
        rows, rhs = [], []
        for idx, lam, vec in eig:
            # the local minima of each violating band (and its edges) carry the constraints
            lo_g = lam[:, 0]
            left = np.concatenate([[np.inf], lo_g[:-1]])
            right = np.concatenate([lo_g[1:], [np.inf]])
            viol = lo_g < -exit_tol * scale
            inner = np.concatenate([[False], viol[:-1]]) & np.concatenate([viol[1:], [False]])
            edge = viol & ~inner
            bad = np.flatnonzero(viol & (((lo_g <= left) & (lo_g <= right)) | edge))
            if bad.size == 0:
                continue
            u = np.zeros((bad.size, nd))
            u[:, idx] = vec[bad, :, 0] * sc[idx][None, :]
            gmat = np.zeros((bad.size, n_par))
            for p in pairs:
                i, j = p
                weight = u[:, i] * u[:, j] * (2.0 if i == j else 4.0)
                gmat[:, offsets[p]:offsets[p] + psi[p].shape[1]] = weight[:, None] * psi[p][bad]
            rows.append(gmat)
            # aim past zero by a fraction of the violation itself (scale-free, so a tiny
            # violation far above w_max does not force a large high-frequency correction)
            rhs.append(-(1.0 + overshoot) * lam[bad, 0])
        g_all = np.vstack(rows) @ q_inv_half @ null_y
        h_all = np.concatenate(rhs)
        # rows the equality makes void (w = 0 itself: Re H(0) is fixed) cannot be met by a
        # step; they are left out (their violation is the fit's own, below round-off there)
        live = np.linalg.norm(g_all, axis=1) > 1e-12 * max(np.abs(g_all).max(), 1e-300)
        cvec = cvec + q_inv_half @ null_y @ _least_distance(g_all[live], h_all[live])
    raise FitError(
        f"radiation fit is not passive after {max_iter} correction iterations: H + H^H has a "
        f"negative eigenvalue of {lo_min:.3g} relative to its largest at "
        f"w = {w_worst:.4g} rad/s; raise max_order or tolerance, or pass "
        f"enforce_passivity=False to accept it with a warning"
    )


def _coupled_groups(nd: int, pairs: list[tuple[int, int]]) -> list[np.ndarray]:
    """DOF groups coupled by fitted pairs (G is block diagonal over them)."""
    parent = list(range(nd))

    def root(k: int) -> int:
        while parent[k] != k:
            parent[k] = parent[parent[k]]
            k = parent[k]
        return k

    for i, j in pairs:
        parent[root(i)] = root(j)
    members: dict[int, list[int]] = {}
    for k in {i for p in pairs for i in p}:
        members.setdefault(root(k), []).append(k)
    return [np.array(sorted(v)) for v in members.values()]


def _null_space(e: np.ndarray) -> np.ndarray:
    """Orthonormal basis (columns) of the null space of e (so ||N z|| = ||z||)."""
    n = e.shape[1]
    if e.shape[0] == 0:
        return np.eye(n)
    _, sv, vh = np.linalg.svd(e, full_matrices=True)
    rank = int(np.sum(sv > 1e-12 * max(float(sv.max()), 1e-300)))
    return vh[rank:].T


def _least_distance(g: np.ndarray, h: np.ndarray) -> np.ndarray:
    """min ||y|| subject to g y >= h (Lawson & Hanson's LDP, solved through NNLS)."""
    from scipy.optimize import nnls

    m, n = g.shape
    e = np.vstack([g.T, h[None, :]])
    f = np.zeros(n + 1)
    f[-1] = 1.0
    u, _ = nnls(e, f, maxiter=50 * (m + n))
    r = e @ u - f
    if abs(r[-1]) < 1e-14:
        raise FitError("passivity enforcement: the linearised constraints are incompatible")
    return -r[:n] / r[-1]


def _refine_minima(w: np.ndarray, lo: np.ndarray, limit: int = 100) -> np.ndarray:
    """Sub-grids (17 points) between the neighbours of the ``limit`` lowest local minima."""
    order = np.argsort(w)
    ws, ls = w[order], lo[order]
    left = np.concatenate([[np.inf], ls[:-1]])
    right = np.concatenate([ls[1:], [np.inf]])
    idx = np.flatnonzero((ls <= left) & (ls <= right))
    idx = idx[np.argsort(ls[idx])[:limit]]
    pts = [np.linspace(ws[max(k - 1, 0)], ws[min(k + 1, ws.size - 1)], 17)[1:-1] for k in idx]
    return np.unique(np.concatenate(pts)) if pts else np.zeros(0)


def warn_not_passive(fit: RadiationFit) -> None:
    """Warn loudly that a model is not passive, with the size of the violation."""
    margin, w = fit.passivity()
    warnings.warn(
        f"radiation state space is NOT passive: H + H^H has a negative eigenvalue of "
        f"{margin:.3g} relative to its largest at w = {w:.4g} rad/s (it can add energy)",
        PassivityWarning,
        stacklevel=4,  # the caller of fit_radiation (past its one_blas_thread wrapper)
    )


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
