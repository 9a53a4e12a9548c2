"""Reaching a Dask scheduler at an address: one question with a deadline before a Client.

Kept apart from :mod:`floatsys.sweeps.core` so the sweep driver stays small.
"""

from __future__ import annotations

from typing import Any

from floatsys.errors import SweepError

#: Seconds to reach a Dask scheduler at an address and get its identity before giving up.
CONNECT_TIMEOUT = 15.0


def probe_scheduler(address: str, timeout: float = CONNECT_TIMEOUT) -> dict[str, Any]:
    """The identity of the Dask scheduler at ``address``, asked within ``timeout`` s.

    A plain ``distributed.Client`` waits forever on a server that accepts and stays silent, and
    reads the first bytes of anything else as a frame length (a 3 EiB allocation for an HTTP
    reply). This asks one ``identity`` question on a comm of its own, in a thread with its own
    event loop (so it also works under a running loop, e.g. Jupyter), and gives up at the
    deadline whatever the other end does.

    Parameters
    ----------
    address
        ``tcp://host:port`` (or tls://, ws://, inproc://).
    timeout
        Deadline (s) for connecting and for the answer.

    Returns
    -------
    dict
        The scheduler's identity (``type`` is ``"Scheduler"``).

    Raises
    ------
    SweepError
        Nothing answered, or what answered is not a Dask scheduler.
    """
    import asyncio
    import threading

    try:
        from distributed.comm import connect
        from distributed.security import Security
    except ImportError as exc:
        raise SweepError(f"scheduler: {address} needs Dask distributed (pip install "
                         f"'floatsys[sweep]'): {exc}") from None

    async def ask() -> Any:
        comm = await connect(address, timeout=timeout,
                             **Security().get_connection_args("client"))
        try:
            await comm.write({"op": "identity", "reply": True})
            return await comm.read()
        finally:
            comm.abort()

    outcome: dict[str, Any] = {}

    def run() -> None:
        try:
            outcome["reply"] = asyncio.run(asyncio.wait_for(ask(), timeout))
        except BaseException as exc:  # MemoryError from a garbage frame length included
            outcome["error"] = exc

    thread = threading.Thread(target=run, name="floatsys-scheduler-probe", daemon=True)
    thread.start()
    thread.join(timeout + 5.0)
    hint = "; is a Dask scheduler (dask scheduler) listening there?"
    if thread.is_alive():
        raise SweepError(f"scheduler: {address} did not answer within {timeout:g} s{hint}")
    exc = outcome.get("error")
    if isinstance(exc, TimeoutError | asyncio.TimeoutError):
        raise SweepError(f"scheduler: {address} did not answer within {timeout:g} s{hint}")
    if isinstance(exc, MemoryError | ValueError | EOFError):
        raise SweepError(f"scheduler: {address} answered with bytes that are not the Dask "
                         f"protocol ({type(exc).__name__}: {str(exc)[:120]}){hint}")
    if exc is not None:
        text = str(exc).strip().splitlines()
        raise SweepError(f"scheduler: cannot talk to {address} ({type(exc).__name__}"
                         f"{': ' + text[0][:200] if text else ''}){hint}")
    reply = outcome.get("reply")
    if not (isinstance(reply, dict) and reply.get("type") == "Scheduler"):
        raise SweepError(f"scheduler: {address} answered, but not as a Dask scheduler "
                         f"(reply {str(reply)[:80]!r}){hint}")
    return reply
