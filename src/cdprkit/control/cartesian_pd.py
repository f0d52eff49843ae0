"""Cartesian PD with model feed-forward and tension distribution.

``a = q_dd_ref + Kd (q_d_ref - q_d) + Kp (q_ref - q)`` (pose coordinates, per axis), then the
cable wrench ``f = M(q) nu_dot(a) + h(q, nu)`` of the controller's model is distributed with the
improved closed form (``t_min <= t <= t_max``). Command kind: cable tensions. With
``feedforward: false`` the reference acceleration term ``q_dd_ref`` is dropped.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit

from .._views import borrow
from ._kernels import pd_accel_into, pose_error_norm
from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    expand_gain,
    param_names,
    register_controller,
    rob_m,
    rob_n,
)
from .feedforward import tensions_for_accel, wrench_ws_size


class CartesianPDConfig(ControllerConfig):
    """``controller: {type: cartesian_pd, kp: [..], kd: [..]}``.

    kp : 1/s^2, one value or one per DOF. kd : 1/s, one value or one per DOF.
    feedforward : include the reference acceleration (default true).
    """

    type: Literal["cartesian_pd"] = "cartesian_pd"
    kp: float | list[float] = 400.0
    kd: float | list[float] = 40.0
    feedforward: bool = True


@njit(cache=True, error_model="numpy")
def cartesian_pd_step(t, dt, meas, ref, params, state, rob, ws, out):
    """PD on the pose error + inverse dynamics + ICF; aux ``[icf_status, |e|]``."""
    meas, ref, params, state = borrow(meas), borrow(ref), borrow(params), borrow(state)
    rob, ws, out = borrow(rob), borrow(ws), borrow(out)  # no refcounts (see borrow)
    n = rob_n(rob)
    m = rob_m(rob)
    a = ws[0:n]
    pd_accel_into(meas, ref, params[0:n], params[n:2 * n], params[2 * n], a)
    st = tensions_for_accel(meas[0:n], meas[n:2 * n], a, rob, ws[n:], out[0:m])
    out[m] = st
    out[m + 1] = pose_error_norm(meas, ref, n)


@register_controller
class CartesianPD(Controller):
    """Cartesian PD + inverse dynamics + tension distribution (command: tensions)."""

    config_cls = CartesianPDConfig
    kind = CommandKind.TENSION
    step = staticmethod(cartesian_pd_step)
    plain_gains = ("kp", "kd")

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        cfg = self.config
        self.workspace_size = n + wrench_ws_size(n, m)
        self.aux_names = ("icf_status", "error_norm")
        self.param_names = param_names(self.robot, ("kp", "dof"), ("kd", "dof"),
                                       ("feedforward", 1))
        return np.concatenate([expand_gain(cfg.kp, n, "kp"), expand_gain(cfg.kd, n, "kd"),
                               [1.0 if cfg.feedforward else 0.0]])
