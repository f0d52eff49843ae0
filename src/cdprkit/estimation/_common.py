"""What the loop's Kalman estimators share: config fields, validation, initial state, output.

Config (``estimator: {kind: ekf, ...}``, SI units):

* ``measure``: the measurement fields the filter uses, a subset of ``pose``, ``pose_rate``,
  ``lengths`` (default ``[pose]``); they become the estimator's ``needs``;
* ``accel_std``: white-acceleration noise density per pose coordinate (m/s^2/sqrt(Hz),
  rad/s^2/sqrt(Hz)), one number or one per DOF, > 0 (the process covariance ``Q``);
* ``meas_std``: per field, one number or one per component (m, m/s, m), > 0, or
  ``meas_cov`` a full (M, M) covariance (``R``), checked positive definite;
* ``p0_std``: initial standard deviations of ``[q, q_dot]`` (one number or 2n values);
* ``x0``: optional initial state ``[q, q_dot]`` (2n values); default: the first measured
  sample (the pose from ``pose``, else forward kinematics of ``lengths``; the rate from
  ``pose_rate`` where measured, else zero).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from numba import njit
from pydantic import Field

from ..dynamics._kernels import twist_from_pose_rate
from ..errors import ConfigError
from ..layouts import EST_AUX, MEAS_POSE, MEAS_POSE_RATE, MEAS_TWIST, StopReason, at
from ..model.packing import pack_robot
from . import _loopmodel as LM
from .base import EstimatorConfig
from .kalman import NON_FINITE, P_NOT_PD, S_NOT_PD, STATUS_TEXT

Num = float | list[float]


class KalmanConfig(EstimatorConfig):
    """Fields shared by ``ekf`` and ``ukf`` (see the module docstring)."""

    measure: list[str] = Field(default_factory=lambda: ["pose"])
    accel_std: Num = 1.0
    meas_std: dict[str, Num] = Field(default_factory=dict)
    meas_cov: list[list[float]] | None = None
    p0_std: Num = 0.01
    x0: list[float] | None = None


def _vec(value: Num, size: int, name: str, positive: bool = True) -> np.ndarray:
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.ndim != 1 or a.shape[0] not in (1, size):
        raise ConfigError(f"estimator.{name}: expected one number or a list of {size} values, "
                          f"got {list(np.shape(value)) or 'a scalar'}")
    if positive and not np.all(a > 0):
        raise ConfigError(f"estimator.{name}: values must be > 0 (a positive definite "
                          f"covariance), got {a.tolist()}")
    return np.broadcast_to(a, (size,)).astype(float)


def check_pd(A: np.ndarray, name: str) -> None:
    """Refuse a non-symmetric or non-positive-definite covariance, naming it."""
    if not np.allclose(A, A.T, rtol=0, atol=1e-12 * max(1.0, np.abs(A).max())):
        raise ConfigError(f"estimator.{name}: the covariance must be symmetric")
    try:
        np.linalg.cholesky(A)
    except np.linalg.LinAlgError:
        ev = float(np.linalg.eigvalsh(A).min())
        raise ConfigError(f"estimator.{name}: the covariance must be positive definite "
                          f"(smallest eigenvalue {ev:.3g})") from None


def kalman_setup(cfg: KalmanConfig, robot: Any, extra: np.ndarray,
                 extra_names: tuple[str, ...] = ()
                 ) -> tuple[np.ndarray, tuple[str, ...], int, tuple[str, ...]]:
    """Validate ``cfg`` for ``robot``; return ``(params, fields, M, param_names)``."""
    n, m = robot.n_dof, robot.n_cables
    fields = tuple(f for f in LM.FIELDS if f in cfg.measure)
    bad = [f for f in cfg.measure if f not in LM.FIELDS]
    if bad or not fields:
        raise ConfigError(f"estimator.measure: expected a non-empty subset of "
                          f"{', '.join(LM.FIELDS)}, got {cfg.measure}")
    if fields == ("pose_rate",):
        raise ConfigError("estimator.measure: the pose rate alone does not observe the pose; "
                          "add pose or lengths")
    unknown = sorted(set(cfg.meas_std) - set(fields))
    if unknown:
        raise ConfigError(f"estimator.meas_std: {', '.join(unknown)} not in measure "
                          f"({', '.join(fields)})")
    M = LM.output_size(n, m, fields)
    if cfg.meas_cov is not None:
        R = np.asarray(cfg.meas_cov, float)
        if R.shape != (M, M):
            raise ConfigError(f"estimator.meas_cov: expected a {M} x {M} matrix for "
                              f"{', '.join(fields)}, got shape {list(R.shape)}")
    else:
        stds = []
        for f in fields:
            size = m if f == "lengths" else n
            stds.append(_vec(cfg.meas_std.get(f, 1e-3), size, f"meas_std.{f}"))
        R = np.diag(np.concatenate(stds) ** 2)
    check_pd(R, "meas_cov" if cfg.meas_cov is not None else "meas_std")
    acc = _vec(cfg.accel_std, n, "accel_std")
    rob = pack_robot(robot)
    params = LM.pack_params(n, m, fields, acc, R, extra, rob)
    return params, fields, M, LM.param_names(robot, fields, M, extra_names, rob.shape[0])


def kalman_initial(cfg: KalmanConfig, robot: Any, meas: np.ndarray, fields: tuple[str, ...],
                   M: int) -> np.ndarray:
    """``[x (2n), P (4n^2), status, nis, innov (M)]`` from ``cfg.x0`` or the first sample."""
    n = robot.n_dof
    N = 2 * n
    if cfg.x0 is not None:
        x = np.asarray(cfg.x0, float)
        if x.shape != (N,):
            raise ConfigError(f"estimator.x0: expected {N} values [pose ({n}), pose rate "
                              f"({n})], got {x.size}")
    else:
        x = np.zeros(N)
        if "pose" in fields or np.all(np.isfinite(meas[:n])):
            x[:n] = meas[:n]
        else:
            from ..kinematics import fk

            res = fk(robot, meas[3 * n:3 * n + robot.n_cables], robot.home_pose)
            x[:n] = res.pose
        rate = meas[n:2 * n]
        x[n:] = np.where(np.isfinite(rate), rate, 0.0)
    if not np.all(np.isfinite(x)):
        raise ConfigError("estimator: the first measured sample has no finite pose; give "
                          "estimator.x0 or measure pose / lengths")
    p0 = _vec(cfg.p0_std, N, "p0_std")
    if not np.all(p0 < 1e150):  # p0^2 stays finite
        raise ConfigError(f"estimator.p0_std: the variances overflow (got {p0.max():g})")
    return np.concatenate([x, np.diag(p0**2).ravel(), np.zeros(M), aux_tail()])


def aux_tail() -> np.ndarray:
    """A fresh :data:`~cdprkit.layouts.EST_AUX` tail: status ok, NIS and innovation norm NaN
    (no update yet)."""
    return np.array([0.0, np.nan, np.nan])


def aux_status(state: np.ndarray) -> int:
    """The status code in the :data:`~cdprkit.layouts.EST_AUX` tail of ``state``."""
    return int(state[state.shape[0] - EST_AUX.size() + EST_AUX.offset("status")])


def kalman_failure(state: np.ndarray) -> tuple[StopReason, str] | None:
    """The stop reason and text of a failed Kalman step (its status in the state's tail):
    a covariance that lost positive definiteness ->
    :attr:`~cdprkit.layouts.StopReason.COVARIANCE_NOT_PD`, a non-finite estimate ->
    ``BAD_ESTIMATE``; None when the status is ok."""
    code = aux_status(state)
    if code in (S_NOT_PD, P_NOT_PD):
        return StopReason.COVARIANCE_NOT_PD, STATUS_TEXT[code]
    if code == NON_FINITE:
        return StopReason.BAD_ESTIMATE, STATUS_TEXT[code]
    return None


@njit(cache=True, error_model="numpy")
def write_out(meas: np.ndarray, x: np.ndarray, n: int, m: int, motion: int,
              out: np.ndarray) -> None:
    """``out`` = ``meas`` with pose, pose rate and twist replaced by the estimate ``x``."""
    for j in range(meas.shape[0]):
        out[j] = meas[j]
    op, ov, ot = at(MEAS_POSE, n, m), at(MEAS_POSE_RATE, n, m), at(MEAS_TWIST, n, m)
    for i in range(n):
        out[op + i] = x[i]
        out[ov + i] = x[n + i]
    twist_from_pose_rate(motion, out[op:op + n], out[ov:ov + n], out[ot:ot + n])
