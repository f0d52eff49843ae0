"""The unscented Kalman filter as a loop estimator (``estimator: {kind: ukf, ...}``).

Same model, config and state layout as :mod:`cdprkit.estimation.ekf`, with the scaled
sigma points of van der Merwe (2004) (``alpha``, ``beta``, ``kappa``) instead of Jacobians
(:func:`cdprkit.estimation.kalman.ukf_predict` / :func:`~cdprkit.estimation.kalman.ukf_update`).
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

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
from .kalman import OK, merwe_weights, ukf_predict, ukf_update, ukf_ws_size


class UKFConfig(KalmanConfig):
    """``estimator: {kind: ukf, alpha: 0.5, beta: 2, kappa: 0, ...}`` (plus the EKF's)."""

    kind: Literal["ukf"] = "ukf"
    alpha: float = Field(0.5, gt=0, le=1, description="sigma-point spread (-)")
    beta: float = Field(2.0, ge=0, description="prior knowledge of the distribution (-)")
    kappa: float = Field(0.0, ge=0, description="secondary scaling (-)")


@njit(cache=True, error_model="numpy")
def ukf_loop_step(t, dt, meas, cmd, params, state, rob, ws, out):
    """One UKF period; ``params`` extra block = ``[lambda, Wm (2N+1), Wc (2N+1)]``."""
    n = int(params[0])
    m = int(params[1])
    M = int(params[5])
    N = 2 * n
    oe = int(params[7])
    lam = params[oe]
    Wm = params[oe + 1:oe + 2 + 2 * N]
    Wc = params[oe + 2 + 2 * N:oe + 3 + 4 * N]
    x = state[0:N]
    P = view2d(state[N:N + N * N], N, N)
    innov = state[N + N * N:N + N * N + M]
    st = N + N * N + M  # the EST_AUX tail: status, nis, innovation_norm
    F = view2d(ws[0:N * N], N, N)
    Q = view2d(ws[N * N:2 * N * N], N, N)
    z = ws[2 * N * N:2 * N * N + M]
    o = 2 * N * N + M
    R = view2d(params[LM.HEADER + n:LM.HEADER + n + M * M], M, M)
    if state[st] == OK:
        LM.cv_matrices(dt, params, F, Q)
        code = ukf_predict(LM.cv_step_into, x, P, cmd, dt, params, Q, Wm, Wc, lam, ws[o:])
        nis = np.nan
        if code == OK:
            LM.gather_into(meas, params, z)
            code, nis = ukf_update(LM.h_into, x, P, z, params, R, Wm, Wc, lam, ws[o:], innov)
        state[st] = code
        state[st + 1] = nis
        state[st + 2] = np.sqrt(np.sum(innov * innov))
    if state[st] != OK:
        for i in range(N):
            x[i] = np.nan
    write_out(meas, x, n, m, int(rob[0]), out)


@register_estimator
class UKF(Estimator):
    """Unscented Kalman filter on the constant-velocity pose model."""

    aux_names = EST_AUX_RECORDED
    config_cls = UKFConfig
    step = staticmethod(ukf_loop_step)

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        N = 2 * n
        lam, Wm, Wc = merwe_weights(N, self.config.alpha, self.config.beta, self.config.kappa)
        extra = np.concatenate([[lam], Wm, Wc])
        names = ("lambda", *(f"Wm_{i}" for i in range(2 * N + 1)),
                 *(f"Wc_{i}" for i in range(2 * N + 1)))
        params, self.fields, self.M, self.param_names = kalman_setup(
            self.config, self.robot, extra, names)
        self.needs = self.fields
        M = self.M
        self.n_state = N + N * N + M + EST_AUX.size()
        self.workspace_size = 2 * N * N + M + ukf_ws_size(N, M, 1, LM.h_ws_size(n, m))
        return params

    def status_code(self, state: np.ndarray) -> int:
        """The filter's status code in ``state`` (0 ok; see ``kalman.STATUS_TEXT``)."""
        return aux_status(state)

    def failure(self, state: np.ndarray) -> tuple[StopReason, str] | None:
        return kalman_failure(state)

    def initial_state(self, meas: np.ndarray, ref: np.ndarray) -> np.ndarray:
        return kalman_initial(self.config, self.robot, meas, self.fields, self.M)
