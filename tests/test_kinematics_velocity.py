"""Velocity kinematics and the length <-> motor angle <-> encoder tick conversions."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

import numpy_reference as ref
from cdprkit.errors import InputError
from cdprkit.kinematics import (
    cable_speeds,
    ik,
    lengths_from_motor_angles,
    motor_angles_from_lengths,
    motor_angles_from_ticks,
    ticks_from_motor_angles,
    twist_from_cable_speeds,
)
from conftest import random_poses

ZOO_KINDS = ["planar_point", "planar_rigid", "planar_rigid_pulley", "spatial_point",
             "spatial_rigid", "spatial_rigid_pulley"]


def _moved_lengths(robot, q: np.ndarray, twist: np.ndarray, h: float) -> np.ndarray:
    """Lengths after moving the platform frame along ``twist`` for time ``h`` (reference IK).

    The origin moves by ``h v``; the orientation by the rotation vector ``h omega`` (world
    frame), both exact for a constant twist.
    """
    p, R = ref.frame(robot.motion.value, q)
    motion = robot.motion.value
    v, w = np.zeros(3), np.zeros(3)
    if motion == "planar_point":
        v[:2] = twist
    elif motion == "planar_rigid":
        v[:2], w[2] = twist[:2], twist[2]
    elif motion == "spatial_point":
        v[:] = twist
    else:
        v[:], w[:] = twist[:3], twist[3:]
    R2 = Rotation.from_rotvec(h * w).as_matrix() @ R
    return ref.ik_frame(robot, p + h * v, R2)[0]


@pytest.mark.parametrize("kind", ZOO_KINDS)
def test_cable_speeds_vs_finite_differences(robots, kind):
    robot = robots[kind]
    rng = np.random.default_rng(20)
    Q = random_poses(robot, 6, seed=21)
    T = rng.normal(size=(6, robot.n_dof))
    ld = cable_speeds(robot, Q, T)
    assert ld.shape == (6, robot.n_cables)
    h = 1e-6
    for k in range(len(Q)):
        fd = (_moved_lengths(robot, Q[k], T[k], h) - _moved_lengths(robot, Q[k], T[k], -h)) / (
            2 * h)
        np.testing.assert_allclose(ld[k], fd, atol=1e-7)


@pytest.mark.parametrize("kind", ZOO_KINDS)
def test_twist_from_cable_speeds_inverts(robots, kind):
    robot = robots[kind]
    rng = np.random.default_rng(22)
    Q = random_poses(robot, 10, seed=23).reshape(2, 5, robot.n_dof)
    T = rng.normal(size=Q.shape)
    t, res = twist_from_cable_speeds(robot, Q, cable_speeds(robot, Q, T))
    assert t.shape == Q.shape and res.shape == (2, 5)
    np.testing.assert_allclose(t, T, atol=1e-9)
    np.testing.assert_allclose(res, 0.0, atol=1e-9)


def test_inconsistent_cable_speeds_leave_a_residual(robots):
    robot = robots["spatial_rigid"]  # 8 cables, 6 DOF: not every l_dot comes from a twist
    q = robot.home_pose
    ld = np.zeros(8)
    ld[0] = 1.0
    t, res = twist_from_cable_speeds(robot, q, ld)
    assert res > 0.1
    # the least-squares solution: the residual is orthogonal to the range of -W^T
    W = ik(robot, q).structure_matrix
    np.testing.assert_allclose(W @ (-W.T @ t - ld), 0.0, atol=1e-12)


def test_velocity_input_errors(robots):
    robot = robots["spatial_rigid"]
    with pytest.raises(InputError, match="twist"):
        cable_speeds(robot, robot.home_pose, np.zeros(5))
    with pytest.raises(InputError, match="cable speeds"):
        twist_from_cable_speeds(robot, robot.home_pose, np.zeros(6))


# ---------------------------------------------------------------- motor angles and ticks

def test_motor_angle_hand_value(robots):
    robot = robots["planar_point"]  # drum radius 0.02 m, gear ratio 2 (conftest defaults)
    L = np.asarray(robot.home_lengths) + np.array([0.01, 0.0, -0.02, 0.0])
    np.testing.assert_allclose(motor_angles_from_lengths(robot, L), [1.0, 0.0, -2.0, 0.0],
                               atol=1e-12)
    ticks = ticks_from_motor_angles(robot, [np.pi, 2 * np.pi, -np.pi / 2, 0.0])
    np.testing.assert_array_equal(ticks, [2048, 4096, -1024, 0])
    assert ticks.dtype == np.int64


@pytest.mark.parametrize("kind", ZOO_KINDS)
def test_motor_angle_round_trips(robots, kind):
    robot = robots[kind]
    Q = random_poses(robot, 12, seed=24).reshape(3, 4, robot.n_dof)
    res = ik(robot, Q)
    ang = res.motor_angles
    assert ang.shape == (3, 4, robot.n_cables)
    np.testing.assert_allclose(motor_angles_from_lengths(robot, res.lengths), ang, atol=1e-15)
    np.testing.assert_allclose(lengths_from_motor_angles(robot, ang), res.lengths, atol=1e-13)
    ticks = ticks_from_motor_angles(robot, ang)
    back = motor_angles_from_ticks(robot, ticks)
    tick = 2 * np.pi / np.asarray(robot.encoder_ticks)
    assert np.all(np.abs(back - ang) <= 0.5 * tick + 1e-12)
    np.testing.assert_array_equal(ticks_from_motor_angles(robot, back), ticks)


def test_motor_input_errors(robots):
    robot = robots["planar_point"]
    with pytest.raises(InputError, match="4 values"):
        motor_angles_from_lengths(robot, [1.0, 2.0])
    with pytest.raises(InputError, match="non-finite"):
        lengths_from_motor_angles(robot, [np.inf, 0, 0, 0])
