"""Pack a compiled robot into the flat vector the kernels read (layout ``layouts.ROB``), and
read it back inside compiled code (the ``rob_*`` accessors, views by field name).

The accessors live here, with the packing, so that every layer that computes with the
robot vector (dynamics, control, sim) reads it the same way.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._views import view2d
from ..layouts import (
    GEOM_COLS,
    ROB,
    ROB_CABLE_FIELDS,
    ROB_COM,
    ROB_DRUM_RADIUS,
    ROB_GEOM,
    ROB_GRAVITY,
    ROB_INERTIA,
    ROB_LOWER,
    ROB_MASS,
    at,
)
from .robot import Robot


def rob_size(n: int, m: int) -> int:
    """Length of the packed robot vector (layout :data:`~cdprkit.layouts.ROB`)."""
    return ROB.size(n, m)


def pack_robot(robot: Robot) -> np.ndarray:
    """The packed robot vector ``rob`` (R,) float64 of ``robot`` (layout ``layouts.ROB``).

    ``[motion, n, m, mass, com (3), inertia (9), gravity (3)] | geom (16 m) | drum_radius |
    winch_inertia | winch_damping | gear_ratio | t_min | t_max | home_lengths | stiffness_EA |
    cable_damping (m each) | lower (n) | upper (n) | home_pose (n)``, SI units.
    """
    hit = _PACKED.get(id(robot))
    if hit is not None and hit[0] is robot:  # the frozen robot packs to the same vector
        return hit[1].copy()
    out = _pack_robot(robot)
    if len(_PACKED) > 64:
        _PACKED.clear()
    _PACKED[id(robot)] = (robot, out)
    return out.copy()


#: packed vectors of recently packed robots (id -> (robot, vector)); ``prepare`` packs the
#: same frozen robot for every run and variant
_PACKED: dict[int, tuple[Robot, np.ndarray]] = {}


def _pack_robot(robot: Robot) -> np.ndarray:
    n, m = robot.n_dof, robot.n_cables
    values = {f: getattr(robot, f) for f in ROB_CABLE_FIELDS}
    return ROB.pack(n, m, motion=robot.motion.code, n=n, m=m, mass=robot.mass, com=robot.com,
                    inertia=robot.inertia, gravity=robot.gravity, geom=robot.geom,
                    lower=robot.lower, upper=robot.upper, home_pose=robot.home_pose, **values)


# ----------------------------------------------------------------------------- accessors


@njit(cache=True, inline="always")
def rob_motion(rob: np.ndarray) -> int:
    """Motion code (:class:`~cdprkit.layouts.MotionCode`)."""
    return int(rob[0])


@njit(cache=True, inline="always")
def rob_n(rob: np.ndarray) -> int:
    """Number of DOF."""
    return int(rob[1])


@njit(cache=True, inline="always")
def rob_m(rob: np.ndarray) -> int:
    """Number of cables."""
    return int(rob[2])


@njit(cache=True, inline="always")
def rob_mass(rob: np.ndarray) -> float:
    """Platform mass (kg)."""
    return rob[at(ROB_MASS, 0, 0)]


@njit(cache=True, inline="always")
def rob_com(rob: np.ndarray) -> np.ndarray:
    """Centre of mass (3,) in the platform frame (m)."""
    o = at(ROB_COM, 0, 0)
    return rob[o:o + 3]


@njit(cache=True, inline="always")
def rob_inertia(rob: np.ndarray) -> np.ndarray:
    """Inertia (3, 3) about the centre of mass, platform axes (kg m^2)."""
    o = at(ROB_INERTIA, 0, 0)
    return view2d(rob[o:o + 9], 3, 3)


@njit(cache=True, inline="always")
def rob_gravity(rob: np.ndarray) -> np.ndarray:
    """Gravity acceleration (3,) in the world frame (m/s^2)."""
    o = at(ROB_GRAVITY, 0, 0)
    return rob[o:o + 3]


@njit(cache=True, inline="always")
def rob_geom(rob: np.ndarray) -> np.ndarray:
    """Packed geometry (m, 16) for :func:`cdprkit.kinematics._kernels.ik_into`."""
    m = int(rob[2])
    o = at(ROB_GEOM, 0, m)
    return view2d(rob[o:o + GEOM_COLS * m], m, GEOM_COLS)


@njit(cache=True, inline="always")
def rob_cable(rob: np.ndarray, k: int) -> np.ndarray:
    """Per-cable field ``k`` (m,), ``k`` indexing :data:`ROB_CABLE_FIELDS`.

    0 drum_radius (m), 1 winch_inertia (kg m^2, at the drum), 2 winch_damping (N m s/rad, at
    the drum), 3 gear_ratio, 4 t_min (N), 5 t_max (N), 6 home_lengths (m), 7 stiffness_EA (N),
    8 cable_damping (N s).
    """
    m = int(rob[2])
    o = at(ROB_DRUM_RADIUS, 0, m) + k * m
    return rob[o:o + m]


@njit(cache=True, inline="always")
def rob_bounds(rob: np.ndarray, k: int) -> np.ndarray:
    """``k`` = 0 lower pose bounds, 1 upper pose bounds, 2 home pose; (n,) each."""
    n = int(rob[1])
    m = int(rob[2])
    o = at(ROB_LOWER, n, m) + k * n
    return rob[o:o + n]
