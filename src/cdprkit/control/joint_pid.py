"""Joint-space PID per motor on the motor angle from the IK of the reference (seed 002).

Reference motor angles (controller model, zero at home, positive paying out)::

    theta_ref = g (L(q_ref) - L_home) / r,   theta_d_ref = g l_dot(q_ref, q_d_ref) / r       (1)

with ``l_dot = -W^T G q_d`` (structure matrix ``W``, ``nu = G q_d``).

``output: torque`` (command kind TORQUE, positive reels cable in): per motor, with
``e = theta_ref - theta`` and the integrator ``z = int e dt``::

    tau = tau_ff - (Kp e + Ki z + Kd (theta_d_ref - theta_d))                          (2)
    tau_cmd = clip(tau, u_min, u_max)

(the minus sign: a positive angle error means too little cable paid out, so the motor must
pay out, i.e. a negative reel-in torque). ``tau_ff`` is ``feedforward``:
``none``; ``pretension`` (default) the torque ``r t_pre / g`` that holds every cable at the
pretension ``t_pre`` (a joint PID alone leaves the internal force of a redundant robot
undetermined); ``model`` the torques of the reference's inverse dynamics distributed over the
cables (:func:`cdprkit.control.feedforward.tensions_for_accel`; where the structure matrix is
rank deficient, e.g. fewer cables than DOF, the pretension torque instead). Output limits
default to the torques of the tension limits, ``[r t_min / g, r t_max / g]``. Anti-windup:
``clamping``
(conditional integration: the integrator does not move in the direction that deepens the
saturation) or ``back_calculation`` (``z += dt (e - (tau_cmd - tau) / (Ki Tt))``, note the
sign of (2)), Astrom & Hagglund, *Advanced PID Control*, 2006, sec. 3.5.

``output: servo`` (command kind MOTOR_ANGLE): the setpoints ``clip(theta_sp, angle_min,
angle_max)`` for the position servo in the motor, with (unless ``feedforward: none``) the
stretch of the pretension ``t_pre`` reeled in on the ``elastic`` plant (only there: on rigid
cables the offset would make the servos pull against each other), so that elastic cables
stay taut instead of ending at their unstretched length with zero tension::

    theta_sp = theta_ref - g L(q_ref) t_pre / ((EA + t_pre) r)                           (3)

(the unstretched length holding ``t_pre`` at length ``L`` is ``EA L / (EA + t_pre)``; no
offset for a cable without stiffness data). Seed 002: the Dynamixel's own PID closes the
loop; the simulator's servo model takes its gains from the scenario's ``actuator:`` section,
which :meth:`JointPID.servo_actuator` fills from this config, and
:func:`dynamixel_gains_to_si` converts the seed's control-table gains Kp = 240, Ki = 48.83,
Kd = 2.4). The PID gains of the config are not used by the step in this mode.

Dynamixel units (ROBOTIS e-Manual, MX-64(2.0) control table, "Position PID Gain (80, 82,
84)"): the internal gains are ``K_P = KPP_TBL / 128``, ``K_I = KPI_TBL / 65536``,
``K_D = KPD_TBL / 16``, acting on the position error in encoder ticks and producing PWM
counts (``PWM Limit`` 885 = 100 %). See :func:`dynamixel_gains_to_si` for the conversion to
N m/rad and its assumptions.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ._kernels import clip, motor_angles_into, ref_cables_ws_size, reference_cables
from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    meas_motor_angles,
    meas_motor_speeds,
    param_names,
    register_controller,
    rob_cable,
    rob_m,
    rob_n,
)
from .computed_torque import nonneg_gain
from .feedforward import tensions_for_accel, wrench_ws_size

# ----------------------------------------------------------------------------- Dynamixel units

#: ROBOTIS e-Manual, MX-64(2.0), Position PID Gain(80, 82, 84): K = K_TBL / divisor
DXL_KP_DIV = 128.0
DXL_KI_DIV = 65536.0
DXL_KD_DIV = 16.0
#: MX-64(2.0) PWM Limit(36) initial value: 885 counts = 100 % duty
DXL_PWM_FULL = 885.0
#: seed 002, Table 5 (read as control-table values)
SEED002_GAINS = {"kp": 240.0, "ki": 48.83, "kd": 2.4}


def dynamixel_gains_to_si(kp_tbl: float, ki_tbl: float, kd_tbl: float, *,
                          stall_torque: float = 6.0, ticks_per_rev: int = 4096,
                          pwm_full: float = DXL_PWM_FULL,
                          cycle: float = 1e-3) -> dict[str, float]:
    """Dynamixel MX (Protocol 2.0) position-PID control-table gains -> SI motor-shaft gains.

    Parameters
    ----------
    kp_tbl, ki_tbl, kd_tbl : float
        Position P/I/D Gain (addresses 84, 82, 80) as written to the control table.
    stall_torque : float
        Output torque at 100 % PWM and zero speed (N m; MX-64 at 12 V: 6.0).
    ticks_per_rev : int
        Encoder ticks per output revolution (4096 for the MX-64).
    pwm_full : float
        PWM counts for 100 % duty (the PWM Limit, 885).
    cycle : float
        Period of the servo's internal control loop (s). **Assumption**: the e-Manual does
        not state it; 1 ms is used by default. It scales the I and D gains only.

    Returns
    -------
    dict
        ``kp`` (N m/rad), ``ki`` (N m/(rad s)), ``kd`` (N m s/rad): the gains of
        ``tau = kp e + ki int(e) dt + kd e_dot`` on the output shaft, for the simulator's
        servo model (scenario ``actuator:``).

    Notes
    -----
    e-Manual: ``K_P = KPP_TBL / 128``, ``K_I = KPI_TBL / 65536``, ``K_D = KPD_TBL / 16``; the
    controller maps the error in ticks to PWM counts. With the torque proportional to the
    duty at stall (``tau = stall_torque * PWM / pwm_full``, back-EMF ignored, the speed
    limit is the servo model's torque-speed line), one tick = ``2 pi / ticks_per_rev`` rad,
    the integral summed once per ``cycle`` and the derivative a difference per ``cycle``::

        kp_SI = K_P c,  ki_SI = K_I c / cycle,  kd_SI = K_D c cycle,
        c = (stall_torque / pwm_full) (ticks_per_rev / 2 pi)

    Seed 002 (Kp 240, Ki 48.83, Kd 2.4) gives about 8.3 N m/rad, 5.4 N m/(rad s) and
    0.0104 N m s/rad.
    """
    for name, v in (("kp_tbl", kp_tbl), ("ki_tbl", ki_tbl), ("kd_tbl", kd_tbl)):
        if not (math.isfinite(v) and v >= 0):
            from ..errors import InputError

            raise InputError(f"{name} must be a finite number >= 0, got {v}")
    c = stall_torque / pwm_full * ticks_per_rev / (2.0 * math.pi)
    return {"kp": kp_tbl / DXL_KP_DIV * c, "ki": ki_tbl / DXL_KI_DIV * c / cycle,
            "kd": kd_tbl / DXL_KD_DIV * c * cycle}


def si_gains_to_dynamixel(kp: float, ki: float, kd: float, *, stall_torque: float = 6.0,
                          ticks_per_rev: int = 4096, pwm_full: float = DXL_PWM_FULL,
                          cycle: float = 1e-3) -> dict[str, int]:
    """Inverse of :func:`dynamixel_gains_to_si`, rounded to the integer table values
    (0..16383 each)."""
    c = stall_torque / pwm_full * ticks_per_rev / (2.0 * math.pi)
    vals = {"kp_tbl": kp / c * DXL_KP_DIV, "ki_tbl": ki * cycle / c * DXL_KI_DIV,
            "kd_tbl": kd / (c * cycle) * DXL_KD_DIV}
    return {k: int(min(max(round(v), 0), 16383)) for k, v in vals.items()}


# ----------------------------------------------------------------------------- controller


class JointPIDConfig(ControllerConfig):
    """``controller: {type: joint_pid, output: torque, kp: 2.0, ki: 5.0, kd: 0.05}``.

    output : ``torque`` (TORQUE command, the PID runs here) or ``servo`` (MOTOR_ANGLE
        setpoints, the PID runs in the servo model).
    kp (N m/rad), ki (N m/(rad s)), kd (N m s/rad) : one value or one per motor.
    feedforward : ``none``, ``pretension`` or ``model`` (see the module docstring).
    pretension : N; default ``t_min + 0.05 (t_max - t_min)`` per cable.
    u_min, u_max : torque limits (N m); default the torques of ``t_min`` and ``t_max``.
    angle_min, angle_max : setpoint limits in servo mode (rad); default unlimited.
    anti_windup : ``clamping`` or ``back_calculation``; tracking_time : ``Tt`` (s).
    """

    type: Literal["joint_pid"] = "joint_pid"
    output: Literal["torque", "servo"] = "torque"
    kp: float | list[float] = 2.0
    ki: float | list[float] = 5.0
    kd: float | list[float] = 0.05
    feedforward: Literal["none", "pretension", "model"] = "pretension"
    pretension: float | list[float] | None = None
    u_min: float | list[float] | None = Field(None, json_schema_extra={"unit": "N m"})
    u_max: float | list[float] | None = Field(None, json_schema_extra={"unit": "N m"})
    angle_min: float | list[float] | None = Field(None, json_schema_extra={"unit": "rad"})
    angle_max: float | list[float] | None = Field(None, json_schema_extra={"unit": "rad"})
    anti_windup: Literal["clamping", "back_calculation"] = "clamping"
    tracking_time: float | None = Field(None, gt=0, json_schema_extra={"unit": "s"})


@njit(cache=True, error_model="numpy")
def joint_pid_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eqs. (1)-(2); aux ``[max |e| (rad), integral_max]`` (+ ``icf_status`` with model ff).

    ``params = [kp | ki | kd | tau_ff_const | u_min | u_max | amin | amax | tt (m each) |
    servo | ff_mode | back | stretch]`` (``stretch``: eq. (3) on, set by
    :meth:`JointPID.for_plant`).
    """
    n = rob_n(rob)
    m = rob_m(rob)
    th = ws[0:m]
    thd = ws[m:2 * m]
    tff = ws[2 * m:3 * m]
    ld = ws[3 * m:4 * m]
    rest = ws[4 * m:]
    # eq. (1): the reference through the model IK, as motor angles
    L = reference_cables(rob, ref, rest, ld)
    motor_angles_into(rob, L, ld, th, thd)
    servo = params[9 * m] > 0.5
    ffm = int(params[9 * m + 1])
    back = params[9 * m + 2] > 0.5
    stretch = params[9 * m + 3] > 0.5
    ang = meas_motor_angles(meas, n, m)
    spd = meas_motor_speeds(meas, n, m)
    emax = 0.0
    for i in range(m):
        emax = max(emax, abs(th[i] - ang[i]))
    out[m] = emax
    if servo:
        rd = rob_cable(rob, 0)
        gr = rob_cable(rob, 3)
        ea = rob_cable(rob, 7)
        for i in range(m):
            sp = th[i]
            if stretch and ea[i] > 0.0:  # reel in the stretch of the pretension, eq. (3)
                tp = gr[i] * params[3 * m + i] / rd[i]
                sp -= gr[i] * L[i] * tp / ((ea[i] + tp) * rd[i])
            out[i] = clip(sp, params[6 * m + i], params[7 * m + i])
        out[m + 1] = 0.0
        out[m + 2] = 0.0
        return
    st = 0
    if ffm == 2:
        rd = rob_cable(rob, 0)
        gr = rob_cable(rob, 3)
        st = tensions_for_accel(ref[0:n], ref[n:2 * n], ref[2 * n:3 * n], rob, rest, tff)
        for i in range(m):
            if st == 2:  # no distribution (rank deficient, m < n): the pretension torque
                tff[i] = params[3 * m + i]
            else:
                tff[i] = rd[i] * tff[i] / gr[i]
    else:
        for i in range(m):
            tff[i] = params[3 * m + i]
    imax = 0.0
    for i in range(m):
        kp = params[i]
        ki = params[m + i]
        kd = params[2 * m + i]
        umin = params[4 * m + i]
        umax = params[5 * m + i]
        e = th[i] - ang[i]
        ed = thd[i] - spd[i]
        z = state[i] + dt * e
        u = tff[i] - (kp * e + ki * z + kd * ed)
        uc = clip(u, umin, umax)
        if back:
            if ki > 0.0:
                z = state[i] + dt * (e - (uc - u) / (ki * params[8 * m + i]))
        elif uc != u:
            # clamping: keep z where moving it would deepen the saturation (u falls with z)
            if (u > umax and e < 0.0) or (u < umin and e > 0.0):
                z = state[i]
        state[i] = z
        out[i] = uc
        imax = max(imax, abs(ki * z))
    out[m + 1] = imax
    out[m + 2] = st


@register_controller
class JointPID(Controller):
    """Joint-space PID per motor on IK motor angles (seed 002); torque or servo setpoints."""

    config_cls = JointPIDConfig
    kind = CommandKind.TORQUE
    step = staticmethod(joint_pid_step)
    needs = ("motor_angles", "motor_speeds")

    def __init__(self, config: JointPIDConfig | dict, robot) -> None:
        super().__init__(config, robot)
        # the command kind depends on the config (per-instance ``kind``, see Controller)
        self.kind = (CommandKind.MOTOR_ANGLE if self.config.output == "servo"
                     else CommandKind.TORQUE)

    def build_params(self) -> np.ndarray:
        from ..errors import ConfigError

        rb = self.robot
        n, m = rb.n_dof, rb.n_cables
        cfg = self.config
        kp = nonneg_gain(cfg.kp, m, "kp")
        ki = nonneg_gain(cfg.ki, m, "ki")
        kd = nonneg_gain(cfg.kd, m, "kd")
        r, g = np.asarray(rb.drum_radius, float), np.asarray(rb.gear_ratio, float)
        tmin, tmax = np.asarray(rb.t_min, float), np.asarray(rb.t_max, float)
        pre = (tmin + 0.05 * (tmax - tmin) if cfg.pretension is None
               else nonneg_gain(cfg.pretension, m, "pretension"))
        # "model" keeps the pretension torque as its fallback where the distribution fails
        tff = r * pre / g if cfg.feedforward in ("pretension", "model") else np.zeros(m)
        u_min = r * tmin / g if cfg.u_min is None else _vec(cfg.u_min, m, "u_min")
        u_max = r * tmax / g if cfg.u_max is None else _vec(cfg.u_max, m, "u_max")
        if np.any(u_min >= u_max):
            raise ConfigError("controller 'u_min' must be below 'u_max' for every motor")
        amin = np.full(m, -np.inf) if cfg.angle_min is None else _vec(cfg.angle_min, m,
                                                                       "angle_min")
        amax = np.full(m, np.inf) if cfg.angle_max is None else _vec(cfg.angle_max, m,
                                                                      "angle_max")
        if cfg.tracking_time is not None:
            tt = np.full(m, float(cfg.tracking_time))
        else:
            tt = np.where(ki > 0, kp / np.where(ki > 0, ki, 1.0), 1.0)
            tt = np.where(tt > 0, tt, 1.0)
        self.n_state = m
        self.workspace_size = 4 * m + max(ref_cables_ws_size(n, m), wrench_ws_size(n, m))
        self.aux_names = ("angle_error_max", "integral_max", "icf_status")
        ffm = {"none": 0, "pretension": 1, "model": 2}[cfg.feedforward]
        self.param_names = param_names(
            rb, ("kp", "cable"), ("ki", "cable"), ("kd", "cable"), ("torque_ff", "cable"),
            ("u_min", "cable"), ("u_max", "cable"), ("angle_min", "cable"),
            ("angle_max", "cable"), ("tracking_time", "cable"), ("servo", 1),
            ("feedforward_mode", 1), ("back_calculation", 1), ("stretch_offset", 1))
        return np.concatenate([kp, ki, kd, tff, u_min, u_max, amin, amax, tt,
                               [float(cfg.output == "servo"), float(ffm),
                                float(cfg.anti_windup == "back_calculation"), 0.0]])

    def for_plant(self, plant: str) -> None:
        """Eq. (3) (the pretension stretch in the servo setpoints) only on ``elastic``
        cables: on rigid ones the offset would make the servos pull against each other."""
        self.params[self.param_names.index("stretch_offset")] = float(
            plant == "elastic" and self.config.output == "servo"
            and self.config.feedforward != "none")

    def servo_actuator(self) -> dict[str, float]:
        """The config's gains as a scenario ``actuator:`` mapping (servo mode)."""
        kp = float(np.mean(np.atleast_1d(self.config.kp)))
        ki = float(np.mean(np.atleast_1d(self.config.ki)))
        kd = float(np.mean(np.atleast_1d(self.config.kd)))
        return {"kp": kp, "ki": ki, "kd": kd}


def _vec(value: float | list[float], size: int, name: str) -> np.ndarray:
    from .base import expand_gain

    return expand_gain(value, size, name)
