"""A hand-written numba EKF step, the way one writes it with numpy inside ``@njit``.

Same model as cdprkit (seed 001's Euler model and its Jacobian, called as functions), the
textbook equations with ``@`` and ``np.linalg.inv`` (allocating temporaries), Joseph form.

The numba functions compile with ``error_model="numpy"`` (no zero test and raise per
division; the same IEEE quotients), as a numba user who tunes a kernel writes them.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from cdprkit.dynamics.underactuated import euler_step_into, jacobian_into


@njit(error_model="numpy")
def ekf_step_numpy(x, P, u, z, Te, mv, Q, R):
    """One predict + update; returns the new ``(x, P)`` (fresh arrays)."""
    n = x.shape[0]
    M = z.shape[0]
    F = np.zeros((n, n))
    scratch = np.zeros(1)
    jacobian_into(x, u, Te, mv, F, scratch)
    xp = np.zeros(n)
    euler_step_into(x, u, Te, mv, xp, scratch)
    Pp = F @ P @ F.T + Q
    H = np.eye(M, n)
    S = H @ Pp @ H.T + R
    K = Pp @ H.T @ np.linalg.inv(S)
    xn = xp + K @ (z - xp[:M])
    IKH = np.eye(n) - K @ H
    Pn = IKH @ Pp @ IKH.T + K @ R @ K.T
    return xn, Pn


@njit(error_model="numpy")
def loop_numpy(N, x, P, u, Z, Te, mv, Q, R):
    for k in range(N):
        x, P = ekf_step_numpy(x, P, u, Z[k % Z.shape[0]], Te, mv, Q, R)
    return x, P
