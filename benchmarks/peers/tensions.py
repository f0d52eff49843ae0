"""Tension-distribution peers: the improved closed form (Pott 2013) in NumPy with
``np.linalg.solve`` and in numba, direct ``daqp`` and ``quadprog`` QPs, and a fused numba
"structure matrix + weight + closed form" for one pose of a spatial rigid robot.

Closed form: ``t = t_m + W_F^T (W_F W_F^T)^{-1} (f - W_F t_m)`` on the free cables F, the
worst violating cable clamped at its bound and the rest re-solved, at most ``m - n`` times;
``f = -w`` is the wrench the cables must produce.

The numba functions compile with ``error_model="numpy"`` (no zero test and raise per
division; the same IEEE quotients), as a numba user who tunes a kernel writes them.
"""

from __future__ import annotations

import numpy as np
from numba import njit


def numpy_icf(W: np.ndarray, f: np.ndarray, lo: np.ndarray, hi: np.ndarray
              ) -> tuple[np.ndarray, bool]:
    """Improved closed form in NumPy (one ``np.linalg.solve`` per pass)."""
    n, m = W.shape
    tm = 0.5 * (lo + hi)
    t = tm.copy()
    free = np.ones(m, bool)
    fr = f.copy()
    for _ in range(m - n + 1):
        Wf = W[:, free]
        t[free] = tm[free] + Wf.T @ np.linalg.solve(Wf @ Wf.T, fr - Wf @ tm[free])
        viol = np.where(free, np.maximum(lo - t, t - hi), 0.0)
        i = int(np.argmax(viol))
        if viol[i] <= 0:
            return t, True
        if free.sum() <= n:
            return t, False
        t[i] = lo[i] if t[i] < lo[i] else hi[i]
        free[i] = False
        fr = fr - W[:, i] * t[i]
    return t, False


@njit(cache=True, error_model="numpy")
def numba_icf(W: np.ndarray, f: np.ndarray, lo: np.ndarray, hi: np.ndarray,
              t: np.ndarray) -> bool:
    """Improved closed form in numba (``np.linalg.solve`` for the n x n system)."""
    n, m = W.shape
    free = np.ones(m, np.bool_)
    fr = f.copy()
    tm = 0.5 * (lo + hi)
    t[:] = tm
    A = np.empty((n, n))
    rhs = np.empty(n)
    for _ in range(m - n + 1):
        for a in range(n):
            s = fr[a]
            for i in range(m):
                if free[i]:
                    s -= W[a, i] * tm[i]
            rhs[a] = s
            for b in range(n):
                s = 0.0
                for i in range(m):
                    if free[i]:
                        s += W[a, i] * W[b, i]
                A[a, b] = s
        y = np.linalg.solve(A, rhs)
        worst, wv = -1, 0.0
        for i in range(m):
            if free[i]:
                s = tm[i]
                for a in range(n):
                    s += W[a, i] * y[a]
                t[i] = s
                v = max(lo[i] - s, s - hi[i])
                if v > wv:
                    worst, wv = i, v
        if worst < 0:
            return True
        nfree = 0
        for i in range(m):
            nfree += free[i]
        if nfree <= n:
            return False
        t[worst] = lo[worst] if t[worst] < lo[worst] else hi[worst]
        free[worst] = False
        for a in range(n):
            fr[a] -= W[a, worst] * t[worst]
    return False


@njit(cache=True, error_model="numpy")
def numba_structure_and_weight(q: np.ndarray, A: np.ndarray, B: np.ndarray, mass: float,
                               com: np.ndarray, g: np.ndarray, W: np.ndarray,
                               f: np.ndarray) -> None:
    """``W`` (6, m) and ``f = -w_g`` (6,) at pose ``q`` (spatial rigid, point exits)."""
    m = A.shape[0]
    ca, sa = np.cos(q[3]), np.sin(q[3])
    cb, sb = np.cos(q[4]), np.sin(q[4])
    cg, sg = np.cos(q[5]), np.sin(q[5])
    R = np.array([[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
                  [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
                  [-sb, cb * sg, cb * cg]])
    for i in range(m):
        bw = R @ B[i]
        c = A[i] - q[:3] - bw
        u = c / np.sqrt(np.dot(c, c))
        W[:3, i] = u
        W[3:, i] = np.cross(bw, u)
    F = mass * g
    rc = R @ com
    f[:3] = -F
    f[3:] = -np.cross(rc, F)


@njit(cache=True, error_model="numpy")
def numba_distribute(q: np.ndarray, A: np.ndarray, B: np.ndarray, mass: float,
                     com: np.ndarray, g: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                     t: np.ndarray) -> bool:
    """One pose of a spatial rigid point-exit robot: ``W``, the weight, the closed form."""
    W = np.empty((6, A.shape[0]))
    f = np.empty(6)
    numba_structure_and_weight(q, A, B, mass, com, g, W, f)
    return numba_icf(W, f, lo, hi, t)


@njit(cache=True, error_model="numpy")
def numba_icf_loop(W: np.ndarray, F: np.ndarray, lo: np.ndarray, hi: np.ndarray,
                   T: np.ndarray) -> int:
    """:func:`numba_icf` over K poses inside compiled code; returns the infeasible count."""
    bad = 0
    for k in range(W.shape[0]):
        bad += not numba_icf(W[k], F[k], lo, hi, T[k])
    return bad


class DaqpQP:
    """``min |t - t_m|^2`` s.t. ``W t = f``, ``lo <= t <= hi`` with ``daqp.solve`` called
    directly; every array but ``f`` built once."""

    def __init__(self, W: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        import daqp

        n, m = W.shape
        self.solve_ = daqp.solve
        self.H = np.eye(m)
        self.c = -0.5 * (lo + hi)
        self.W = np.ascontiguousarray(W)
        self.bu = np.concatenate([hi, np.zeros(n)])
        self.bl = np.concatenate([lo, np.zeros(n)])
        self.sense = np.concatenate([np.zeros(m, np.int32), np.full(n, 5, np.int32)])
        self.m = m

    def __call__(self, f: np.ndarray, W: np.ndarray | None = None) -> np.ndarray:
        m = self.m
        self.bu[m:] = f
        self.bl[m:] = f
        x, _, flag, _ = self.solve_(self.H, self.c, self.W if W is None else W, self.bu,
                                    self.bl, self.sense)
        assert flag >= 1
        return x


class QuadprogQP:
    """The same QP with ``quadprog.solve_qp`` (Goldfarb-Idnani); ``C = [W^T, I, -I]``."""

    def __init__(self, W: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> None:
        import quadprog

        n, m = W.shape
        self.solve_ = quadprog.solve_qp
        self.G = np.eye(m)
        self.a = 0.5 * (lo + hi)
        self.C = np.ascontiguousarray(np.hstack([W.T, np.eye(m), -np.eye(m)]))
        self.b = np.concatenate([np.zeros(n), lo, -hi])
        self.n = n

    def __call__(self, f: np.ndarray) -> np.ndarray:
        self.b[:self.n] = f
        return self.solve_(self.G, self.a, self.C, self.b, self.n)[0]
