"""Run an estimator on recorded data (a run's columns) instead of inside the loop.

:func:`estimate_recorded` rebuilds the measurement vector of every recorded row from the
run's columns (the controller layout :data:`cdprkit.layouts.MEAS`): ``pose`` from ``<dof>``,
``twist`` from ``v_<dof>`` and ``pose_rate`` from it (``q_dot = G(q)^-1 twist``), and per
cable ``length_``, ``speed_``, ``tension_``, ``motor_angle_``, ``motor_speed_``; a field whose
columns are absent reads NaN. The command held over the previous period is the previous row's
``cmd_<cable>`` (the first row's for the first step). The estimator's step then runs row by
row, exactly as in the loop, and the estimate is returned as ``<dof>_hat`` (pose) and
``v_<dof>_hat`` (pose rate) columns, followed by the estimator's recorded aux signals
(:attr:`~cdprkit.estimation.base.Estimator.aux_names`: ``nis``, ``innovation_norm``), as the
loop records them.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..dynamics._kernels import pose_rate_from_twist
from ..errors import InputError
from ..layouts import MEAS, MEAS_FIELDS, STOP_REASONS, StopReason
from ..model.packing import pack_robot
from ..model.robot import Robot
from .base import Estimator

#: column prefix of each per-cable measurement field
_CABLE_PREFIX = {"lengths": "length_", "speeds": "speed_", "tensions": "tension_",
                 "motor_angles": "motor_angle_", "motor_speeds": "motor_speed_"}


def measurement_rows(columns: list[str], data: np.ndarray, robot: Robot
                     ) -> tuple[np.ndarray, dict[str, bool]]:
    """The measurement vectors (K, 3n + 5m) of recorded rows and which fields are present."""
    n, m = robot.n_dof, robot.n_cables
    K = data.shape[0]
    meas = np.full((K, MEAS.size(n, m)), np.nan)
    col = {c: i for i, c in enumerate(columns)}
    present = dict.fromkeys(MEAS_FIELDS, False)

    def take(names: list[str]) -> np.ndarray | None:
        if all(c in col for c in names):
            return data[:, [col[c] for c in names]]
        return None

    pose = take(list(robot.dof_names))
    twist = take([f"v_{d}" for d in robot.dof_names])
    if pose is not None:
        meas[:, _sl("pose", n, m)] = pose
        present["pose"] = True
    if twist is not None:
        meas[:, _sl("twist", n, m)] = twist
        present["twist"] = True
        if pose is not None:
            qd = np.zeros(n)
            for k in range(K):
                pose_rate_from_twist(robot.motion.code, pose[k], twist[k], qd)
                meas[k, _sl("pose_rate", n, m)] = qd
            present["pose_rate"] = True
    for f, pre in _CABLE_PREFIX.items():
        block = take([f"{pre}{c}" for c in robot.cable_names])
        if block is not None:
            meas[:, _sl(f, n, m)] = block
            present[f] = True
    return meas, present


def estimate_recorded(columns: list[str], data: np.ndarray, robot: Robot,
                      est: Estimator) -> tuple[list[str], np.ndarray, dict[str, Any]]:
    """Run ``est`` over the recorded rows; returns ``(columns, values, termination)``.

    ``values`` (K, 2n + E) holds ``<dof>_hat``, ``v_<dof>_hat``, then the ``E``
    :attr:`~cdprkit.estimation.base.Estimator.aux_names`; after a non-finite estimate the
    remaining rows are NaN and ``termination`` says when and why (the estimator's
    :meth:`~cdprkit.estimation.base.Estimator.failure`).

    Raises
    ------
    InputError
        When the run has no ``t`` column, fewer than two rows, or lacks a field the
        estimator needs (named with the columns it looked for).
    """
    if "t" not in columns:
        raise InputError("recorded run: no 't' column")
    if data.shape[0] < 2:
        raise InputError(f"recorded run: need at least 2 rows, got {data.shape[0]}")
    n, m = robot.n_dof, robot.n_cables
    meas, present = measurement_rows(columns, data, robot)
    for f in est.needs:
        if not present[f] or not np.all(np.isfinite(meas[:, _sl(f, n, m)])):
            where = (", ".join(robot.dof_names) if f == "pose" else
                     ", ".join(f"v_{d}" for d in robot.dof_names) + " and the pose"
                     if f in ("pose_rate", "twist") else
                     ", ".join(f"{_CABLE_PREFIX[f]}{c}" for c in robot.cable_names))
            raise InputError(f"estimator needs the measurement {f!r}: the recorded run has "
                             f"no finite columns {where}")
    t = data[:, columns.index("t")]
    ci = [columns.index(f"cmd_{c}") for c in robot.cable_names
          if f"cmd_{c}" in columns]
    cmds = data[:, ci] if len(ci) == m else np.zeros((data.shape[0], m))
    rob = pack_robot(robot)
    state = est.initial_state(meas[0].copy(), np.zeros(3 * n))
    ws = np.zeros(est.workspace_size)
    out = np.zeros(meas.shape[1])
    aux = tuple(getattr(est, "aux_names", ()))
    E = len(aux)
    vals = np.full((data.shape[0], 2 * n + E), np.nan)
    term = {"completed": True, "reason": "completed", "time": float(t[-1])}
    for k in range(data.shape[0]):
        dt = float(t[1] - t[0]) if k == 0 else float(t[k] - t[k - 1])
        cmd = cmds[max(k - 1, 0)].copy()
        est.step(float(t[k]), dt, meas[k].copy(), cmd, est.params, state, rob, ws, out)
        vals[k, :n] = out[0:n]
        vals[k, n:2 * n] = out[n:2 * n]
        vals[k, 2 * n:] = state[state.shape[0] - E:]
        if not np.all(np.isfinite(vals[k, :2 * n])):
            vals[k] = np.nan
            found = est.failure(state)
            reason = STOP_REASONS[StopReason.BAD_ESTIMATE if found is None else found[0]]
            if found is not None:
                reason += f" ({found[1]})"
            term = {"completed": False, "reason": reason, "time": float(t[k])}
            break
    names = ([f"{d}_hat" for d in robot.dof_names] + [f"v_{d}_hat" for d in robot.dof_names]
             + list(aux))
    return names, vals, term


def _sl(f: str, n: int, m: int) -> slice:
    """Slice of measurement field ``f`` in the measurement vector."""
    o = MEAS.offset(f, n, m)
    return slice(o, o + (n if f in ("pose", "pose_rate", "twist") else m))
