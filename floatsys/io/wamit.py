"""WAMIT readers: the full output ``.out`` and the numeric set ``.1 .3 .3fk .3sc .hst``.

Both return HydroData (:mod:`floatsys.hydro.data`) in SI units, dimensionalised as the WAMIT
manual (ch. 4) says: A = rho L^k Abar, B = rho w L^k Bbar, X = rho g L^m Xbar,
C = rho g L^(k-1) Cbar, with k = 3/4/5 for translation-translation / one rotation / two
rotations, m = 2 for forces and 3 for moments, and L = ULEN. The implementation lives in
:mod:`floatsys.io.wamit_out` and :mod:`floatsys.io.wamit_numeric`.
"""

from floatsys.io.wamit_numeric import read_wamit_numeric
from floatsys.io.wamit_out import read_wamit_out

__all__ = ["read_wamit_numeric", "read_wamit_out"]
