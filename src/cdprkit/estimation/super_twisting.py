"""The second-order sliding-mode observer as a loop estimator (``estimator: {kind: sodtsm}``).

:func:`cdprkit.estimation.sodtsm.sodtsm_update` per pose coordinate with the model
acceleration ``a = 0`` (the command's meaning depends on the controller, so no model is
assumed): the observer is then the super-twisting robust exact differentiator (A. Levant,
"Robust exact differentiation via sliding mode technique", *Automatica* 34(3), 1998), exact
for accelerations bounded by ``accel_bound`` (``f+``, m/s^2 and rad/s^2). Gains from
:func:`cdprkit.estimation.sodtsm.davila_gains` unless ``lam`` and ``alpha`` are given.

State ``[q^ (n), v^ (n), y_prev (n), started, status, nis, |e|]``: from the second period
on, the step first advances the estimate with the previous measured pose (the Euler observer
is a one-step predictor), then stores the new one. The last three entries are the
:data:`~cdprkit.layouts.EST_AUX` tail: the status of the update, NIS (NaN: the observer has
no innovation covariance) and the norm of the output error ``e = y_k - q^_k`` (the measured
pose against its one-step prediction), recorded as ``innovation_norm``.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit
from pydantic import Field

from ..errors import ConfigError
from ..layouts import EST_AUX, EST_AUX_RECORDED, StopReason
from . import _loopmodel as LM
from ._common import Num, _vec, aux_tail, kalman_failure, write_out
from .base import Estimator, EstimatorConfig, register_estimator
from .sodtsm import davila_gains, sodtsm_update


class SODTSMConfig(EstimatorConfig):
    """``estimator: {kind: sodtsm, accel_bound: 5.0}`` (or explicit ``lam``, ``alpha``)."""

    kind: Literal["sodtsm"] = "sodtsm"
    accel_bound: float = Field(5.0, gt=0, description="f+, bound of |q_ddot| (SI)")
    alpha_margin: float = Field(1.5, gt=1, description="alpha = alpha_margin f+")
    p: float = Field(0.5, gt=0, lt=1, description="Davila et al. (2005) Theorem 1")
    lam: Num | None = None
    alpha: Num | None = None
    x0: list[float] | None = None


@njit(cache=True, error_model="numpy")
def sodtsm_loop_step(t, dt, meas, cmd, params, state, rob, ws, out):
    """One observer period; ``params = [lam (n), alpha (n)]``."""
    n = int(rob[1])
    m = int(rob[2])
    xh = state[0:2 * n]
    yp = state[2 * n:3 * n]
    if state[3 * n] != 0.0:
        state[3 * n + 1] = sodtsm_update(LM.zero_accel, xh, yp, cmd, dt, params[0:n],
                                         params[n:2 * n], params, ws)
    state[3 * n] = 1.0
    e2 = 0.0
    for i in range(n):
        yp[i] = meas[i]
        e2 += (meas[i] - xh[i]) ** 2
    state[3 * n + 3] = np.sqrt(e2)
    write_out(meas, xh, n, m, int(rob[0]), out)


@register_estimator
class SODTSM(Estimator):
    """Super-twisting (second-order sliding-mode) observer of the pose and its rate."""

    config_cls = SODTSMConfig
    step = staticmethod(sodtsm_loop_step)
    needs = ("pose",)
    aux_names = EST_AUX_RECORDED

    def build_params(self) -> np.ndarray:
        n = self.robot.n_dof
        cfg = self.config
        lam, alpha = davila_gains(cfg.accel_bound, cfg.alpha_margin, cfg.p)
        lam_v = _vec(cfg.lam if cfg.lam is not None else lam, n, "lam")
        alpha_v = _vec(cfg.alpha if cfg.alpha is not None else alpha, n, "alpha")
        self.n_state = 3 * n + 1 + EST_AUX.size()
        self.workspace_size = n + 1
        self.param_names = tuple(f"lam_{d}" for d in self.robot.dof_names) + tuple(
            f"alpha_{d}" for d in self.robot.dof_names)
        return np.concatenate([lam_v, alpha_v])

    def initial_state(self, meas: np.ndarray, ref: np.ndarray) -> np.ndarray:
        n = self.robot.n_dof
        if self.config.x0 is not None:
            x = np.asarray(self.config.x0, float)
            if x.shape != (2 * n,):
                raise ConfigError(f"estimator.x0: expected {2 * n} values [pose ({n}), pose "
                                  f"rate ({n})], got {x.size}")
        else:
            rate = meas[n:2 * n]
            x = np.concatenate([meas[:n], np.where(np.isfinite(rate), rate, 0.0)])
        if not np.all(np.isfinite(x[:n])):
            raise ConfigError("estimator: the first measured sample has no finite pose")
        return np.concatenate([x, meas[:n], [0.0], aux_tail()])

    def failure(self, state: np.ndarray) -> tuple[StopReason, str] | None:
        return kalman_failure(state)
