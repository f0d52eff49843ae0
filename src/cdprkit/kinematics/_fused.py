"""Fused kernels behind the public kinematics API: validation and computation in one call.

The public functions (:func:`cdprkit.kinematics.ik`, :func:`~cdprkit.kinematics.fk`) used to
validate in NumPy (several passes and temporaries), run the kernel, then check and convert the
results in NumPy again; for one pose that Python work cost 10-20 times the kernel. The kernels
here check what the public API checks (finite values, bounds, singular poses) while they
compute, and report a status instead of raising: on any non-zero status the caller re-runs the
general, NumPy-validated path, which raises the usual error. The per-pose arithmetic is that of
:mod:`cdprkit.kinematics._kernels` (the same functions, the same operation order), so the
results are bit-identical to the general path (tested).

Per-cable constants ``C`` (m, 19): the 16 columns of ``robot.geom``, then the home length
(m), the gear ratio and the drum radius (m), so that the motor angle
``gear * (L - L_home) / r_drum`` (:func:`cdprkit.kinematics.motor.motor_angles_from_lengths`)
is computed in the same kernel.

Batch kernels for point-exit robots are specialised at compile time per motion type (the
motion code a literal of each compiled loop, the frame in registers, no branch per cable:
:data:`POINT_BATCH`) and vectorised over the cables (:func:`_point_row`: the constants
transposed, the loop body free of aliases so that its arrays are ``noalias``); robots with
pulleys use one kernel with the general cable model (:func:`pulley_batch`).
:func:`batch_kernel` picks the kernel.
"""

from __future__ import annotations

from collections.abc import Callable
from functools import cache

import numpy as np
from numba import njit, prange

from ._kernels import (
    BATCH_CHUNK,
    _column,
    cable_one,
    fk_lm_into,
    ik_into,
    pose_to_frame,
    workspace_size,
)

#: the FK scratch length, :func:`~cdprkit.kinematics._kernels.workspace_size` compiled
_fk_ws_size = njit(cache=True, inline="always")(workspace_size)

CONST_COLS = 19
OK = 0
FALLBACK = 1  # invalid input or singular pose: the caller takes the general path


@njit(cache=True, inline="always")
def _pose_ok(q: np.ndarray, lo: np.ndarray, hi: np.ndarray, check: bool) -> bool:
    """Finite, and (with ``check``) inside ``[lo - 1e-12, hi + 1e-12]`` as in ``as_poses``."""
    for a in range(q.shape[0]):
        x = q[a]
        if not np.isfinite(x):
            return False
        if check and (x < lo[a] - 1e-12 or x > hi[a] + 1e-12):
            return False
    return True


@njit(cache=True, inline="always")
def _row_ok(Q: np.ndarray, k: int, lo: np.ndarray, hi: np.ndarray, check: bool) -> bool:
    """:func:`_pose_ok` of row ``k`` of ``Q`` without branches (cheap inside a batch loop)."""
    ok = True
    for a in range(Q.shape[1]):
        x = Q[k, a]
        ok = ok & (x - x == 0.0)  # finite (nan and inf give nan)
        if check:
            ok = ok & (x >= lo[a] - 1e-12) & (x <= hi[a] + 1e-12)
    return ok


@njit(cache=True, inline="always")
def _row_in(Q: np.ndarray, k: int, B: np.ndarray) -> int:
    """:func:`_row_ok` of row ``k`` of ``Q`` against the padded bounds ``B`` (2, n) of
    :func:`padded_bounds`: twelve comparisons, nothing else (nan fails every comparison, and
    the padded bounds are finite, so they refuse infinities too); 1 if the row passes, else 0.

    The verdict is an integer on purpose: numba's alias analysis counts every boolean
    variable as a possibly aliasing (mutable) value, and a parallel loop whose body has one
    is compiled without ``noalias`` on its arrays (see :data:`POINT_BATCH`)."""
    ok = 1
    for a in range(Q.shape[1]):
        x = Q[k, a]
        ok &= (x >= B[0, a]) & (x <= B[1, a])
    return ok


def padded_bounds(lower: np.ndarray, upper: np.ndarray, check: bool) -> np.ndarray:
    """``B`` (2, n) of :func:`_row_in`: with ``check``, ``[lower - 1e-12, upper + 1e-12]``
    (the values :func:`_pose_ok` compares with), otherwise the largest finite range; clamped to
    finite values, so that a row passes iff :func:`_row_ok` passes it."""
    big = np.finfo(np.float64).max
    lo = np.asarray(lower, float)
    hi = np.asarray(upper, float)
    if not check:
        return np.array([np.full(lo.shape, -big), np.full(hi.shape, big)])
    return np.array([np.maximum(lo - 1e-12, -big), np.minimum(hi + 1e-12, big)])


@njit(cache=True, inline="always")
def _n_bad(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray, check: bool, start: int,
           stop: int) -> int:
    """Rows ``start:stop`` of ``Q`` that :func:`_pose_ok` refuses."""
    bad = 0
    for k in range(start, stop):
        bad += not _row_ok(Q, k, lo, hi, check)
    return bad


@njit(cache=True, inline="always")
def _motor_angles(C: np.ndarray, L: np.ndarray, MA: np.ndarray) -> bool:
    """Motor angles from lengths; False if a length is not positive (or nan)."""
    for i in range(C.shape[0]):
        if not L[i] > 0.0:
            return False
        MA[i] = C[i, 17] * (L[i] - C[i, 16]) / C[i, 18]
    return True


@njit(cache=True, error_model="numpy")
def ik_one(motion: int, point: bool, q: np.ndarray, K: np.ndarray, check: bool,
           L: np.ndarray, U: np.ndarray, W: np.ndarray, MA: np.ndarray) -> int:
    """Validated IK of one pose ``q`` (n,): lengths, unit vectors, ``W`` and motor angles.

    Parameters
    ----------
    motion : motion code (0-3). point : no cable has a pulley (then the frame stays in
        registers, :func:`_point_pose`; otherwise the general cable model ``ik_into``).
    q : (n,) pose. K : (2 n + 19 m,) the packed constants :func:`pack_constants`
        (bounds, then ``C``): one array argument instead of three, since every array argument
        costs the call about 0.1 us of unboxing.
    check : test the bounds. L, U, W, MA : (m,), (m, 3), (n, m), (m,) out.

    Returns
    -------
    :data:`OK`, or :data:`FALLBACK` for a non-finite or out-of-bounds pose or a singular pose
    (outputs then undefined).
    """
    n = q.shape[0]
    m = L.shape[0]
    lo = K[:n]
    hi = K[n:2 * n]
    C = K[2 * n:].reshape((m, CONST_COLS))
    if not _pose_ok(q, lo, hi, check):
        return FALLBACK
    if point:  # the motion a literal of each branch: no per-cable branches
        if motion == 3:
            ok = _point_pose(3, q, C, L, U, W, MA)
        elif motion == 2:
            ok = _point_pose(2, q, C, L, U, W, MA)
        elif motion == 1:
            ok = _point_pose(1, q, C, L, U, W, MA)
        else:
            ok = _point_pose(0, q, C, L, U, W, MA)
        return OK if ok else FALLBACK
    p = np.empty(3)
    R = np.empty((3, 3))
    bw = np.empty(3)
    ik_into(motion, q, C, L, U, W, p, R, bw)
    return OK if _motor_angles(C, L, MA) else FALLBACK


def pack_constants(lower: np.ndarray, upper: np.ndarray, C: np.ndarray) -> np.ndarray:
    """``K`` of :func:`ik_one`: ``[lower (n), upper (n), C (m x 19, row by row)]``, float64."""
    return np.concatenate([np.asarray(lower, float).ravel(), np.asarray(upper, float).ravel(),
                           np.ascontiguousarray(C, dtype=float).ravel()])


@njit(cache=True)
def ik_serial_checked(motion: int, Q: np.ndarray, C: np.ndarray, lo: np.ndarray,
                      hi: np.ndarray, check: bool, L: np.ndarray, U: np.ndarray,
                      W: np.ndarray, MA: np.ndarray) -> int:
    """:func:`ik_one` over the rows of ``Q`` (N, n), serially; FALLBACK if a row is bad."""
    if _n_bad(Q, lo, hi, check, 0, Q.shape[0]):
        return FALLBACK
    p = np.empty(3)
    R = np.empty((3, 3))
    bw = np.empty(3)
    for k in range(Q.shape[0]):
        ik_into(motion, Q[k], C, L[k], U[k], W[k], p, R, bw)
        if not _motor_angles(C, L[k], MA[k]):
            return FALLBACK
    return OK


@njit(cache=True, inline="always")
def _frame(motion: int, Q: np.ndarray, k: int) -> tuple[float, ...]:
    """``p`` (3) and ``R`` (3 x 3, row by row) of :func:`~._kernels.pose_to_frame` of the pose
    ``Q[k]`` as scalars: the same expressions (``rot_zyx_into`` for Z-Y-X Euler angles).
    Row ``k`` of a 2-d ``Q`` is read in place (a row view would count as an alias in a
    parallel loop, see :data:`POINT_BATCH`)."""
    if motion == 0:
        return Q[k, 0], Q[k, 1], 0.0, 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    if motion == 1:
        c, s = np.cos(Q[k, 2]), np.sin(Q[k, 2])
        return Q[k, 0], Q[k, 1], 0.0, c, -s, 0.0, s, c, 0.0, 0.0, 0.0, 1.0
    if motion == 2:
        return Q[k, 0], Q[k, 1], Q[k, 2], 1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 1.0
    ca, sa = np.cos(Q[k, 3]), np.sin(Q[k, 3])
    cb, sb = np.cos(Q[k, 4]), np.sin(Q[k, 4])
    cg, sg = np.cos(Q[k, 5]), np.sin(Q[k, 5])
    return (Q[k, 0], Q[k, 1], Q[k, 2], ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg,
            sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg, -sb, cb * sg, cb * cg)


@njit(cache=True, inline="always")
def _point_pose(motion: int, q: np.ndarray, C: np.ndarray, L: np.ndarray, U: np.ndarray,
                W: np.ndarray, MA: np.ndarray) -> bool:
    """IK of one pose of a point-exit robot, the frame held in local scalars.

    ``motion`` must be a compile-time constant for the branches to vanish (see
    :data:`POINT_BATCH`).

    The operations are those of :func:`~._kernels.pose_to_frame`, the point branch of
    ``_kernels.cable_one`` and ``_column`` in the same order (bit-identical results); only
    the memory traffic differs: no scratch arrays, ``p`` and ``R`` stay in registers (stores
    into the outputs would otherwise force the compiler to reload them for every cable).
    False if a length is not positive; the outputs are then undefined (the general kernel's
    ``nan`` unit vectors of a zero length are not reproduced: no branch per cable, the caller
    takes the general path).
    """
    p0, p1, p2, r00, r01, r02, r10, r11, r12, r20, r21, r22 = _frame(
        motion, q.reshape((1, q.shape[0])), 0)
    ok = True
    for i in range(C.shape[0]):
        g3, g4, g5 = C[i, 3], C[i, 4], C[i, 5]
        bw0 = r00 * g3 + r01 * g4 + r02 * g5
        bw1 = r10 * g3 + r11 * g4 + r12 * g5
        bw2 = r20 * g3 + r21 * g4 + r22 * g5
        c0 = C[i, 0] - (p0 + bw0)
        c1 = C[i, 1] - (p1 + bw1)
        c2 = C[i, 2] - (p2 + bw2)
        li = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        u0 = c0 / li  # li = 0: nan or inf (the callers compile with error_model="numpy"), and
        # False below: the caller falls back
        u1 = c1 / li
        u2 = c2 / li
        L[i] = li
        U[i, 0] = u0
        U[i, 1] = u1
        U[i, 2] = u2
        W[0, i] = u0
        W[1, i] = u1
        if motion == 1:
            W[2, i] = bw0 * u1 - bw1 * u0
        elif motion >= 2:
            W[2, i] = u2
        if motion == 3:
            W[3, i] = bw1 * u2 - bw2 * u1
            W[4, i] = bw2 * u0 - bw0 * u2
            W[5, i] = bw0 * u1 - bw1 * u0
        ok = ok & (li > 0.0)
        MA[i] = C[i, 17] * (li - C[i, 16]) / C[i, 18]
    return ok


@njit(cache=True, inline="always")
def _point_row(motion: int, Q: np.ndarray, k: int, T: np.ndarray, L: np.ndarray,
               U: np.ndarray, W: np.ndarray, MA: np.ndarray) -> int:
    """:func:`_point_pose` of row ``k`` of ``Q`` into row ``k`` of the batch outputs, with the
    constants transposed, ``T`` (19, m) (:func:`_transposed`): 1 if every length is
    positive, else 0.

    The same operations in the same order as :func:`_point_pose` (bit-identical results),
    laid out for SIMD: in the loop over the cables every load (a row of ``T``) and almost
    every store (``L``, ``MA``, the rows of ``W``) is contiguous over the cables, so the
    compiler computes four cables per instruction (packed square roots and divisions are the
    same IEEE operations as scalar ones). The unit vectors ``U`` (m, 3), interleaved, would
    stop that; they are copied from the rows of ``W`` after the loop (the planar motions,
    whose ``W`` holds no ``u_z``, store it in the loop).
    """
    p0, p1, p2, r00, r01, r02, r10, r11, r12, r20, r21, r22 = _frame(motion, Q, k)
    m = T.shape[1]
    ok = 1
    for i in range(m):
        g3, g4, g5 = T[3, i], T[4, i], T[5, i]
        bw0 = r00 * g3 + r01 * g4 + r02 * g5
        bw1 = r10 * g3 + r11 * g4 + r12 * g5
        bw2 = r20 * g3 + r21 * g4 + r22 * g5
        c0 = T[0, i] - (p0 + bw0)
        c1 = T[1, i] - (p1 + bw1)
        c2 = T[2, i] - (p2 + bw2)
        li = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        u0 = c0 / li  # li = 0: nan or inf (error_model="numpy"), and 0 below: fall back
        u1 = c1 / li
        u2 = c2 / li
        L[k, i] = li
        W[k, 0, i] = u0
        W[k, 1, i] = u1
        if motion == 1:
            W[k, 2, i] = bw0 * u1 - bw1 * u0
        elif motion >= 2:
            W[k, 2, i] = u2
        if motion == 3:
            W[k, 3, i] = bw1 * u2 - bw2 * u1
            W[k, 4, i] = bw2 * u0 - bw0 * u2
            W[k, 5, i] = bw0 * u1 - bw1 * u0
        if motion < 2:
            U[k, i, 2] = u2
        ok &= li > 0.0
        MA[k, i] = T[17, i] * (li - T[16, i]) / T[18, i]
    for i in range(m):
        U[k, i, 0] = W[k, 0, i]
        U[k, i, 1] = W[k, 1, i]
        if motion >= 2:
            U[k, i, 2] = W[k, 2, i]
    return ok


@njit(cache=True)
def _transposed(C: np.ndarray) -> np.ndarray:
    """A C-ordered copy of ``C.T`` (``np.ascontiguousarray(C.T)`` would make the transposed
    view an alias inside the parallel kernels, see :data:`POINT_BATCH`)."""
    T = np.empty((C.shape[1], C.shape[0]))
    for i in range(C.shape[0]):
        for j in range(C.shape[1]):
            T[j, i] = C[i, j]
    return T


# Point-exit batch kernels, one per motion code. The code is a literal inside each loop body
# on purpose: numba passes a closure constant (or a captured function) into a parallel loop
# body as a run-time argument, which keeps the per-cable branches and cost 20-25 % here. One
# parallel region per call (each region costs a wake-up of the thread pool); the status goes
# to a byte per pose (a reduction inside the loop costs about 10 %). The row check compares
# with precomputed padded bounds (``_row_ok``'s subtractions and finiteness test cost 6 % of
# the loop). ``error_model="numpy"``: a division by zero gives inf or nan (then a length is
# zero and the row falls back) instead of a test and a raise per division; the quotients
# are the same IEEE divisions, bit for bit.
# The loop body indexes the 2-d and 3-d arrays in place and keeps its verdicts in integers:
# then numba finds no alias in it (a row view ``L[k]`` or a boolean variable counts as one)
# and compiles the body with ``noalias`` arrays (they are distinct: the outputs are fresh),
# so that the loop over the cables in :func:`_point_row` is vectorised without run-time
# overlap checks (with them, LLVM vectorises only from 28 cables on). With the constants
# transposed this takes about a quarter off the compute per pose of the 8-cable robot.
@njit(cache=True, parallel=True, error_model="numpy")
def _point_batch_0(Q, C, B, L, U, W, MA, ok) -> None:
    T = _transposed(C)
    for k in prange(Q.shape[0]):
        ok[k] = _row_in(Q, k, B) & _point_row(0, Q, k, T, L, U, W, MA)


@njit(cache=True, parallel=True, error_model="numpy")
def _point_batch_1(Q, C, B, L, U, W, MA, ok) -> None:
    T = _transposed(C)
    for k in prange(Q.shape[0]):
        ok[k] = _row_in(Q, k, B) & _point_row(1, Q, k, T, L, U, W, MA)


@njit(cache=True, parallel=True, error_model="numpy")
def _point_batch_2(Q, C, B, L, U, W, MA, ok) -> None:
    T = _transposed(C)
    for k in prange(Q.shape[0]):
        ok[k] = _row_in(Q, k, B) & _point_row(2, Q, k, T, L, U, W, MA)


@njit(cache=True, parallel=True, error_model="numpy")
def _point_batch_3(Q, C, B, L, U, W, MA, ok) -> None:
    T = _transposed(C)
    for k in prange(Q.shape[0]):
        ok[k] = _row_in(Q, k, B) & _point_row(3, Q, k, T, L, U, W, MA)


POINT_BATCH = (_point_batch_0, _point_batch_1, _point_batch_2, _point_batch_3)


def _point_batch(motion: int) -> Callable[..., int]:
    """Validated parallel IK of a point-exit robot (IK computed for every row, invalid rows
    included: harmless, and no branch in the loop), then the status of every row."""
    kern = POINT_BATCH[motion]

    def run(Q: np.ndarray, C: np.ndarray, B: np.ndarray, L: np.ndarray, U: np.ndarray,
            W: np.ndarray, MA: np.ndarray) -> int:
        ok = np.empty(Q.shape[0], np.bool_)
        kern(Q, C, B, L, U, W, MA, ok)
        return OK if ok.all() else FALLBACK

    return run


@njit(cache=True, parallel=True)
def pulley_batch(motion: int, Q: np.ndarray, C: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                 check: bool, L: np.ndarray, U: np.ndarray, W: np.ndarray,
                 MA: np.ndarray) -> int:
    """Validated parallel IK of a robot with pulleys (any mix of exits; the general cable
    model ``_kernels.cable_one``, ``motion`` a run-time argument)."""
    N = Q.shape[0]
    m = C.shape[0]
    n_chunks = (N + BATCH_CHUNK - 1) // BATCH_CHUNK
    bad = 0
    for c in prange(n_chunks):  # validate first: a pass without stores
        bad += _n_bad(Q, lo, hi, check, c * BATCH_CHUNK, min(N, (c + 1) * BATCH_CHUNK))
    if bad:
        return FALLBACK
    for c in prange(n_chunks):
        p = np.empty(3)
        R = np.empty((3, 3))
        bw = np.empty(3)
        for k in range(c * BATCH_CHUNK, min(N, (c + 1) * BATCH_CHUNK)):
            q = Q[k]
            pose_to_frame(motion, q, p, R)
            Lk = L[k]
            Uk = U[k]
            Wk = W[k]
            for i in range(m):
                Lk[i] = cable_one(C, i, p, R, Uk[i], bw)
                _column(motion, Uk[i], bw, Wk, i)
            if not _motor_angles(C, Lk, MA[k]):
                bad += 1
    return OK if bad == 0 else FALLBACK


@cache
def batch_kernel(motion: int, point: bool) -> Callable[..., int]:
    """The parallel IK batch kernel of a motion code (0-3) and exit model (compiled on first
    use, cached on disk): ``kernel(Q, C, lo, hi, check, B, L, U, W, MA) -> status`` with
    ``B`` :func:`padded_bounds` of ``lo``, ``hi``, ``check`` (the point-exit kernels use
    ``B``, the pulley kernel the others)."""
    if point:
        run = _point_batch(motion)
        return lambda Q, C, lo, hi, check, B, L, U, W, MA: run(Q, C, B, L, U, W, MA)
    return lambda Q, C, lo, hi, check, B, L, U, W, MA: pulley_batch(motion, Q, C, lo, hi,
                                                                    check, L, U, W, MA)


@njit(cache=True)
def fk_one(motion: int, lengths: np.ndarray, guess: np.ndarray, geom: np.ndarray,
           lo: np.ndarray, hi: np.ndarray, max_iter: int, tol: float, q: np.ndarray
           ) -> tuple[int, int, float, bool, bool]:
    """Validated warm-started FK of one length set (:func:`fk_lm_into`), bounds test included.

    Parameters
    ----------
    lengths : (m,) cable lengths (m); must be finite and positive. guess : (n,) finite.
    q : (n,) out, the solution (canonical angles).

    Returns
    -------
    status, iterations, largest residual (m), stationary, in bounds; status :data:`OK`, or
    :data:`FALLBACK` for invalid lengths or guess (nothing computed).

    Notes
    -----
    The bounds test is that of ``forward._in_bounds_kernel``: every component within
    ``[lo, hi]`` widened by ``1e-9 (1 + |hi - lo|)``.
    """
    n = q.shape[0]
    for i in range(lengths.shape[0]):
        if not (lengths[i] > 0.0 and lengths[i] < np.inf):
            return FALLBACK, 0, 0.0, False, False
    for a in range(n):
        if not np.isfinite(guess[a]):
            return FALLBACK, 0, 0.0, False, False
        q[a] = guess[a]
    ws = np.empty(_fk_ws_size(n, geom.shape[0]))
    it, r, s = fk_lm_into(motion, lengths, geom, q, max_iter, tol, ws)
    inside = True
    for a in range(n):
        slack = 1e-9 * (1.0 + abs(hi[a] - lo[a]))
        if not (lo[a] - slack <= q[a] <= hi[a] + slack):
            inside = False
            break
    return OK, it, r, s, inside


__all__ = ["CONST_COLS", "FALLBACK", "OK", "batch_kernel", "fk_one", "ik_one",
           "ik_serial_checked", "pack_constants", "padded_bounds"]
