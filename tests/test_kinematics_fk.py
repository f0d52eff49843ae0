"""Forward kinematics: IK -> FK round trips, closed form, failure reporting, batches."""

from __future__ import annotations

from functools import cache

import numpy as np
import pytest
from hypothesis import HealthCheck, assume, given, settings
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import numpy_reference as ref
from cdprkit.errors import InputError, KinematicsError
from cdprkit.kinematics import (
    cable_lengths,
    fk,
    fk_closed_form,
    fk_from_motor_angles,
    has_closed_form,
    ik,
    length_jacobian,
)
from cdprkit.model import library_names, load_robot
from conftest import random_poses

LIBRARY = library_names()
ZOO_KINDS = ["planar_point", "planar_rigid", "planar_rigid_pulley", "spatial_point",
             "spatial_rigid", "spatial_rigid_pulley"]
UNIT = arrays(float, 6, elements=st.floats(-1.0, 1.0))
SETTINGS = settings(max_examples=30, deadline=None,
                    suppress_health_check=[HealthCheck.function_scoped_fixture])


@cache
def lib(name: str):
    return load_robot(name)


def _pose(robot, u: np.ndarray, shrink: float) -> np.ndarray:
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    return 0.5 * (lo + hi) + 0.5 * (hi - lo) * shrink * u[: robot.n_dof]


def _ik_or_skip(robot, q: np.ndarray) -> np.ndarray:
    try:
        L = ref.ik(robot, q)[0]
    except ValueError:  # attachment inside a pulley: no IK here
        L = np.full(robot.n_cables, np.nan)
    assume(np.all(np.isfinite(L)) and np.all(L > 1e-6))
    return cable_lengths(robot, q, check_bounds=False)


def _well_posed(robot, q: np.ndarray) -> bool:
    """Locally unique FK: the length Jacobian has full column rank, not near-singular."""
    s = np.linalg.svd(length_jacobian(robot, q, check_bounds=False), compute_uv=False)
    return robot.n_cables >= robot.n_dof and s[-1] > 1e-3 * s[0]


def _round_trip(robot, q, guess, *, pose_tol=1e-7):
    L = _ik_or_skip(robot, q)
    res = fk(robot, L, guess)
    assert res.residual <= 1e-10, (q, guess, res)
    # converged = lengths matched AND inside the bounds; an under-actuated robot may find
    # another pose with the same lengths, possibly outside the bounds (then not converged)
    assert res.converged == bool(res.in_bounds)
    if not robot.underactuated:
        assert res.converged, (q, guess, res)
    # whatever pose it found reproduces the lengths (checked with the independent reference)
    np.testing.assert_allclose(ref.ik(robot, res.pose)[0], L, atol=1e-9)
    return res


def _check_nearby(robot, u, v):
    q = _pose(robot, u, 0.8)
    assume(_well_posed(robot, q))
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    guess = q + 0.02 * (hi - lo) * v[: robot.n_dof]
    res = _round_trip(robot, q, guess)
    np.testing.assert_allclose(res.pose, q, atol=1e-7)


def _check_home(robot, u):
    q = _pose(robot, u, 0.3)
    assume(_well_posed(robot, q) or robot.underactuated)
    res = _round_trip(robot, q, None)
    if not robot.underactuated:
        np.testing.assert_allclose(res.pose, q, atol=1e-7)


@pytest.mark.parametrize("name", LIBRARY)
@SETTINGS
@given(u=UNIT, v=UNIT)
def test_round_trip_library_nearby_guess(name, u, v):
    robot = lib(name)
    if robot.underactuated:  # lengths do not fix the pose: only the lengths must match
        q = _pose(robot, u, 0.8)
        _round_trip(robot, q, q + 0.01 * v[: robot.n_dof])
    else:
        _check_nearby(robot, u, v)


@pytest.mark.parametrize("name", LIBRARY)
@SETTINGS
@given(u=UNIT)
def test_round_trip_library_from_home(name, u):
    _check_home(lib(name), u)


@pytest.mark.parametrize("kind", ZOO_KINDS)
@SETTINGS
@given(u=UNIT, v=UNIT)
def test_round_trip_zoo_nearby_guess(robots, kind, u, v):
    _check_nearby(robots[kind], u, v)


@pytest.mark.parametrize("kind", ZOO_KINDS)
@SETTINGS
@given(u=UNIT)
def test_round_trip_zoo_from_home(robots, kind, u):
    _check_home(robots[kind], u)


# ---------------------------------------------------------------- closed form

def _closed_form_robots(robots):
    out = [robots["planar_point"], robots["spatial_point"]]
    out += [lib(n) for n in ("planar4", "arascam") if n in LIBRARY]
    return out


def test_closed_form_matches_numerical(robots):
    for robot in _closed_form_robots(robots):
        assert has_closed_form(robot)
        Q = random_poses(robot, 50, seed=11)
        L = cable_lengths(robot, Q)
        cf = fk_closed_form(robot, L)
        num = fk(robot, L, Q + 1e-3)
        assert cf.converged.all() and num.converged.all(), robot.name
        assert (cf.iterations == 0).all()
        np.testing.assert_allclose(cf.pose, Q, atol=1e-9)
        np.testing.assert_allclose(cf.pose, num.pose, atol=1e-9)


def test_closed_form_flags_inconsistent_lengths(robots):
    robot = robots["spatial_point"]
    L = cable_lengths(robot, [0.2, 0.1, 1.0])
    L[3] += 0.05  # the fourth cable is the consistency check
    res = fk_closed_form(robot, L)
    assert not res.converged
    assert res.residual == pytest.approx(0.05, rel=1e-6)


def test_closed_form_refuses_other_robots(robots):
    with pytest.raises(KinematicsError, match="no closed-form"):
        fk_closed_form(robots["spatial_rigid"], np.ones(8))


# ---------------------------------------------------------------- failures are reported

@pytest.mark.parametrize("kind", ZOO_KINDS)
def test_impossible_lengths_not_converged(robots, kind):
    robot = robots[kind]
    res = fk(robot, np.full(robot.n_cables, 1e-4))
    assert not res.converged
    assert res.residual > 1e-6
    assert np.all(np.isfinite(res.pose)) or res.iterations == 0


@pytest.mark.parametrize("kind", ["planar_rigid", "spatial_rigid", "spatial_rigid_pulley"])
def test_max_iter_one_from_far_away(robots, kind):
    robot = robots[kind]
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    q = lo + 0.9 * (hi - lo)
    L = cable_lengths(robot, q)
    res = fk(robot, L, lo + 0.1 * (hi - lo), max_iter=1)
    assert not res.converged
    assert res.iterations == 1
    assert res.residual > 1e-6
    # the reported residual is that of the returned pose
    got = cable_lengths(robot, res.pose, check_bounds=False)
    assert np.abs(got - L).max() == pytest.approx(float(res.residual), rel=1e-9)


def test_input_errors(robots):
    robot = robots["spatial_rigid"]
    with pytest.raises(InputError, match="8 values"):
        fk(robot, np.ones(7))
    with pytest.raises(InputError, match="positive"):
        fk(robot, -np.ones(8))
    with pytest.raises(InputError, match="positive"):
        fk(robot, np.full(8, np.nan))
    with pytest.raises(InputError, match="max_iter"):
        fk(robot, np.ones(8), max_iter=0)
    with pytest.raises(InputError, match="tol"):
        fk(robot, np.ones(8), tol=0.0)
    with pytest.raises(InputError, match="guess"):
        fk(robot, np.ones(8), guess=[0.0, 1.0])


# ---------------------------------------------------------------- batches and guesses

def test_batch_shapes_and_guess_untouched(robots):
    robot = robots["spatial_rigid_pulley"]
    Q = random_poses(robot, 2 * 3 * 4, seed=12).reshape(2, 3, 4, 6)
    L = cable_lengths(robot, Q)
    guess = Q + 0.01
    g0 = guess.copy()
    res = fk(robot, L, guess)
    np.testing.assert_array_equal(guess, g0)
    assert res.pose.shape == (2, 3, 4, 6)
    assert res.converged.shape == res.iterations.shape == res.residual.shape == (2, 3, 4)
    assert res.converged.all()
    np.testing.assert_allclose(res.pose, Q, atol=1e-8)
    one = fk(robot, L[1, 2, 3], guess[1, 2, 3])
    np.testing.assert_allclose(one.pose, res.pose[1, 2, 3], atol=1e-14)
    # one guess broadcast over the batch
    res_b = fk(robot, L, robot.home_pose)
    assert res_b.pose.shape == (2, 3, 4, 6)


def test_parallel_path_equals_serial(robots):
    from cdprkit.kinematics.forward import FK_PARALLEL_THRESHOLD
    robot = robots["spatial_rigid"]
    N = FK_PARALLEL_THRESHOLD * 3
    Q = random_poses(robot, N, seed=13)
    L = cable_lengths(robot, Q)
    big = fk(robot, L, Q + 0.01)
    small = [fk(robot, L[i:i + 10], Q[i:i + 10] + 0.01) for i in range(0, N, 10)]
    np.testing.assert_array_equal(big.pose, np.concatenate([s.pose for s in small]))
    np.testing.assert_array_equal(big.iterations, np.concatenate([s.iterations for s in small]))
    assert big.converged.all()


def test_fk_from_motor_angles(robots):
    for robot in robots.values():
        Q = random_poses(robot, 5, seed=14)
        ang = ik(robot, Q).motor_angles
        res = fk_from_motor_angles(robot, ang, Q + 1e-3)
        assert res.converged.all()
        np.testing.assert_allclose(res.pose, Q, atol=1e-8)
        home = fk_from_motor_angles(robot, np.zeros(robot.n_cables), robot.home_pose + 1e-3)
        np.testing.assert_allclose(home.pose, robot.home_pose, atol=1e-8)


def test_mirror_solution_outside_bounds_is_not_converged():
    """A suspended robot has a mirror solution above its anchors: same lengths, not a pose."""
    robot = lib("arascam")
    q = np.array([0.0, 0.0, 2.0])
    L = cable_lengths(robot, q)
    res = fk(robot, L, [0.0, 0.0, 5.0])
    assert res.residual < 1e-9  # the lengths match...
    assert res.pose[2] > robot.anchors[:, 2].max()  # ...at the mirror pose above the anchors
    assert not res.in_bounds and not res.converged
    good = fk(robot, L, [0.0, 0.0, 2.5])
    assert good.converged and good.in_bounds
    np.testing.assert_allclose(good.pose, q, atol=1e-9)
