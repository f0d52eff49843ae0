"""The p2us3 linkage robots' plant family: the five loop kernels and the Python preparation.

See :mod:`cdprkit.dynamics.family` for the contract. State ``x = [p (3), p_dot (3)]``
(platform coordinates; the loop reads ``x[:n]`` as the pose and ``x[n:2n]`` as the twist,
which is ``p_dot`` for a translating platform); the command ``out[:3]`` holds actuator forces
(N, command kind FORCE, clipped to the force limits by the plant); dynamics eq. (8) of
:mod:`cdprkit.dynamics.linkage`, classical RK4.

Plant configuration ``pc``: the parameter changes during the run (``plant.variation`` of the
scenario, or :meth:`cdprkit.model.linkage.LinkageRobot.with_variation`),
``pc = [N, at_1, payload_1, friction_scale_1, ..., at_N, payload_N, friction_scale_N]``
(``N >= 0``, increasing times): from ``at_j`` on, the platform carries ``payload_j`` kg more
and the rail friction is scaled by ``friction_scale_j`` (both relative to the robot file). The
plant scratch ``pws`` holds the plant's clock, a stop the integrator met, the *effective*
packed robot (the robot with the latest change applied), then the dynamics scratch.

Stops, the family's reason table :data:`STOPS` (``status[stop_detail]`` the actuator index,
``status[stop_value]`` the value named in the message):

* ``END_OF_STROKE``: a carriage beyond its stroke (it hit an end stop); value: its position;
* ``SINGULAR_TYPE1``: a link perpendicular to its rail, ``|B_ii| / L_i < 1e-6``, or an
  integration step that would take a platform point beyond its leg's reach (``B_ii^2`` is the
  IK radicand, so a continuous motion leaves the reach only through this singularity; the
  state is kept at the step before); value: ``|B_ii| / L_i``;
* ``SINGULAR_TYPE2``: ``det A`` of the working mode's sign below ``1e-6 L_1 L_2 L_3`` (the
  links coplanar, or crossed over to the other working mode); value: that ratio.

Record columns per actuator: position ``q_<a>`` (m), rate ``qd_<a>`` (m/s), applied force
``force_<a>`` (N) and command ``cmd_<a>`` (N) (``4 m``). Event counts (:data:`EVENTS`):
``force_max_steps`` / ``force_min_steps``, actuator-periods whose force command was at or
beyond ``f_max`` / ``f_min`` (saturated).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numba import njit

from .._views import view2d
from ..errors import SimulationError
from ..kinematics._linkage import SINGULAR, UNREACHABLE, det3
from ..kinematics.linkage import SINGULAR_TOL
from ..layouts import (
    ST_STOP_DETAIL,
    ST_STOP_VALUE,
    ST_TMAX_STEPS,
    ST_TMIN_STEPS,
    CommandKind,
    StopReason,
)
from ..model.linkage import (
    ROB_COULOMB,
    ROB_F_MAX,
    ROB_F_MIN,
    ROB_LENGTH,
    ROB_MASS,
    ROB_MODE,
    ROB_Q_MAX,
    ROB_Q_MIN,
    ROB_SIZE,
    ROB_VISCOUS,
    LinkageRobot,
)
from . import _linkage as DK
from .family import FamilyStop, PlantFamily, PlantSetup

#: plant scratch: clock | pending stop | effective robot | dynamics scratch
_CLOCK = 0
_PENDING = 1
_ROB = 2
_DYN = _ROB + ROB_SIZE
PWS_SIZE = _DYN + DK.WS_SIZE
IWS_SIZE = 8  #: the state at the start of an integration step (6)

OK = int(StopReason.OK)
END_OF_STROKE = int(StopReason.END_OF_STROKE)
SINGULAR_TYPE1 = int(StopReason.SINGULAR_TYPE1)
SINGULAR_TYPE2 = int(StopReason.SINGULAR_TYPE2)
_TOL = SINGULAR_TOL


@njit(cache=True, inline="always", error_model="numpy")
def _effective(rob: np.ndarray, pc: np.ndarray, pws: np.ndarray) -> None:
    """The effective plant robot in ``pws`` at the plant's clock: the latest change of
    ``pc`` whose time has come (none: the robot itself)."""
    for j in range(ROB_SIZE):
        pws[_ROB + j] = rob[j]
    last = -1
    for c in range(int(pc[0])):
        if pws[_CLOCK] >= pc[1 + 3 * c] - 1e-12:
            last = c
    if last >= 0:
        pws[_ROB + ROB_MASS] += pc[2 + 3 * last]
        fs = pc[3 + 3 * last]
        for i in range(3):
            pws[_ROB + ROB_VISCOUS + i] *= fs
            pws[_ROB + ROB_COULOMB + i] *= fs


@njit(cache=True, inline="always", error_model="numpy")
def linkage_setup(rob: np.ndarray, pc: np.ndarray, pws: np.ndarray) -> None:
    """Run constants: the effective robot at the current clock (0 at the start of a run)."""
    _effective(rob, pc, pws)


@njit(cache=True, inline="always", error_model="numpy")
def _stop(status: np.ndarray, code: int, detail: int, value: float) -> int:
    status[ST_STOP_DETAIL] = detail
    status[ST_STOP_VALUE] = value
    return code


@njit(cache=True, inline="always", error_model="numpy")
def linkage_measure(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                    pc: np.ndarray, pws: np.ndarray, iws: np.ndarray, mt: np.ndarray,
                    status: np.ndarray) -> int:
    """True signals (``DK.measure_into``) of ``x``; a stop of the reason table (module
    docstring): a carriage beyond its stroke, a type-1 or type-2 singularity (or a type-1 one
    the integrator met in the last period)."""
    reff = pws[_ROB:_DYN]
    ws = pws[_DYN:]
    st = DK.measure_into(x, cmd, reff, ws, mt)
    bd = ws[DK._BD:DK._BD + 3]
    # type 1: the leg nearest its singularity (an unreachable leg has B_ii = NaN: 0 here)
    worst, r1 = 0, math.inf
    for i in range(3):
        b = abs(bd[i]) / reff[ROB_LENGTH + i]
        b = 0.0 if not (b == b) else b
        if b < r1:
            worst, r1 = i, b
    if st != 0 or r1 < _TOL or pws[_PENDING] == SINGULAR_TYPE1:
        return _stop(status, SINGULAR_TYPE1, worst, r1)
    for i in range(3):
        q = mt[9 + i]
        if q < reff[ROB_Q_MIN + i] or q > reff[ROB_Q_MAX + i]:
            return _stop(status, END_OF_STROKE, i, q)
    W = view2d(ws[DK._W:DK._W + 9], 3, 3)
    r2 = (det3(W) * reff[ROB_MODE]
          / (reff[ROB_LENGTH] * reff[ROB_LENGTH + 1] * reff[ROB_LENGTH + 2]))
    if r2 < _TOL:
        return _stop(status, SINGULAR_TYPE2, -1, r2)
    return OK


@njit(cache=True, inline="always", error_model="numpy")
def linkage_react(x: np.ndarray, out: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                  pc: np.ndarray, pws: np.ndarray, iws: np.ndarray, status: np.ndarray) -> None:
    """Count saturated actuator commands (at or beyond ``f_max`` / ``f_min``: the
    controllers of the family clip their forces to the limits, so a saturated command is one
    *at* a limit)."""
    for i in range(3):
        if out[i] >= rob[ROB_F_MAX + i]:
            status[ST_TMAX_STEPS] += 1
        elif out[i] <= rob[ROB_F_MIN + i]:
            status[ST_TMIN_STEPS] += 1


@njit(cache=True, inline="always", error_model="numpy")
def linkage_record(r: np.ndarray, b: int, out: np.ndarray, mt: np.ndarray, rob: np.ndarray,
                   pws: np.ndarray) -> int:
    """Columns ``q, qd, force, cmd`` per actuator from column ``b`` (``mt`` of this period)."""
    for i in range(3):
        r[b + i] = mt[9 + i]
        r[b + 3 + i] = mt[12 + i]
        r[b + 6 + i] = min(max(out[i], rob[ROB_F_MIN + i]), rob[ROB_F_MAX + i])
        r[b + 9 + i] = out[i]
    return b + 12


@njit(cache=True, inline="always", error_model="numpy")
def linkage_advance(x: np.ndarray, h: float, nsub: int, method: int, out: np.ndarray,
                    wext: np.ndarray, rob: np.ndarray, pc: np.ndarray, pws: np.ndarray,
                    iws: np.ndarray) -> None:
    """``nsub`` RK4 steps of ``h`` under the held forces; the clock advances and a parameter
    change applies from the step that starts at or after its time. A step whose stages leave
    a leg's reach (or meet a type-1 singularity) is undone and marked for the next
    ``measure`` (the state stays finite, the run stops with the reason)."""
    for _ in range(nsub):
        for j in range(6):
            iws[j] = x[j]
        st = DK.rk4_step_into(x, h, out, wext, pws[_ROB:_DYN], pws[_DYN:])
        finite = True
        for j in range(6):
            if not np.isfinite(x[j]):
                finite = False
        if not finite or st == UNREACHABLE or st == SINGULAR:
            for j in range(6):
                x[j] = iws[j]
            pws[_PENDING] = SINGULAR_TYPE1
            return
        pws[_CLOCK] += h
        _effective(rob, pc, pws)


def record_columns(dof: tuple[str, ...], actuators: tuple[str, ...]) -> list[str]:
    """Names of :func:`linkage_record`'s columns."""
    return [f"{pre}_{a}" for pre in ("q", "qd", "force", "cmd") for a in actuators]


def _actuator(robot: Any, i: int) -> str:
    names = tuple(getattr(robot, "actuator_names", ()))
    return names[i] if 0 <= i < len(names) else f"#{i + 1}"


def _stroke_message(robot: Any, i: int, q: float) -> str:
    lo, hi = float(robot.q_min[i]), float(robot.q_max[i])
    end = f"upper end {hi:.4g} m" if q > hi else f"lower end {lo:.4g} m"
    return (f"end of stroke: the carriage of actuator {_actuator(robot, i)} reached the {end} "
            f"of its stroke [{lo:.4g}, {hi:.4g}] m (q = {q:.6g} m)")


def _type1_message(robot: Any, i: int, value: float) -> str:
    return (f"type-1 (serial) singularity at actuator {_actuator(robot, i)}: its link reached "
            f"the boundary of its reach, perpendicular to its rail (|B_ii| / L_i = "
            f"{value:.3g})")


def _type2_message(robot: Any, i: int, value: float) -> str:
    return ("type-2 (parallel) singularity: the three links are coplanar (det A / (L_1 L_2 "
            f"L_3) = {value:.3g} with the working mode's sign)")


#: the family's reason table (codes of :class:`cdprkit.layouts.StopReason`)
STOPS = {END_OF_STROKE: FamilyStop("end of stroke", _stroke_message),
         SINGULAR_TYPE1: FamilyStop("type-1 singularity", _type1_message),
         SINGULAR_TYPE2: FamilyStop("type-2 singularity", _type2_message)}
#: event counts: actuator-periods with a saturated force command
EVENTS = (("force_max_steps", ST_TMAX_STEPS), ("force_min_steps", ST_TMIN_STEPS))


def _refuse(cond: bool, msg: str) -> None:
    if cond:
        raise SimulationError(f"p2us3 plant: {msg}")


def variation_table(changes: Any) -> list[tuple[float, float, float]]:
    """``(at, payload, friction_scale)`` per change of ``plant.variation`` (objects with
    ``at``, ``payload``, ``friction_scale``; ``None`` keeps the previous change's value, at
    first 0 kg and 1)."""
    out: list[tuple[float, float, float]] = []
    pay, fs = 0.0, 1.0
    for c in changes:
        pay = pay if c.payload is None else float(c.payload)
        fs = fs if c.friction_scale is None else float(c.friction_scale)
        out.append((float(c.at), pay, fs))
    return out


def variation_vector(robot: LinkageRobot, scenario: Any) -> np.ndarray:
    """The plant configuration ``pc`` (module docstring) of ``plant.variation`` or of the
    robot's :attr:`~cdprkit.model.linkage.LinkageRobot.variation` (not both).

    Raises
    ------
    SimulationError
        Both given, or a change that leaves the platform without mass (naming the change).
    """
    changes = variation_table(getattr(scenario.plant, "variation", ()))
    if robot.variation is not None:
        _refuse(bool(changes), "plant.variation and a robot from with_variation() both change "
                "the parameters: give the changes in one place")
        changes = [tuple(float(v) for v in robot.variation)]
    for j, (at, pay, _fs) in enumerate(changes):
        _refuse(robot.mass + pay <= 0, f"plant.variation[{j}] (at {at:g} s): payload {pay:g} "
                f"kg leaves the platform ({robot.mass:g} kg) without mass")
    pc = np.zeros(1 + 3 * len(changes))
    pc[0] = len(changes)
    for j, c in enumerate(changes):
        pc[1 + 3 * j:4 + 3 * j] = c
    return pc


def prepare_plant(robot: LinkageRobot, scenario: Any, q0: np.ndarray, nu0: np.ndarray,
                  kind: int, dt: float) -> PlantSetup:
    """The linkage plant of a run: initial state, plant configuration (the parameter changes,
    :func:`variation_vector`), the packed plant and controller models
    (``model_errors.mass_scale`` scales the controller's platform mass, ``friction_scale`` its
    rail friction), the holding forces at ``q0`` (command before ``t = 0``) and the RK4
    sub-steps.

    Raises
    ------
    SimulationError
        A plant section, command kind or model error the family does not have.
    """
    from .linkage import holding_command, initial_state

    sc = scenario
    _refuse(kind != int(CommandKind.FORCE), "the actuators take forces: use a controller "
            "whose command kind is FORCE (actuator forces, e.g. feedback_linearization, asmc)")
    _refuse(sc.plant.integrator != "rk4", f"plant.integrator {sc.plant.integrator!r}: only "
            "rk4 is implemented for this family")
    _refuse(sc.plant.model == "elastic", "plant.model elastic is a cable model; the links are "
            "rigid (use rigid or rigid_winch, which mean the same here)")
    me = sc.model_errors
    _refuse(me.anchor_std != 0 or me.anchor_scale != 1 or me.inertia_scale != 1,
            "model_errors: only mass_scale and friction_scale apply (the platform mass and the "
            "rail friction of the controller's model); anchor_std, anchor_scale and "
            "inertia_scale are cable-robot errors")
    sen = sc.sensors
    _refuse(bool(sen.quantize_encoders) or bool(sen.lengths_from_encoders),
            "sensors.quantize_encoders / lengths_from_encoders are cable-winch encoder models")
    try:
        x0 = initial_state(robot, q0, nu0)
        cmd0 = holding_command(robot, q0)
    except Exception as e:  # KinematicsError: a clear reason
        raise SimulationError(f"p2us3 plant: initial pose {np.asarray(q0).tolist()}: {e}") \
            from None
    rob_p = np.ascontiguousarray(robot.rob, dtype=np.float64).copy()
    rob_c = rob_p.copy()
    rob_c[ROB_MASS] *= me.mass_scale
    rob_c[ROB_VISCOUS:ROB_VISCOUS + 3] *= me.friction_scale
    rob_c[ROB_COULOMB:ROB_COULOMB + 3] *= me.friction_scale
    pc = variation_vector(robot, sc)
    nsub = max(1, int(sc.plant.substeps))
    return PlantSetup(x0, pc, rob_p, rob_c, cmd0, nsub, PWS_SIZE, IWS_SIZE)


LINKAGE = PlantFamily("p2us3", linkage_setup, linkage_measure, linkage_react, linkage_record,
                      linkage_advance, record_columns, prepare_plant, STOPS, EVENTS)
