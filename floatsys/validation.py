"""Checks of user-given model values shared by the body and connection definitions."""

from __future__ import annotations

from typing import Any

import numpy as np

from floatsys.errors import ModelError


def flag(owner: str, name: str, value: Any) -> bool:
    """A bool (or the integer 0 or 1); any other value (``"no"``, ``2``) is a ModelError.

    Parameters
    ----------
    owner
        Body or connection name, for the error message.
    name
        Field name, for the error message.
    value
        The value given.

    Returns
    -------
    bool
        ``value`` as a bool.

    Raises
    ------
    ModelError
        ``value`` is neither a bool nor the integer 0 or 1.
    """
    if isinstance(value, (bool, np.bool_)):
        return bool(value)
    if isinstance(value, (int, np.integer)) and value in (0, 1):
        return bool(value)
    raise ModelError(f"expected True or False, got {value!r}", owner=owner, field=name)


def has_bool(value: Any) -> bool:
    """True if ``value`` is a bool, a boolean array, or a (nested) list/tuple holding a bool.

    ``float(True)`` is 1.0 and ``np.array((True, 0.0))`` is ``[1., 0.]``: without this check a
    flag given where a number belongs would silently become 1 (e.g. a stiffness of 1 N/m).
    """
    if isinstance(value, (bool, np.bool_)):
        return True
    if isinstance(value, np.ndarray):
        if value.dtype == bool:
            return True
        return value.dtype == object and any(has_bool(v) for v in value.ravel())
    if isinstance(value, (list, tuple)):
        return any(has_bool(v) for v in value)
    return False


def refuse_bool(owner: str, name: str, value: Any, error: type[Exception] = ModelError) -> None:
    """Raise ``error`` (a ModelError by default) naming the field if ``value`` holds a bool."""
    if has_bool(value):
        msg = f"expected a number, got {value!r} (a boolean is not a number)"
        if issubclass(error, ModelError):
            raise error(msg, owner=owner, field=name)
        raise error(f"{owner}.{name}: {msg}")


def number(owner: str, name: str, value: Any, *, finite: bool = True) -> float:
    """``value`` as a float; a bool, text or non-number is a :class:`ModelError` naming it.

    Parameters
    ----------
    owner, name
        Owner (body, connection, ``"simulate"``...) and field, for the message.
    value
        The value given.
    finite
        Also refuse NaN and infinities.
    """
    if isinstance(value, (str, bytes, bool, np.bool_)):
        raise ModelError(f"expected a number, got {value!r}", owner=owner, field=name)
    try:
        v = float(value)
    except (TypeError, ValueError) as exc:
        raise ModelError(f"expected a number, got {value!r}", owner=owner, field=name) from exc
    if finite and not np.isfinite(v):
        raise ModelError(f"must be finite, got {value!r}", owner=owner, field=name)
    return v


def check_name_text(kind: str, value: Any, field: str = "name") -> None:
    """Refuse a name with control, format or unassigned characters (NUL, newline, U+FFFF...).

    Names become FMU variable names in modelDescription.xml, NetCDF coordinates and file
    names; XML 1.0 cannot carry most control characters at all.

    Parameters
    ----------
    kind
        What is named (``"tether"``, ``"PTO"``...), for the message.
    value
        The name given (non-strings are left to the caller's own check).
    field
        The field holding the text (``"name"``, ``"unit"``, ``"description"``).

    Raises
    ------
    ModelError
        Naming the field ``name`` and the first offending character.
    """
    if not isinstance(value, str):
        return
    import unicodedata

    for i, ch in enumerate(value):
        if unicodedata.category(ch).startswith("C"):
            raise ModelError(f"{kind} {field} {value!r} holds the control character "
                             f"U+{ord(ch):04X} at position {i}: names go into the FMU's "
                             "modelDescription.xml and the results files", owner=kind,
                             field=field)
