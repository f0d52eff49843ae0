"""Cable lengths <-> drum angles <-> motor angles <-> encoder ticks.

Seed 002 eq. 8 writes the motor angle as ``theta = |c| / r - theta_0``; seed 000 eq. 13 the
pulley rotation as ``beta = (L0 - L) / r``. cdprkit uses one convention for every robot:

``drum angle = (L - L_home) / r_drum``  (positive when paying cable out, zero at home)
``motor angle = gear_ratio * drum angle``  (rad)
``ticks = motor angle / (2 pi) * encoder_ticks``

so seed 002's ``theta_0 = L_home / r`` and seed 000's ``beta = -drum angle``.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..model.robot import Robot


def _check(robot: Robot, values: object, name: str) -> np.ndarray:
    a = np.asarray(values, dtype=float)
    if a.ndim == 0 or a.shape[-1] != robot.n_cables:
        got = a.shape[-1] if a.ndim else 1
        raise InputError(f"{name} needs {robot.n_cables} values (one per cable), got {got}")
    if not np.all(np.isfinite(a)):
        raise InputError(f"{name} contains non-finite values")
    return a


def motor_angles_from_lengths(robot: Robot, lengths: object) -> np.ndarray:
    """Motor shaft angles (..., m) in rad from cable lengths (..., m) in m."""
    L = _check(robot, lengths, "lengths")
    return robot.gear_ratio * (L - robot.home_lengths) / robot.drum_radius


def lengths_from_motor_angles(robot: Robot, motor_angles: object) -> np.ndarray:
    """Cable lengths (..., m) in m from motor shaft angles (..., m) in rad."""
    th = _check(robot, motor_angles, "motor angles")
    return robot.home_lengths + th * robot.drum_radius / robot.gear_ratio


def ticks_from_motor_angles(robot: Robot, motor_angles: object) -> np.ndarray:
    """Encoder ticks (..., m), rounded to integers, from motor angles (rad)."""
    th = _check(robot, motor_angles, "motor angles")
    return np.rint(th / (2 * np.pi) * robot.encoder_ticks).astype(np.int64)


def motor_angles_from_ticks(robot: Robot, ticks: object) -> np.ndarray:
    """Motor angles (..., m) in rad from encoder ticks."""
    t = _check(robot, ticks, "ticks")
    return t * (2 * np.pi) / robot.encoder_ticks
