"""Where each cable meets its swivel pulley: centres, tangent points and wrap arcs.

The cable-length kernel (:func:`cdprkit.kinematics._kernels.cable_one`) needs only the
length and direction; drawing a robot with idler pulleys also needs the geometry behind
them, the same model: with ``B = p + R b`` and ``d = B - a`` in the pulley frame
``(x_A, y_A, z_A)``, the swivel angle is ``gamma = atan2(d.y_A, d.x_A)``, the pulley plane is
spanned by ``e_r = cos(gamma) x_A + sin(gamma) y_A`` and ``z_A``, the centre is
``M = a + r e_r``, and with ``B - M = (m_r, m_z)`` in that plane the cable leaves the pulley
at the tangent point ``C = M + r (cos(phi_c) e_r + sin(phi_c) z_A)``,
``phi_c = atan2(m_z, m_r) + acos(r / |B - M|)``, after wrapping ``beta = pi - phi_c`` (in
[0, 2 pi)) from the exit ``a`` (angle ``pi``). Pott, *Cable-Driven Parallel Robots*,
Springer 2018, ch. 3. The length is ``r beta + |B - C|``, as in the kernel.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..model.robot import Robot
from . import _kernels as K


@dataclass(frozen=True)
class PulleyWrap:
    """The pulley geometry of one pose (``m`` cables; point exits have ``radius`` 0, their
    centre and tangent point at the anchor and a zero wrap).

    Attributes
    ----------
    radius : (m,) pulley radius ``r`` (m).
    centre : (m, 3) pulley centre ``M`` (m, world frame).
    tangent : (m, 3) tangent point ``C`` where the free cable leaves the pulley (m).
    attachment : (m, 3) platform attachment ``B = p + R b`` (m).
    wrap : (m,) wrap angle ``beta`` from the exit ``a`` to ``C`` (rad), in [0, 2 pi).
    e_r, e_z : (m, 3) unit vectors spanning the pulley plane (``e_z = z_A``).
    """

    radius: np.ndarray
    centre: np.ndarray
    tangent: np.ndarray
    attachment: np.ndarray
    wrap: np.ndarray
    e_r: np.ndarray
    e_z: np.ndarray

    def arcs(self, n: int = 16) -> np.ndarray:
        """Points (m, n, 3) along each wrap arc, from the exit ``a`` (angle pi) to the tangent
        point ``C`` (angle ``pi - beta``): ``M + r (cos(phi) e_r + sin(phi) e_z)``."""
        s = np.linspace(0.0, 1.0, n)
        phi = np.pi - self.wrap[:, None] * s[None, :]  # (m, n)
        r = self.radius[:, None, None]
        return (self.centre[:, None, :] + r * (np.cos(phi)[..., None] * self.e_r[:, None, :]
                                               + np.sin(phi)[..., None] * self.e_z[:, None, :]))


def pulley_wraps(robot: Robot, pose: np.ndarray) -> PulleyWrap:
    """The pulley centres, tangent points and wrap angles of ``robot`` at ``pose`` (n,).

    Returns
    -------
    PulleyWrap
        NaN tangent point and wrap for a cable whose attachment lies inside its pulley
        (where :func:`~cdprkit.kinematics.ik` refuses the pose).
    """
    q = np.asarray(pose, dtype=float)
    p, R = np.zeros(3), np.eye(3)
    K.pose_to_frame(robot.motion.code, q, p, R)
    a = np.asarray(robot.anchors, float)
    B = p + np.asarray(robot.attachments, float) @ R.T
    F = np.asarray(robot.pulley_frame, float)  # rows x_A, y_A, z_A
    r = np.asarray(robot.pulley_radius, float)
    d = B - a
    dx, dy, dz = (np.einsum("ij,ij->i", d, F[:, k]) for k in range(3))
    g = np.arctan2(dy, dx)
    e_r = np.cos(g)[:, None] * F[:, 0] + np.sin(g)[:, None] * F[:, 1]
    e_z = F[:, 2].copy()
    M = a + r[:, None] * e_r
    m_r, m_z = np.cos(g) * dx + np.sin(g) * dy - r, dz
    dist = np.hypot(m_r, m_z)
    with np.errstate(invalid="ignore", divide="ignore"):
        psi = np.where(r > 0, np.arccos(np.where(dist > r, r / dist, np.nan)), 0.0)
    phi_c = np.arctan2(m_z, m_r) + psi
    beta = np.where(r > 0, np.mod(np.pi - phi_c, 2 * np.pi), 0.0)
    C = M + r[:, None] * (np.cos(phi_c)[:, None] * e_r + np.sin(phi_c)[:, None] * e_z)
    C = np.where((r > 0)[:, None], C, a)
    return PulleyWrap(r, M, C, B, beta, e_r, e_z)
