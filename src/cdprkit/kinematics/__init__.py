"""Kinematics: IK, FK, structure matrix, pulley geometry, motor angles, velocities."""

from .forward import FKResult, fk, fk_closed_form, fk_from_motor_angles, has_closed_form
from .inverse import (
    IKBuffers,
    IKResult,
    cable_lengths,
    ik,
    ik_into,
    length_jacobian,
    pose_rate_map,
    structure_matrix,
)
from .motor import (
    lengths_from_motor_angles,
    motor_angles_from_lengths,
    motor_angles_from_ticks,
    ticks_from_motor_angles,
)
from .poses import as_poses, pose_from_user
from .velocity import cable_speeds, twist_from_cable_speeds

__all__ = ["FKResult", "IKBuffers", "IKResult", "as_poses", "cable_lengths", "cable_speeds", "fk",
           "fk_closed_form", "fk_from_motor_angles", "has_closed_form", "ik", "ik_into",
           "length_jacobian", "lengths_from_motor_angles", "motor_angles_from_lengths",
           "motor_angles_from_ticks", "pose_from_user", "pose_rate_map", "structure_matrix",
           "ticks_from_motor_angles", "twist_from_cable_speeds"]
