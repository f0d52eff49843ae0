"""``FastCall``: the public one-pose paths call their kernel past the numba dispatcher once it
has compiled, and fall back to the dispatcher when it has more than one signature."""

from __future__ import annotations

import numpy as np
import pytest
from numba import njit

from cdprkit._entry import FastCall, entry
from cdprkit.errors import PoseError
from cdprkit.kinematics import fk, ik
from cdprkit.kinematics import forward as FW
from cdprkit.kinematics import inverse as INV
from cdprkit.model import load_robot


def _scaled_sum(a, x, out):
    s = 0.0
    for i in range(x.shape[0]):
        out[i] = a * x[i]
        s += out[i]
    return s


_one_signature = njit(_scaled_sum)  # one dispatcher per test: xdist may run them in any order
_two_signatures = njit(_scaled_sum)


def test_fast_call_switches_to_the_entry_after_the_first_call() -> None:
    call = FastCall(_one_signature)
    x = np.arange(5.0)
    out = np.empty(5)
    assert call.fn == call._first  # nothing compiled yet: the dispatcher
    assert call.fn(2.0, x, out) == 20.0
    assert call.fn is entry(_one_signature) and call.fn is not call._first
    out2 = np.empty(5)
    assert call.fn(3.0, x, out2) == _one_signature(3.0, x, np.empty(5)) == 30.0
    np.testing.assert_array_equal(out2, 3.0 * x)


def test_fast_call_keeps_the_dispatcher_with_two_signatures() -> None:
    _two_signatures(1.0, np.arange(3.0), np.empty(3))
    _two_signatures(1.0, np.arange(3, dtype=np.float32), np.empty(3))  # a second signature
    assert entry(_two_signatures) is None
    call = FastCall(_two_signatures)
    assert call.fn(2.0, np.arange(4, dtype=np.float32), np.empty(4)) == 12.0
    assert call.fn == call._first  # still typed by the dispatcher


def test_ik_one_pose_through_the_entry_equals_the_general_path() -> None:
    r = load_robot("ipanema1")
    q = np.array(r.home_pose, float) + 0.01
    ik(r, q)
    assert INV._IK_ONE.fn is entry(INV.F.ik_one)  # past the dispatcher from now on
    ro = q.copy()
    ro.setflags(write=False)  # read the same way through the one compiled signature
    for pose in (q, ro, q.tolist()):
        a, b = ik(r, pose), INV._ik_general(r, q, True)
        for f in ("lengths", "unit_vectors", "structure_matrix", "motor_angles"):
            np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    out = q.copy()
    out[0] = r.upper[0] + 0.5
    for flag in (None, 0, 1, np.bool_(True)):  # converted: the one bool signature
        if flag:
            with pytest.raises(PoseError):
                ik(r, out, check_bounds=flag)
        else:
            np.testing.assert_array_equal(ik(r, out, check_bounds=flag).lengths,
                                          INV._ik_general(r, out, False).lengths)
    assert INV._IK_ONE.fn is entry(INV.F.ik_one)


def test_fk_strided_guess_takes_the_general_path() -> None:
    """A guess that is not C-contiguous is never given to the one-signature kernel's entry
    (it would be read as contiguous): the same answer as its contiguous copy."""
    r = load_robot("ipanema1")
    q = np.array(r.home_pose, float) + 0.02
    L = ik(r, q).lengths
    fk(r, L, np.array(r.home_pose, float))  # a contiguous guess: the entry from now on
    assert FW._FK_ONE.fn is entry(FW.F.fk_one)
    wide = np.repeat(np.array(r.home_pose, float), 2)
    strided = wide[::2]
    assert not strided.flags.c_contiguous
    assert FW._fk_fast(r, L, strided, 100, 1e-10) is None  # refused by the fast path
    assert FW._fk_fast(r, L, np.ascontiguousarray(strided), 100, 1e-10) is not None
    a = fk(r, L, strided)
    b = fk(r, L, np.ascontiguousarray(strided))
    np.testing.assert_array_equal(a.pose, b.pose)
    assert bool(a.converged) and np.allclose(a.pose, q, atol=1e-8)
