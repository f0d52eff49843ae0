"""Wave-based control of seed 004 (Khalilpour et al., Fig. 5, eqs. 13-17).

Outer loop and force distribution as in cascade control (eqs. 16-17, see
:mod:`cdprkit.control.cascade`): ``f_d = Kp (x_d - x) + Kv (x_d_dot - x_dot) - w_g``,
``tau_d = W^+ f_d + (I - W^+ W) t_p`` (improved closed form, ``tau_d >= t_min``).

Admittance integrator on the force error (eq. 15) shifts the desired cable lengths (eq. 14)::

    L_tau = Y int (tau_d - tau) dt,      L_f = L_d - L_tau,      L_f_dot = L_d_dot - Y (tau_d - tau)

with ``L_d = L(x_d)``, ``L_d_dot = -W(x_d)^T G x_d_dot`` from the controller's (possibly
wrong) model: a cable that pulls less than desired (``tau < tau_d``) gets a shorter length
target, so it is reeled in until it carries its share, whatever the kinematic error.

Joint-space PD on the lengths (eq. 13), as a motor torque (positive reels in)::

    U = Kp_l (L_f - L) + Kv_l (L_f_dot - L_dot)          (N, along the cable; > 0 pays out)
    u = (r / g) (ff tau_d - U)                           clipped to [u_min, u_max]

``ff tau_d`` (``force_feedforward``, default true) is the static torque of the desired tension,
so the PD only corrects; without it the admittance integrator builds the holding force up.
``L`` and ``L_dot`` are the measured cable lengths and speeds (encoders). Command kind:
TORQUE. State: ``L_tau`` (m,), forward Euler, and a flag (1,): on the first step after a
reset ``L_tau = L_d - L`` (the shift starts at the measured lengths, as after homing, so a
kinematic model error gives no initial jump).

Defaults are tuned for the library robot ``arascam`` (4.5 kg, drum 3 cm): Kp = 400 N/m,
Kv = 60 N s/m, Kp_l = 1000 N/m, Kv_l = 100 N s/m, Y = 0.005 m/(N s). On the ``rigid_winch``
plant the measured tension follows the torque algebraically and the force loop gain is about
``Y Kp_l`` (1/s): with ``Kp_l = 4000`` it oscillates into slack; keep ``Y Kp_l`` near 5 1/s.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ._kernels import clip, pose_error_norm, ref_cables_ws_size, reference_cables
from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    meas_lengths,
    meas_speeds,
    meas_tensions,
    register_controller,
    rob_cable,
    rob_m,
    rob_n,
)
from .cascade import outer_loop_names, outer_loop_params, outer_pd_tensions, outer_ws_size


class WaveConfig(ControllerConfig):
    """``controller: {type: wave, kp: 400, kv: 60, kp_length: 1000, kv_length: 100,
    admittance: 0.005}``.

    kp, kv : outer PD (N/m, N s/m; per DOF). feedforward : reference acceleration term.
    pretension : null-space pretension (N); default ``t_min + 0.1 (t_max - t_min)``.
    kp_length (N/m), kv_length (N s/m) : joint-space PD, one value or one per cable.
    admittance : ``Y`` (m/(N s)), one value or one per cable.
    force_feedforward : include ``tau_d`` in the torque. u_min, u_max : torque limits (N m).
    """

    type: Literal["wave"] = "wave"
    kp: float | list[float] = Field(400.0, json_schema_extra={"unit": "N/m, N m/rad"})
    kv: float | list[float] = Field(60.0, json_schema_extra={"unit": "N s/m, N m s/rad"})
    feedforward: bool = False
    pretension: float | list[float] | None = None
    kp_length: float | list[float] = 1000.0
    kv_length: float | list[float] = 100.0
    admittance: float | list[float] = Field(0.005, description="Y, m/(N s)",
                                            json_schema_extra={"unit": "m/(N s)"})
    force_feedforward: bool = True
    u_min: float | list[float] | None = Field(None, json_schema_extra={"unit": "N m"})
    u_max: float | list[float] | None = Field(None, json_schema_extra={"unit": "N m"})


@njit(cache=True, error_model="numpy")
def wave_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Eqs. (13)-(17); aux ``[icf_status, |e|, max |L_tau|]``.

    ``params = [kp | kv (n) | tlo | thi | kpl | kvl | Y | u_min | u_max (m) | ff | fff]``.
    """
    n = rob_n(rob)
    m = rob_m(rob)
    rd = rob_cable(rob, 0)
    gr = rob_cable(rob, 3)
    b = 2 * n
    td = ws[0:m]
    Ldd = ws[m:2 * m]
    # desired lengths and speeds of the reference (model IK)
    j = 2 * m
    Ld = reference_cables(rob, ref, ws[j:], Ldd)
    j += ref_cables_ws_size(n, m)
    st = outer_pd_tensions(meas, ref, params[0:n], params[n:2 * n], params[b + 7 * m] > 0.5,
                           params[b:b + m], params[b + m:b + 2 * m], rob, ws[j:], td)
    fff = params[b + 7 * m + 1]
    L = meas_lengths(meas, n, m)
    Ldot = meas_speeds(meas, n, m)
    tau = meas_tensions(meas, n, m)
    if state[m] < 0.5:
        # first step after a reset: start the shift at the measured lengths (no jump from a
        # kinematic model error, as after homing)
        for i in range(m):
            state[i] = Ld[i] - L[i]
        state[m] = 1.0
    lmax = 0.0
    for i in range(m):
        kpl = params[b + 2 * m + i]
        kvl = params[b + 3 * m + i]
        Y = params[b + 4 * m + i]
        ef = td[i] - tau[i]
        state[i] += dt * Y * ef
        Lf = Ld[i] - state[i]
        Lfd = Ldd[i] - Y * ef
        Uc = kpl * (Lf - L[i]) + kvl * (Lfd - Ldot[i])
        u = rd[i] / gr[i] * (fff * td[i] - Uc)
        out[i] = clip(u, params[b + 5 * m + i], params[b + 6 * m + i])
        lmax = max(lmax, abs(state[i]))
    out[m] = st
    out[m + 1] = pose_error_norm(meas, ref, n)
    out[m + 2] = lmax


@register_controller
class WaveBased(Controller):
    """Seed 004 wave-based control: admittance-shifted lengths + joint PD (motor torques)."""

    config_cls = WaveConfig
    kind = CommandKind.TORQUE
    step = staticmethod(wave_step)
    needs = ("pose", "pose_rate", "lengths", "speeds", "tensions")

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        self.n_state = m + 1
        self.workspace_size = 2 * m + ref_cables_ws_size(n, m) + outer_ws_size(n, m)
        self.aux_names = ("icf_status", "error_norm", "length_shift_max")
        self.param_names = outer_loop_names(self.robot,
                                            ("kp_length", "kv_length", "admittance"))
        return outer_loop_params(self.robot, self.config,
                                 ("kp_length", "kv_length", "admittance"))
