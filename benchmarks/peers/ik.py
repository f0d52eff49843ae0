"""IK peers for a spatial rigid platform with point exits: one-pose NumPy, one-pose numba,
batched numba ``prange``. Outputs are those of ``cdprkit.ik``: lengths (m), unit vectors
``u_i`` (attachment towards anchor), ``W = [u; (R b) x u]`` and motor angles
``gear * (L - L_home) / r_drum``.

The numba peers compile with ``error_model="numpy"`` (a division by zero gives inf or nan
instead of a test and a raise per division), as cdprkit's specialised kernels do: the same
IEEE quotients, without the zero test.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


def numpy_ik_one(q: np.ndarray, A: np.ndarray, B: np.ndarray, home: np.ndarray,
                 gear: np.ndarray, drum: np.ndarray
                 ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """One pose in NumPy, written for one pose (scalar trigonometry, (m, 3) arrays)."""
    ca, sa = math.cos(q[3]), math.sin(q[3])
    cb, sb = math.cos(q[4]), math.sin(q[4])
    cg, sg = math.cos(q[5]), math.sin(q[5])
    R = np.array([[ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg],
                  [sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg],
                  [-sb, cb * sg, cb * cg]])
    bw = B @ R.T
    c = A - q[:3] - bw
    L = np.sqrt(np.einsum("ij,ij->i", c, c))
    U = c / L[:, None]
    W = np.concatenate((U.T, np.cross(bw, U).T))
    return L, U, W, gear * (L - home) / drum


@njit(cache=True, inline="always")
def _pose(q: np.ndarray, A: np.ndarray, B: np.ndarray, home: np.ndarray, gear: np.ndarray,
          drum: np.ndarray, L: np.ndarray, U: np.ndarray, W: np.ndarray,
          MA: np.ndarray) -> None:
    ca, sa = np.cos(q[3]), np.sin(q[3])
    cb, sb = np.cos(q[4]), np.sin(q[4])
    cg, sg = np.cos(q[5]), np.sin(q[5])
    r00, r01, r02 = ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg
    r10, r11, r12 = sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg
    r20, r21, r22 = -sb, cb * sg, cb * cg
    for i in range(A.shape[0]):
        bx = r00 * B[i, 0] + r01 * B[i, 1] + r02 * B[i, 2]
        by = r10 * B[i, 0] + r11 * B[i, 1] + r12 * B[i, 2]
        bz = r20 * B[i, 0] + r21 * B[i, 1] + r22 * B[i, 2]
        cx = A[i, 0] - q[0] - bx
        cy = A[i, 1] - q[1] - by
        cz = A[i, 2] - q[2] - bz
        li = np.sqrt(cx * cx + cy * cy + cz * cz)
        ux, uy, uz = cx / li, cy / li, cz / li
        L[i] = li
        U[i, 0] = ux
        U[i, 1] = uy
        U[i, 2] = uz
        W[0, i] = ux
        W[1, i] = uy
        W[2, i] = uz
        W[3, i] = by * uz - bz * uy
        W[4, i] = bz * ux - bx * uz
        W[5, i] = bx * uy - by * ux
        MA[i] = gear[i] * (li - home[i]) / drum[i]


@njit(cache=True, error_model="numpy")
def numba_ik_one(q, A, B, home, gear, drum, L, U, W, MA) -> None:
    """One pose into preallocated outputs (the fastest a one-pose numba function gets)."""
    _pose(q, A, B, home, gear, drum, L, U, W, MA)


@njit(cache=True, parallel=True, error_model="numpy")
def _batch(Q, A, B, home, gear, drum, L, U, W, MA) -> None:
    for k in prange(Q.shape[0]):
        _pose(Q[k], A, B, home, gear, drum, L[k], U[k], W[k], MA[k])


def numba_ik_batch(Q: np.ndarray, A: np.ndarray, B: np.ndarray, home: np.ndarray,
                   gear: np.ndarray, drum: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """N poses (N, 6), parallel over poses (numba ``prange``); allocates its outputs."""
    N, m = Q.shape[0], A.shape[0]
    L, U, W, MA = np.empty((N, m)), np.empty((N, m, 3)), np.empty((N, 6, m)), np.empty((N, m))
    _batch(Q, A, B, home, gear, drum, L, U, W, MA)
    return L, U, W, MA
