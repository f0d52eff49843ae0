"""Plain-NumPy reference kinematics, written independently of ``cdprkit.kinematics._kernels``.

Nothing here imports the kernels: rotations are built as products of elementary matrices,
the structure matrix with ``np.cross``, and the swivel pulley from the geometry below.

Swivel pulley (derived here)
----------------------------
The cable comes from the winch along the swivel axis ``z`` and reaches the pulley at the
exit point ``a``. The pulley turns about the line through ``a`` along ``z`` so that its plane
contains the platform attachment ``B``; in that plane use 2-D coordinates ``(s, t)`` along
the radial unit vector ``e`` (the direction of ``B - a`` projected normal to ``z``) and
along ``z``. The pulley is the circle of radius ``r`` about ``M = (r, 0)``; ``a = (0, 0)`` is
its point at polar angle ``pi`` (seen from ``M``), where the tangent is ``z``.

A point of the circle at polar angle ``theta`` is ``M + r (cos theta, sin theta)``; moving
along ``+t`` at ``a`` means ``theta`` decreases, so the cable is on the circle for ``theta``
going from ``pi`` down to the angle ``theta_c`` of the tangent point ``C`` and then leaves it
along its direction of travel ``(sin theta_c, -cos theta_c)``. The two tangents from ``B``
touch the circle at ``phi_B +- acos(r / |B - M|)``, ``phi_B`` the polar angle of ``B - M``;
the right one is the one whose direction of travel points at ``B``. The wrapped angle is
``pi - theta_c`` in ``[0, 2 pi)``, the free length ``|B - C| = sqrt(|B - M|^2 - r^2)`` and
the length ``L = r * wrap + |B - C|``. ``u = (C - B) / |C - B|``.
"""

from __future__ import annotations

import numpy as np


def rz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[c, -s, 0.0], [s, c, 0.0], [0.0, 0.0, 1.0]])


def ry(b: float) -> np.ndarray:
    c, s = np.cos(b), np.sin(b)
    return np.array([[c, 0.0, s], [0.0, 1.0, 0.0], [-s, 0.0, c]])


def rx(g: float) -> np.ndarray:
    c, s = np.cos(g), np.sin(g)
    return np.array([[1.0, 0.0, 0.0], [0.0, c, -s], [0.0, s, c]])


def _drz(a: float) -> np.ndarray:
    c, s = np.cos(a), np.sin(a)
    return np.array([[-s, -c, 0.0], [c, -s, 0.0], [0.0, 0.0, 0.0]])


def _dry(b: float) -> np.ndarray:
    c, s = np.cos(b), np.sin(b)
    return np.array([[-s, 0.0, c], [0.0, 0.0, 0.0], [-c, 0.0, -s]])


def _drx(g: float) -> np.ndarray:
    c, s = np.cos(g), np.sin(g)
    return np.array([[0.0, 0.0, 0.0], [0.0, -s, -c], [0.0, c, -s]])


def frame(motion: str, q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Platform origin (3,) and rotation (3, 3) of pose ``q``."""
    q = np.asarray(q, float)
    p = np.zeros(3)
    if motion == "planar_point":
        p[:2] = q
        return p, np.eye(3)
    if motion == "planar_rigid":
        p[:2] = q[:2]
        return p, rz(q[2])
    if motion == "spatial_point":
        return q.copy(), np.eye(3)
    return q[:3].copy(), rz(q[3]) @ ry(q[4]) @ rx(q[5])


def rate_map(motion: str, q: np.ndarray) -> np.ndarray:
    """``G`` with twist = G @ q_dot, from omega^ = R_dot R^T (Z-Y-X Euler angles)."""
    n = len(q)
    G = np.eye(n)
    if motion != "spatial_rigid":
        return G
    a, b, g = q[3:]
    R = rz(a) @ ry(b) @ rx(g)
    parts = [_drz(a) @ ry(b) @ rx(g), rz(a) @ _dry(b) @ rx(g), rz(a) @ ry(b) @ _drx(g)]
    for k, dR in enumerate(parts):
        S = dR @ R.T
        G[3:, 3 + k] = [S[2, 1], S[0, 2], S[1, 0]]
    return G


def pulley_cable(a: np.ndarray, B: np.ndarray, r: float,
                 frame_rows: np.ndarray) -> tuple[float, np.ndarray, float, float]:
    """Length, unit vector u (B -> tangent point), wrap angle and free length of one cable.

    ``frame_rows`` (3, 3): rows x (reference), y, z (swivel axis) of the pulley.
    """
    z = frame_rows[2]
    d = B - a
    d_perp = d - (d @ z) * z
    e = d_perp / np.linalg.norm(d_perp)
    s_b, t_b = d @ e, d @ z
    Ms, Mt = r, 0.0
    rho = np.hypot(s_b - Ms, t_b - Mt)
    if rho <= r:
        raise ValueError("attachment inside the pulley")
    phi_b = np.arctan2(t_b - Mt, s_b - Ms)
    free = np.sqrt(rho**2 - r**2)
    best = None
    for theta in (phi_b + np.arccos(r / rho), phi_b - np.arccos(r / rho)):
        Cs, Ct = Ms + r * np.cos(theta), Mt + r * np.sin(theta)
        travel = np.array([np.sin(theta), -np.cos(theta)])
        if travel @ np.array([s_b - Cs, t_b - Ct]) > 0:
            best = (theta, Cs, Ct)
    assert best is not None
    theta, Cs, Ct = best
    wrap = np.mod(np.pi - theta, 2 * np.pi)
    C = a + Cs * e + Ct * z
    u = (C - B) / np.linalg.norm(C - B)
    return r * wrap + free, u, wrap, free


def ik(robot, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Lengths (m,), unit vectors (m, 3), structure matrix (n, m) of one pose."""
    return ik_frame(robot, *frame(robot.motion.value, q))


def ik_frame(robot, p: np.ndarray, R: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Same as :func:`ik` for a platform frame given as origin ``p`` and rotation ``R``."""
    motion = robot.motion.value
    m = robot.n_cables
    L = np.empty(m)
    U = np.empty((m, 3))
    cols = []
    for i in range(m):
        bw = R @ np.asarray(robot.attachments[i])
        B = p + bw
        a = np.asarray(robot.anchors[i])
        r = float(robot.pulley_radius[i])
        if r > 0:
            L[i], U[i], _, _ = pulley_cable(a, B, r, np.asarray(robot.pulley_frame[i]))
        else:
            c = a - B
            L[i] = np.linalg.norm(c)
            U[i] = c / L[i]
        mom = np.cross(bw, U[i])
        if motion == "planar_point":
            cols.append(U[i, :2])
        elif motion == "planar_rigid":
            cols.append([U[i, 0], U[i, 1], mom[2]])
        elif motion == "spatial_point":
            cols.append(U[i])
        else:
            cols.append(np.concatenate([U[i], mom]))
    return L, U, np.array(cols, float).T

