"""The cable robots' plant family: the five loop kernels and the Python preparation.

See :mod:`cdprkit.dynamics.family` for the contract. State ``x`` and plant configuration
``pc`` as in :mod:`cdprkit.dynamics._kernels`; the record columns are, per cable, length,
speed, tension, motor torque, motor angle and speed, slack flag and command (``8 m``).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit

from ..errors import SimulationError
from ..layouts import (
    MEAS_MOTOR_ANGLES,
    MEAS_MOTOR_SPEEDS,
    ROB_DRUM_RADIUS,
    ROB_GEAR_RATIO,
    ROB_HOME_LENGTHS,
    ROB_T_MAX,
    ROB_T_MIN,
    ST_SLACK_ONSETS,
    ST_SLACK_STEPS,
    ST_TMAX_STEPS,
    ST_TMIN_STEPS,
    STATUS_SIZE,
    CommandKind,
    PlantCode,
    StopReason,
    at,
)
from ..model.packing import pack_robot
from ..model.robot import Robot
from ._kernels import (
    integrate_prepared,
    integrator_ws_size,
    plant_setup,
    plant_ws_size,
    rhs_prepared_into,
    rhs_reuse_into,
)
from .family import PlantFamily, PlantSetup
from .inverse import tensions_for_accel, wrench_ws_size
from .plants import check_step, initial_state, plant_vector

OK = int(StopReason.OK)
ZERO_LENGTH = int(StopReason.ZERO_LENGTH)
_ELASTIC = int(PlantCode.ELASTIC)


@njit(cache=True, error_model="numpy")
def true_signals(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                 pc: np.ndarray, pws: np.ndarray, xdot: np.ndarray, mt: np.ndarray) -> None:
    """Evaluate the plant at ``x`` under ``cmd``; write the measurement layout into ``mt``
    (any ``pws``: prepares it with :func:`~cdprkit.dynamics._kernels.plant_setup`)."""
    plant_setup(rob, pc, pws)
    _true_signals(x, cmd, wext, rob, pc, pws, xdot, mt)


@njit(cache=True, inline="always", error_model="numpy")
def _true_signals(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                  pc: np.ndarray, pws: np.ndarray, xdot: np.ndarray, mt: np.ndarray) -> None:
    """:func:`true_signals` into a ``pws`` prepared for this run."""
    n = int(rob[1])
    m = int(rob[2])
    rhs_prepared_into(x, cmd, wext, rob, pc, xdot, pws)
    rd = rob[at(ROB_DRUM_RADIUS, n, m):at(ROB_DRUM_RADIUS, n, m) + m]
    gr = rob[at(ROB_GEAR_RATIO, n, m):at(ROB_GEAR_RATIO, n, m) + m]
    Lh = rob[at(ROB_HOME_LENGTHS, n, m):at(ROB_HOME_LENGTHS, n, m) + m]
    for a in range(n):
        mt[a] = x[a]
        mt[n + a] = xdot[a]
        mt[2 * n + a] = x[n + a]
    b = 3 * n
    for i in range(m):
        mt[b + i] = pws[i]
        mt[b + m + i] = pws[m + i]
        mt[b + 2 * m + i] = pws[2 * m + i]
        if int(pc[0]) == _ELASTIC:
            mt[b + 3 * m + i] = gr[i] * x[2 * n + i]
            mt[b + 4 * m + i] = gr[i] * x[2 * n + m + i]
        else:
            mt[b + 3 * m + i] = gr[i] * (pws[i] - Lh[i]) / rd[i]
            mt[b + 4 * m + i] = gr[i] * pws[m + i] / rd[i]


@njit(cache=True, inline="always", error_model="numpy")
def cable_measure(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                  pc: np.ndarray, pws: np.ndarray, iws: np.ndarray, mt: np.ndarray,
                  status: np.ndarray) -> int:
    """True signals of ``x`` under the held command ``cmd`` into ``mt``; a cable of length <= 0
    stops (:data:`ZERO_LENGTH`, a shared reason: ``status`` is not written)."""
    S = x.shape[0]
    _true_signals(x, cmd, wext, rob, pc, pws, iws[S:2 * S], mt)
    for i in range(int(rob[2])):
        if not (pws[i] > 0.0):
            return ZERO_LENGTH
    return OK


@njit(cache=True, inline="always", error_model="numpy")
def cable_react(x: np.ndarray, out: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                pc: np.ndarray, pws: np.ndarray, iws: np.ndarray, status: np.ndarray) -> None:
    """The plant at ``x_k`` under the new command ``out``: cable lengths, speeds, tensions,
    torques and slack flags in ``pws``; counts slack onsets, slack cable-periods and
    cable-periods above ``t_max`` / taut below ``t_min`` into ``status``."""
    n = int(rob[1])
    m = int(rob[2])
    S = x.shape[0]
    rhs_reuse_into(x, out, wext, rob, pc, iws[0:S], pws)
    tmin = rob[at(ROB_T_MIN, n, m):at(ROB_T_MIN, n, m) + m]
    tmax = rob[at(ROB_T_MAX, n, m):at(ROB_T_MAX, n, m) + m]
    for i in range(m):
        sl = pws[4 * m + i]
        if sl > 0.5:
            status[ST_SLACK_STEPS] += 1
            if status[STATUS_SIZE + i] < 0.5:
                status[ST_SLACK_ONSETS] += 1
        status[STATUS_SIZE + i] = sl
        ti = pws[2 * m + i]
        if ti > tmax[i]:
            status[ST_TMAX_STEPS] += 1
        if sl < 0.5 and ti < tmin[i]:
            status[ST_TMIN_STEPS] += 1


@njit(cache=True, inline="always", error_model="numpy")
def cable_record(r: np.ndarray, b: int, out: np.ndarray, mt: np.ndarray, rob: np.ndarray,
                 pws: np.ndarray) -> int:
    """The cable columns of a record row from column ``b`` (lengths, speeds, tensions, torques,
    motor angles and speeds, slack flags, commands: ``8 m``); returns the next column."""
    n = int(rob[1])
    m = int(rob[2])
    for i in range(m):
        r[b + i] = pws[i]
        r[b + m + i] = pws[m + i]
        r[b + 2 * m + i] = pws[2 * m + i]
        r[b + 3 * m + i] = pws[3 * m + i]
        r[b + 4 * m + i] = mt[at(MEAS_MOTOR_ANGLES, n, m) + i]
        r[b + 5 * m + i] = mt[at(MEAS_MOTOR_SPEEDS, n, m) + i]
        r[b + 6 * m + i] = pws[4 * m + i]
        r[b + 7 * m + i] = out[i]
    return b + 8 * m


@njit(cache=True, inline="always", error_model="numpy")
def cable_advance(x: np.ndarray, h: float, nsub: int, method: int, out: np.ndarray,
                  wext: np.ndarray, rob: np.ndarray, pc: np.ndarray, pws: np.ndarray,
                  iws: np.ndarray) -> None:
    """Integrate the plant over ``nsub`` steps of ``h`` under the held command ``out``
    (``k1`` of the first step reused from :func:`cable_react`)."""
    integrate_prepared(x, h, nsub, method, out, wext, rob, pc, pws, iws, True)


def record_columns(dof: tuple[str, ...], cables: tuple[str, ...]) -> list[str]:
    """Names of :func:`cable_record`'s columns."""
    cols: list[str] = []
    for pre in ("length", "speed", "tension", "torque", "motor_angle", "motor_speed", "slack",
                "cmd"):
        cols += [f"{pre}_{c}" for c in cables]
    return cols


def prepare_plant(robot: Robot, scenario: Any, q0: np.ndarray, nu0: np.ndarray, kind: int,
                  dt: float) -> PlantSetup:
    """The cable plant of a run: the packed plant and controller models (with the scenario's
    ``model_errors``), the static tensions at ``q0`` (improved closed form) that set the
    elastic cables' pretension and the held command, the initial state, the plant vector and
    the sub-steps that keep the integrator stable at control period ``dt``."""

    sc = scenario
    n, m = robot.n_dof, robot.n_cables
    if kind == CommandKind.FORCE:
        raise SimulationError("command kind FORCE (prismatic actuator forces) is for linkage "
                              "robots; a cable robot takes TENSION, TORQUE, MOTOR_ANGLE or "
                              "LENGTH commands")
    if sc.plant.variation:
        raise SimulationError("plant.variation (payload and friction changing during the run) "
                              "is implemented for the p2us3 linkage robots only")
    if sc.model_errors.friction_scale != 1.0:
        raise SimulationError("model_errors.friction_scale scales the rail friction of a "
                              "linkage robot's model; cable robots have no such term")
    servo = kind in (CommandKind.MOTOR_ANGLE, CommandKind.LENGTH)
    if servo and sc.plant.model == "rigid":
        raise SimulationError("motor-angle and length commands need a winch plant "
                              "(plant.model: rigid_winch or elastic)")
    rob_p = pack_robot(robot)
    rob_c = perturbed_model(rob_p, robot, sc.model_errors)
    t_hold = np.zeros(m)  # the static tensions at the initial pose (improved closed form)
    tensions_for_accel(q0, np.zeros(n), np.zeros(n), rob_p, np.zeros(wrench_ws_size(n, m)),
                       t_hold)
    x0 = initial_state(robot, sc.plant.model, servo, q0, nu0,
                       t_hold if sc.plant.model == "elastic" else None)
    nsub = (1 if sc.plant.integrator == "solve_ivp"  # adaptive: no fixed step to check
            else check_step(robot, q0, sc.plant, dt, actuator=sc.actuator, servo=servo))
    pc = plant_vector(sc.plant.model, kind, sc.actuator)
    cmd0 = holding_command(robot, kind, sc.plant.model, x0, t_hold)
    return PlantSetup(x0, pc, rob_p, rob_c, cmd0, nsub, plant_ws_size(n, m),
                      integrator_ws_size(x0.shape[0]))


def perturbed_model(rob: np.ndarray, robot: Robot, me: Any) -> np.ndarray:
    out = rob.copy()
    if (me.mass_scale == 1.0 and me.inertia_scale == 1.0 and me.anchor_scale == 1.0
            and not me.anchor_std > 0):  # no model error (the default): x * 1.0 is x
        return out
    m = robot.n_cables
    out[3] *= me.mass_scale
    out[7:16] *= me.inertia_scale
    g = out[19:19 + 16 * m].reshape(m, 16)
    g[:, 0:3] *= me.anchor_scale
    if me.anchor_std > 0:
        rng = np.random.default_rng(me.seed)
        d = rng.normal(0.0, me.anchor_std, size=(m, 3))
        if robot.motion.is_planar:
            d[:, 2] = 0.0
        g[:, 0:3] += d
    return out


def holding_command(robot: Robot, kind: int, plant: str, x0: np.ndarray,
                     t_hold: np.ndarray) -> np.ndarray:
    """The command (m,) "before" ``t = 0``, which the measurement at ``k = 0`` sees: the
    static tensions ``t_hold`` (N) at the initial pose (tension commands), the motor torques
    that produce them ``r t / g`` (torque commands), or the current motor angles / cable
    lengths (servo setpoints: the servo holds)."""
    n, m = robot.n_dof, robot.n_cables
    r, g, Lh = robot.drum_radius, robot.gear_ratio, robot.home_lengths
    if kind == CommandKind.TENSION:
        return t_hold.copy()
    if kind == CommandKind.TORQUE:
        return r * t_hold / g
    if plant == "elastic":
        theta = x0[2 * n:2 * n + m]  # drum angles: the unstretched length L0 = Lh + r theta
    else:
        from ..kinematics import ik

        theta = (ik(robot, x0[:n], check_bounds=False).lengths - Lh) / r
    return g * theta if kind == CommandKind.MOTOR_ANGLE else Lh + r * theta


CABLE = PlantFamily("cable", plant_setup, cable_measure, cable_react, cable_record,
                    cable_advance, record_columns, prepare_plant)
