"""Feedback linearisation (computed torque) of the 3-[P-2(US)] robot in joint space.

The comparison controller of seed 003 (Mazare & Taghizadeh 2016: "a feedback linearization
controller"). With the nominal joint-space model ``M_q, h_q`` of eq. (7) of
:mod:`cdprkit.dynamics.linkage` (the controller's ``rob``, which may differ from the plant)::

    e = q_r - q,   a = q_dd_r + Kd e_dot + Kp e                                         (1)
    tau = M_q(q) a + h_q(q, q_dot) - tau_f,model(q_dot)                                   (2)

so that an exact model gives ``e_dd + Kd e_dot + Kp e = 0`` (Khalil & Dombre, *Modeling,
Identification and Control of Robots*, 2002, ch. 14). ``q_r, q_dot_r, q_dd_r`` come from the
platform reference through the closed-form IK and eqs. (3), (5) of
:mod:`cdprkit.kinematics.linkage`. The forces are clipped to the model's force limits.

Command: actuator forces (N) in ``out[:3]`` (command kind FORCE: prismatic actuator
forces along the rails, N). Aux: ``error_norm`` (|e|, m),
``model_status`` (0 = the model was evaluated at the measured joints' FK pose).
Linkage robots only (for cable robots use ``computed_torque``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ..errors import ConfigError
from ..model.linkage import LinkageRobot
from ._linkage import (
    _HH,
    _MM,
    _QDDR,
    _QDR,
    _QR,
    MEAS_Q,
    MEAS_QD,
    WS_SIZE,
    clip_forces,
    joint_reference_into,
    measured_model_into,
    model_friction,
)
from .base import CommandKind, Controller, ControllerConfig, register_controller
from .computed_torque import nonneg_gain


class FeedbackLinearizationConfig(ControllerConfig):
    """``controller: {type: feedback_linearization, kp: 400, kd: 40}`` (linkage robots; gains
    one value or one per actuator; the defaults put both error poles at -20 rad/s)."""

    type: Literal["feedback_linearization"] = "feedback_linearization"
    kp: float | list[float] = Field(400.0, description="proportional gain Kp (1/s^2)")
    kd: float | list[float] = Field(40.0, description="derivative gain Kd (1/s)")
    friction: bool = Field(True, description="subtract the model's rail friction")


@njit(cache=True, error_model="numpy")
def feedback_linearization_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eqs. (1)-(2); aux ``[error_norm, model_status]``."""
    joint_reference_into(ref, rob, ws)
    st = measured_model_into(meas, rob, ws)
    fr = params[6] > 0.5
    en = 0.0
    for i in range(3):
        e = ws[_QR + i] - meas[MEAS_Q + i]
        ed = ws[_QDR + i] - meas[MEAS_QD + i]
        en += e * e
        ws[_QR + i] = ws[_QDDR + i] + params[3 + i] * ed + params[i] * e  # a, eq. (1)
    for i in range(3):
        s = ws[_HH + i]
        for j in range(3):
            s += ws[_MM + 3 * i + j] * ws[_QR + j]
        if fr:
            s -= model_friction(rob, i, meas[MEAS_QD + i])
        out[i] = s
    clip_forces(rob, out)
    out[3] = np.sqrt(en)
    out[4] = st


def require_linkage(robot: object, controller: str) -> LinkageRobot:
    """The robot if it is a linkage robot, else a :class:`ConfigError` naming alternatives."""
    if not isinstance(robot, LinkageRobot):
        raise ConfigError(f"controller {controller!r} is for the p2us3 linkage family (joint-"
                          f"space actuator forces); robot {getattr(robot, 'name', robot)!r} is "
                          "a cable robot: use computed_torque or smc")
    return robot


@register_controller
class FeedbackLinearization(Controller):
    """Computed torque with the nominal linkage model + PD (command: actuator forces)."""

    config_cls = FeedbackLinearizationConfig
    kind = CommandKind.FORCE
    step = staticmethod(feedback_linearization_step)

    def build_params(self) -> np.ndarray:
        require_linkage(self.robot, "feedback_linearization")
        cfg = self.config
        self.workspace_size = WS_SIZE
        self.aux_names = ("error_norm", "model_status")
        return np.concatenate([nonneg_gain(cfg.kp, 3, "kp"), nonneg_gain(cfg.kd, 3, "kd"),
                               [float(cfg.friction)]])
