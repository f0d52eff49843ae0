"""Kinematics of an 8-cable 6-DOF robot (IPAnema 1 geometry): IK, structure matrix, FK.

Peers: a straightforward vectorised NumPy IK (what one writes without cdprkit) and
``scipy.optimize.least_squares`` (Levenberg-Marquardt, MINPACK) with the same analytic
Jacobian ``dL/dq = -W^T G(q)`` for the numerical forward kinematics.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import least_squares

from _harness import Case
from cdprkit.kinematics import IKBuffers, cable_lengths, fk, ik, ik_into
from cdprkit.kinematics import _kernels as K
from cdprkit.model import Robot, RobotSpec, compile_robot, library_names, load_robot

_CORNERS = [(-1, 1), (1, 1), (1, -1), (-1, -1)]


def robot_8x6() -> Robot:
    """Library ``ipanema1`` if present, else the same geometry built in code."""
    if "ipanema1" in library_names():
        return load_robot("ipanema1")
    cables = [{"anchor": [2.0 * sx, 1.5 * sy, z], "attachment": [0.06 * sx, 0.06 * sy, 0.0],
               "drum_radius": 0.02, "t_min": 1.0, "t_max": 3000.0}
              for z in (2.0, 0.0) for sx, sy in _CORNERS]
    return compile_robot(RobotSpec.model_validate({
        "name": "ipanema1_bench", "motion": "spatial_rigid",
        "metadata": {"source": "IPAnema 1 geometry (ROBOTS.md), built in code"},
        "platform": {"mass": 5.0, "inertia": np.diag([0.1, 0.1, 0.1]).tolist()},
        "cables": cables,
        "workspace": {"lower": [-1.5, -1.0, 0.3, -0.3, -0.3, -0.3],
                      "upper": [1.5, 1.0, 1.7, 0.3, 0.3, 0.3]},
        "home_pose": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0]}))


# ------------------------------------------------------------------ NumPy peer

def _rot(Q: np.ndarray) -> np.ndarray:
    a, b, g = Q[:, 3], Q[:, 4], Q[:, 5]
    ca, sa, cb, sb, cg, sg = np.cos(a), np.sin(a), np.cos(b), np.sin(b), np.cos(g), np.sin(g)
    return np.stack([
        np.stack([ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg], -1),
        np.stack([sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg], -1),
        np.stack([-sb, cb * sg, cb * cg], -1)], -2)


def numpy_ik(anchors: np.ndarray, attachments: np.ndarray,
             Q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Vectorised point-exit IK for poses Q (N, 6): lengths, unit vectors, W (N, 6, m)."""
    R = _rot(Q)
    bw = np.einsum("nij,mj->nmi", R, attachments)
    c = anchors[None] - Q[:, None, :3] - bw
    L = np.linalg.norm(c, axis=-1)
    U = c / L[..., None]
    W = np.concatenate([U, np.cross(bw, U)], axis=-1).transpose(0, 2, 1)
    return L, U, W


def numpy_length_jacobian(anchors, attachments, q):
    """``dL/dq = -W^T G(q)`` (m, 6) with the Z-Y-X Euler-rate map ``G``."""
    _, _, W = numpy_ik(anchors, attachments, q[None])
    a, b = q[3], q[4]
    G = np.eye(6)
    G[3:, 3:] = [[0.0, -np.sin(a), np.cos(a) * np.cos(b)],
                 [0.0, np.cos(a), np.sin(a) * np.cos(b)],
                 [1.0, 0.0, -np.sin(b)]]
    return -W[0].T @ G


# ------------------------------------------------------------------ cases

def cases(quick: bool) -> list[Case]:
    robot = robot_8x6()
    A = np.ascontiguousarray(robot.anchors)
    B = np.ascontiguousarray(robot.attachments)
    rng = np.random.default_rng(0)
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    mid, half = 0.5 * (lo + hi), 0.4 * (hi - lo)
    q = mid + half * rng.uniform(-1, 1, 6)
    n_batch = 10_000 if quick else 100_000
    Q = mid + half * rng.uniform(-1, 1, (n_batch, 6))

    buf = IKBuffers(robot)
    m, n = robot.n_cables, robot.n_dof
    L1, U1, W1 = np.empty(m), np.empty((m, 3)), np.empty((n, m))
    p, R, bw = np.empty(3), np.empty((3, 3)), np.empty(3)
    code, geom = robot.motion.code, robot.geom

    def kernel_one() -> None:
        K.ik_into(code, q, geom, L1, U1, W1, p, R, bw)

    def peer_one():
        return numpy_ik(A, B, q[None])

    # FK: measured lengths of pose q, warm start 1 cm / 0.01 rad away
    L = cable_lengths(robot, q)
    guess = q + 0.01 * np.array([1, -1, 1, -1, 1, -1])
    ws = np.empty(K.workspace_size(n, m))
    qk = np.empty(n)

    def fk_kernel() -> None:
        qk[:] = guess
        K.fk_lm_into(code, L, geom, qk, 100, 1e-10, ws)

    def scipy_fk():
        fun = lambda x: numpy_ik(A, B, x[None])[0][0] - L  # noqa: E731
        jac = lambda x: numpy_length_jacobian(A, B, x)  # noqa: E731
        return least_squares(fun, guess, jac=jac, method="lm", xtol=1e-12, ftol=1e-12,
                             gtol=1e-12)

    np_peer = "numpy"
    return [
        Case("kinematics.ik_one_pose.ik", lambda: ik(robot, q), np_peer, peer_one, 1,
             "<= 2 us (public, validating)"),
        Case("kinematics.ik_one_pose.ik_into", lambda: ik_into(q, buf), np_peer, peer_one, 1,
             "<= 2 us"),
        Case("kinematics.ik_one_pose.kernel", kernel_one, np_peer, peer_one, 1, "<= 2 us"),
        Case(f"kinematics.ik_batch_{n_batch}", lambda: ik(robot, Q), np_peer,
             lambda: numpy_ik(A, B, Q), n_batch, ">= 2e6 /s"),
        Case("kinematics.fk_warm.fk", lambda: fk(robot, L, guess), "scipy least_squares",
             scipy_fk, 1, "<= 20 us, >= 50x"),
        Case("kinematics.fk_warm.kernel", fk_kernel, "scipy least_squares", scipy_fk, 1,
             "<= 20 us, >= 50x"),
    ]
