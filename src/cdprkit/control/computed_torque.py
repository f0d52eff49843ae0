"""Computed torque (feedback linearisation) with the winch model, plus the shared model kernel.

Control law (pose coordinates, per axis, ``e = q_ref - q``)::

    q_dd_cmd = q_dd_ref + Kd (q_d_ref - q_d) + Kp (q_ref - q)                     (1)

and the cable commands that make the controller's model accelerate by ``q_dd_cmd``:
the platform wrench ``f = M(q) nu_dot + h(q, nu)`` (``nu = G q_d``,
``nu_dot = G q_dd_cmd + G_dot q_d``) is distributed over the cables with the improved closed
form (``W t = f``, ``t_min <= t <= t_max``), and with ``winch: true`` the drum dynamics of
seed 000 (eqs. 11-14, ``J theta_dd + C theta_d = r t - g tau``) are inverted per cable::

    t_cmd = t + D_J (W^T nu_dot - lvp) - D_C l_dot,   D_J = J / r^2,  D_C = C / r^2     (2)

(``l_ddot = -W^T nu_dot + lvp``, ``lvp`` the velocity-product part of the cable acceleration),
so that the command *tension* ``t_cmd = g tau / r`` (the plant's motor torque for a TENSION
command) produces the actual cable tension ``t`` (>= t_min) on the ``rigid_winch`` plant.
Substituting (2) into the plant gives ``e_dd + Kd e_d + Kp e = 0`` exactly when the model is
exact and the distribution is feasible: the linearised system is a decoupled double
integrator per axis (Khalil & Dombre, *Modeling, Identification and Control of Robots*,
2002, ch. 14; for CDPRs e.g. Pott, *Cable-Driven Parallel Robots*, Springer 2018, ch. 9).

Use ``winch: false`` with the ``rigid`` plant (ideal tension sources, no drum), where (2)
would add drum torques that do not exist. Command kind: TENSION.

:func:`accel_tensions` is the shared kernel of the model-based controllers (``smc``,
``cartesian_pid``, ``computed_torque``).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ..dynamics._kernels import (
    _views,
    cable_state_into,
    plant_ws_size,
    twist_acc_from_pose_into,
)
from ..statics._kernels import icf_workspace_size
from ._kernels import inverse_dynamics_into, pd_accel_into, pose_error_norm, saturated_icf
from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    expand_gain,
    param_names,
    register_controller,
    rob_cable,
    rob_geom,
    rob_m,
    rob_motion,
    rob_n,
)

# ----------------------------------------------------------------------------- shared kernel


def accel_ws_size(n: int, m: int) -> int:
    """Scratch length of :func:`accel_tensions`: ``nu, nu_dot, f`` (3n), the tension
    distribution's scratch, then the plant scratch of :func:`cable_state_into`."""
    return 3 * n + icf_workspace_size(n, m) + plant_ws_size(n, m)


@njit(cache=True, inline="always")
def accel_tensions(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, rob: np.ndarray,
                   ws: np.ndarray, t: np.ndarray, full_model: bool, winch: bool) -> int:
    """Cable commands (m,) making the model platform at ``(q, qd)`` accelerate by ``qdd``.

    Parameters
    ----------
    q, qd, qdd : (n,) float64
        Pose (m, rad), pose rate and the desired pose acceleration (pose coordinates).
    rob : (R,) float64
        Packed model robot (:func:`cdprkit.control.base.pack_robot`).
    ws : (accel_ws_size(n, m),) float64
        Scratch.
    t : (m,) float64
        Output: command tensions (N); the actual cable tensions when ``winch`` is false.
    full_model : bool
        True: ``f = M nu_dot + h(q, nu)`` (velocity products and gravity). False: the
        velocity products are dropped, ``f = M nu_dot - w_gravity``.
    winch : bool
        Add the drum inertia and damping terms, eq. (2) of the module docstring.

    Returns
    -------
    int
        Status of the tension distribution (:func:`cdprkit.control._kernels.saturated_icf`):
        0 feasible, 1 infeasible (the distributed part of ``t`` is the last ICF attempt
        saturated to ``[t_min, t_max]``), 2 rank-deficient structure matrix (mid-range).
    """
    motion = rob_motion(rob)
    n = rob_n(rob)
    m = rob_m(rob)
    rd = rob_cable(rob, 0)
    Jw = rob_cable(rob, 1)
    Cw = rob_cable(rob, 2)
    nu = ws[0:n]
    nud = ws[n:2 * n]
    f = ws[2 * n:3 * n]
    j = 3 * n + n * n + 3 * n + 2 * m  # + icf_workspace_size
    iw = ws[3 * n:j]
    pws = ws[j:]
    # plant scratch: cable lengths, speeds, velocity products, structure matrix, mass, bias
    (_L, ld, _t, _tau, _slack, lvp, _U, W, M, _b, _acc, _qd, h, _p, R, _bw, _sc, _q2, _ntmp,
     _A0) = _views(pws, n, m)
    twist_acc_from_pose_into(motion, q, qd, qdd, nu, nud)
    cable_state_into(motion, q, nu, rob_geom(rob), pws, winch)
    vel = nu
    if not full_model:  # gravity only: the bias wrench at zero twist
        for a in range(n):
            f[a] = 0.0
        vel = f
    inverse_dynamics_into(rob, R, vel, nud, M, h, f)
    st = saturated_icf(W, f, rob_cable(rob, 4), rob_cable(rob, 5), t, iw)
    if winch:
        for i in range(m):
            r2 = rd[i] * rd[i]
            s = -lvp[i]
            for a in range(n):
                s += W[a, i] * nud[a]
            t[i] += Jw[i] / r2 * s - Cw[i] / r2 * ld[i]
    return st


# ----------------------------------------------------------------------------- controller


class ComputedTorqueConfig(ControllerConfig):
    """``controller: {type: computed_torque, kp: .., kd: .., winch: true}``.

    kp : 1/s^2, one value or one per DOF (default 400: natural frequency 20 rad/s).
    kd : 1/s, one value or one per DOF (default 40: critical damping with kp = 400).
    winch : invert the drum dynamics too (eq. 2); false for the ``rigid`` plant.
    """

    type: Literal["computed_torque"] = "computed_torque"
    kp: float | list[float] = 400.0
    kd: float | list[float] = 40.0
    winch: bool = True
    velocity_products: bool = Field(True, description="include h(q, nu) beyond gravity")


@njit(cache=True, error_model="numpy")
def computed_torque_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eq. (1) + model inversion (2); aux ``[icf_status, |e|]``."""
    n = rob_n(rob)
    m = rob_m(rob)
    a = ws[0:n]
    pd_accel_into(meas, ref, params[0:n], params[n:2 * n], 1.0, a)
    st = accel_tensions(meas[0:n], meas[n:2 * n], a, rob, ws[n:], out[0:m],
                        params[2 * n] > 0.5, params[2 * n + 1] > 0.5)
    out[m] = st
    out[m + 1] = pose_error_norm(meas, ref, n)


def nonneg_gain(value: float | list[float], size: int, name: str) -> np.ndarray:
    """:func:`expand_gain` that also refuses negative values (they make the loop unstable)."""
    from ..errors import ConfigError

    g = expand_gain(value, size, name)
    if np.any(g < 0):
        raise ConfigError(f"controller gain {name!r}: values must be >= 0, got {g.tolist()}")
    return g


@register_controller
class ComputedTorque(Controller):
    """Feedback linearisation of the platform + winch model (command: tensions)."""

    config_cls = ComputedTorqueConfig
    kind = CommandKind.TENSION
    step = staticmethod(computed_torque_step)
    plain_gains = ("kp", "kd")

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        cfg = self.config
        self.workspace_size = n + accel_ws_size(n, m)
        self.aux_names = ("icf_status", "error_norm")
        self.param_names = param_names(self.robot, ("kp", "dof"), ("kd", "dof"),
                                       ("velocity_products", 1), ("winch", 1))
        return np.concatenate([nonneg_gain(cfg.kp, n, "kp"), nonneg_gain(cfg.kd, n, "kd"),
                               [float(cfg.velocity_products), float(cfg.winch)]])
