"""The metrics of a batch of runs as arrays, one value per run, for expressions.

The tracking metrics are those of :func:`cdprkit.analysis.metrics.tracking_metrics`
(trapezoid rule on the recorded samples, ``e = actual - reference``): per DOF, and overall on
the Euclidean error over the position axes (m). They are computed in one compiled pass over
the batch's rows (:func:`cdprkit.tuning._kernels.batch_sums`, every run and metric in one
call) instead of one NumPy call per metric, so that reducing a generation of runs costs a
small fraction of simulating it; the test suite checks them against
:func:`~cdprkit.analysis.metrics.tracking_metrics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from numba import typed

from ._kernels import CABLE, TRACK, batch_sums, table_width
from .expressions import EVENT_METRICS


class Layout:
    """Column indices of the signals the metrics read (one robot / controller layout)."""

    def __init__(self, columns: Sequence[str], robot: Any) -> None:
        cols = list(columns)
        self.dof = tuple(robot.dof_names)
        self.cables = tuple(robot.cable_names)
        self.n_pos = int(robot.motion.n_position)
        self.act = np.array([cols.index(d) for d in self.dof])
        self.ref = np.array([cols.index(f"{d}_ref") for d in self.dof])
        self.cmd = np.array([cols.index(f"cmd_{c}") for c in self.cables])
        self.ten = np.array([cols.index(f"tension_{c}") for c in self.cables])
        self.t_min = np.asarray(robot.t_min, float)
        self.t_max = np.asarray(robot.t_max, float)


def batch_metrics(runs: Sequence[Any], layout: Layout) -> dict[str, np.ndarray]:
    """Metric arrays (N,) of ``N`` runs, keyed as in :func:`~.expressions.metric_names`.

    Parameters
    ----------
    runs : sequence of cdprkit.sim.Run
        Runs of one robot and controller layout (rows possibly sub-sampled).
    layout : Layout

    Returns
    -------
    dict of str to ndarray (N,)
        Tracking metrics (SI), cable metrics, event counts; NaN where a run has fewer than
        two rows or non-finite values (such a run is infeasible).

    Notes
    -----
    With the trapezoid rule on the sample times ``t_k`` (``tau = t - t_0``, ``T = t_K -
    t_0``): ``ISE = int e^2 dt``, ``IAE = int |e| dt``, ``ITAE = int tau |e| dt``,
    ``MSE = ISE / T``, ``RMSE = sqrt(MSE)``, ``max_error = max |e|``, ``final_error =
    |e(t_K)|``, ``effort = int cmd^2 dt``.
    """
    N = len(runs)
    n, m = len(layout.dof), len(layout.cables)
    env: dict[str, np.ndarray] = {}
    for name in EVENT_METRICS:
        env[name] = np.zeros(N)
    for j, r in enumerate(runs):
        ev, term = r.events, r.termination
        env["slack_steps"][j] = ev.get("slack_cable_steps", 0)
        env["slack_events"][j] = ev.get("slack_events", 0)
        env["below_t_min_steps"][j] = ev.get("below_t_min_steps", 0)
        env["above_t_max_steps"][j] = ev.get("above_t_max_steps", 0)
        env["completed"][j] = 1.0 if term.get("completed", False) else 0.0
        env["t_end"][j] = term.get("time", 0.0)
    S = np.empty((N, table_width(n, m)))
    if N:
        batch_sums(typed.List([np.ascontiguousarray(r.data, dtype=np.float64) for r in runs]),
                   layout.act, layout.ref, layout.cmd, layout.ten, layout.n_pos, S)
    b = n + 1
    for q, name in enumerate(TRACK):
        env[name] = S[:, q * b + n]
        for a in range(n):
            env[f"{name}.{layout.dof[a]}"] = S[:, q * b + a]
    c0 = len(TRACK) * b
    eff, tmin, tmax = (S[:, c0 + q * m:c0 + (q + 1) * m] for q in range(len(CABLE)))
    env["effort"], env["min_tension"], env["max_tension"] = (
        eff.sum(axis=1), tmin.min(axis=1), tmax.max(axis=1))
    env["t_min"] = np.full(N, layout.t_min.max())
    env["t_max"] = np.full(N, layout.t_max.min())
    for i, c in enumerate(layout.cables):
        env[f"effort.{c}"], env[f"min_tension.{c}"] = eff[:, i], tmin[:, i]
        env[f"max_tension.{c}"] = tmax[:, i]
        env[f"t_min.{c}"] = np.full(N, layout.t_min[i])
        env[f"t_max.{c}"] = np.full(N, layout.t_max[i])
    return env
