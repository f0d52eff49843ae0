"""The fused fast paths of ``ik`` and ``fk`` equal the general (NumPy-validated) paths.

Bit for bit, on every library robot (each motion type, point exits and pulleys), for one
pose, serial batches and the parallel batch kernels specialised per motion and exit model;
inputs the fast path does not take, and inputs it refuses, give the general path's result or
error.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.errors import InputError, KinematicsError, PoseError
from cdprkit.kinematics import _fused as F
from cdprkit.kinematics import _kernels as K
from cdprkit.kinematics import fk, ik
from cdprkit.kinematics import forward as FW
from cdprkit.kinematics import inverse as INV
from cdprkit.model import library_names, load_robot

LIB = library_names()
FIELDS = ("lengths", "unit_vectors", "structure_matrix", "motor_angles")


def _same_ik(a, b) -> None:
    assert type(a) is type(b)
    for f in FIELDS:
        x, y = getattr(a, f), getattr(b, f)
        assert x.shape == y.shape and x.dtype == y.dtype
        np.testing.assert_array_equal(x, y)


def _poses(r, N: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return r.lower + (r.upper - r.lower) * rng.uniform(0.05, 0.95, (N, r.n_dof))


@pytest.mark.parametrize("name", LIB)
def test_ik_fast_equals_general(name: str) -> None:
    r = load_robot(name)
    Q = _poses(r, INV.PARALLEL_THRESHOLD + 100)
    _same_ik(ik(r, Q), INV._ik_general(r, Q, True))  # parallel, specialised kernel
    _same_ik(ik(r, Q[:37]), INV._ik_general(r, Q[:37], True))  # serial
    for q in Q[:5]:
        _same_ik(ik(r, q), INV._ik_general(r, q, True))  # one pose
        _same_ik(ik(r, q.tolist()), INV._ik_general(r, q, True))  # converted, then fast
    out = Q.copy()
    out[3, 0] = r.upper[0] + 1.0  # outside the bounds: allowed without the check
    _same_ik(ik(r, out, check_bounds=False), INV._ik_general(r, out, False))
    _same_ik(ik(r, out[:9], check_bounds=False), INV._ik_general(r, out[:9], False))


def test_specialised_kernels_cover_every_motion_and_exit_model() -> None:
    kinds = {(INV.robot_constants(load_robot(n)).code, INV.robot_constants(load_robot(n)).point)
             for n in LIB}
    assert {0, 1, 2, 3} <= {c for c, _ in kinds}  # every motion code is tested above
    assert {True, False} <= {p for _, p in kinds}  # point exits and pulleys


def test_ik_fast_path_inputs_it_does_not_take() -> None:
    r = load_robot("ipanema1")
    Q = _poses(r, 12)
    ref = INV._ik_general(r, Q, True)
    _same_ik(ik(r, Q.astype(np.float32).astype(np.float64)), INV._ik_general(
        r, Q.astype(np.float32).astype(np.float64), True))
    F = np.asfortranarray(Q)  # not C-ordered: the general path
    _same_ik(ik(r, F), ref)
    ro = Q.copy()
    ro.setflags(write=False)  # read-only (a robot's home pose is)
    _same_ik(ik(r, ro), ref)
    _same_ik(ik(r, ro[0]), INV._ik_general(r, Q[0], True))
    _same_ik(ik(r, r.home_pose), INV._ik_general(r, r.home_pose, True))
    Q3 = Q.reshape(3, 4, 6)  # more leading dimensions: the general path
    res = ik(r, Q3)
    assert res.structure_matrix.shape == (3, 4, 6, 8)
    np.testing.assert_array_equal(res.lengths.reshape(12, 8), ref.lengths)


@pytest.mark.parametrize("bad", ["nan", "bounds", "shape", "text"])
def test_ik_fast_path_refusals_raise_the_general_errors(bad: str) -> None:
    r = load_robot("ipanema1")
    q = np.array(r.home_pose, float)
    if bad == "nan":
        q[2] = np.nan
    elif bad == "bounds":
        q[1] = r.upper[1] + 0.5
    elif bad == "shape":
        q = q[:5]
    else:
        q = ["a"] * 6
    for poses in (q, np.tile(q, (3000, 1)) if bad != "text" else q):
        with pytest.raises(PoseError) as fast:
            ik(r, poses)
        with pytest.raises(PoseError) as general:
            INV._ik_general(r, poses, True)
        assert str(fast.value) == str(general.value)


@pytest.mark.parametrize("check", [True, False])
def test_batch_row_check_at_the_bounds_equals_the_general_check(check: bool) -> None:
    """The parallel kernels compare rows with precomputed padded bounds: the same verdict as
    ``as_poses`` at the tolerance edge, beyond it, and for infinities."""
    r = load_robot("ipanema1")
    Q = np.tile(np.array(r.home_pose, float), (INV.PARALLEL_THRESHOLD + 10, 1))
    lo, hi = r.lower[0] - 1e-12, r.upper[0] + 1e-12
    for x in (lo, np.nextafter(lo, -np.inf), hi, np.nextafter(hi, np.inf), np.inf, -np.inf):
        P = Q.copy()
        P[7, 0] = x
        try:
            fast = ik(r, P, check_bounds=check)
        except PoseError as e:
            fast = e
        try:
            general = INV._ik_general(r, P, check)
        except PoseError as e:
            general = e
        if isinstance(general, Exception):
            assert type(fast) is type(general) and str(fast) == str(general), x
        else:
            _same_ik(fast, general)
    # the kernel's own verdict per row, against the general path's test
    c = INV.robot_constants(r)
    assert c.point  # ipanema1 has point exits: the specialised kernel
    xs = np.array([lo, np.nextafter(lo, -np.inf), hi, np.nextafter(hi, np.inf), np.inf,
                   -np.inf, np.nan, 0.0])
    P = np.tile(np.array(r.home_pose, float), (xs.size, 1))
    P[:, 0] = xs
    m, n = r.n_cables, r.n_dof
    ok = np.empty(xs.size, np.bool_)
    F.POINT_BATCH[c.code](P, c.C, c.bounds if check else c.no_bounds, np.empty((xs.size, m)),
                          np.empty((xs.size, m, 3)), np.empty((xs.size, n, m)),
                          np.empty((xs.size, m)), ok)
    expected = np.isfinite(xs) & (~check | ((xs >= r.lower[0] - 1e-12)
                                            & (xs <= r.upper[0] + 1e-12)))
    np.testing.assert_array_equal(ok, expected)


def test_ik_fast_path_singular_pose_raises() -> None:
    r = load_robot("planar4")
    q = np.array(r.anchors[0, :2] - r.attachments[0, :2])  # attachment on its anchor
    with pytest.raises(KinematicsError, match="singular"):
        ik(r, q, check_bounds=False)
    with pytest.raises(KinematicsError, match="singular"):
        ik(r, np.tile(q, (3000, 1)), check_bounds=False)


def _fk_general(monkeypatch, *args, **kwargs):
    with monkeypatch.context() as mp:
        mp.setattr(FW, "_fk_fast", lambda *a, **k: None)
        return fk(*args, **kwargs)


@pytest.mark.parametrize("name", LIB)
def test_fk_fast_equals_general(name: str, monkeypatch) -> None:
    r = load_robot(name)
    rng = np.random.default_rng(4)
    for q in _poses(r, 6, seed=5):
        L = ik(r, q).lengths
        for guess in (None, q + 0.02 * rng.standard_normal(r.n_dof)):
            a = fk(r, L, guess)
            b = _fk_general(monkeypatch, r, L, guess)
            for f in ("pose", "converged", "iterations", "residual", "in_bounds"):
                x, y = getattr(a, f), getattr(b, f)
                assert x.shape == y.shape and x.dtype == y.dtype, f
                np.testing.assert_array_equal(x, y)
        a = fk(r, L, None, max_iter=2, tol=1e-14)  # not converged: the same last iterate
        b = _fk_general(monkeypatch, r, L, None, max_iter=2, tol=1e-14)
        np.testing.assert_array_equal(a.pose, b.pose)
        assert bool(a.converged) == bool(b.converged)


def test_fk_fast_path_refusals_raise_the_general_errors(monkeypatch) -> None:
    r = load_robot("ipanema1")
    L = np.array(r.home_lengths, float)
    for bad in (np.where(np.arange(8) == 2, -1.0, L), np.where(np.arange(8) == 0, np.nan, L)):
        with pytest.raises(InputError) as fast:
            fk(r, bad)
        with pytest.raises(InputError) as general:
            _fk_general(monkeypatch, r, bad)
        assert str(fast.value) == str(general.value)
    g = np.array(r.home_pose, float)
    g[0] = np.inf
    with pytest.raises(PoseError):
        fk(r, L, g)


def test_fused_fk_scratch_size_matches_the_kernel() -> None:
    from cdprkit.kinematics import _fused

    for n, m in ((2, 4), (3, 8), (6, 8), (6, 12)):
        assert _fused._fk_ws_size(n, m) == K.workspace_size(n, m)
