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
