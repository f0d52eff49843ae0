"""Cartesian PID with tension distribution (the PID baseline of seeds 000 and 004).

Per axis (pose coordinates), ``e = q_ref - q``, integrator ``z = int e dt``::

    a = ff q_dd_ref + Kp e + Ki z + Kd (q_d_ref - q_d)                       (1)

then the cable commands that make the controller's model accelerate by ``a``
(:func:`cdprkit.control.computed_torque.accel_tensions`): with ``feedforward: true`` the
full inverse dynamics ``f = M(q) nu_dot(a) + h(q, nu)``, otherwise ``f = M(q) a - w_g``
(mass scaling and gravity only, the classical "PID + gravity compensation"); the wrench is
distributed with the improved closed form (``t_min <= t <= t_max``); ``winch: true`` adds the
drum inertia/damping per cable (seed 000 eqs. 11-14). Gains are accelerations per unit error
(``Kp`` 1/s^2, ``Ki`` 1/s^3, ``Kd`` 1/s), so they carry over between robots of different mass.

Anti-windup: ``clamping`` (conditional integration: the integrator is frozen in a step whose
tension distribution is infeasible, i.e. the actuators saturate, and ``|Ki z|`` is limited to
``i_limit`` m/s^2 per axis) or ``back_calculation`` (``z += dt (e + (a_sat - a) / (Ki Tt))``
with the tracking time ``Tt``; ``a_sat`` is ``a`` clipped to ``+-a_limit`` and the same
``i_limit`` clamp applies). ``a_limit`` bounds the commanded acceleration per axis in both
modes (Astrom & Hagglund, *Advanced PID Control*, 2006, sec. 3.5). Command kind: TENSION.

State: ``z`` (n,), integrated with forward Euler, ``z_k = z_{k-1} + dt e_k``.
"""

from __future__ import annotations

import math
from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ._kernels import clip, pose_error_norm
from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    param_names,
    register_controller,
    rob_m,
    rob_n,
)
from .computed_torque import accel_tensions, accel_ws_size, nonneg_gain


class CartesianPIDConfig(ControllerConfig):
    """``controller: {type: cartesian_pid, kp: 400, ki: 1000, kd: 40}``.

    kp (1/s^2), ki (1/s^3), kd (1/s): one value or one per DOF.
    feedforward : reference acceleration + velocity products in the model (default true).
    winch : drum dynamics in the model (false for the ``rigid`` plant).
    anti_windup : ``clamping`` or ``back_calculation``.
    i_limit : bound of ``|Ki z|`` per axis (m/s^2, rad/s^2); default unlimited.
    a_limit : bound of the commanded acceleration per axis; default unlimited.
    tracking_time : ``Tt`` of back-calculation (s); default ``sqrt(Ti Td)`` with
        ``Ti = Kp/Ki``, ``Td = Kd/Kp`` (or ``Ti`` when ``Kd = 0``).
    """

    type: Literal["cartesian_pid"] = "cartesian_pid"
    kp: float | list[float] = 400.0
    ki: float | list[float] = 1000.0
    kd: float | list[float] = 40.0
    feedforward: bool = True
    winch: bool = True
    anti_windup: Literal["clamping", "back_calculation"] = "clamping"
    i_limit: float | list[float] | None = Field(None, json_schema_extra={"unit": "m/s^2, rad/s^2"})
    a_limit: float | list[float] | None = Field(None, json_schema_extra={"unit": "m/s^2, rad/s^2"})
    tracking_time: float | None = Field(None, gt=0, json_schema_extra={"unit": "s"})


@njit(cache=True, error_model="numpy")
def cartesian_pid_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eq. (1) + model + ICF with anti-windup; aux ``[icf_status, |e|, |Ki z|_max]``.

    ``params = [kp | ki | kd | i_limit | a_limit | tt (n each) | ff | winch | mode]``.
    """
    n = rob_n(rob)
    m = rob_m(rob)
    a = ws[0:n]
    z_old = ws[n:2 * n]
    ff = params[6 * n]
    back = params[6 * n + 2] > 0.5
    imax = 0.0
    for k in range(n):
        kp = params[k]
        ki = params[n + k]
        kd = params[2 * n + k]
        ilim = params[3 * n + k]
        alim = params[4 * n + k]
        e = ref[k] - meas[k]
        ed = ref[n + k] - meas[n + k]
        z_old[k] = state[k]
        z = state[k] + dt * e
        if ki > 0.0:
            zl = ilim / ki
            z = clip(z, -zl, zl)
        ak = ff * ref[2 * n + k] + kp * e + ki * z + kd * ed
        asat = clip(ak, -alim, alim)
        if back and ki > 0.0:
            z = state[k] + dt * (e + (asat - ak) / (ki * params[5 * n + k]))
            zl = ilim / ki
            z = clip(z, -zl, zl)
        state[k] = z
        a[k] = asat
        imax = max(imax, abs(ki * z))
    st = accel_tensions(meas[0:n], meas[n:2 * n], a, rob, ws[2 * n:], out[0:m], ff > 0.5,
                        params[6 * n + 1] > 0.5)
    if st != 0 and not back:
        for k in range(n):  # conditional integration: saturated actuators freeze z
            state[k] = z_old[k]
    out[m] = st
    out[m + 1] = pose_error_norm(meas, ref, n)
    out[m + 2] = imax


def tracking_times(kp: np.ndarray, ki: np.ndarray, kd: np.ndarray) -> np.ndarray:
    """Back-calculation tracking times (n,) (s) from the gains (n,): ``sqrt(Ti Td)`` with
    ``Ti = kp / ki`` and ``Td = kd / kp`` (``Ti`` alone without derivative action, 1 s when
    undefined), the usual choice between the two (Astrom & Hagglund, *Advanced PID
    Control*, 2006, sec. 3.5)."""
    tt = []
    for p, i, d in zip(kp.tolist(), ki.tolist(), kd.tolist(), strict=True):
        ti = p / i if i > 0 else 1.0
        td = d / p if p > 0 else 0.0
        t = math.sqrt(ti * td) if td > 0 else ti
        tt.append(t if t > 0 and math.isfinite(t) else 1.0)
    return np.array(tt, dtype=np.float64)


def limit_vector(value: float | list[float] | None, size: int, name: str) -> np.ndarray:
    """A limit (``None`` = unlimited -> +inf) as (size,), refusing values <= 0."""
    from ..errors import ConfigError

    if value is None:
        return np.full(size, np.inf)
    v = nonneg_gain(value, size, name)
    if np.any(v <= 0):
        raise ConfigError(f"controller {name!r}: values must be > 0, got {v.tolist()}")
    return v


@register_controller
class CartesianPID(Controller):
    """Cartesian PID + model + tension distribution, with anti-windup (tensions)."""

    config_cls = CartesianPIDConfig
    kind = CommandKind.TENSION
    step = staticmethod(cartesian_pid_step)
    plain_gains = ("kp", "ki", "kd")

    def derive_params(self, params: np.ndarray) -> None:
        """The back-calculation tracking times from the gains (when not configured)."""
        if self.config.tracking_time is None:
            n = self.robot.n_dof
            params[5 * n:6 * n] = tracking_times(params[:n], params[n:2 * n],
                                                 params[2 * n:3 * n])

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        cfg = self.config
        kp = nonneg_gain(cfg.kp, n, "kp")
        ki = nonneg_gain(cfg.ki, n, "ki")
        kd = nonneg_gain(cfg.kd, n, "kd")
        tt = (np.full(n, float(cfg.tracking_time)) if cfg.tracking_time is not None
              else tracking_times(kp, ki, kd))
        self.n_state = n
        self.workspace_size = 2 * n + accel_ws_size(n, m)
        self.aux_names = ("icf_status", "error_norm", "integral_max")
        self.param_names = param_names(
            self.robot, ("kp", "dof"), ("ki", "dof"), ("kd", "dof"), ("i_limit", "dof"),
            ("a_limit", "dof"), ("tracking_time", "dof"), ("feedforward", 1), ("winch", 1),
            ("back_calculation", 1))
        return np.concatenate([kp, ki, kd, limit_vector(cfg.i_limit, n, "i_limit"),
                               limit_vector(cfg.a_limit, n, "a_limit"), tt,
                               [float(cfg.feedforward), float(cfg.winch),
                                float(cfg.anti_windup == "back_calculation")]])
