"""How floatsys warnings reach a user: concise lines, each shown once.

Nothing here acts at import time. The ``floatsys`` command calls :func:`concise_warnings`
around a sub-command, which formats :class:`~floatsys.errors.FloatsysWarning` subclasses as
``Category: message`` (no file name, line number or echoed source line; other warnings keep
Python's own format). Sweep workers run their tasks under :func:`capture`, send the warnings
back as plain records, and the main process shows each distinct one once with :func:`replay`.
"""

from __future__ import annotations

import importlib
import warnings
from collections.abc import Iterable, Iterator, Mapping
from contextlib import contextmanager
from typing import Any

from floatsys.errors import FloatsysWarning

_python_formatwarning = warnings.formatwarning


def format_warning(message: Warning | str, category: type[Warning], filename: str,
                   lineno: int, line: str | None = None) -> str:
    """``warnings.formatwarning`` replacement: floatsys warnings as one ``Category: text`` line.

    Parameters
    ----------
    message, category, filename, lineno, line
        As :func:`warnings.formatwarning`.

    Returns
    -------
    str
        The text written to stderr (ends with a newline).
    """
    if isinstance(category, type) and issubclass(category, FloatsysWarning):
        return f"{category.__name__}: {message}\n"
    return _python_formatwarning(message, category, filename, lineno, line)


@contextmanager
def concise_warnings() -> Iterator[None]:
    """Format floatsys warnings with :func:`format_warning` inside the block (restored after)."""
    previous = warnings.formatwarning
    warnings.formatwarning = format_warning
    try:
        yield
    finally:
        warnings.formatwarning = previous


def to_record(w: warnings.WarningMessage) -> dict[str, Any]:
    """A caught warning as plain data (JSON- and pickle-safe) for :func:`replay`."""
    msg = w.message
    return {
        "category": f"{w.category.__module__}:{w.category.__qualname__}",
        "message": str(msg),
        "details": list(getattr(msg, "details", ())),
        "filename": str(w.filename),
        "lineno": int(w.lineno),
    }


@contextmanager
def capture() -> Iterator[list[dict[str, Any]]]:
    """Record every warning raised inside the block (none is printed) as plain records.

    Yields
    ------
    list of dict
        Filled on exit of the block: one record per warning (see :func:`to_record`).
    """
    records: list[dict[str, Any]] = []
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            yield records
        finally:
            records.extend(to_record(w) for w in caught)


def _category(spec: str) -> type[Warning]:
    module, _, name = spec.partition(":")
    try:
        obj: Any = importlib.import_module(module)
        for part in name.split("."):
            obj = getattr(obj, part)
    except (ImportError, AttributeError):
        return UserWarning
    return obj if isinstance(obj, type) and issubclass(obj, Warning) else UserWarning


def replay(records: Iterable[Mapping[str, Any]], seen: set[tuple[str, str]] | None = None
           ) -> int:
    """Issue each distinct recorded warning once, in the main process.

    Parameters
    ----------
    records
        Records from :func:`capture` (e.g. collected from several worker processes).
    seen
        ``(category, message)`` pairs already shown; updated in place.

    Returns
    -------
    int
        How many warnings were issued.
    """
    seen = set() if seen is None else seen
    shown = 0
    for rec in records:
        key = (str(rec["category"]), str(rec["message"]))
        if key in seen:
            continue
        seen.add(key)
        cat = _category(key[0])
        msg: Warning = (cat(key[1], rec.get("details", ())) if issubclass(cat, FloatsysWarning)
                        else cat(key[1]))
        warnings.warn_explicit(msg, cat, str(rec.get("filename", "")),
                               int(rec.get("lineno", 0)))
        shown += 1
    return shown
