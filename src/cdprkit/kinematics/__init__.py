"""Kinematics: IK, FK, structure matrix, pulley geometry, motor angles, velocities.

The names load on first use (PEP 562): ``from cdprkit.kinematics import ik`` imports the IK
module and its kernels, not the FK solvers.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

from .._lazy import attach

#: each public name and the submodule that defines it
_LAZY = {
    "FKResult": "forward", "fk": "forward", "fk_closed_form": "forward",
    "fk_from_motor_angles": "forward", "has_closed_form": "forward",
    "IKBuffers": "inverse", "IKResult": "inverse", "cable_lengths": "inverse", "ik": "inverse",
    "ik_into": "inverse", "length_jacobian": "inverse", "pose_rate_map": "inverse",
    "structure_matrix": "inverse",
    "lengths_from_motor_angles": "motor", "motor_angles_from_lengths": "motor",
    "motor_angles_from_ticks": "motor", "ticks_from_motor_angles": "motor",
    "as_poses": "poses", "pose_from_user": "poses",
    "cable_speeds": "velocity", "twist_from_cable_speeds": "velocity",
}

__all__ = ["FKResult", "IKBuffers", "IKResult", "as_poses", "cable_lengths", "cable_speeds", "fk",
           "fk_closed_form", "fk_from_motor_angles", "has_closed_form", "ik", "ik_into",
           "length_jacobian", "lengths_from_motor_angles", "motor_angles_from_lengths",
           "motor_angles_from_ticks", "pose_from_user", "pose_rate_map", "structure_matrix",
           "ticks_from_motor_angles", "twist_from_cable_speeds"]

if TYPE_CHECKING:  # pragma: no cover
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


__getattr__, __dir__ = attach(__name__, _LAZY, globals())
