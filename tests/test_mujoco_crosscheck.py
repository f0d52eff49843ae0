"""Cross-check against MuJoCo: spatial tendons between sites, pull-only tendon actuators.

A spatial point mass on 4 cables (slide joints x, y, z in MuJoCo) is driven by the same
tension sequence in both simulators (rigid cables as tension sources, RK4, dt = 1 ms, command
held per step). Tolerance: positions agree within 1e-7 m over 0.3 s.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

from cdprkit.control.base import CommandKind  # noqa: E402
from cdprkit.sim import simulate  # noqa: E402


def _mjcf(robot, q0, dt):
    sites = "".join(f'<site name="a{i}" pos="{a[0]} {a[1]} {a[2]}" size="0.01"/>'
                    for i, a in enumerate(robot.anchors))
    tendons = "".join(f'<spatial name="t{i}"><site site="a{i}"/><site site="b"/></spatial>'
                      for i in range(robot.n_cables))
    acts = "".join(f'<motor tendon="t{i}" gear="-1" ctrllimited="true" ctrlrange="0 1000"/>'
                   for i in range(robot.n_cables))
    g = robot.gravity
    return f"""<mujoco><option timestep="{dt}" integrator="RK4" gravity="{g[0]} {g[1]} {g[2]}"/>
    <worldbody>{sites}
      <body name="p" pos="0 0 0">
        <joint name="x" type="slide" axis="1 0 0" ref="0"/>
        <joint name="y" type="slide" axis="0 1 0"/>
        <joint name="z" type="slide" axis="0 0 1"/>
        <inertial pos="0 0 0" mass="{robot.mass}" diaginertia="1e-3 1e-3 1e-3"/>
        <site name="b" pos="0 0 0" size="0.01"/>
      </body></worldbody>
    <tendon>{tendons}</tendon><actuator>{acts}</actuator></mujoco>"""


def test_same_commands_same_trajectory(robots):
    r = robots["spatial_point"]
    dt, K = 1e-3, 301
    q0 = np.array([0.05, -0.03, 1.0])
    from cdprkit.statics import distribute

    t_eq = distribute(r, q0).tensions
    k = np.arange(K)[:, None]
    cmds = t_eq * (1.0 + 0.1 * np.sin(2 * np.pi * k * dt * np.array([1.0, 2.0, 3.0, 1.5])))

    class Sequence:
        kind = CommandKind.TENSION
        params = np.zeros(1)
        workspace_size = 1
        aux_names = ()

        def initial_state(self, meas, ref):
            return np.zeros(1)

        def step(self, t, dt_, meas, ref, params, state, rob, ws, out):
            out[:] = cmds[round(t / dt)]

    run = simulate({"robot": "spatial_point", "duration": (K - 1) * dt,
                    "control_rate": 1 / dt, "plant": {"model": "rigid"},
                    "controller": {"type": "feedforward"}, "initial": {"pose": q0.tolist()}},
                   robot=r, controller=Sequence())
    model = mujoco.MjModel.from_xml_string(_mjcf(r, q0, dt))
    data = mujoco.MjData(model)
    data.qpos[:] = q0
    mj = np.empty((K, 3))
    for i in range(K):
        mj[i] = data.qpos
        data.ctrl[:] = cmds[i]
        mujoco.mj_step(model, data)
    ours = np.stack([run["x"], run["y"], run["z"]], axis=1)
    assert len(run) == K
    assert np.max(np.abs(ours - q0)) > 1e-3  # it moved
    np.testing.assert_allclose(ours, mj, atol=1e-7)
