"""Adaptive sliding-mode control with an uncertainty (perturbation) estimator, seed 003.

Mazare & Taghizadeh (2016) describe the controller only in words (their equations are lost):
"an approximately known inverse dynamics model output as model-based part of the controller,
an estimated uncertainty term to compensate for the un-modeled dynamics, external
disturbances, and time-varying parameters, and also a decentralized PID controller as a
feedback part". This module implements that structure with two published pieces:

* the **perturbation estimation** of sliding-mode control with perturbation estimation
  (SMCPE; Elmali & Olgac, Int. J. Control 56(4), 923-941, 1992; the same estimate as
  time-delay control, Youcef-Toumi & Ito, ASME J. Dyn. Syst. Meas. Control 112, 1990):
  writing the true joint-space dynamics with the nominal model ``M, h`` (eq. 7 of
  :mod:`cdprkit.dynamics.linkage`, the controller's ``rob``) as::

      M(q) q_dd + h(q, q_dot) - tau_f(q_dot) = tau + psi                                (1)

  (``tau_f`` the model's rail friction, or 0 with ``friction: false``) the perturbation
  ``psi`` (friction and model errors, payload change, disturbances) is
  estimated from the last period's force and the measured acceleration, low-pass filtered
  with time constant ``T_f`` against noise::

      psi_raw,k = M(q_k) (q_dot_k - q_dot_k-1) / dt + h - tau_f - tau_k-1
      psi_hat,k = psi_hat,k-1 + dt / (T_f + dt) (psi_raw,k - psi_hat,k-1)               (2)

* an **adaptive switching gain** (Plestan, Shtessel, Bregeault & Poznyak, Int. J. Control
  83(9), 1907-1919, 2010) on the sliding variable ``s = e_dot + lambda e`` per actuator,
  ``e = q_r - q``::

      k_dot = gamma |s| sign(|s| - phi),   k_min <= k <= k_max                          (3)

  (the gain grows while the state is outside the boundary layer and shrinks inside it),
  applied through the boundary layer ``sat(s / phi)`` (continuous, no chattering).

Control law (``u_PID`` is decentralised: one PID per actuator on its own joint error)::

    tau = M(q) q_dd_r + h(q, q_dot) - tau_f - psi_hat + u_PID + k sat(s / phi)
    u_PID = Kp e + Ki int(e) + Kd e_dot                                                 (4)

Substituting (4) in (1): ``M e_dd + Kd e_dot + Kp e + Ki int(e) + k sat(s/phi) = psi_hat -
psi``: the PID and the switching term act on the estimation error only. The integral is
clamped to ``int_max`` (anti wind-up). Forces are clipped to the model's limits, and ``tau``
in (2) is that clipped force (what the actuator produced).

Command: actuator forces (N) in ``out[:3]`` (command kind FORCE, as for
``feedback_linearization``). Aux: ``error_norm`` (m), ``psi_1..3`` (the estimate, N),
``s_1..3`` (m/s), ``k_1..3`` (N), ``model_status``. Linkage robots only.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ..errors import ConfigError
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
from .feedback_linearization import require_linkage

#: params layout (3 values each unless noted)
P_KP, P_KI, P_KD, P_LAM, P_PHI, P_GAMMA, P_KMIN, P_KMAX, P_IMAX = 0, 3, 6, 9, 12, 15, 18, 21, 24
P_TF = 27  #: estimator time constant T_f (s), 1 value
P_EST = 28  #: 1: perturbation estimate on, 0: off (ablation)
P_FRICTION = 29  #: 1: the model includes the rail friction
N_PARAMS = 30
#: state layout: int(e) (3) | psi_hat (3) | k (3) | tau_prev (3) | qd_prev (3) | started (1)
S_INT, S_PSI, S_K, S_TAU, S_QD, S_STARTED = 0, 3, 6, 9, 12, 15
N_STATE = 16


class ASMCConfig(ControllerConfig):
    """``controller: {type: asmc, kp: .., ki: .., kd: .., lam: .., phi: .., gamma: ..}``
    (linkage robots; gains one value or one per actuator)."""

    type: Literal["asmc"] = "asmc"
    kp: float | list[float] = Field(1200.0, description="PID proportional gain (N/m)")
    ki: float | list[float] = Field(8000.0, description="PID integral gain (N/(m s))")
    kd: float | list[float] = Field(60.0, description="PID derivative gain (N s/m)")
    lam: float | list[float] = Field(20.0, description="sliding surface slope lambda (1/s)")
    phi: float | list[float] = Field(0.02, description="boundary layer width (m/s)")
    gamma: float | list[float] = Field(200.0, description="adaptation rate of the switching "
                                       "gain, eq. (3) (N s/m)")
    k_min: float | list[float] = Field(0.0, description="switching gain lower bound and "
                                       "start value (N)")
    k_max: float | list[float] = Field(10.0, description="switching gain upper bound (N)")
    int_max: float | list[float] = Field(0.05, description="integral clamp (m s)")
    tf: float = Field(0.01, gt=0, description="perturbation estimator time constant (s)")
    estimator: bool = Field(True, description="use the perturbation estimate (false: the same "
                            "law without it, an ablation)")
    friction: bool = Field(True, description="the nominal model includes the rail friction "
                           "(h - tau_f in eqs. 2, 4), as in feedback_linearization")


@njit(cache=True, error_model="numpy")
def asmc_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eqs. (2)-(4); aux ``[error_norm, psi (3), s (3), k (3), model_status]``."""
    joint_reference_into(ref, rob, ws)
    st = measured_model_into(meas, rob, ws)
    started = state[S_STARTED] > 0.5
    use_est = params[P_EST] > 0.5
    g = dt / (params[P_TF] + dt)
    if params[P_FRICTION] > 0.5:  # nominal model h - tau_f
        for i in range(3):
            ws[_HH + i] -= model_friction(rob, i, meas[MEAS_QD + i])
    en = 0.0
    for i in range(3):
        qd = meas[MEAS_QD + i]
        # perturbation estimate, eq. (2): M qdd_meas + h - tau_prev
        if started and use_est:
            raw = ws[_HH + i] - state[S_TAU + i]
            for j in range(3):
                raw += ws[_MM + 3 * i + j] * (meas[MEAS_QD + j] - state[S_QD + j]) / dt
            state[S_PSI + i] += g * (raw - state[S_PSI + i])
        e = ws[_QR + i] - meas[MEAS_Q + i]
        ed = ws[_QDR + i] - qd
        en += e * e
        s = ed + params[P_LAM + i] * e
        phi = params[P_PHI + i]
        # adaptive gain, eq. (3) (explicit Euler)
        k = state[S_K + i]
        if started:
            sg = 1.0 if abs(s) > phi else -1.0
            k += dt * params[P_GAMMA + i] * abs(s) * sg
            k = min(max(k, params[P_KMIN + i]), params[P_KMAX + i])
            state[S_K + i] = k
            ii = state[S_INT + i] + e * dt
            imax = params[P_IMAX + i]
            state[S_INT + i] = min(max(ii, -imax), imax)
        sat = s / phi if phi > 0.0 else (1.0 if s > 0.0 else (-1.0 if s < 0.0 else 0.0))
        sat = min(max(sat, -1.0), 1.0)
        pid = params[P_KP + i] * e + params[P_KI + i] * state[S_INT + i] + params[P_KD + i] * ed
        ws[_QR + i] = pid + k * sat  # feedback part, kept for the force sum below
        out[4 + i] = state[S_PSI + i]
        out[7 + i] = s
        out[10 + i] = k
    for i in range(3):
        f = ws[_HH + i] - state[S_PSI + i] + ws[_QR + i]
        for j in range(3):
            f += ws[_MM + 3 * i + j] * ws[_QDDR + j]
        out[i] = f
    clip_forces(rob, out)
    for i in range(3):
        state[S_TAU + i] = out[i]
        state[S_QD + i] = meas[MEAS_QD + i]
    state[S_STARTED] = 1.0
    out[3] = np.sqrt(en)
    out[13] = st


@register_controller
class ASMC(Controller):
    """Adaptive sliding-mode control with perturbation estimation (command: actuator forces)."""

    config_cls = ASMCConfig
    kind = CommandKind.FORCE
    step = staticmethod(asmc_step)

    def build_params(self) -> np.ndarray:
        require_linkage(self.robot, "asmc")
        c = self.config
        self.workspace_size = WS_SIZE
        self.n_state = N_STATE
        self.aux_names = ("error_norm", "psi_1", "psi_2", "psi_3", "s_1", "s_2", "s_3", "k_1",
                          "k_2", "k_3", "model_status")
        g = {n: nonneg_gain(getattr(c, n), 3, n) for n in ("kp", "ki", "kd", "lam", "phi",
                                                            "gamma", "k_min", "k_max",
                                                            "int_max")}
        if np.any(g["k_min"] > g["k_max"]):
            raise ConfigError(f"controller asmc: k_min {g['k_min'].tolist()} must not exceed "
                              f"k_max {g['k_max'].tolist()}")
        p = np.concatenate([g["kp"], g["ki"], g["kd"], g["lam"], g["phi"], g["gamma"],
                            g["k_min"], g["k_max"], g["int_max"], [c.tf, float(c.estimator),
                                                              float(c.friction)]])
        assert p.shape == (N_PARAMS,)
        return p

    def initial_state(self, meas: np.ndarray, ref: np.ndarray) -> np.ndarray:
        s = np.zeros(N_STATE)
        s[S_K:S_K + 3] = self.params[P_KMIN:P_KMIN + 3]
        return s
