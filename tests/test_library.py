"""The built-in robot library: every file loads, documents itself and is kinematically sane."""

from __future__ import annotations

import itertools

import numpy as np
import pytest
from scipy.optimize import linprog

from cdprkit.errors import UnknownNameError
from cdprkit.kinematics import ik
from cdprkit.kinematics.rotations import rot_zyx_into
from cdprkit.model import Robot, library_names
from cdprkit.model.loading import load_robot, load_spec

EXPECTED = {"planar4", "larm8", "rehab1r2t", "arascam", "underactuated4", "ipanema1",
            "cogiro", "kntu_planar"}
SUSPENDED = ["arascam", "underactuated4", "cogiro"]
NAMES = library_names()


def _grid(robot: Robot, k: int) -> np.ndarray:
    axes = [np.linspace(lo, hi, k) for lo, hi in zip(robot.lower, robot.upper, strict=True)]
    return np.array(list(itertools.product(*axes)))


def _holds(robot: Robot, q: np.ndarray) -> bool:
    """True if tensions within [t_min, t_max] balance the platform weight at pose q."""
    W = ik(robot, q).structure_matrix
    f = robot.mass * robot.gravity
    if robot.motion.is_planar:
        w = f[: W.shape[0]] if W.shape[0] == 2 else np.array([f[0], f[1], 0.0])
    elif robot.n_dof == 3:
        w = f
    else:
        R = np.empty((3, 3))
        rot_zyx_into(q[3], q[4], q[5], R)
        w = np.concatenate([f, np.cross(R @ robot.com, f)])
    lp = linprog(np.ones(robot.n_cables), A_eq=W, b_eq=-w,
                 bounds=list(zip(robot.t_min, robot.t_max, strict=True)))
    return lp.status == 0


def test_library_contains_the_documented_robots():
    assert EXPECTED <= set(NAMES)


@pytest.mark.parametrize("name", NAMES)
def test_robot_loads_and_documents_its_source(name):
    spec = load_spec(name)
    assert spec.name == name
    assert spec.metadata.source.strip()
    assert len(spec.metadata.assumptions) >= 1
    assert all(a.strip() for a in spec.metadata.assumptions)
    robot = load_robot(name)
    assert robot.name == name
    assert np.all(robot.t_min > 0) and np.all(robot.t_min < robot.t_max)
    assert robot.mass > 0


@pytest.mark.parametrize("name", NAMES)
def test_home_pose_inside_bounds(name):
    robot = load_robot(name)
    assert np.all(robot.lower < robot.upper)
    assert np.all(robot.home_pose >= robot.lower) and np.all(robot.home_pose <= robot.upper)
    assert np.all(np.isfinite(robot.home_lengths)) and np.all(robot.home_lengths > 0)
    assert np.allclose(ik(robot, robot.home_pose).motor_angles, 0.0, atol=1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_ik_finite_on_a_grid_inside_the_bounds(name):
    robot = load_robot(name)
    q = _grid(robot, 5 if robot.n_dof <= 3 else 3)
    res = ik(robot, q)
    assert np.all(np.isfinite(res.lengths)) and np.all(res.lengths > 0)
    assert np.all(np.isfinite(res.structure_matrix))
    assert np.allclose(np.linalg.norm(res.unit_vectors, axis=-1), 1.0)


@pytest.mark.parametrize("name", NAMES)
def test_ik_finite_at_random_poses_inside_the_bounds(name):
    robot = load_robot(name)
    rng = np.random.default_rng(7)
    q = robot.lower + (robot.upper - robot.lower) * rng.random((3000, robot.n_dof))
    L = ik(robot, q).lengths
    assert np.all(np.isfinite(L)) and np.all(L > 0)


@pytest.mark.parametrize("name", [n for n in NAMES if load_spec(n).cables[0].pulley])
def test_pulley_lengths_close_to_point_model(name):
    """With the workspace on the reachable side of each pulley, the wrap adds at most
    pi r to the point-model length and varies smoothly (no jump of the swivel angle)."""
    robot = load_robot(name)
    spec = robot.spec.model_copy(deep=True)
    for c in spec.cables:
        c.pulley = None
    point = load_robot(spec)
    q = _grid(robot, 7 if robot.n_dof <= 3 else 3)
    d = ik(robot, q).lengths - ik(point, q).lengths
    assert np.all(d >= -1e-9)
    assert np.all(d <= np.pi * robot.pulley_radius + 1e-9)


@pytest.mark.parametrize("name", NAMES)
def test_weight_held_at_home(name):
    """The home pose can be held with tensions inside the limits (cables pull upwards for
    the suspended robots; planar robots in a horizontal plane need a zero-wrench balance)."""
    robot = load_robot(name)
    assert _holds(robot, robot.home_pose)


@pytest.mark.parametrize("name", SUSPENDED)
def test_suspended_robot_cables_pull_upwards(name):
    robot = load_robot(name)
    u = ik(robot, robot.home_pose).unit_vectors
    assert np.all(u[:, 2] > 0)
    assert robot.anchors[:, 2].min() > robot.upper[2]


def test_underactuated_flag():
    for name in NAMES:
        assert load_robot(name).underactuated is (name == "underactuated4"), name


def test_planar_robots_move_in_a_horizontal_plane():
    for name in NAMES:
        robot = load_robot(name)
        if robot.motion.is_planar:
            assert np.allclose(robot.gravity[:2], 0.0), name


def test_arascam_anchor_order_matches_the_closed_form_fk():
    """Seed 004: x = (l2^2 - l1^2) / (2a), y = (l3^2 - l1^2) / (2b)."""
    robot = load_robot("arascam")
    a, b = 3.56, 7.05
    p = np.array([0.3, -0.4, 2.5])
    L = ik(robot, p).lengths
    assert np.isclose((L[1] ** 2 - L[0] ** 2) / (2 * a), p[0])
    assert np.isclose((L[2] ** 2 - L[0] ** 2) / (2 * b), p[1])


def test_seed_cable_lengths_at_home():
    assert np.allclose(load_robot("planar4").home_lengths, 0.4525, atol=1e-6)
    assert np.allclose(load_robot("larm8").home_lengths, 0.4525, atol=1e-6)


def test_unknown_robot_name_lists_the_known_robots():
    with pytest.raises(UnknownNameError) as err:
        load_robot("no_such_robot")
    msg = str(err.value)
    assert "no_such_robot" in msg
    for name in NAMES:
        assert name in msg
