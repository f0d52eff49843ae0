"""The fused fast paths of ``solve`` and ``distribute`` equal the general paths, field by
field, on every library robot (feasible and infeasible poses, both closed forms)."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.errors import CdprError, PoseError
from cdprkit.kinematics import structure_matrix
from cdprkit.model import library_names, load_robot
from cdprkit.statics import distribute, solve
from cdprkit.statics import tensions as T

LIB = library_names()


def _same(a, b) -> None:
    assert type(a) is type(b)
    np.testing.assert_array_equal(a.tensions, b.tensions)
    for f in ("feasible", "method", "violations", "status", "reason"):
        assert getattr(a, f) == getattr(b, f), f
    assert a.residual == b.residual or (np.isnan(a.residual) and np.isnan(b.residual))
    np.testing.assert_array_equal(a.wrench, b.wrench)
    assert a.as_dict().keys() == b.as_dict().keys()


def _refuse(*args, **kwargs):
    raise TypeError("refused")  # what the dispatcher of the fused kernel raises for other types


def _general(monkeypatch, fn, *args, **kwargs):
    with monkeypatch.context() as mp:
        mp.setattr(T.SF, "solve_cf", _refuse)  # solve's fast path falls back
        mp.setattr(T, "_distribute_fast", lambda *a, **k: None)
        try:
            return fn(*args, **kwargs)
        except CdprError as e:
            return e


@pytest.mark.parametrize("name", LIB)
def test_distribute_and_solve_fast_equal_general(name: str, monkeypatch) -> None:
    r = load_robot(name)
    rng = np.random.default_rng(7)
    seen = set()
    for q in r.lower + (r.upper - r.lower) * rng.random((40, r.n_dof)):
        for method in ("improved-closed-form", "closed-form"):
            for gravity in (True, False):
                try:
                    a = distribute(r, q, method=method, gravity=gravity)
                except CdprError as e:
                    a = e
                b = _general(monkeypatch, distribute, r, q, method=method, gravity=gravity)
                if isinstance(a, Exception):
                    assert type(a) is type(b) and str(a) == str(b)
                    continue
                _same(a, b)
                seen.add(a.status)
                W = structure_matrix(r, q)
                lo, hi = np.array(r.t_min), np.array(r.t_max)
                s = solve(W, a.wrench, lo, hi, method=method, cable_names=r.cable_names)
                _same(s, _general(monkeypatch, solve, W, a.wrench, lo, hi, method=method,
                                  cable_names=r.cable_names))
                _same(s, a)
                tight = lo + 1e-3 * (hi - lo)  # mostly infeasible
                s2 = solve(W, a.wrench + 1.0, lo, tight, method=method)
                _same(s2, _general(monkeypatch, solve, W, a.wrench + 1.0, lo, tight,
                                   method=method))
                seen.add(s2.status)
    if not r.underactuated:
        assert seen == {"feasible", "infeasible"}  # both branches of the fast path ran


def test_solve_fast_path_inputs_it_does_not_take(monkeypatch) -> None:
    r = load_robot("ipanema1")
    q = np.array(r.home_pose, float)
    W = structure_matrix(r, q)
    a = distribute(r, q)
    ref = _general(monkeypatch, solve, W, a.wrench, r.t_min, r.t_max)
    _same(solve(W, a.wrench, r.t_min, r.t_max), ref)  # read-only robot arrays
    _same(solve(W.tolist(), list(a.wrench), list(r.t_min), list(r.t_max)), ref)
    _same(solve(np.asfortranarray(W), a.wrench, r.t_min, r.t_max), ref)
    _same(solve(W, a.wrench, float(r.t_min[0]), float(r.t_max[0])), ref)  # scalars
    _same(solve(W.astype(np.float32), a.wrench, r.t_min, r.t_max),
          _general(monkeypatch, solve, W.astype(np.float32), a.wrench, r.t_min, r.t_max))
    _same(distribute(r, q.tolist()), a)
    _same(distribute(r, q, t_max=r.t_max), a)
    # the defaults the fast path assumes: no wrench, the robot's limits
    b = distribute(r, q, wrench=np.ones(6))
    assert not np.array_equal(b.wrench, a.wrench)


def test_fast_path_refusals_raise_the_general_errors(monkeypatch) -> None:
    r = load_robot("ipanema1")
    q = np.array(r.home_pose, float)
    q[0] = r.upper[0] + 1.0
    with pytest.raises(PoseError) as e:
        distribute(r, q)
    assert str(e.value) == str(_general(monkeypatch, distribute, r, q))
    res = distribute(r, q, check_bounds=False)
    _same(res, _general(monkeypatch, distribute, r, q, check_bounds=False))
    W = np.zeros((6, 8))  # rank deficient: the general path's NaN result
    _same(solve(W, np.zeros(6), np.array(r.t_min), np.array(r.t_max)),
          _general(monkeypatch, solve, W, np.zeros(6), np.array(r.t_min), np.array(r.t_max)))


def test_solve_fast_path_is_the_one_signature_kernel(monkeypatch) -> None:
    r = load_robot("ipanema1")
    q = np.array(r.home_pose, float)
    W = np.ascontiguousarray(structure_matrix(r, q))
    w = distribute(r, q).wrench
    lo, hi = np.array(r.t_min), np.array(r.t_max)
    calls = []
    real = T.SF.solve_cf

    def counting(*args):
        calls.append(args)
        return real(*args)

    monkeypatch.setattr(T.SF, "solve_cf", counting)
    assert solve(W, w, lo, hi).feasible and len(calls) == 1  # the fused kernel answered
    assert len(real.signatures) == 1  # never compiled for other input types
    t = np.empty(8)
    for bad in (W.astype(np.float32), np.asfortranarray(W), r.t_min, W.tolist()):
        args = (bad, w, lo, hi) if bad is not r.t_min else (W, w, bad, hi)
        with pytest.raises(TypeError):
            real(*args, True, t)  # refused by the dispatcher: solve takes the general path
    assert len(real.signatures) == 1
