"""Z-Y-X Euler angles, rotation matrices and the Euler-rate map (compiled).

Convention of the seeds (seed 002 eq. 4): ``R = Rz(alpha) @ Ry(beta) @ Rx(gamma)``; a planar
rigid platform rotates by ``phi`` about z. The angular velocity in the world frame is
``omega = E(alpha, beta) @ [alpha_dot, beta_dot, gamma_dot]`` with
``E = [[0, -sin a, cos a cos b], [0, cos a, sin a cos b], [1, 0, -sin b]]``.
"""

from __future__ import annotations

import numpy as np
from numba import njit


@njit(cache=True, inline="always")
def rot_zyx_into(alpha: float, beta: float, gamma: float, R: np.ndarray) -> None:
    """Write ``Rz(alpha) Ry(beta) Rx(gamma)`` into ``R`` (3, 3); allocation-free."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    cb, sb = np.cos(beta), np.sin(beta)
    cg, sg = np.cos(gamma), np.sin(gamma)
    R[0, 0] = ca * cb
    R[0, 1] = ca * sb * sg - sa * cg
    R[0, 2] = ca * sb * cg + sa * sg
    R[1, 0] = sa * cb
    R[1, 1] = sa * sb * sg + ca * cg
    R[1, 2] = sa * sb * cg - ca * sg
    R[2, 0] = -sb
    R[2, 1] = cb * sg
    R[2, 2] = cb * cg


@njit(cache=True, inline="always")
def euler_rate_into(alpha: float, beta: float, E: np.ndarray) -> None:
    """Write the map from Z-Y-X Euler rates to world angular velocity into ``E`` (3, 3)."""
    ca, sa = np.cos(alpha), np.sin(alpha)
    cb, sb = np.cos(beta), np.sin(beta)
    E[0, 0] = 0.0
    E[0, 1] = -sa
    E[0, 2] = ca * cb
    E[1, 0] = 0.0
    E[1, 1] = ca
    E[1, 2] = sa * cb
    E[2, 0] = 1.0
    E[2, 1] = 0.0
    E[2, 2] = -sb


def rot_zyx(angles: np.ndarray) -> np.ndarray:
    """Rotation matrices from Z-Y-X Euler angles.

    Parameters
    ----------
    angles : array (..., 3), rad
        ``(alpha, beta, gamma)``.

    Returns
    -------
    R : array (..., 3, 3)
    """
    a = np.asarray(angles, float)
    out = np.empty(a.shape[:-1] + (3, 3))
    flat_a, flat_o = a.reshape(-1, 3), out.reshape(-1, 3, 3)
    for k in range(flat_a.shape[0]):
        rot_zyx_into(flat_a[k, 0], flat_a[k, 1], flat_a[k, 2], flat_o[k])
    return out


def euler_zyx_from_matrix(R: np.ndarray) -> np.ndarray:
    """Z-Y-X Euler angles (..., 3) of rotation matrices (..., 3, 3); beta in [-pi/2, pi/2]."""
    R = np.asarray(R, float)
    alpha = np.arctan2(R[..., 1, 0], R[..., 0, 0])
    beta = np.arcsin(np.clip(-R[..., 2, 0], -1.0, 1.0))
    gamma = np.arctan2(R[..., 2, 1], R[..., 2, 2])
    return np.stack([alpha, beta, gamma], axis=-1)


def euler_rate_matrix(angles: np.ndarray) -> np.ndarray:
    """``E`` (..., 3, 3) with ``omega = E @ euler_rates`` for Z-Y-X angles (..., 3)."""
    a = np.asarray(angles, float)
    out = np.empty(a.shape[:-1] + (3, 3))
    flat_a, flat_o = a.reshape(-1, 3), out.reshape(-1, 3, 3)
    for k in range(flat_a.shape[0]):
        euler_rate_into(flat_a[k, 0], flat_a[k, 1], flat_o[k])
    return out
