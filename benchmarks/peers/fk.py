"""FK peers for a spatial rigid platform with point exits: a hand-written numba
Levenberg-Marquardt, and residual/Jacobian pairs (NumPy and numba) for
``scipy.optimize.least_squares``.

Residual ``r(q) = L(q) - L_measured``; Jacobian ``dL/dq = -[u^T, ((R b) x u)^T E(alpha, beta)]``
per cable with ``E`` the Z-Y-X Euler-rate map (``omega = E [alpha', beta', gamma']``).

The numba functions compile with ``error_model="numpy"`` (no zero test and raise per
division; the same IEEE quotients), as a numba user who tunes a kernel writes them.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit


@njit(cache=True, error_model="numpy")
def numba_residual_jac(q: np.ndarray, A: np.ndarray, B: np.ndarray, Lm: np.ndarray,
                       r: np.ndarray, J: np.ndarray) -> None:
    """``r`` (m,) and ``J`` (m, 6) at pose ``q`` (point exits, Z-Y-X Euler)."""
    ca, sa = np.cos(q[3]), np.sin(q[3])
    cb, sb = np.cos(q[4]), np.sin(q[4])
    cg, sg = np.cos(q[5]), np.sin(q[5])
    r00, r01, r02 = ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg
    r10, r11, r12 = sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg
    r20, r21, r22 = -sb, cb * sg, cb * cg
    # columns of E: d omega / d (alpha, beta, gamma) = (0, 0, 1), (-sa, ca, 0), (ca cb, sa cb, -sb)
    for i in range(A.shape[0]):
        bx = r00 * B[i, 0] + r01 * B[i, 1] + r02 * B[i, 2]
        by = r10 * B[i, 0] + r11 * B[i, 1] + r12 * B[i, 2]
        bz = r20 * B[i, 0] + r21 * B[i, 1] + r22 * B[i, 2]
        cx = A[i, 0] - q[0] - bx
        cy = A[i, 1] - q[1] - by
        cz = A[i, 2] - q[2] - bz
        li = np.sqrt(cx * cx + cy * cy + cz * cz)
        ux, uy, uz = cx / li, cy / li, cz / li
        mx, my, mz = by * uz - bz * uy, bz * ux - bx * uz, bx * uy - by * ux
        r[i] = li - Lm[i]
        J[i, 0] = -ux
        J[i, 1] = -uy
        J[i, 2] = -uz
        J[i, 3] = -mz
        J[i, 4] = -(-sa * mx + ca * my)
        J[i, 5] = -(ca * cb * mx + sa * cb * my - sb * mz)


@njit(cache=True, error_model="numpy")
def numba_lm(Lm: np.ndarray, q0: np.ndarray, A: np.ndarray, B: np.ndarray, max_iter: int,
             tol: float) -> tuple[np.ndarray, int, float]:
    """Levenberg-Marquardt (Marquardt's diagonal scaling), warm started at ``q0``.

    Stops when the largest length residual is below ``tol`` (m). Returns (pose, iterations,
    largest residual).
    """
    m, n = A.shape[0], 6
    q = q0.copy()
    r = np.empty(m)
    J = np.empty((m, n))
    rt = np.empty(m)
    Jt = np.empty((m, n))
    numba_residual_jac(q, A, B, Lm, r, J)
    cost = np.dot(r, r)
    lam = 1e-3
    it = 0
    while it < max_iter and np.max(np.abs(r)) > tol:
        it += 1
        JTJ = J.T @ J
        g = J.T @ r
        accepted = False
        while lam < 1e12:
            M = JTJ.copy()
            for a in range(n):
                M[a, a] += lam * JTJ[a, a]
            dq = np.linalg.solve(M, -g)
            qt = q + dq
            numba_residual_jac(qt, A, B, Lm, rt, Jt)
            ct = np.dot(rt, rt)
            if ct < cost:
                q, r, J, rt, Jt = qt, rt, Jt, r, J
                cost = ct
                lam = max(lam * 0.1, 1e-12)
                accepted = True
                break
            lam *= 10.0
        if not accepted:
            break
    return q, it, np.max(np.abs(r))


def numpy_residual(q: np.ndarray, A: np.ndarray, B: np.ndarray, Lm: np.ndarray) -> np.ndarray:
    """Length residual in NumPy, written for one pose."""
    ca, sa = math.cos(q[3]), math.sin(q[3])
    cb, sb = math.cos(q[4]), math.sin(q[4])
    cg, sg = math.cos(q[5]), math.sin(q[5])
    R = np.array([[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
                  [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
                  [-sb, cb * sg, cb * cg]])
    c = A - q[:3] - B @ R.T
    return np.sqrt(np.einsum("ij,ij->i", c, c)) - Lm


def numpy_jac(q: np.ndarray, A: np.ndarray, B: np.ndarray, Lm: np.ndarray) -> np.ndarray:
    """``dL/dq`` (m, 6) in NumPy."""
    ca, sa = math.cos(q[3]), math.sin(q[3])
    cb, sb = math.cos(q[4]), math.sin(q[4])
    cg, sg = math.cos(q[5]), math.sin(q[5])
    R = np.array([[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
                  [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
                  [-sb, cb * sg, cb * cg]])
    bw = B @ R.T
    c = A - q[:3] - bw
    U = c / np.sqrt(np.einsum("ij,ij->i", c, c))[:, None]
    E = np.array([[0.0, -sa, ca * cb], [0.0, ca, sa * cb], [1.0, 0.0, -sb]])
    return -np.hstack((U, np.cross(bw, U) @ E))


def numba_fun_jac(A: np.ndarray, B: np.ndarray, Lm: np.ndarray):
    """``(fun, jac)`` for ``least_squares`` from the compiled :func:`numba_residual_jac`."""
    m = A.shape[0]

    def fun(q: np.ndarray) -> np.ndarray:
        r = np.empty(m)
        numba_residual_jac(q, A, B, Lm, r, np.empty((m, 6)))
        return r

    def jac(q: np.ndarray) -> np.ndarray:
        J = np.empty((m, 6))
        numba_residual_jac(q, A, B, Lm, np.empty(m), J)
        return J

    return fun, jac
