"""Sliding mode control of seed 000 (Inel & Zennir, eqs. 17-24), with tension distribution.

Per axis ``k`` (pose coordinates), with the tracking error ``e = q - q_ref`` and
``e_d = q_d - q_d_ref`` (seed 000 writes the regulation case ``q_d_ref = 0``)::

    s = C1 e + C2 e_d                                        (eqs. 17, 18)
    s_d = -K s - Q sign(s)                                   (eqs. 21, 22, reaching law)

Reading (the paper's eqs. 19-20, 23-24 are garbled in the source): differentiating the
surface, ``s_d = C1 e_d + C2 e_dd``, so the reaching law is met when::

    e_dd = -(C1 e_d + K s + Q sign(s)) / C2                  (eqs. 23, 24 divided by C2)
    q_dd_cmd = q_dd_ref + e_dd

which is the consistent reading of eqs. 23-24: their terms ``K1 x_d`` (``C1 + K C2``),
``K2 (x - x_ref)`` (``K C1``) and ``Q sign(s)`` are the terms above multiplied by ``C2``, and
the coupling terms ``sigma`` come from the off-diagonal mass terms that the model inversion
below removes. With the paper's gains ``C1 = 55000, C2 = 150, K = 150, Q = 100`` the sliding
dynamics ``e_d = -(C1/C2) e`` has the time constant 2.7 ms, the reaching dynamics 6.7 ms, and
the switching term is an acceleration of ``Q / C2 = 0.67 m/s^2``; the error dynamics on the
surface neighbourhood are ``e_dd + (C1/C2 + K) e_d + K (C1/C2) e = -(Q/C2) sign(s)``, i.e.
poles at ``-K`` and ``-C1/C2``. A control period of 1 ms or less is needed for these poles
(the paper's 6 ms sampling is its plotting grid).

Equivalent control from the model: the cable commands that give the model platform the
acceleration ``q_dd_cmd`` (:func:`cdprkit.control.computed_torque.accel_tensions`, with the
drum inertia and damping of seed 000 eqs. 8-14 when ``winch: true``), distributed with the
improved closed form so that every cable keeps ``t >= t_min`` (seed 000 sec. 4: "the cables
always taut with t_min positive").

``surface: absolute_velocity`` is the paper-literal reading of eq. 17 as printed,
``s = C1 (x - x_ref) + C2 x_dot`` (the absolute velocity, not the error rate): then
``s_d = C1 e_d + C2 x_dd`` and the reaching law gives ``q_dd_cmd = (s_d - C1 e_d) / C2``, with
no reference acceleration. On that surface ``s = 0`` the velocity is ``x_dot = -(C1/C2) e``,
so following a reference at speed ``v`` takes an error ``e = -(C2/C1) v`` (2.7 ms times the
speed for the paper's gains). The default ``error_rate`` is the tracking form of eqs. 17-18.

Boundary layer (``phi > 0``, in the units of ``s``): ``sign(s)`` is replaced by
``sat(s / phi)`` against chattering (Slotine & Li, *Applied Nonlinear Control*, 1991, 7.3).
Command kind: TENSION. Stateless.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from .._views import borrow
from ._kernels import clip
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

#: seed 000's gains (sec. 4): C12dx = 55000, C22dx = 150, K2dx = 150, Q2dx = 100 (x and y)
PAPER_GAINS = {"c1": 55000.0, "c2": 150.0, "k": 150.0, "q": 100.0}


class SMCConfig(ControllerConfig):
    """``controller: {type: smc, c1: 55000, c2: 150, k: 150, q: 100, phi: 0}``.

    c1 : weight of the position error in the surface (1 value or one per DOF).
    c2 : weight of the velocity error (s); must be > 0.
    k : proportional reaching gain (1/s). q : switching gain (units of ``c1 * m / s``).
    phi : boundary-layer width in units of ``s`` (0 = pure ``sign``).
    winch : include the drum dynamics in the equivalent control (false for the ``rigid``
        plant). velocity_products : include ``h(q, nu)`` beyond gravity.
    """

    type: Literal["smc"] = "smc"
    c1: float | list[float] = Field(PAPER_GAINS["c1"], json_schema_extra={"unit": "1"})
    c2: float | list[float] = Field(PAPER_GAINS["c2"], json_schema_extra={"unit": "s"})
    k: float | list[float] = Field(PAPER_GAINS["k"], json_schema_extra={"unit": "1/s"})
    q: float | list[float] = Field(PAPER_GAINS["q"], json_schema_extra={"unit": "m/s, rad/s"})
    phi: float | list[float] = Field(0.0, json_schema_extra={"unit": "m, rad"})
    winch: bool = True
    velocity_products: bool = Field(True, description="include h(q, nu) beyond gravity")
    surface: Literal["error_rate", "absolute_velocity"] = Field(
        "error_rate", description="s = C1 e + C2 e_dot (error_rate) or the paper-literal "
                                  "s = C1 e + C2 x_dot (absolute_velocity, eq. 17 as printed)")


@njit(cache=True, inline="always")
def smc_switch(s: float, phi: float) -> float:
    """``sign(s)`` for ``phi <= 0``, else ``sat(s / phi)``."""
    if phi > 0.0:
        return clip(s / phi, -1.0, 1.0)
    if s > 0.0:
        return 1.0
    if s < 0.0:
        return -1.0
    return 0.0


@njit(cache=True, error_model="numpy")
def smc_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Surface, reaching law, equivalent control; aux ``[icf_status, s_<dof>...]``.

    ``params = [c1 (n) | c2 (n) | k (n) | q (n) | phi (n) | velocity_products | winch |
    absolute_velocity]``.
    """
    meas, ref, params, state = borrow(meas), borrow(ref), borrow(params), borrow(state)
    rob, ws, out = borrow(rob), borrow(ws), borrow(out)  # no refcounts (see borrow)
    n = rob_n(rob)
    m = rob_m(rob)
    a = ws[0:n]
    absolute = params[5 * n + 2] > 0.5
    for j in range(n):
        c1 = params[j]
        c2 = params[n + j]
        e = meas[j] - ref[j]
        ed = meas[n + j] - ref[n + j]
        if absolute:  # eq. 17 as printed: s = C1 e + C2 x_dot
            s = c1 * e + c2 * meas[n + j]
            sd = -params[2 * n + j] * s - params[3 * n + j] * smc_switch(s, params[4 * n + j])
            a[j] = (sd - c1 * ed) / c2
        else:
            s = c1 * e + c2 * ed
            sd = -params[2 * n + j] * s - params[3 * n + j] * smc_switch(s, params[4 * n + j])
            a[j] = ref[2 * n + j] + (sd - c1 * ed) / c2
        out[m + 1 + j] = s
    st = accel_tensions(meas[0:n], meas[n:2 * n], a, rob, ws[n:], out[0:m],
                        params[5 * n] > 0.5, params[5 * n + 1] > 0.5)
    out[m] = st


def smc_surface(e: np.ndarray, e_dot: np.ndarray, c1: np.ndarray | float,
                c2: np.ndarray | float) -> np.ndarray:
    """Sliding surface ``s = C1 e + C2 e_dot`` (seed 000 eqs. 17-18), any shape (..., n)."""
    return np.asarray(c1) * np.asarray(e) + np.asarray(c2) * np.asarray(e_dot)


def smc_reaching(s: np.ndarray, k: np.ndarray | float, q: np.ndarray | float,
                 phi: np.ndarray | float = 0.0) -> np.ndarray:
    """Reaching law ``s_dot = -K s - Q sign(s)`` (seed 000 eqs. 21-22); ``sat(s/phi)`` for
    ``phi > 0``."""
    s = np.asarray(s, float)
    phi = np.broadcast_to(np.asarray(phi, float), s.shape)
    sw = np.where(phi > 0, np.clip(s / np.where(phi > 0, phi, 1.0), -1, 1), np.sign(s))
    return -np.asarray(k) * s - np.asarray(q) * sw


def smc_error_accel(e: np.ndarray, e_dot: np.ndarray, c1: np.ndarray | float,
                    c2: np.ndarray | float, k: np.ndarray | float, q: np.ndarray | float,
                    phi: np.ndarray | float = 0.0) -> np.ndarray:
    """Error acceleration ``e_dd = (s_dot - C1 e_dot) / C2`` that realises the reaching law."""
    s = smc_surface(e, e_dot, c1, c2)
    return (smc_reaching(s, k, q, phi) - np.asarray(c1) * np.asarray(e_dot)) / np.asarray(c2)


@register_controller
class SlidingMode(Controller):
    """Seed 000 sliding mode control + model-based equivalent control + ICF (tensions)."""

    config_cls = SMCConfig
    kind = CommandKind.TENSION
    step = staticmethod(smc_step)
    plain_gains = ("c1", "k", "q", "phi")

    def build_params(self) -> np.ndarray:
        from ..errors import ConfigError

        n, m = self.robot.n_dof, self.robot.n_cables
        cfg = self.config
        c2 = nonneg_gain(cfg.c2, n, "c2")
        if np.any(c2 <= 0):
            raise ConfigError(f"controller gain 'c2': values must be > 0 (it divides the "
                              f"reaching law), got {c2.tolist()}")
        self.workspace_size = n + accel_ws_size(n, m)
        self.aux_names = ("icf_status",) + tuple(f"s_{d}" for d in self.robot.dof_names)
        self.param_names = param_names(self.robot, ("c1", "dof"), ("c2", "dof"), ("k", "dof"),
                                       ("q", "dof"), ("phi", "dof"), ("velocity_products", 1),
                                       ("winch", 1), ("absolute_velocity", 1))
        return np.concatenate([nonneg_gain(cfg.c1, n, "c1"), c2, nonneg_gain(cfg.k, n, "k"),
                               nonneg_gain(cfg.q, n, "q"), nonneg_gain(cfg.phi, n, "phi"),
                               [float(cfg.velocity_products), float(cfg.winch),
                                float(cfg.surface == "absolute_velocity")]])
