"""MJCF builders and helpers for the MuJoCo cross-checks (tests/test_mujoco_crosscheck.py).

Conventions shared with cdprkit (checked by the tests, not assumed):

* A cable is a spatial tendon between a frame site (the anchor ``a_i``) and a platform site
  (the attachment ``b_i`` in platform axes); its length is ``|a_i - p - R b_i|``, as in
  cdprkit's point-exit kinematics.
* MuJoCo applies a tendon force ``f`` as the generalised force ``J_L^T f`` with
  ``J_L = dL/dq``, so a positive tendon force *lengthens* the tendon. A cable tension ``t``
  pulls, i.e. it is the tendon force ``-t``: the motors have ``gear="-1"`` and the control is
  the tension (``ctrlrange="0 t_max"`` makes them pull-only).
* A free joint's ``qpos`` is the body-frame origin (= cdprkit's pose origin ``p``) and the
  unit quaternion of ``R``; ``qvel = (v_origin in world axes, omega in body axes)``. The
  ``<inertial>`` element carries the centre of mass (platform axes) and the inertia about the
  centre of mass in platform axes (``fullinertia``), exactly cdprkit's ``com`` / ``inertia``.
* Elastic cables are tendon springs with the dead band ``springlength="0 L0"`` (force
  ``-k (L - L0)`` only while ``L > L0``, none while slack) and ``k = EA / L0``; cable damping
  ``d`` (N s, per metre of cable) is the tendon damping ``d / L0``. MuJoCo's tendon damping
  acts whether or not the cable is taut, cdprkit's only while it is: compare damped runs only
  while every cable stays taut.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np

from cdprkit.kinematics.rotations import rot_zyx


def _v(x: Sequence[float]) -> str:
    return " ".join(repr(float(c)) for c in x)


def cable_mjcf(robot, dt: float, *, elastic_L0: np.ndarray | None = None,
               free_body: bool | None = None) -> str:
    """MJCF of ``robot`` (point exits only): frame sites, platform sites, one spatial tendon
    per cable and either pull-only tension motors (``elastic_L0 is None``) or pull-only
    tendon springs with unstretched lengths ``elastic_L0``.

    A spatial point mass has three slide joints (x, y, z); a spatial rigid body a free joint.
    RK4 at ``dt``, the robot's gravity, no contacts (no geoms).
    """
    if robot.motion.code not in (2, 3):
        raise ValueError("spatial robots only")
    rigid = robot.motion.code == 3 if free_body is None else free_body
    m = robot.n_cables
    anchors = np.asarray(robot.anchors, float)
    attach = np.asarray(robot.attachments, float) if rigid else np.zeros((m, 3))
    frame = "".join(f'<site name="a{i}" pos="{_v(anchors[i])}" size="0.01"/>' for i in range(m))
    plat = "".join(f'<site name="b{i}" pos="{_v(attach[i])}" size="0.01"/>' for i in range(m))
    if rigid:
        I = np.asarray(robot.inertia, float)
        joints = '<freejoint name="root"/>'
        inertial = (f'<inertial pos="{_v(robot.com)}" mass="{float(robot.mass)!r}" '
                    f'fullinertia="{_v([I[0, 0], I[1, 1], I[2, 2], I[0, 1], I[0, 2], I[1, 2]])}"/>')
    else:
        joints = "".join(f'<joint name="{c}" type="slide" axis="{ax}"/>'
                         for c, ax in zip("xyz", ("1 0 0", "0 1 0", "0 0 1"), strict=True))
        inertial = f'<inertial pos="0 0 0" mass="{float(robot.mass)!r}" diaginertia="1 1 1"/>'
    tendons, acts = [], []
    for i in range(m):
        extra = ""
        if elastic_L0 is not None:
            L0 = float(elastic_L0[i])
            k = float(robot.stiffness_EA[i]) / L0
            b = float(robot.cable_damping[i]) / L0
            extra = f' stiffness="{k!r}" damping="{b!r}" springlength="0 {L0!r}"'
        tendons.append(f'<spatial name="t{i}"{extra}><site site="a{i}"/><site site="b{i}"/>'
                       "</spatial>")
        if elastic_L0 is None:
            acts.append(f'<motor name="m{i}" tendon="t{i}" gear="-1" ctrllimited="true" '
                        f'ctrlrange="0 {float(robot.t_max[i]) * 10!r}"/>')
    g = np.asarray(robot.gravity, float)
    return (f'<mujoco><option timestep="{dt!r}" integrator="RK4" gravity="{_v(g)}"/>'
            f"<worldbody>{frame}<body name=\"p\">{joints}{inertial}{plat}</body></worldbody>"
            f"<tendon>{''.join(tendons)}</tendon><actuator>{''.join(acts)}</actuator>"
            "</mujoco>")


def quat_from_zyx(angles: Sequence[float]) -> np.ndarray:
    """MuJoCo quaternion (w, x, y, z) of cdprkit's ``R = Rz(alpha) Ry(beta) Rx(gamma)``."""
    import mujoco

    q = np.empty(4)
    mujoco.mju_mat2Quat(q, rot_zyx(np.asarray(angles, float)).reshape(9))
    return q


def set_pose(model, data, pose: np.ndarray, twist: np.ndarray | None = None) -> None:
    """Set a MuJoCo state from a cdprkit pose (and twist ``(v, omega_world)``)."""
    import mujoco

    pose = np.asarray(pose, float)
    mujoco.mj_resetData(model, data)
    if pose.shape[0] == 6:
        data.qpos[:3] = pose[:3]
        data.qpos[3:7] = quat_from_zyx(pose[3:6])
        if twist is not None:
            R = rot_zyx(pose[3:6])
            data.qvel[:3] = twist[:3]
            data.qvel[3:6] = R.T @ np.asarray(twist[3:6], float)
    else:
        data.qpos[:] = pose
        if twist is not None:
            data.qvel[:] = twist


def rotation(data) -> np.ndarray:
    """Platform rotation matrix of a free-joint model (from ``qpos``)."""
    import mujoco

    R = np.empty(9)
    mujoco.mju_quat2Mat(R, data.qpos[3:7])
    return R.reshape(3, 3)


def rotation_angle(Ra: np.ndarray, Rb: np.ndarray) -> np.ndarray:
    """Angle (rad) of ``Ra^T Rb`` for stacks (..., 3, 3): the orientation difference."""
    D = np.einsum("...ji,...jk->...ik", Ra, Rb)
    # robust for tiny angles: |skew part| = sin(angle)
    s = 0.5 * np.stack([D[..., 2, 1] - D[..., 1, 2], D[..., 0, 2] - D[..., 2, 0],
                        D[..., 1, 0] - D[..., 0, 1]], axis=-1)
    c = 0.5 * (np.trace(D, axis1=-2, axis2=-1) - 1.0)
    return np.arctan2(np.linalg.norm(s, axis=-1), c)
