"""Numerical results that do not depend on where they are computed.

Threaded BLAS (OpenBLAS, MKL) splits some products and factorisations differently for each
thread count, so the same fit on a 2-thread laptop process and on a Dask worker (whose nanny
sets ``OPENBLAS_NUM_THREADS=1``) can differ in the last bits. An adaptive ODE solver turns a
last-bit change of the model into a different step sequence, i.e. a change of the order of its
tolerance in the results (measured: 8.4e-6 relative on a two-body sweep's absorbed power). The
computations whose results feed a model therefore run with one BLAS thread everywhere.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

F = TypeVar("F", bound=Callable[..., Any])


def one_blas_thread(fn: F) -> F:
    """Decorate ``fn`` to run with the BLAS libraries of the process limited to one thread.

    The previous limits are restored on return. The cost is only that of losing BLAS threading
    inside ``fn`` (the radiation fit works on matrices of a few hundred rows).
    """

    @functools.wraps(fn)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        from threadpoolctl import threadpool_limits

        with threadpool_limits(limits=1, user_api="blas"):
            return fn(*args, **kwargs)

    return wrapper  # type: ignore[return-value]
