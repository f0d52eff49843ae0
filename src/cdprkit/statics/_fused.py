"""Fused kernels behind :func:`cdprkit.statics.solve` and :func:`~cdprkit.statics.distribute`.

One compiled call does what the public functions did in several NumPy steps: the closed form
(plain or improved, :func:`cdprkit.statics._kernels.icf_into`), the wrench residual
``|W t + w|`` and, for :func:`distribute_cf`, the pose check, the structure matrix and the
platform weight before it. The arithmetic is that of the general path operation by operation
(the same kernels), so the tensions are bit-identical to it; the residual and ``|w|`` are
computed here for both paths (:func:`residual_norms`). A status other than :data:`OK` sends
the caller to the general path, which raises the usual error.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from ..kinematics._fused import CONST_COLS, _pose_ok
from ..kinematics._kernels import ik_into
from ._kernels import RANK_DEFICIENT, _closed_form_core, gravity_wrench_into

OK = 0
FALLBACK = 1
INFEASIBLE = 2  # solve_cf: computed, not feasible
RESIDUAL_TOL = 1e-9  # relative to 1 + |w| (cdprkit.statics.tensions.RESIDUAL_TOL)


@njit(cache=True, inline="always")
def _norms(W: np.ndarray, t: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    n, m = W.shape
    r2 = 0.0
    w2 = 0.0
    for a in range(n):
        s = 0.0
        for i in range(m):
            s += W[a, i] * t[i]
        s += w[a]
        r2 += s * s
        w2 += w[a] * w[a]
    return np.sqrt(r2), np.sqrt(w2)


@njit(cache=True)
def residual_norms(W: np.ndarray, t: np.ndarray, w: np.ndarray) -> tuple[float, float]:
    """``(|W t + w|, |w|)``, Euclidean norms (summed in index order).

    Parameters
    ----------
    W : (n, m) structure matrix; t : (m,) tensions (N); w : (n,) external wrench (N, N m).
    """
    return _norms(W, t, w)


@njit(cache=True, inline="always")
def _solve(W: np.ndarray, w: np.ndarray, t_min: np.ndarray, t_max: np.ndarray,
           improved: bool, t: np.ndarray) -> tuple[int, int, float, float]:
    n, m = W.shape
    f = np.empty(n)
    for a in range(n):
        f[a] = -w[a]
    ws = np.empty(n * n + 3 * n + 2 * m)  # icf_workspace_size(n, m)
    code = _closed_form_core(W, f, t_min, t_max, t, ws, m - n if improved else 0)
    if code == RANK_DEFICIENT:
        return FALLBACK, code, 0.0, 0.0
    r, wn = _norms(W, t, w)
    return OK, code, r, wn


#: ``solve_cf``'s only signature: float64 arrays in C order (the fast path's contract; any other
#: input raises ``TypeError`` in the dispatcher instead of compiling a new specialisation)
_SOLVE_SIG = ("Tuple((int64, int64, float64, float64))(float64[:, ::1], float64[::1], "
              "float64[::1], float64[::1], boolean, float64[::1])")


def _solve_cf(W: np.ndarray, w: np.ndarray, t_min: np.ndarray, t_max: np.ndarray,
              improved: bool, t: np.ndarray) -> tuple[int, int, float, float]:
    """(Improved) closed form for ``W t + w = 0`` and its residual, one call, shapes checked.

    Compiled for :data:`_SOLVE_SIG` only, on first use, as ``solve_cf`` of this module (a
    signature given to ``njit`` compiles when the module is imported, which would cost every
    ``import cdprkit.statics`` the start-up of LLVM, about 0.2 s).

    Parameters
    ----------
    W : (n, m), m > n; w : (n,) external wrench (N, N m); t_min, t_max : (m,) bounds (N).
    improved : improved closed form (else the plain one). t : (m,) out, tensions (N).

    Returns
    -------
    status: :data:`OK` (feasible: code 0 and ``|W t + w| <= RESIDUAL_TOL (1 + |w|)``, the test
    of :func:`cdprkit.statics.tensions._result`), :data:`INFEASIBLE` (computed, not feasible),
    or :data:`FALLBACK` for shapes other than the above or a rank-deficient ``W``; the closed
    form's code (0 feasible, 1 infeasible), ``|W t + w|`` and ``|w|``.
    """
    n, m = W.shape
    if (m < n + 1 or w.shape[0] != n or t_min.shape[0] != m or t_max.shape[0] != m
            or t.shape[0] != m):
        return FALLBACK, 0, 0.0, 0.0
    st, code, r, wn = _solve(W, w, t_min, t_max, improved, t)
    if st == OK and not (code == 0 and r <= RESIDUAL_TOL * (1.0 + wn)):
        st = INFEASIBLE  # the caller builds the infeasible result
    return st, code, r, wn


def __getattr__(name: str) -> object:
    """``solve_cf``: :func:`_solve_cf` compiled for its one signature on first access (then a
    plain module attribute: no cost on later look-ups)."""
    if name == "solve_cf":
        fn = njit(_SOLVE_SIG, cache=True)(_solve_cf)
        globals()["solve_cf"] = fn
        return fn
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def pack_statics(t_min: np.ndarray, t_max: np.ndarray, mass: float, com: np.ndarray,
                 g: np.ndarray) -> np.ndarray:
    """``S`` of :func:`distribute_cf`: ``[t_min (m), t_max (m), mass, com (3), g (3)]``."""
    return np.concatenate([np.asarray(t_min, float), np.asarray(t_max, float), [float(mass)],
                           np.asarray(com, float), np.asarray(g, float)])


@njit(cache=True)
def distribute_cf(motion: int, q: np.ndarray, K: np.ndarray, check: bool, S: np.ndarray,
                  gravity: bool, improved: bool, t: np.ndarray, w: np.ndarray
                  ) -> tuple[int, int, float, float]:
    """Tensions of a robot at one pose: pose check, ``W``, weight, closed form, residual.

    Parameters
    ----------
    motion, q, K, check : as :func:`cdprkit.kinematics._fused.ik_one` (``K`` the packed pose
        bounds and per-cable constants).
    S : (2 m + 7,) :func:`pack_statics`: tension bounds (N), mass (kg), com (3,) (m, platform
        frame), g (3,) (m/s^2): the platform's weight, added when ``gravity``.
    improved : improved closed form (else plain). t : (m,) out, tensions (N).
    w : (n,) out, the balanced external wrench ``0 + w_g`` (as the general path's
        ``zeros + gravity_wrench``).

    Returns
    -------
    as :func:`solve_cf`; :data:`FALLBACK` also for an invalid or singular pose.
    """
    n = q.shape[0]
    m = t.shape[0]
    lo = K[:n]
    hi = K[n:2 * n]
    C = K[2 * n:].reshape((m, CONST_COLS))
    t_min = S[:m]
    t_max = S[m:2 * m]
    if not _pose_ok(q, lo, hi, check):
        return FALLBACK, 0, 0.0, 0.0
    L = np.empty(m)
    U = np.empty((m, 3))
    W = np.empty((n, m))
    p = np.empty(3)
    R = np.empty((3, 3))
    bw = np.empty(3)
    ik_into(motion, q, C, L, U, W, p, R, bw)  # leaves the platform rotation in R
    for i in range(m):
        if not L[i] > 0.0:
            return FALLBACK, 0, 0.0, 0.0
    if gravity:
        gw = np.empty(n)
        gravity_wrench_into(motion, R, S[2 * m], S[2 * m + 1:2 * m + 4], S[2 * m + 4:2 * m + 7],
                            gw)
        for a in range(n):
            w[a] = 0.0 + gw[a]
    else:
        for a in range(n):
            w[a] = 0.0
    return _solve(W, w, t_min, t_max, improved, t)
