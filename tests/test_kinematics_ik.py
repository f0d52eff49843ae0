"""Inverse kinematics: golden cases, finite differences, pulley limit, batches, NumPy reference."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import numpy_reference as ref
from cdprkit.errors import KinematicsError, PoseError
from cdprkit.kinematics import (
    IKBuffers,
    cable_lengths,
    ik,
    ik_into,
    length_jacobian,
    pose_rate_map,
    structure_matrix,
)
from cdprkit.model import library_names, load_robot
from conftest import IPANEMA_ANCHORS, IPANEMA_ATTACH, SPATIAL_WS, random_poses, spatial_pulleys

LIBRARY = library_names()
ZOO_KINDS = ["planar_point", "planar_rigid", "planar_rigid_pulley", "spatial_point",
             "spatial_rigid", "spatial_rigid_pulley"]


@cache
def lib(name: str):
    return load_robot(name)


def valid_poses(robot, n: int, seed: int = 0) -> np.ndarray:
    """Random poses inside the bounds at which the IK is defined (no cable inside a pulley)."""
    Q = random_poses(robot, 4 * n, seed)
    ok = [q for q in Q if np.all(np.isfinite(ref_lengths(robot, q)))]
    return np.array(ok[:n])


def ref_lengths(robot, q: np.ndarray) -> np.ndarray:
    try:
        return ref.ik(robot, q)[0]
    except ValueError:
        return np.full(robot.n_cables, np.nan)


# ---------------------------------------------------------------- golden, by hand

def test_golden_planar_point(make_robot):
    r = make_robot("g2", "planar_point", [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]],
                   [[0.0, 0.0]] * 4)
    res = ik(r, [0.1, 0.2])
    # a_i - p: (-0.6, -0.7), (0.4, -0.7), (0.4, 0.3), (-0.6, 0.3)
    np.testing.assert_allclose(res.lengths, np.sqrt([0.85, 0.65, 0.25, 0.45]), rtol=1e-14)
    np.testing.assert_allclose(res.unit_vectors[2], [0.8, 0.6, 0.0], atol=1e-15)
    np.testing.assert_allclose(res.structure_matrix[:, 2], [0.8, 0.6], atol=1e-15)
    np.testing.assert_allclose(res.structure_matrix[:, 0], [-0.6, -0.7] / np.sqrt(0.85))
    assert res.structure_matrix.shape == (2, 4)


def test_golden_planar_rigid_quarter_turn(make_robot):
    r = make_robot("g3", "planar_rigid", [[-1.0, 0.0], [1.0, 0.0], [0.0, 1.0], [0.0, -1.0]],
                   [[0.1, 0.0]] * 4)
    res = ik(r, [0.0, 0.0, np.pi / 2], check_bounds=False)
    # R b = (0, 0.1): cable 2 runs from (0, 0.1) to (1, 0): c = (1, -0.1)
    L2 = np.sqrt(1.01)
    assert res.lengths[1] == pytest.approx(L2, rel=1e-14)
    u = np.array([1.0, -0.1]) / L2
    # moment (R b x u)_z = 0 * u_y - 0.1 * u_x
    np.testing.assert_allclose(res.structure_matrix[:, 1], [u[0], u[1], -0.1 * u[0]],
                               atol=1e-15)
    assert res.lengths[2] == pytest.approx(0.9, rel=1e-14)  # straight up to (0, 1)


def test_golden_spatial_rigid_90_degrees(robots):
    r = robots["spatial_rigid"]
    # alpha = 90 deg: Rz maps (x, y, z) -> (-y, x, z); b_1 = (-0.06, 0.06, 0) -> (-0.06, -0.06, 0)
    res = ik(r, [0.0, 0.0, 1.0, np.pi / 2, 0.0, 0.0], check_bounds=False)
    c1 = np.array([-2.0 + 0.06, 1.5 + 0.06, 2.0 - 1.0])
    assert res.lengths[0] == pytest.approx(np.linalg.norm(c1), rel=1e-14)
    u1 = c1 / np.linalg.norm(c1)
    np.testing.assert_allclose(res.structure_matrix[:3, 0], u1, atol=1e-15)
    np.testing.assert_allclose(res.structure_matrix[3:, 0], np.cross([-0.06, -0.06, 0.0], u1),
                               atol=1e-15)
    # gamma = 90 deg: Rx maps (x, y, z) -> (x, -z, y); b_2 = (0.06, 0.06, 0) -> (0.06, 0, 0.06)
    res = ik(r, [0.0, 0.0, 1.0, 0.0, 0.0, np.pi / 2], check_bounds=False)
    c2 = np.array([2.0 - 0.06, 1.5, 2.0 - 1.06])
    assert res.lengths[1] == pytest.approx(np.linalg.norm(c2), rel=1e-14)
    # beta = 90 deg: Ry maps (x, y, z) -> (z, y, -x); b_2 -> (0, 0.06, -0.06); cable 6 is the
    # bottom (+, +) corner (2, 1.5, 0)
    res = ik(r, [0.0, 0.0, 1.0, 0.0, np.pi / 2, 0.0], check_bounds=False)
    c6 = np.array([2.0, 1.5 - 0.06, 0.0 - 1.0 + 0.06])
    assert res.lengths[5] == pytest.approx(np.linalg.norm(c6), rel=1e-14)


@pytest.fixture(scope="module")
def one_pulley(make_robot):
    """Spatial point robot; cable 1 leaves a pulley (r = 0.1) at (0, 0, 2), axis -z, ref +x."""
    anchors = [[0.0, 0.0, 2.0], [3.0, 0.0, 2.0], [0.0, 3.0, 2.0], [-3.0, -3.0, 2.0]]
    pulleys = [{"radius": 0.1, "axis": [0, 0, -1], "reference": [1, 0, 0]}, None, None, None]
    return make_robot("g_pulley", "spatial_point", anchors, [[0.0, 0.0, 0.0]] * 4,
                      pulleys=pulleys, workspace=([-2, -2, -2], [4, 4, 4]), home=[0.5, 0, 1])


def test_golden_pulley_quarter_wrap(one_pulley):
    r, ell = 0.1, 1.0
    # B = a + (r + l) x_A + r z_A: the cable comes down along z_A, wraps a quarter turn and
    # leaves horizontally from the tangent point (r, 0, -r) relative to a... towards +x
    B = np.array([r + ell, 0.0, 2.0 - r])
    res = ik(one_pulley, B)
    assert res.lengths[0] == pytest.approx(r * np.pi / 2 + ell, rel=1e-13)
    np.testing.assert_allclose(res.unit_vectors[0], [-1.0, 0.0, 0.0], atol=1e-13)
    # same after swivelling by 90 degrees (platform along y_A = z_A x x_A = (0, -1, 0))
    res = ik(one_pulley, [0.0, -(r + ell), 2.0 - r])
    assert res.lengths[0] == pytest.approx(r * np.pi / 2 + ell, rel=1e-13)
    np.testing.assert_allclose(res.unit_vectors[0], [0.0, 1.0, 0.0], atol=1e-13)


def test_golden_pulley_half_wrap(one_pulley):
    r, ell = 0.1, 0.5
    # B = a + 2 r x_A - l z_A: the cable goes half round and comes back up
    res = ik(one_pulley, [2 * r, 0.0, 2.0 + ell])
    assert res.lengths[0] == pytest.approx(r * np.pi + ell, rel=1e-13)
    np.testing.assert_allclose(res.unit_vectors[0], [0.0, 0.0, -1.0], atol=1e-13)


def test_golden_pulley_straight_out_along_reference(one_pulley):
    r = 0.1
    for D in (1.0, 2.5, 1e4):
        # B = a + D x_A (same height as the exit): |B - M| = D - r
        res = ik(one_pulley, [D, 0.0, 2.0], check_bounds=False)
        wrap = np.pi - np.arccos(r / (D - r))
        free = np.sqrt((D - r) ** 2 - r**2)
        assert res.lengths[0] == pytest.approx(r * wrap + free, rel=1e-13)
        _, _, wrap_ref, free_ref = ref.pulley_cable(
            np.array([0.0, 0.0, 2.0]), np.array([D, 0.0, 2.0]), r, np.asarray(
                one_pulley.pulley_frame[0]))
        assert wrap_ref == pytest.approx(wrap, rel=1e-13)
        assert free_ref == pytest.approx(free, rel=1e-13)
    assert wrap == pytest.approx(np.pi / 2, abs=1e-4)  # far away: a quarter turn


def test_pulley_attachment_inside_is_singular(one_pulley):
    with pytest.raises(KinematicsError, match="inside its pulley"):
        ik(one_pulley, [0.1, 0.0, 2.0 - 0.05])


def test_errors():
    r = lib("planar4")
    with pytest.raises(PoseError, match="needs 2 values"):
        ik(r, [0.0, 0.0, 0.0])
    with pytest.raises(PoseError, match="non-finite"):
        ik(r, [np.nan, 0.0])
    with pytest.raises(PoseError, match="outside the workspace"):
        ik(r, [5.0, 0.0])
    with pytest.raises(KinematicsError, match="zero length"):  # attachment on the anchor
        ik(r, np.asarray(r.anchors[0, :2]) - np.asarray(r.attachments[0, :2]),
           check_bounds=False)


# ---------------------------------------------------------------- compiled vs NumPy reference

def _compare_reference(robot, Q):
    res = ik(robot, Q, check_bounds=False)
    for k, q in enumerate(Q):
        L, U, W = ref.ik(robot, q)
        np.testing.assert_allclose(res.lengths[k], L, rtol=1e-12, atol=1e-12)
        np.testing.assert_allclose(res.unit_vectors[k], U, atol=1e-11)
        np.testing.assert_allclose(res.structure_matrix[k], W, atol=1e-11)


@pytest.mark.parametrize("kind", ZOO_KINDS)
def test_compiled_equals_reference_zoo(robots, kind):
    r = robots[kind]
    _compare_reference(r, valid_poses(r, 50, seed=1))


@pytest.mark.parametrize("name", LIBRARY)
def test_compiled_equals_reference_library(name):
    r = lib(name)
    _compare_reference(r, valid_poses(r, 50, seed=2))


@settings(max_examples=40, deadline=None,
          suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(u=arrays(float, 6, elements=st.floats(-1.0, 1.0)))
def test_compiled_equals_reference_hypothesis(robots, u):
    for kind in ("spatial_rigid_pulley", "planar_rigid_pulley"):
        r = robots[kind]
        lo, hi = np.asarray(r.lower), np.asarray(r.upper)
        q = 0.5 * (lo + hi) + 0.5 * (hi - lo) * u[: r.n_dof]
        assume(np.all(np.isfinite(ref_lengths(r, q))))
        _compare_reference(r, q[None])


# ---------------------------------------------------------------- structure matrix vs FD

def _check_fd(robot, Q, h=1e-6, tol=2e-7):
    J = length_jacobian(robot, Q, check_bounds=False)
    W = structure_matrix(robot, Q, check_bounds=False)
    n = robot.n_dof
    for k, q in enumerate(Q):
        Jfd = np.empty((robot.n_cables, n))
        for j in range(n):
            e = np.zeros(n)
            e[j] = h
            Jfd[:, j] = (cable_lengths(robot, q + e, check_bounds=False)
                         - cable_lengths(robot, q - e, check_bounds=False)) / (2 * h)
        np.testing.assert_allclose(J[k], Jfd, atol=tol)
        # and the documented identity dL/dq = -W^T G with the reference rate map
        G = ref.rate_map(robot.motion.value, q)
        np.testing.assert_allclose(J[k], -W[k].T @ G, atol=1e-13)


@pytest.mark.parametrize("kind", ZOO_KINDS)
def test_structure_matrix_vs_finite_differences_zoo(robots, kind):
    r = robots[kind]
    _check_fd(r, valid_poses(r, 8, seed=3))


@pytest.mark.parametrize("name", LIBRARY)
def test_structure_matrix_vs_finite_differences_library(name):
    r = lib(name)
    _check_fd(r, valid_poses(r, 8, seed=4))


def test_pose_rate_map_vs_reference(robots):
    r = robots["spatial_rigid"]
    Q = random_poses(r, 20, seed=5)
    G = pose_rate_map(r, Q)
    for k, q in enumerate(Q):
        np.testing.assert_allclose(G[k], ref.rate_map("spatial_rigid", q), atol=1e-14)


# ---------------------------------------------------------------- pulley -> point as r -> 0

@pytest.mark.parametrize("planar", [False, True])
def test_pulley_model_tends_to_point_model(make_robot, robots, planar):
    if planar:
        from conftest import PLANAR_ANCHORS, PLANAR_ATTACH_RIGID, planar_pulleys
        point = robots["planar_rigid"]
        build = lambda rad: make_robot(  # noqa: E731
            "t_shrink", "planar_rigid", PLANAR_ANCHORS, PLANAR_ATTACH_RIGID,
            pulleys=planar_pulleys(rad, 0.5), workspace=([-0.3, -0.3, -0.5], [0.3, 0.3, 0.5]))
    else:
        point = robots["spatial_rigid"]
        build = lambda rad: make_robot(  # noqa: E731
            "t_shrink", "spatial_rigid", IPANEMA_ANCHORS, IPANEMA_ATTACH,
            pulleys=spatial_pulleys(rad), workspace=SPATIAL_WS, home=[0, 0, 1.0, 0, 0, 0])
    Q = random_poses(point, 30, seed=6)
    ref_res = ik(point, Q)
    errs = []
    radii = [1e-2, 1e-3, 1e-4, 1e-5]
    for rad in radii:
        res = ik(build(rad), Q)
        e_len = np.abs(res.lengths - ref_res.lengths).max()
        e_W = np.abs(res.structure_matrix - ref_res.structure_matrix).max()
        errs.append(e_len)
        assert e_len < 5 * rad and e_W < 20 * rad
    errs = np.array(errs)
    ratios = errs[:-1] / errs[1:]
    assert np.all((ratios > 5) & (ratios < 20)), ratios  # ~ linear in r


# ---------------------------------------------------------------- batches

@pytest.mark.parametrize("kind", ["planar_rigid_pulley", "spatial_rigid", "spatial_point"])
def test_batch_equals_loop(robots, kind):
    r = robots[kind]
    Q = random_poses(r, 24, seed=7)
    res = ik(r, Q)
    for k, q in enumerate(Q):
        one = ik(r, q)
        assert one.lengths.shape == (r.n_cables,)
        np.testing.assert_array_equal(res.lengths[k], one.lengths)
        np.testing.assert_array_equal(res.unit_vectors[k], one.unit_vectors)
        np.testing.assert_array_equal(res.structure_matrix[k], one.structure_matrix)
        np.testing.assert_array_equal(res.motor_angles[k], one.motor_angles)
    Q3 = Q.reshape(2, 3, 4, r.n_dof)
    res3 = ik(r, Q3)
    assert res3.lengths.shape == (2, 3, 4, r.n_cables)
    assert res3.unit_vectors.shape == (2, 3, 4, r.n_cables, 3)
    assert res3.structure_matrix.shape == (2, 3, 4, r.n_dof, r.n_cables)
    np.testing.assert_array_equal(res3.structure_matrix[1, 2, 3], res.structure_matrix[23])
    np.testing.assert_array_equal(cable_lengths(r, Q3)[0, 1, 2], res.lengths[6])
    np.testing.assert_array_equal(length_jacobian(r, Q3)[1, 0, 1],
                                  length_jacobian(r, Q[13]))


def test_parallel_path_equals_serial(robots):
    from cdprkit.kinematics.inverse import PARALLEL_THRESHOLD
    r = robots["spatial_rigid_pulley"]
    N = PARALLEL_THRESHOLD + 517  # not a multiple of the chunk size
    Q = random_poses(r, N, seed=8)
    big = ik(r, Q)
    small = [ik(r, Q[i:i + 100]) for i in range(0, N, 100)]
    np.testing.assert_allclose(big.lengths, np.concatenate([s.lengths for s in small]),
                               rtol=1e-15, atol=0)
    np.testing.assert_allclose(big.structure_matrix,
                               np.concatenate([s.structure_matrix for s in small]),
                               rtol=1e-15, atol=1e-15)
    assert np.isfinite(big.unit_vectors).all()


def test_low_level_ik_into_matches_ik(robots):
    r = robots["spatial_rigid_pulley"]
    buf = IKBuffers(r)
    for q in random_poses(r, 10, seed=9):
        out = ik_into(q, buf)
        assert out is buf
        res = ik(r, q)
        np.testing.assert_array_equal(buf.lengths, res.lengths)
        np.testing.assert_array_equal(buf.unit_vectors, res.unit_vectors)
        np.testing.assert_array_equal(buf.structure_matrix, res.structure_matrix)


def test_motor_angles_zero_at_home(robots):
    for r in robots.values():
        np.testing.assert_allclose(ik(r, r.home_pose).motor_angles, 0.0, atol=1e-12)
