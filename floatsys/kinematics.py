"""Rigid-body kinematics shared by forces and connections: rotation matrices and skew matrices.

Euler convention (used everywhere in floatsys): the body orientation is given by roll, pitch and
yaw (rad) about the global x, y and z axes, composed as ``R = Rz(yaw) @ Ry(pitch) @ Rx(roll)``
(intrinsic z-y'-x'' / extrinsic x-y-z, the usual ship convention). ``R`` maps body-fixed vectors
to global axes: ``p_global = X + R @ p_body``. Angular velocity is taken as the vector of
Euler-angle rates, which is exact to first order in the angles (the small-angle assumption of
the linear hydrodynamic model).

Every function works on numpy arrays and on CasADi ``SX``/``MX`` symbols alike.
"""

from __future__ import annotations

from typing import Any

import casadi as ca
import numpy as np


def _is_symbolic(*values: Any) -> bool:
    return any(isinstance(v, ca.SX | ca.MX | ca.DM) for v in values)


def _stack(rows: list[list[Any]], symbolic: bool) -> Any:
    if symbolic:
        return ca.vertcat(*[ca.horzcat(*r) for r in rows])
    return np.array(rows, dtype=float)


def rotation_matrix(roll: Any, pitch: Any, yaw: Any) -> Any:
    """Rotation matrix ``Rz(yaw) Ry(pitch) Rx(roll)`` (body axes -> global axes).

    Parameters
    ----------
    roll, pitch, yaw
        Euler angles (rad), floats or CasADi scalars.

    Returns
    -------
    numpy.ndarray or casadi.SX
        3 x 3 rotation matrix.
    """
    sym = _is_symbolic(roll, pitch, yaw)
    lib = ca if sym else np
    cr, sr = lib.cos(roll), lib.sin(roll)
    cp, sp = lib.cos(pitch), lib.sin(pitch)
    cy, sy = lib.cos(yaw), lib.sin(yaw)
    rows = [
        [cy * cp, cy * sp * sr - sy * cr, cy * sp * cr + sy * sr],
        [sy * cp, sy * sp * sr + cy * cr, sy * sp * cr - cy * sr],
        [-sp, cp * sr, cp * cr],
    ]
    return _stack(rows, sym)


def skew(a: Any) -> Any:
    """Skew-symmetric cross-product matrix: ``skew(a) @ b == a x b``.

    Parameters
    ----------
    a
        3-vector (numpy or CasADi).

    Returns
    -------
    numpy.ndarray or casadi.SX
        3 x 3 matrix.
    """
    sym = _is_symbolic(a)
    if not sym:
        a = np.asarray(a, dtype=float).reshape(3)
    rows = [[0.0, -a[2], a[1]], [a[2], 0.0, -a[0]], [-a[1], a[0], 0.0]]
    return _stack(rows, sym)


def cross(a: Any, b: Any) -> Any:
    """Cross product ``a x b`` for numpy or CasADi 3-vectors."""
    if _is_symbolic(a, b):
        return ca.cross(ca.vec(a) if isinstance(a, ca.SX | ca.MX) else ca.DM(a),
                        ca.vec(b) if isinstance(b, ca.SX | ca.MX) else ca.DM(b))
    return np.cross(np.asarray(a, float), np.asarray(b, float))
