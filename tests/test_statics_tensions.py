"""Tension distribution: equilibrium, bounds, agreement of methods, continuity, shapes."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from cdprkit.errors import InputError, KinematicsError, UnknownNameError
from cdprkit.kinematics import structure_matrix
from cdprkit.model import library_names, load_robot
from cdprkit.statics import (
    METHODS,
    decompose,
    distribute,
    distribute_batch,
    gravity_wrench,
    icf_numpy,
    null_space,
    solve,
    with_pretension,
)
from cdprkit.statics import _kernels as SK

LIB = library_names()


def _lib(name: str):
    if name not in LIB:
        pytest.skip(f"library robot {name} not present")
    return load_robot(name)


def _random_poses(robot, n: int, seed: int, shrink: float = 0.8) -> np.ndarray:
    rng = np.random.default_rng(seed)
    c = 0.5 * (robot.lower + robot.upper)
    h = 0.5 * (robot.upper - robot.lower) * shrink
    return c + (2 * rng.random((n, robot.n_dof)) - 1) * h


def _check(robot, res) -> None:
    """Whenever a method says feasible: W t + w = 0 to 1e-9 and every bound holds."""
    if res.feasible:
        assert res.residual <= 1e-9 * (1 + np.linalg.norm(res.wrench))
        assert np.all(res.tensions >= robot.t_min) and np.all(res.tensions <= robot.t_max)
        assert res.violations == []
    else:
        assert res.status in ("infeasible", "rank-deficient")
        assert res.reason


@pytest.mark.parametrize("name", LIB)
@pytest.mark.parametrize("method", METHODS)
def test_library_home_pose_every_method(name: str, method: str) -> None:
    r = load_robot(name)
    if method == "barycenter" and r.n_cables != r.n_dof + 2:
        with pytest.raises(InputError, match="m = n \\+ 2"):
            distribute(r, r.home_pose, method=method)
        return
    res = distribute(r, r.home_pose, method=method)
    _check(r, res)
    W = structure_matrix(r, r.home_pose)
    w = gravity_wrench(r, r.home_pose)
    assert res.residual == pytest.approx(np.linalg.norm(W @ res.tensions + w), abs=1e-12)
    if method in ("improved-closed-form", "qp", "least-squares"):
        assert res.feasible, (name, method, res.reason)


def test_random_poses_and_wrenches_ipanema() -> None:
    r = _lib("ipanema1")
    rng = np.random.default_rng(3)
    for q in _random_poses(r, 40, 1, 0.6):
        w = rng.normal(size=6) * np.array([30, 30, 30, 3, 3, 3])
        for method in ("closed-form", "improved-closed-form", "qp", "barycenter"):
            _check(r, distribute(r, q, w, method=method))


def test_icf_equals_qp_on_same_active_set() -> None:
    """ICF = bounded QP of |t - t_mid| when the QP's active set is the clamped set."""
    r = _lib("ipanema1")
    rng = np.random.default_rng(5)
    agreed = clamped = 0
    for q in _random_poses(r, 60, 2, 0.3):
        w = rng.normal(size=6) * np.array([120, 120, 240, 12, 12, 12])
        a = distribute(r, q, w, method="improved-closed-form")
        b = distribute(r, q, w, method="qp")
        if a.feasible:
            assert b.feasible  # ICF feasible => the QP is feasible
        if not (a.feasible and b.feasible):
            continue
        act_a = np.isclose(a.tensions, r.t_min) | np.isclose(a.tensions, r.t_max)
        act_b = np.isclose(b.tensions, r.t_min) | np.isclose(b.tensions, r.t_max)
        if np.array_equal(act_a, act_b):
            np.testing.assert_allclose(a.tensions, b.tensions, rtol=1e-7, atol=1e-6)
            agreed += 1
            clamped += int(act_a.any())
    assert agreed >= 10 and clamped >= 1


def test_barycenter_is_centroid_of_feasible_polygon() -> None:
    r = _lib("ipanema1")
    q = np.array([0.2, -0.1, 1.0, 0.05, 0.0, -0.05])
    W = structure_matrix(r, q)
    w = gravity_wrench(r, q)
    res = distribute(r, q, method="barycenter")
    assert res.feasible
    tp, N = decompose(W, w)
    assert N.shape == (8, 2)
    # independent centroid: mean of a fine lambda grid restricted to the polygon
    lam = np.linalg.lstsq(N, res.tensions - tp, rcond=None)[0]
    span = 3 * float(r.t_max.max())
    g = np.linspace(-span, span, 1201)
    L0, L1 = np.meshgrid(g, g, indexing="ij")
    T = tp[None] + np.stack([L0.ravel(), L1.ravel()], 1) @ N.T
    inside = np.all((T >= r.t_min) & (T <= r.t_max), axis=1)
    assert inside.sum() > 1000
    cen = np.stack([L0.ravel()[inside], L1.ravel()[inside]], 1).mean(axis=0)
    step = g[1] - g[0]
    np.testing.assert_allclose(lam, cen, atol=2 * step)
    assert np.all(res.tensions > r.t_min) and np.all(res.tensions < r.t_max)


@pytest.mark.parametrize("method", ["qp", "barycenter"])
def test_continuity_along_smooth_trajectory(method: str) -> None:
    r = _lib("ipanema1")
    s = np.linspace(0.0, 1.0, 301)[:, None]
    q0 = np.array([-0.6, -0.4, 0.6, -0.05, 0.05, 0.0])
    q1 = np.array([0.6, 0.4, 1.4, 0.05, -0.05, 0.1])
    Q = q0 + (3 * s**2 - 2 * s**3) * (q1 - q0)
    res = distribute_batch(r, Q, method=method)
    assert res.feasible.all()
    jumps = np.abs(np.diff(res.tensions, axis=0)).max(axis=1)
    # a discontinuity would show as a jump far above the typical step
    assert jumps.max() <= 10 * np.median(jumps) + 1e-6
    assert jumps.max() < 0.02 * float(r.t_max.max())


def test_batch_equals_loop() -> None:
    r = _lib("ipanema1")
    Q = _random_poses(r, 25, 7, 0.7)
    Wr = np.random.default_rng(8).normal(size=(25, 6)) * 20
    for method in ("improved-closed-form", "closed-form", "barycenter", "qp"):
        b = distribute_batch(r, Q, Wr, method=method)
        assert b.tensions.shape == (25, 8) and b.feasible.shape == (25,)
        for k in range(25):
            one = distribute(r, Q[k], Wr[k], method=method)
            assert one.feasible == b.feasible[k]
            np.testing.assert_allclose(one.tensions, b.tensions[k], rtol=1e-10, atol=1e-9)
            assert one.residual == pytest.approx(b.residual[k], abs=1e-9)


def test_batch_keeps_leading_dimensions() -> None:
    r = _lib("planar4")
    Q = np.zeros((3, 4, 2))
    b = distribute_batch(r, Q)
    assert b.tensions.shape == (3, 4, 4) and b.feasible.shape == (3, 4)


@pytest.mark.parametrize("improved", [True, False])
def test_compiled_equals_numpy(improved: bool) -> None:
    rng = np.random.default_rng(11)
    for n, m in [(2, 4), (3, 4), (3, 5), (6, 8), (6, 7), (6, 6)]:
        lo, hi = np.full(m, 1.0), np.full(m, 50.0)
        ws = np.empty(SK.icf_workspace_size(n, m))
        for _ in range(40):
            W = rng.normal(size=(n, m))
            f = W @ rng.uniform(-10, 60, m)
            t = np.empty(m)
            kern = SK.icf_into if improved else SK.closed_form_into
            code = kern(W, f, lo, hi, t, ws)
            tr, cr = icf_numpy(W, f, lo, hi, improved=improved)
            assert code == cr
            if code != 2:
                np.testing.assert_allclose(t, tr, rtol=1e-8, atol=1e-8)
            if code == 0:
                assert np.all(t >= lo) and np.all(t <= hi)
                np.testing.assert_allclose(W @ t, f, atol=1e-9 * (1 + np.abs(f).max()))


def test_icf_kernel_status_codes() -> None:
    ws = np.empty(SK.icf_workspace_size(3, 4))
    t = np.empty(4)
    W = np.zeros((3, 4))
    W[0] = 1.0  # rank 1
    assert SK.icf_into(W, np.ones(3), np.ones(4), np.full(4, 9.0), t, ws) == 2
    W = np.array([[1.0, -1.0, 0.0, 0.0], [0.0, 0.0, 1.0, -1.0], [1.0, 1.0, 1.0, 1.0]])
    # needs |f| beyond what the bounds allow -> infeasible
    assert SK.icf_into(W, np.array([0.0, 0.0, 1000.0]), np.ones(4), np.full(4, 9.0), t,
                       ws) == 1
    assert SK.icf_into(W, np.array([0.0, 0.0, 20.0]), np.ones(4), np.full(4, 9.0), t, ws) == 0
    np.testing.assert_allclose(t, 5.0)


def test_barycenter_kernel_infeasible_and_wrong_size() -> None:
    rng = np.random.default_rng(2)
    W = rng.normal(size=(3, 5))
    ws = np.empty(SK.barycenter_workspace_size(3, 5))
    t = np.empty(5)
    assert SK.barycenter_into(W, W @ np.full(5, 1e4), np.ones(5), np.full(5, 10.0), t, ws) == 1
    assert SK.barycenter_into(rng.normal(size=(3, 4)), np.ones(3), np.ones(4), np.full(4, 9.0),
                              np.empty(4), ws) == 2


def test_null_space_and_decomposition() -> None:
    r = _lib("ipanema1")
    q = np.array([0.1, 0.2, 0.9, 0.0, 0.1, 0.0])
    W = structure_matrix(r, q)
    w = gravity_wrench(r, q) + np.array([5.0, 0, 0, 0, 1.0, 0])
    N = null_space(W)
    assert N.shape == (8, 2)
    np.testing.assert_allclose(W @ N, 0, atol=1e-12)
    np.testing.assert_allclose(N.T @ N, np.eye(2), atol=1e-12)
    tp, N2 = decompose(W, w)
    lam = np.array([30.0, -12.0])
    np.testing.assert_allclose(W @ (tp + N2 @ lam) + w, 0, atol=1e-10)
    Nb = null_space(np.stack([W, W]))
    assert Nb.shape == (2, 8, 2)
    t = with_pretension(W, w, r.t_min)
    assert np.all(t >= r.t_min - 1e-7)
    np.testing.assert_allclose(W @ t + w, 0, atol=1e-8)


def test_gravity_wrench() -> None:
    r = _lib("planar4")
    np.testing.assert_array_equal(gravity_wrench(r, np.zeros((5, 2))), 0.0)  # horizontal plane
    spec = _lib("ipanema1").spec.model_dump()
    spec["platform"]["com"] = [0.1, 0.0, -0.05]
    from cdprkit.model import RobotSpec, compile_robot

    r6 = compile_robot(RobotSpec.model_validate(spec))
    q = np.array([0.0, 0.0, 1.0, 0.3, -0.2, 0.1])
    wg = gravity_wrench(r6, q)
    from scipy.spatial.transform import Rotation

    R = Rotation.from_euler("ZYX", q[3:]).as_matrix()
    F = r6.mass * r6.gravity
    np.testing.assert_allclose(wg[:3], F)
    np.testing.assert_allclose(wg[3:], np.cross(R @ r6.com, F), atol=1e-12)
    assert gravity_wrench(r6, np.stack([q, q])).shape == (2, 6)


def test_underactuated_least_squares_reports_residual() -> None:
    r = _lib("underactuated4")
    assert r.underactuated
    res = distribute(r, r.home_pose)
    assert res.method == "least-squares"
    assert np.all(res.tensions >= r.t_min) and np.all(res.tensions <= r.t_max)
    q = r.home_pose.copy()
    q[3] += 0.3  # a yawed pose is not an equilibrium of a 4-cable 6-DOF platform
    res2 = distribute(r, q)
    _check(r, res2)
    assert res2.residual > 1e-6 and not res2.feasible
    pinv = distribute(r, q, method="pseudo-inverse")
    assert pinv.method == "pseudo-inverse" and not pinv.feasible


def test_limit_overrides_and_errors() -> None:
    r = _lib("planar4")
    res = distribute(r, [0.0, 0.0], t_min=2.0, t_max=3.0)
    assert res.feasible and np.all(res.tensions >= 2.0)
    with pytest.raises(InputError, match="needs 2 components"):
        distribute(r, [0.0, 0.0], [1.0, 2.0, 3.0])
    with pytest.raises(InputError, match="below t_max"):
        distribute(r, [0.0, 0.0], t_min=5.0, t_max=5.0)
    with pytest.raises(InputError, match="negative"):
        distribute(r, [0.0, 0.0], t_min=-1.0)
    with pytest.raises(InputError, match="1 or 4 values"):
        distribute(r, [0.0, 0.0], t_max=[1.0, 2.0])
    with pytest.raises(UnknownNameError, match="known"):
        distribute(r, [0.0, 0.0], method="magic")
    with pytest.raises(InputError, match="one pose"):
        distribute(r, np.zeros((2, 2)))
    with pytest.raises(KinematicsError):
        distribute(r, r.anchors[0, :2] - r.attachments[0, :2], check_bounds=False)


def test_infeasible_is_reported_never_below_tmin() -> None:
    r = _lib("planar4")
    for method in ("closed-form", "improved-closed-form", "qp", "barycenter"):
        res = distribute(r, [0.0, 0.0], [200.0, 0.0], method=method)
        assert not res.feasible
        assert res.violations or res.residual > 1e-6
        for cable, bound, amount in res.violations:
            assert cable in r.cable_names and bound in ("t_min", "t_max") and amount > 0


def test_rank_deficient_structure_matrix() -> None:
    W = np.array([[1.0, 1.0, 1.0, 1.0], [0.0, 0.0, 0.0, 0.0]])
    for method in ("improved-closed-form", "closed-form", "qp"):
        res = solve(W, np.array([-1.0, 0.0]), 1.0, 10.0, method=method)
        assert res.status == "rank-deficient" and not res.feasible


_R: dict[str, object] = {}


def _robot(name: str):
    if name not in _R:
        _R[name] = load_robot(name)
    return _R[name]


@settings(max_examples=60, deadline=None, suppress_health_check=[HealthCheck.too_slow])
@given(name=st.sampled_from([n for n in ("planar4", "kntu_planar", "ipanema1", "cogiro",
                                         "rehab1r2t", "larm8") if n in LIB]),
       u=st.lists(st.floats(0.0, 1.0), min_size=6, max_size=6),
       wv=st.lists(st.floats(-60.0, 60.0), min_size=6, max_size=6),
       method=st.sampled_from(["closed-form", "improved-closed-form", "qp", "barycenter"]))
def test_property_feasible_means_equilibrium_within_bounds(name, u, wv, method) -> None:
    r = _robot(name)
    n = r.n_dof
    q = r.lower + (0.05 + 0.9 * np.array(u[:n])) * (r.upper - r.lower)
    if method == "barycenter" and r.n_cables != n + 2:
        method = "qp"
    try:
        res = distribute(r, q, np.array(wv[:n]), method=method)
    except KinematicsError:
        return
    _check(r, res)
    if res.feasible:
        assert np.all(res.tensions >= r.t_min)
