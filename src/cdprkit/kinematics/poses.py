"""Pose validation and conversion at the edge (degrees on the command line, radians inside)."""

from __future__ import annotations

import numpy as np

from ..errors import PoseError
from ..model.robot import Robot


def as_poses(robot: Robot, poses: object, *, check_bounds: bool = True,
             name: str = "pose") -> np.ndarray:
    """Validate poses for ``robot`` and return them as a float array (..., n).

    Parameters
    ----------
    poses : array_like (..., n)
        Positions (m) then angles (rad), in the robot's DOF order ``robot.dof_names``.
    check_bounds : bool
        Refuse poses outside ``[robot.lower, robot.upper]``.

    Raises
    ------
    PoseError
        Wrong last dimension, non-finite values, or (with ``check_bounds``) out of bounds;
        the message names the component and the bound.
    """
    try:
        q = np.asarray(poses, dtype=float)
    except (TypeError, ValueError) as e:
        raise PoseError(f"{name} must be numbers, got {poses!r}") from e
    n = robot.n_dof
    if q.ndim == 0 or q.shape[-1] != n:
        got = q.shape[-1] if q.ndim else 1
        raise PoseError(f"{name} of robot {robot.name!r} needs {n} values "
                        f"{robot.dof_names}, got {got}")
    if not np.all(np.isfinite(q)):
        raise PoseError(f"{name} contains non-finite values (nan or inf)")
    if check_bounds:
        below = q < robot.lower - 1e-12
        above = q > robot.upper + 1e-12
        if below.any() or above.any():
            k = int(np.nonzero((below | above).reshape(-1, n).any(axis=0))[0][0])
            val = q.reshape(-1, n)[(below | above).reshape(-1, n)[:, k], k][0]
            raise PoseError(
                f"{name} component {robot.dof_names[k]} = {val:.6g} lies outside the workspace "
                f"bounds [{robot.lower[k]:.6g}, {robot.upper[k]:.6g}] of robot {robot.name!r}")
    return q


def pose_from_user(robot: Robot, values: list[float]) -> np.ndarray:
    """Pose (n,) from user values: positions in m, angles in degrees (converted to rad)."""
    q = np.array(values, dtype=float)
    if q.shape == (robot.n_dof,):
        npos = robot.motion.n_position
        q[npos:] = np.deg2rad(q[npos:])
    return q
