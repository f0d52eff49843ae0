"""Cascade control of seed 004 (Khalilpour et al., Fig. 4, eqs. 10-12): outer PD on the pose,
force distribution with a null-space term, inner PI on the measured cable forces.

Outer loop (workspace PD, eq. 12, plus gravity compensation; pose coordinates)::

    f_d = Kp (x_d - x) + Kv (x_d_dot - x_dot) - w_g(x)  [+ M(x) x_d_ddot with feedforward]

(seed 004 calls Kp, Kv "PI" in one place and "PD" in another; eq. 12 is a PD). ``w_g`` is the
gravity wrench of the controller's model (the paper omits it; a suspended robot cannot hover
without it or an integrator).

Force distribution (eq. 11, ``tau_d = J^+ f_d + Q``, Q a null-space term)::

    tau_d = t_p + W^+ (f_d - W t_p) = W^+ f_d + (I - W^+ W) t_p,    W^+ = W^T (W W^T)^-1

with the pretension vector ``t_p`` in the null space (the closed form of Pott et al. 2009,
:func:`cdprkit.statics._kernels.icf_into`, run with the bounds ``[t_min, 2 t_p - t_min]`` whose
midpoint is ``t_p``, so that cables are re-solved at ``t_min`` when the plain closed form would
go below it: the "improved" closed form).

Inner loop (force PI, eq. 10, on the measured tensions ``tau``), as a motor torque (positive
reels in) with the static feed-forward of the desired tension::

    u = (r / g) [ ff tau_d + Kp_t (tau_d - tau) + Ki_t int (tau_d - tau) dt ]

clipped to ``[u_min, u_max]`` (default ``[0, r t_max / g]``) with conditional integration as
anti-windup. ``Kp_t`` (dimensionless) must stay below 1 on plants whose measured tension
follows the previous command algebraically (``rigid_winch``): the discrete inner loop has a
pole at ``-Kp_t``. Command kind: TORQUE. State: the force integrators (m,).

Defaults are tuned for the library robot ``arascam`` (4.5 kg): Kp = 400 N/m, Kv = 60 N s/m.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from .._views import view2d
from ..statics._kernels import gravity_wrench_into, icf_workspace_size
from ._kernels import (
    clip,
    ik_ws_size,
    model_ik,
    model_mass_into,
    pose_error_norm,
    saturated_icf,
)
from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    meas_tensions,
    param_names,
    register_controller,
    rob_cable,
    rob_com,
    rob_gravity,
    rob_m,
    rob_mass,
    rob_motion,
    rob_n,
)
from .computed_torque import nonneg_gain

# ----------------------------------------------------------------------------- shared outer loop


def outer_ws_size(n: int, m: int) -> int:
    """Scratch of :func:`outer_pd_tensions`."""
    return ik_ws_size(n, m) + n * n + 2 * n + icf_workspace_size(n, m)


@njit(cache=True, inline="always")
def outer_pd_tensions(meas: np.ndarray, ref: np.ndarray, kp: np.ndarray, kv: np.ndarray,
                      ff: bool, tlo: np.ndarray, thi: np.ndarray, rob: np.ndarray,
                      ws: np.ndarray, td: np.ndarray) -> float:
    """Outer PD wrench ``f_d`` at the measured pose and its distribution ``tau_d`` (m,).

    ``f_d = Kp (x_d - x) + Kv (x_d_dot - x_dot) - w_g(x) [+ M(x) x_d_ddot]`` (eq. 12 of the
    module docstring, ``w_g`` from :func:`cdprkit.statics._kernels.gravity_wrench_into`),
    distributed with :func:`cdprkit.statics._kernels.icf_into` within ``[tlo, thi]``
    (through :func:`cdprkit.control._kernels.saturated_icf`: an infeasible result is
    saturated to ``[tlo, thi]``, a rank-deficient one is the midpoint, the pretension).

    Parameters
    ----------
    meas, ref : measurement and reference vectors (layouts of ``docs/controllers.md``).
    kp, kv : (n,) PD gains (N/m or N m/rad; N s/m or N m s/rad).
    ff : add ``M(x) x_d_ddot`` (the reference acceleration through the model mass).
    tlo, thi : (m,) bounds of the distribution (midpoint = the null-space pretension).
    rob : packed model robot. ws : scratch (:func:`outer_ws_size`). td : (m,) output (N).

    Returns
    -------
    float
        The ICF status (0 feasible, 1 infeasible, 2 rank deficient); ``ws`` starts with the
        model IK at the measured pose (layout of :func:`cdprkit.control._kernels.model_ik`:
        lengths ``L(x)`` in ``ws[0:m]``) on return.
    """
    n = rob_n(rob)
    m = rob_m(rob)
    q = meas[0:n]
    _L, _U, W, R = model_ik(rob, q, ws)
    j = ik_ws_size(n, m)
    M = view2d(ws[j:j + n * n], n, n)
    j += n * n
    wg = ws[j:j + n]
    f = ws[j + n:j + 2 * n]
    iw = ws[j + 2 * n:]
    gravity_wrench_into(rob_motion(rob), R, rob_mass(rob), rob_com(rob), rob_gravity(rob), wg)
    for a in range(n):
        f[a] = kp[a] * (ref[a] - q[a]) + kv[a] * (ref[n + a] - meas[n + a]) - wg[a]
    if ff:
        model_mass_into(rob, R, M)
        for a in range(n):
            s = 0.0
            for b in range(n):
                s += M[a, b] * ref[2 * n + b]
            f[a] += s
    return float(saturated_icf(W, f, tlo, thi, td, iw))


def pretension_bounds(robot, pretension: float | list[float] | None) -> tuple[np.ndarray,
                                                                              np.ndarray]:
    """Distribution bounds ``[t_min, min(t_max, 2 t_p - t_min)]`` for the pretension ``t_p``
    (default ``t_min + 0.1 (t_max - t_min)``)."""
    from ..errors import ConfigError

    m = robot.n_cables
    tmin = np.asarray(robot.t_min, float)
    tmax = np.asarray(robot.t_max, float)
    tp = (tmin + 0.1 * (tmax - tmin) if pretension is None
          else nonneg_gain(pretension, m, "pretension"))
    if np.any(tp <= tmin) or np.any(tp >= tmax):
        raise ConfigError(f"controller 'pretension': every value must lie strictly between "
                          f"t_min and t_max ({tmin.tolist()} .. {tmax.tolist()} N), got "
                          f"{np.atleast_1d(tp).tolist()}")
    return tmin.copy(), np.minimum(tmax, 2.0 * tp - tmin)


# ----------------------------------------------------------------------------- controller


class CascadeConfig(ControllerConfig):
    """``controller: {type: cascade, kp: 400, kv: 60, kp_force: 0.5, ki_force: 20}``.

    kp (N/m, N m/rad), kv (N s/m, N m s/rad) : outer PD, one value or one per DOF.
    feedforward : add the reference acceleration through the model mass (default false, as
        in the paper's model-independent loop).
    pretension : null-space pretension ``t_p`` (N); default ``t_min + 0.1 (t_max - t_min)``.
    kp_force (1), ki_force (1/s) : inner force PI, one value or one per cable.
    force_feedforward : include ``tau_d`` itself in the torque (default true).
    u_min, u_max : motor torque limits (N m); default ``0`` and ``r t_max / g``.
    """

    type: Literal["cascade"] = "cascade"
    kp: float | list[float] = 400.0
    kv: float | list[float] = 60.0
    feedforward: bool = False
    pretension: float | list[float] | None = Field(None, json_schema_extra={"unit": "N"})
    kp_force: float | list[float] = 0.5
    ki_force: float | list[float] = 20.0
    force_feedforward: bool = True
    u_min: float | list[float] | None = Field(None, json_schema_extra={"unit": "N m"})
    u_max: float | list[float] | None = Field(None, json_schema_extra={"unit": "N m"})


@njit(cache=True, error_model="numpy")
def cascade_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eqs. (10)-(12); aux ``[icf_status, |e|, min tau_d]``.

    ``params = [kp | kv (n each) | tlo | thi | kpf | kif | u_min | u_max (m each) | ff | fff]``.
    """
    n = rob_n(rob)
    m = rob_m(rob)
    rd = rob_cable(rob, 0)
    gr = rob_cable(rob, 3)
    b = 2 * n
    td = ws[0:m]
    st = outer_pd_tensions(meas, ref, params[0:n], params[n:2 * n], params[b + 6 * m] > 0.5,
                           params[b:b + m], params[b + m:b + 2 * m], rob, ws[m:], td)
    fff = params[b + 6 * m + 1]
    tau = meas_tensions(meas, n, m)
    tdmin = np.inf
    for i in range(m):
        kpf = params[b + 2 * m + i]
        kif = params[b + 3 * m + i]
        umin = params[b + 4 * m + i]
        umax = params[b + 5 * m + i]
        ef = td[i] - tau[i]
        z = state[i] + dt * ef
        c = rd[i] / gr[i]
        u = c * (fff * td[i] + kpf * ef + kif * z)
        if (u > umax and ef > 0.0) or (u < umin and ef < 0.0):
            z = state[i]  # conditional integration
        state[i] = z
        out[i] = clip(u, umin, umax)
        tdmin = min(tdmin, td[i])
    out[m] = st
    out[m + 1] = pose_error_norm(meas, ref, n)
    out[m + 2] = tdmin


def torque_limits(robot, u_min, u_max) -> tuple[np.ndarray, np.ndarray]:
    """Motor torque limits (m,) each, default ``[0, r t_max / g]``."""
    from ..errors import ConfigError
    from .base import expand_gain

    m = robot.n_cables
    c = np.asarray(robot.drum_radius, float) / np.asarray(robot.gear_ratio, float)
    lo = np.zeros(m) if u_min is None else expand_gain(u_min, m, "u_min")
    hi = c * np.asarray(robot.t_max, float) if u_max is None else expand_gain(u_max, m,
                                                                              "u_max")
    if np.any(lo >= hi):
        raise ConfigError("controller 'u_min' must be below 'u_max' for every motor")
    return lo, hi


def outer_loop_params(robot, cfg, inner: tuple[str, ...]) -> np.ndarray:
    """``params`` of a controller on the shared outer loop (cascade, wave-based)::

        [kp | kv (n each) | tlo | thi | inner gains | u_min | u_max (m each) | ff | fff]

    with the per-cable gains named ``inner`` (fields of ``cfg``) in that order."""
    n, m = robot.n_dof, robot.n_cables
    tlo, thi = pretension_bounds(robot, cfg.pretension)
    lo, hi = torque_limits(robot, cfg.u_min, cfg.u_max)
    return np.concatenate([nonneg_gain(cfg.kp, n, "kp"), nonneg_gain(cfg.kv, n, "kv"), tlo, thi,
                           *(nonneg_gain(getattr(cfg, k), m, k) for k in inner), lo, hi,
                           [float(cfg.feedforward), float(cfg.force_feedforward)]])


def outer_loop_names(robot, inner: tuple[str, ...]) -> tuple[str, ...]:
    """Names of :func:`outer_loop_params`' entries."""
    return param_names(robot, ("kp", "dof"), ("kv", "dof"), ("t_low", "cable"),
                       ("t_high", "cable"), *((k, "cable") for k in inner), ("u_min", "cable"),
                       ("u_max", "cable"), ("feedforward", 1), ("force_feedforward", 1))


@register_controller
class Cascade(Controller):
    """Seed 004 cascade control: pose PD -> force distribution -> force PI (motor torques)."""

    config_cls = CascadeConfig
    kind = CommandKind.TORQUE
    step = staticmethod(cascade_step)
    needs = ("pose", "pose_rate", "tensions")

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        self.n_state = m
        self.workspace_size = m + outer_ws_size(n, m)
        self.aux_names = ("icf_status", "error_norm", "desired_tension_min")
        self.param_names = outer_loop_names(self.robot, ("kp_force", "ki_force"))
        return outer_loop_params(self.robot, self.config, ("kp_force", "ki_force"))
