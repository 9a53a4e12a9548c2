"""Capytaine matrix engine whose block-circulant products use the FFT.

With a rotation-symmetric mesh of ``n`` wedges of ``w`` panels each, Capytaine 3.0 stores the
influence matrices as block-circulant matrices (``n`` blocks of ``w x w``) and already solves
the linear system through the FFT (``n`` small LU factorisations). Its matrix-vector product,
used once per problem to get the potential on the hull, is the plain sum over all ``n^2``
block products, ``O(n^2 w^2)``: for the buoy's fine mesh (512 wedges) it costs more than the
Green function itself. :class:`FFTCirculantEngine` returns the same matrices wrapped so that
the product is ``ifft(fft(C) fft(x))`` along the block axis, ``O(n w^2 + n w log n)``; the
numbers are the same to rounding (checked in ``tests/test_bem.py``).
"""

from __future__ import annotations

from typing import Any

import numpy as np


def _circulant_classes() -> tuple[type, type]:
    from capytaine.bem.engines import DefaultMatrixEngine
    from capytaine.tools.block_circulant_matrices import BlockCirculantMatrix

    return DefaultMatrixEngine, BlockCirculantMatrix


def fft_block_circulant(blocks: np.ndarray) -> Any:
    """A Capytaine ``BlockCirculantMatrix`` (first block column ``blocks``) with an FFT product.

    Parameters
    ----------
    blocks
        Array of shape (n, w, w): block ``k`` couples wedge ``j`` to wedge ``(j + k) mod n``.

    Returns
    -------
    capytaine.tools.block_circulant_matrices.BlockCirculantMatrix
        Same matrix; ``M @ x`` for a 1-D ``x`` of length ``n w`` goes through the FFT.
    """
    _, base = _circulant_classes()

    class _FFTBlockCirculant(base):  # type: ignore[misc, valid-type]
        _blocks_fft: np.ndarray | None = None

        def __matmul__(self, other: Any) -> Any:
            if not (isinstance(other, np.ndarray) and other.ndim == 1
                    and isinstance(self.blocks, np.ndarray) and self.blocks.ndim == 3):
                return super().__matmul__(other)
            n, w, _ = self.blocks.shape
            if self._blocks_fft is None:
                self._blocks_fft = np.fft.fft(self.blocks, axis=0)
            # y_k = sum_i C_{(k - i) mod n} x_i is a cyclic convolution over the block index.
            x_hat = np.fft.fft(other.reshape(n, w), axis=0)
            y_hat = np.einsum("kij,kj->ki", self._blocks_fft, x_hat)
            return np.fft.ifft(y_hat, axis=0).reshape(n * w)

    return _FFTBlockCirculant(np.asarray(blocks))


def fft_circulant_engine(**kwargs: Any) -> Any:
    """Capytaine's ``DefaultMatrixEngine`` whose rotation-symmetric matrices use an FFT product.

    Parameters
    ----------
    **kwargs
        Passed to ``capytaine.bem.engines.DefaultMatrixEngine`` (``green_function``,
        ``linear_solver``).

    Returns
    -------
    capytaine.bem.engines.DefaultMatrixEngine
        For ``capytaine.BEMSolver(engine=...)``. Meshes without rotation symmetry are handled
        exactly as by the default engine.
    """
    engine_base, circulant = _circulant_classes()

    class FFTCirculantEngine(engine_base):  # type: ignore[misc, valid-type]
        def _build_matrices_with_symmetries(self, mesh1: Any, mesh2: Any,
                                            **kw: Any) -> tuple[Any, Any]:
            mats = super()._build_matrices_with_symmetries(mesh1, mesh2, **kw)
            return tuple(
                fft_block_circulant(m.blocks)
                if type(m) is circulant and isinstance(m.blocks, np.ndarray)
                and m.blocks.ndim == 3 else m
                for m in mats)

    return FFTCirculantEngine(**kwargs)
