"""Velocity kinematics: cable speeds from the platform twist and back.

``l_dot = -W^T t`` with the twist ``t = (v, omega)`` of the platform frame origin (world
frame; for planar rigid robots ``(v_x, v_y, omega_z)``). The inverse is the least-squares
solution ``t = -(W^T)^+ l_dot``; for a redundant robot (m > n) cable speeds that no twist
produces leave a residual, which is reported.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.robot import Robot
from .inverse import structure_matrix


def _vec(a: object, n: int, name: str) -> np.ndarray:
    v = np.asarray(a, dtype=float)
    if v.ndim == 0 or v.shape[-1] != n:
        raise InputError(f"{name} needs {n} values, got {v.shape[-1] if v.ndim else 1}")
    if not np.all(np.isfinite(v)):
        raise InputError(f"{name} contains non-finite values")
    return v


def cable_speeds(robot: Robot, poses: object, twists: object) -> np.ndarray:
    """Cable speeds ``l_dot`` (..., m) in m/s for poses (..., n) and twists (..., n)."""
    W = structure_matrix(robot, poses, check_bounds=False)
    t = _vec(twists, robot.n_dof, "twist")
    return -np.einsum("...nm,...n->...m", W, t)


def twist_from_cable_speeds(robot: Robot, poses: object,
                            speeds: object) -> tuple[np.ndarray, np.ndarray]:
    """Least-squares twist (..., n) from cable speeds (..., m), and the residual norm (...).

    Notes
    -----
    Solves ``min |W^T t + l_dot|`` per pose (minimum-norm ``t`` when that is not unique, as
    for an under-actuated robot); the residual is ``|W^T t + l_dot|`` (m/s).
    """
    W = structure_matrix(robot, poses, check_bounds=False)
    ld = _vec(speeds, robot.n_cables, "cable speeds")
    A = -np.swapaxes(W, -1, -2)
    # pseudo-inverse: batched, and the minimum-norm twist for an under-actuated robot
    t = np.einsum("...nm,...m->...n", np.linalg.pinv(A), ld)
    res = np.linalg.norm(np.einsum("...mn,...n->...m", A, t) - ld, axis=-1)
    return t, res
