"""The extended Kalman filter as a loop estimator (``estimator: {kind: ekf, ...}``).

Model: :mod:`cdprkit.estimation._loopmodel` (constant velocity in pose coordinates; output
the selected fields among pose, pose rate and cable lengths, with the analytic length
Jacobian ``-W^T G``). Each control period: predict over ``dt`` (``x = F x``,
``P = F P F^T + Q``), then the Joseph-form update of :func:`cdprkit.estimation.kalman.ekf_update`.
State: ``[x (2n), P (2n x 2n), innovation (M), status, NIS, |innovation|]`` (the last
three the :data:`~cdprkit.layouts.EST_AUX` tail; NIS and the innovation norm are recorded).
When the innovation or the posterior covariance is not positive definite, or the estimate is
not finite, the step writes NaN into the estimate and the status code
(:data:`~cdprkit.estimation.kalman.STATUS_TEXT`) into the state: the loop then stops at that
time with "estimator covariance lost positive definiteness" (or "non-finite estimate"),
through :meth:`EKF.failure`.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit

from .._views import view2d
from ..layouts import EST_AUX, EST_AUX_RECORDED, StopReason
from . import _loopmodel as LM
from ._common import (
    KalmanConfig,
    aux_status,
    kalman_failure,
    kalman_initial,
    kalman_setup,
    write_out,
)
from .base import Estimator, register_estimator
from .kalman import OK, ekf_predict, ekf_update, ekf_ws_size


class EKFConfig(KalmanConfig):
    """``estimator: {kind: ekf, measure: [pose], accel_std: 1.0, meas_std: {pose: 1e-3}}``."""

    kind: Literal["ekf"] = "ekf"


@njit(cache=True, error_model="numpy")
def ekf_loop_step(t, dt, meas, cmd, params, state, rob, ws, out):
    """One EKF period (see the module docstring)."""
    n = int(params[0])
    m = int(params[1])
    M = int(params[5])
    N = 2 * n
    x = state[0:N]
    P = view2d(state[N:N + N * N], N, N)
    innov = state[N + N * N:N + N * N + M]
    st = N + N * N + M  # the EST_AUX tail: status, nis, innovation_norm
    o = 0
    F = view2d(ws[o:o + N * N], N, N)
    o += N * N
    Q = view2d(ws[o:o + N * N], N, N)
    o += N * N
    H = view2d(ws[o:o + M * N], M, N)
    o += M * N
    z = ws[o:o + M]
    o += M
    hx = ws[o:o + M]
    o += M
    xn = ws[o:o + N]
    o += N
    R = view2d(params[LM.HEADER + n:LM.HEADER + n + M * M], M, M)
    if state[st] == OK:
        LM.cv_matrices(dt, params, F, Q)
        LM.cv_step_into(x, cmd, dt, params, xn, ws[o:])
        for i in range(N):
            x[i] = xn[i]
        ekf_predict(P, F, Q, ws[o:])
        LM.gather_into(meas, params, z)
        LM.h_into(x, params, hx, ws[o:])
        LM.H_into(x, params, H, ws[o:])
        code, nis = ekf_update(x, P, z, hx, H, R, ws[o:], innov)
        state[st] = code
        state[st + 1] = nis
        state[st + 2] = np.sqrt(np.sum(innov * innov))
    if state[st] != OK:
        for i in range(N):
            x[i] = np.nan
    write_out(meas, x, n, m, int(rob[0]), out)


@register_estimator
class EKF(Estimator):
    """Extended Kalman filter on the constant-velocity pose model."""

    aux_names = EST_AUX_RECORDED
    config_cls = EKFConfig
    step = staticmethod(ekf_loop_step)

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        params, self.fields, self.M, self.param_names = kalman_setup(
            self.config, self.robot, np.zeros(0))
        self.needs = self.fields
        N, M = 2 * n, self.M
        self.n_state = N + N * N + M + EST_AUX.size()
        self.workspace_size = (2 * N * N + M * N + 2 * M + N
                               + max(ekf_ws_size(N, M), LM.h_ws_size(n, m)))
        return params

    def status_code(self, state: np.ndarray) -> int:
        """The filter's status code in ``state`` (0 ok; see ``kalman.STATUS_TEXT``)."""
        return aux_status(state)

    def failure(self, state: np.ndarray) -> tuple[StopReason, str] | None:
        return kalman_failure(state)

    def initial_state(self, meas: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return kalman_initial(self.config, self.robot, meas, self.fields, self.M)
