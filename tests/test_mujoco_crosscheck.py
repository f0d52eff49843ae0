"""Cross-check against MuJoCo: spatial tendons between sites, pull-only tendon actuators/springs.

The same robot, driven by the same command sequence (replayed open loop by a Python
controller, held per control period), follows the same trajectory in cdprkit and in MuJoCo
(RK4 at the same step, gravity, no contacts). The MJCF builder and the conventions (tendon
force sign, free-joint state, inertia frame, spring dead band) are in ``tests/mujoco_models.py``.

What is compared, and the tolerances (measured maxima at the time of writing in brackets):

1. Spatial point mass on 4 cables, tension sources (``rigid`` plant), 0.3 s at dt = 1 ms:
   positions within 1e-9 m [~1e-17 m: the same RK4 in the same coordinates, rounding only].
2. Sign convention and equations of motion, statically: at the tension distribution of a pose
   MuJoCo's acceleration vanishes (a cable tension is the tendon force ``-t``, motor
   ``gear=-1``); for random twists and tensions cdprkit's ``forward_dynamics`` equals MuJoCo's
   ``qacc`` (angular part rotated to world axes) within 1e-10 relative [~1e-14].
3. 6-DOF rigid body on 8 cables (IPAnema 1 frame; platform with a centre of mass off the pose
   origin and a full, non-diagonal inertia about it), time-varying tensions, initial twist,
   0.5 s at dt = 1 ms (it moves 5-8 cm and turns 0.05-0.12 rad): origin position within
   1e-9 m [~1.4e-12 m], orientation (angle of ``R_cdpr^T R_mujoco``) within 1e-9 rad
   [~2.6e-11 rad]. Both integrators are classical RK4,
   but cdprkit integrates Z-Y-X Euler angles and MuJoCo a quaternion on the rotation group, so
   the trajectories differ by O(dt^4) truncation terms: halving dt divides the orientation
   difference by ~16 (asserted: by more than 8). The stated 1e-9 leaves a wide margin for
   rounding and platform differences, while modelling errors are far above it (checked by
   hand: inertia taken about the origin instead of the COM, 2e-4 m / 8e-3 rad; off-diagonal
   inertia dropped, 4e-4 m / 1.6e-2 rad; COM at the origin, 5e-3 m / 0.14 rad).
4. Elastic cables (``elastic`` plant, IPAnema 1, centre of mass at the origin): springs
   ``EA / L0`` on the stretch ``L - L0`` only while stretched, in MuJoCo the tendon spring
   ``stiffness = EA / L0`` with the dead band ``springlength = "0 L0"``, and cable damping
   ``d / L0`` (same law on both sides: ``t = EA (L - L0) / L0 + d l_dot / L0``). The winches
   are held: winch inertia 1e12 kg m^2 and zero motor torque (TORQUE command), so ``L0`` moves
   by < 1e-12 m over the run (asserted). A wrench kick during the first 20 ms (MuJoCo
   ``xfrc_applied``, equal to cdprkit's wrench about the origin because the centre of mass is
   there), then 0.48 s of free oscillation. (The offset is a kick because the elastic plant
   pre-stretches the cables to the static tensions at ``initial.pose``, so a pose offset is
   an equilibrium, and an ``initial.twist`` also starts the drums at ``l_dot / r``, which
   held winches would keep.)
   a. undamped, kick large enough that cables go slack and re-tighten repeatedly;
   b. damped (``d`` = 500 N s, every cable stays taut, as MuJoCo's tendon damping also acts
      on a slack tendon while cdprkit's does not).
   Position within 1e-9 m, orientation within 1e-9 rad, cable lengths within 1e-9 m and
   tensions within 1e-4 N [a: ~3e-13 m, ~1e-12 rad, ~3e-13 m, ~3e-8 N of up to 1.2 kN;
   b: ~6e-14 m, ~4e-14 rad, ~3e-14 m, ~7e-9 N]. The slack transitions (a kink in
   the force) do not cost accuracy because both RK4s evaluate the same stage states up to the
   O(dt^4) orientation difference.
"""

from __future__ import annotations

import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import mujoco_models as mm  # noqa: E402
from cdprkit.control.base import CommandKind  # noqa: E402
from cdprkit.dynamics.plants import forward_dynamics  # noqa: E402
from cdprkit.kinematics import ik  # noqa: E402
from cdprkit.kinematics.rotations import rot_zyx  # noqa: E402
from cdprkit.model import load_robot  # noqa: E402
from cdprkit.sim import simulate  # noqa: E402
from cdprkit.statics import distribute  # noqa: E402


class Replay:
    """Open-loop Python controller: replays ``cmds[k]`` at the control instant ``t = k dt``."""

    params = np.zeros(1)
    workspace_size = 1
    aux_names = ()

    def __init__(self, kind: CommandKind, cmds: np.ndarray, dt: float) -> None:
        self.kind = kind
        self.cmds = cmds
        self.dt = dt

    def initial_state(self, meas, ref):
        return np.zeros(1)

    def step(self, t, dt_, meas, ref, params, state, rob, ws, out):
        out[:] = self.cmds[round(t / self.dt)]


def _pose(run, robot) -> np.ndarray:
    return np.stack([run[d] for d in robot.dof_names], axis=1)


def _simulate(robot, plant: str, controller: Replay, K: int, dt: float, q0, **extra):
    sc = {"robot": robot.name, "duration": (K - 1) * dt, "control_rate": 1 / dt,
          "plant": {"model": plant}, "controller": {"type": "feedforward"},
          "initial": {"pose": list(map(float, q0))}, **extra}
    run = simulate(sc, robot=robot, controller=controller)
    assert run.termination["completed"], run.termination
    assert len(run) == K
    return run


# --------------------------------------------------------------------------- point mass


def test_point_mass_same_commands_same_trajectory(robots):
    r = robots["spatial_point"]
    dt, K = 1e-3, 301
    q0 = np.array([0.05, -0.03, 1.0])
    t_eq = distribute(r, q0).tensions
    k = np.arange(K)[:, None]
    cmds = t_eq * (1.0 + 0.1 * np.sin(2 * np.pi * k * dt * np.array([1.0, 2.0, 3.0, 1.5])))
    run = _simulate(r, "rigid", Replay(CommandKind.TENSION, cmds, dt), K, dt, q0)
    model = mujoco.MjModel.from_xml_string(mm.cable_mjcf(r, dt))
    data = mujoco.MjData(model)
    mm.set_pose(model, data, q0)
    mj = np.empty((K, 3))
    for i in range(K):
        mj[i] = data.qpos
        data.ctrl[:] = cmds[i]
        mujoco.mj_step(model, data)
    ours = _pose(run, r)
    assert np.max(np.abs(ours - q0)) > 1e-3  # it moved
    np.testing.assert_allclose(ours, mj, rtol=0, atol=1e-9)


# --------------------------------------------------------------------------- rigid body

_PLATFORM = {"mass": 25.0, "com": [0.01, -0.02, 0.03],
             "inertia": [[0.9, 0.05, -0.03], [0.05, 0.7, 0.04], [-0.03, 0.04, 0.5]]}
_Q0 = np.array([0.1, -0.05, 1.0, 0.05, -0.03, 0.08])


@pytest.fixture(scope="module")
def body_robot():
    """IPAnema 1 frame and cables, a platform whose COM is off the origin, full inertia."""
    return load_robot("ipanema1").with_changes(platform=_PLATFORM)


def test_sign_convention_and_equations_of_motion(body_robot):
    r = body_robot
    model = mujoco.MjModel.from_xml_string(mm.cable_mjcf(r, 1e-3))
    data = mujoco.MjData(model)
    t_eq = distribute(r, _Q0).tensions
    mm.set_pose(model, data, _Q0)
    data.ctrl[:] = t_eq
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.ten_length, ik(r, _Q0).lengths, rtol=0, atol=1e-12)
    # static equilibrium: the tensions pull (tendon force -t), gravity is balanced
    assert np.max(np.abs(data.qacc)) < 1e-9
    R = rot_zyx(_Q0[3:])
    rng = np.random.default_rng(4)
    for _ in range(5):
        twist = rng.normal(size=6) * np.array([0.3, 0.3, 0.3, 2.0, 2.0, 2.0])
        t = t_eq * rng.uniform(0.3, 1.7, size=r.n_cables)
        acc = forward_dynamics(r, _Q0, twist, t)
        mm.set_pose(model, data, _Q0, twist)
        data.ctrl[:] = t
        mujoco.mj_forward(model, data)
        mj = np.r_[data.qacc[:3], R @ data.qacc[3:]]  # MuJoCo: omega_dot in body axes
        np.testing.assert_allclose(acc, mj, rtol=0, atol=1e-10 * np.max(np.abs(acc)))


def _rigid_body_pair(r, dt: float, T: float = 0.5):
    K = round(T / dt) + 1
    t_eq = distribute(r, _Q0).tensions
    k = np.arange(K)[:, None]
    freq = np.array([1.0, 2.0, 3.0, 1.5, 2.5, 0.7, 1.8, 3.3])
    phase = np.linspace(0.0, 2 * np.pi, r.n_cables, endpoint=False)
    cmds = t_eq * (1.0 + 0.15 * np.sin(2 * np.pi * k * dt * freq + phase))
    twist0 = np.array([0.05, -0.02, 0.03, 0.2, -0.3, 0.4])
    run = _simulate(r, "rigid", Replay(CommandKind.TENSION, cmds, dt), K, dt, _Q0,
                    initial={"pose": _Q0.tolist(), "twist": twist0.tolist()})
    model = mujoco.MjModel.from_xml_string(mm.cable_mjcf(r, dt))
    data = mujoco.MjData(model)
    mm.set_pose(model, data, _Q0, twist0)
    P, Rm = np.empty((K, 3)), np.empty((K, 3, 3))
    for i in range(K):
        P[i], Rm[i] = data.qpos[:3], mm.rotation(data)
        data.ctrl[:] = cmds[i]
        mujoco.mj_step(model, data)
    ours = _pose(run, r)
    assert run.events["slack_cable_steps"] == 0
    dp = np.max(np.abs(ours[:, :3] - P))
    dang = np.max(mm.rotation_angle(rot_zyx(ours[:, 3:]), Rm))
    return ours, dp, dang


def test_rigid_body_tension_sources_same_trajectory(body_robot):
    ours, dp, dang = _rigid_body_pair(body_robot, 1e-3)
    moved = np.max(np.abs(ours - _Q0), axis=0)
    assert np.all(moved[:3] > 0.01) and np.all(moved[3:] > 0.04)  # it moved and turned
    assert dp < 1e-9, dp
    assert dang < 1e-9, dang
    # the residual is RK4 truncation (Euler angles vs quaternion): O(dt^4)
    _, dp2, dang2 = _rigid_body_pair(body_robot, 5e-4)
    assert dang2 < dang / 8, (dang, dang2)
    assert dp2 < 1e-9, dp2


# --------------------------------------------------------------------------- elastic cables


def _elastic_robot(damping: float):
    """IPAnema 1 with held winches (huge drum inertia, no winch damping) and cable damping."""
    base = load_robot("ipanema1")
    cables = [dict(c, winch_inertia=1e12, winch_damping=0.0, damping=damping)
              for c in base.spec.model_dump()["cables"]]
    return base.with_changes(cables=cables)


@pytest.mark.parametrize(("damping", "kick", "slack"), [
    (0.0, [800.0, -600.0, 1200.0, 60.0, -40.0, 50.0], True),
    (500.0, [150.0, -100.0, 200.0, 10.0, -8.0, 12.0], False),
], ids=["undamped-slack", "damped-taut"])
def test_elastic_free_oscillation(damping, kick, slack):
    r = _elastic_robot(damping)
    dt, T, t_kick = 1e-3, 0.5, 0.02
    K = round(T / dt) + 1
    q0 = np.array([0.1, -0.05, 1.0, 0.0, 0.0, 0.0])
    hold = Replay(CommandKind.TORQUE, np.zeros((K, r.n_cables)), dt)
    run = _simulate(r, "elastic", hold, K, dt, q0,
                    disturbance={"wrench": kick, "start": 0.0, "stop": t_kick})
    # unstretched lengths (pre-stretched to the static tensions at q0) stay put
    L0 = r.home_lengths + r.drum_radius * run.signals("motor_angle_") / r.gear_ratio
    assert np.max(np.abs(L0 - L0[0])) < 1e-12
    L0 = L0[0]

    model = mujoco.MjModel.from_xml_string(mm.cable_mjcf(r, dt, elastic_L0=L0))
    data = mujoco.MjData(model)
    mm.set_pose(model, data, q0)
    body = model.body("p").id
    P, Rm = np.empty((K, 3)), np.empty((K, 3, 3))
    lengths, tens = np.empty((K, r.n_cables)), np.empty((K, r.n_cables))
    k_spring = r.stiffness_EA / L0
    for i in range(K):
        mujoco.mj_forward(model, data)
        P[i], Rm[i] = data.qpos[:3], mm.rotation(data)
        lengths[i] = data.ten_length
        taut = data.ten_length > L0
        tens[i] = np.where(taut, k_spring * (data.ten_length - L0)
                           + r.cable_damping / L0 * data.ten_velocity, 0.0)
        data.xfrc_applied[body] = kick if i * dt < t_kick else 0.0
        mujoco.mj_step(model, data)

    ours = _pose(run, r)
    moved = np.max(np.abs(ours - q0), axis=0)
    assert np.all(moved[:3] > 1e-4) and np.all(moved[3:] > 1e-4)
    slack_steps = run.events["slack_cable_steps"]
    if slack:
        assert slack_steps > 100 and run.events["slack_events"] > 10
    else:
        assert slack_steps == 0 and np.all(tens > 0.0)
        # damped: the oscillation about q0 (still the equilibrium) decays
        dev = np.linalg.norm(ours[:, :3] - q0[:3], axis=1)
        assert np.max(dev[-100:]) < 0.3 * np.max(dev[:150])
    dp = np.max(np.abs(ours[:, :3] - P))
    dang = np.max(mm.rotation_angle(rot_zyx(ours[:, 3:]), Rm))
    assert dp < 1e-9, dp
    assert dang < 1e-9, dang
    np.testing.assert_allclose(run.signals("length_"), lengths, rtol=0, atol=1e-9)
    np.testing.assert_allclose(run.signals("tension_"), tens, rtol=0, atol=1e-4)
