"""Inverse kinematics: cable lengths, unit vectors and the structure matrix of poses.

Every function takes poses with leading batch dimensions ``(..., n)`` and returns arrays
with the same leading dimensions. The per-pose work is the compiled kernel
:func:`cdprkit.kinematics._kernels.ik_into`; batches of 2048 poses or more run in parallel.

:func:`ik` takes a fast path for float64 arrays of shape (n,) or (N, n) (C order): one fused
kernel (:mod:`cdprkit.kinematics._fused`) validates, computes lengths, unit vectors, ``W`` and
motor angles, and checks for singular poses; any other input, and any input the fused kernel
refuses, takes the general path (NumPy validation, the same per-pose kernel), which raises the
usual errors. Both paths give bit-identical results.

For tight loops over single poses inside Python (a controller step) :class:`IKBuffers` with
:func:`ik_into` is the low-level path: preallocated outputs, no validation, no allocation.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import lru_cache
from typing import NamedTuple

import numpy as np

from .._entry import FastCall
from ..errors import KinematicsError
from ..model.robot import Robot
from . import _fused as F
from . import _kernels as K
from .motor import motor_angles_from_lengths
from .poses import as_poses

PARALLEL_THRESHOLD = 2048
_F64 = np.dtype(np.float64)


class IKResult(NamedTuple):
    """Inverse kinematics of a batch of poses (leading dimensions ``...``).

    An immutable named tuple (``L, U, W, MA = ik(robot, q)`` unpacks it): built in one
    ``tuple.__new__``, a fraction of a frozen dataclass's ``__init__``, which cost about as
    much as the one-pose kernel.

    Attributes
    ----------
    lengths : (..., m) cable lengths (m), pulley wrap included.
    unit_vectors : (..., m, 3) unit vectors ``u_i`` from attachment towards the exit (world).
    structure_matrix : (..., n, m) ``W`` with ``W t + w_ext = 0`` at equilibrium.
    motor_angles : (..., m) motor shaft angles (rad), zero at the robot's home pose.
    """

    lengths: np.ndarray
    unit_vectors: np.ndarray
    structure_matrix: np.ndarray
    motor_angles: np.ndarray


_tuple_new = tuple.__new__
_empty = np.empty
#: the one-pose kernel, called past its dispatcher once compiled (every argument's type is
#: fixed by :func:`ik`'s fast path: a float64 C-contiguous pose of the robot's shape, the
#: robot's own constants, ``bool(check_bounds)``, fresh outputs)
_IK_ONE = FastCall(F.ik_one)


def _ik_result(L: np.ndarray, U: np.ndarray, W: np.ndarray, MA: np.ndarray) -> IKResult:
    """``IKResult(L, U, W, MA)`` without the generated ``__new__``: the same object."""
    return _tuple_new(IKResult, (L, U, W, MA))


@dataclass(frozen=True, eq=False)
class RobotConstants:
    """Writable float64 copies of a robot's constants for the fused kernels.

    (numba types a read-only array apart and dispatches it through a slow path; the robot's
    arrays are read-only.) ``C`` (m, 19): geometry, home lengths, gear ratios, drum radii (see
    :mod:`cdprkit.kinematics._fused`); ``point``: no cable has a pulley; ``home``: home pose;
    ``shape``, ``u_shape``, ``w_shape``: the shapes (n,), (m, 3), (n, m); ``K``: bounds and
    ``C`` packed in one array for the one-pose kernel (:func:`~._fused.pack_constants`);
    ``bounds``, ``no_bounds``: the padded bounds of the batch kernels with and without the
    bounds check (:func:`~._fused.padded_bounds`).
    Never modified: the fused kernels only read them.
    """

    code: int
    n: int
    m: int
    shape: tuple[int]
    C: np.ndarray
    lower: np.ndarray
    upper: np.ndarray
    point: bool
    home: np.ndarray
    u_shape: tuple[int, int]
    w_shape: tuple[int, int]
    K: np.ndarray
    bounds: np.ndarray
    no_bounds: np.ndarray


@lru_cache(maxsize=256)
def robot_constants(robot: Robot) -> RobotConstants:
    """The :class:`RobotConstants` of ``robot`` (cached per robot object)."""
    m, n = robot.n_cables, robot.n_dof
    C = np.empty((m, F.CONST_COLS))
    C[:, :K.GEOM_COLS] = robot.geom
    C[:, 16] = np.broadcast_to(robot.home_lengths, (m,))
    C[:, 17] = np.broadcast_to(robot.gear_ratio, (m,))
    C[:, 18] = np.broadcast_to(robot.drum_radius, (m,))
    lower, upper = np.array(robot.lower, float), np.array(robot.upper, float)
    return RobotConstants(robot.motion.code, n, m, (n,), C, lower, upper,
                          bool(np.all(robot.geom[:, 6] <= 0.0)),
                          np.array(robot.home_pose, float), (m, 3), (n, m),
                          F.pack_constants(lower, upper, C),
                          F.padded_bounds(lower, upper, True), F.padded_bounds(lower, upper, False))


def _ik_batch_fast(c: RobotConstants, q: np.ndarray, check: bool) -> IKResult | None:
    """The fused path for float64 C-ordered ``q`` of shape (N, n); None to fall back."""
    m, n = c.m, c.n
    if q.ndim != 2 or q.shape[1] != n:
        return None
    N = q.shape[0]
    L = np.empty((N, m))
    U = np.empty((N, m, 3))
    W = np.empty((N, n, m))
    MA = np.empty((N, m))
    if N >= PARALLEL_THRESHOLD:
        B = c.bounds if check else c.no_bounds
        st = F.batch_kernel(c.code, c.point)(q, c.C, c.lower, c.upper, check, B, L, U, W, MA)
    else:
        st = F.ik_serial_checked(c.code, q, c.C, c.lower, c.upper, check, L, U, W, MA)
    return _ik_result(L, U, W, MA) if st == F.OK else None


class IKBuffers:
    """Preallocated outputs (and scratch) for :func:`ik_into`, for one robot.

    Attributes
    ----------
    lengths : (m,) cable lengths (m); unit_vectors : (m, 3); structure_matrix : (n, m).
    The arrays are overwritten by every :func:`ik_into` call; copy them to keep a result.
    """

    __slots__ = ("_args", "lengths", "robot", "structure_matrix", "unit_vectors")

    def __init__(self, robot: Robot) -> None:
        m, n = robot.n_cables, robot.n_dof
        self.robot = robot
        self.lengths = np.empty(m)
        self.unit_vectors = np.empty((m, 3))
        self.structure_matrix = np.empty((n, m))
        self._args = (robot.motion.code, robot.geom, self.lengths, self.unit_vectors,
                      self.structure_matrix, np.empty(3), np.empty((3, 3)), np.empty(3))


def ik_into(pose: np.ndarray, buffers: IKBuffers) -> IKBuffers:
    """IK of one pose into preallocated ``buffers`` (no validation, no allocation).

    Parameters
    ----------
    pose : (n,) float64 array, positions (m) then angles (rad); NOT checked (shape, finite
        values, bounds). Use :func:`ik` unless the call sits in a hot loop.
    buffers : :class:`IKBuffers` of the robot.

    Returns
    -------
    ``buffers``, with ``lengths``, ``unit_vectors`` and ``structure_matrix`` filled in. A
    singular pose gives ``nan`` lengths instead of an exception.
    """
    code, geom, L, U, W, p, R, bw = buffers._args
    K.ik_into(code, pose, geom, L, U, W, p, R, bw)
    return buffers


def _run(robot: Robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    lead = q.shape[:-1]
    Q = np.ascontiguousarray(q.reshape(-1, robot.n_dof))
    N, m, n = Q.shape[0], robot.n_cables, robot.n_dof
    L = np.empty((N, m))
    U = np.empty((N, m, 3))
    W = np.empty((N, n, m))
    kern = K.ik_batch if N >= PARALLEL_THRESHOLD else K.ik_serial
    kern(robot.motion.code, Q, robot.geom, L, U, W)
    if not np.all(L > 0):  # also catches nan (attachment inside a pulley)
        k = int(np.nonzero(~(L > 0).all(axis=1))[0][0])
        raise KinematicsError(f"pose {Q[k].tolist()} is singular for robot {robot.name!r}: a "
                              "cable has zero length or its attachment is inside its pulley")
    return L.reshape(lead + (m,)), U.reshape(lead + (m, 3)), W.reshape(lead + (n, m))


def ik(robot: Robot, poses: object, *, check_bounds: bool = True) -> IKResult:
    """Full inverse kinematics of poses (..., n): lengths, unit vectors, W, motor angles.

    Raises
    ------
    PoseError
        Wrong shape, non-finite values, outside the bounds (unless ``check_bounds=False``).
    KinematicsError
        A singular pose (a cable of zero length).
    """
    q = poses
    if type(q) is not np.ndarray or q.dtype is not _F64:
        try:
            q = np.asarray(poses, dtype=float)
        except (TypeError, ValueError):
            q = None  # the general path names the problem
    if q is not None and q.flags.c_contiguous:
        c = robot_constants(robot)
        if q.shape == c.shape:  # one pose, inline: this path is the one of tight loops
            L = _empty(c.m)
            U = _empty(c.u_shape)
            W = _empty(c.w_shape)
            MA = _empty(c.m)
            st = _IK_ONE.fn(c.code, c.point, q, c.K, bool(check_bounds), L, U, W, MA)
            if st == 0:  # OK
                return _tuple_new(IKResult, (L, U, W, MA))
        else:
            res = _ik_batch_fast(c, q, check_bounds)
            if res is not None:
                return res
    return _ik_general(robot, poses, check_bounds)


def _ik_general(robot: Robot, poses: object, check_bounds: bool) -> IKResult:
    """:func:`ik` validated in NumPy (any input; raises the errors)."""
    q = as_poses(robot, poses, check_bounds=check_bounds)
    L, U, W = _run(robot, q)
    return IKResult(L, U, W, motor_angles_from_lengths(robot, L))


def cable_lengths(robot: Robot, poses: object, *, check_bounds: bool = True) -> np.ndarray:
    """Cable lengths (..., m) in metres for poses (..., n)."""
    return _run(robot, as_poses(robot, poses, check_bounds=check_bounds))[0]


def structure_matrix(robot: Robot, poses: object, *, check_bounds: bool = True) -> np.ndarray:
    """Structure (wrench) matrix ``W`` (..., n, m) for poses (..., n).

    Notes
    -----
    ``W[:, i] = [u_i ; (R b_i) x u_i]`` restricted to the DOF (planar rigid: ``[u_x, u_y,
    (R b_i x u_i)_z]``); the equilibrium of the platform is ``W t + w_ext = 0`` and the cable
    speeds are ``l_dot = -W^T twist``.
    """
    return _run(robot, as_poses(robot, poses, check_bounds=check_bounds))[2]


def pose_rate_map(robot: Robot, poses: object) -> np.ndarray:
    """``G`` (..., n, n) with ``twist = G @ pose_rate`` (Euler rates to angular velocity)."""
    q = as_poses(robot, poses, check_bounds=False)
    n = robot.n_dof
    flat = q.reshape(-1, n)
    G = np.empty((flat.shape[0], n, n))
    for k in range(flat.shape[0]):
        K.pose_rate_map_into(robot.motion.code, flat[k], G[k])
    return G.reshape(q.shape[:-1] + (n, n))


def length_jacobian(robot: Robot, poses: object, *, check_bounds: bool = True) -> np.ndarray:
    """``dL/dq`` (..., m, n): derivative of the cable lengths with respect to the pose vector.

    ``dL/dq = -W^T G(q)`` with ``G`` from :func:`pose_rate_map`.
    """
    W = structure_matrix(robot, poses, check_bounds=check_bounds)
    return -np.swapaxes(W, -1, -2) @ pose_rate_map(robot, poses)
