"""The metrics of a batch of runs as arrays, one value per run, for expressions.

The tracking metrics are those of :func:`cdprkit.analysis.metrics.tracking_metrics`
(trapezoid rule on the recorded samples, ``e = actual - reference``): per DOF, and overall on
the Euclidean error over the position axes (m). They are computed in one compiled pass over
the batch's rows (:func:`cdprkit.tuning._kernels.batch_sums`, every run and metric in one
call, the runs in parallel over numba's threads) instead of one NumPy call per metric, so
that reducing a generation of runs costs a small fraction of simulating it. The runs of one
:func:`cdprkit.sim.simulate_batch` are views of one record array (N, rows, columns); the
kernel reads them in place from that array (:func:`record_stores`), nothing is copied or
gathered into a list per run. The test suite checks the metrics against
:func:`~cdprkit.analysis.metrics.tracking_metrics`.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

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


def record_stores(runs: Sequence[Any]
                  ) -> list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]]:
    """The record arrays holding the rows of ``runs``, for :func:`~._kernels.batch_sums`.

    Parameters
    ----------
    runs : sequence of cdprkit.sim.Run
        ``N`` runs; those of one :func:`cdprkit.sim.simulate_batch` are views ``rec[b, :K]``
        of its one C-contiguous record array ``rec`` (B, R, C).

    Returns
    -------
    list of (rec, index, slot, rows)
        One entry per distinct record array: ``rec`` (B, R, C) float64, and int arrays
        (n_g,) such that run ``index[i]`` is ``rec[slot[i], :rows[i]]``. A run that is not
        such a view gets its own entry (its rows, made contiguous, as ``rec`` (1, K, C)).
        Runs with fewer than two rows are left out (their metrics are NaN).
    """
    groups: dict[int, tuple[np.ndarray, list[int], list[int], list[int]]] = {}
    alone: list[tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]] = []
    for j, r in enumerate(runs):
        d = r.data
        K = d.shape[0]
        if K < 2:
            continue
        b = d.base
        if (isinstance(b, np.ndarray) and b.ndim == 3 and d.ndim == 2
                and b.dtype == np.float64 and d.dtype == np.float64
                and b.flags.c_contiguous and d.shape[1] == b.shape[2]
                and d.strides == b.strides[1:] and K <= b.shape[1]):
            slot, rest = divmod(d.ctypes.data - b.ctypes.data, b.strides[0])
            if rest == 0 and 0 <= slot < b.shape[0]:
                g = groups.get(id(b))
                if g is None:
                    g = groups[id(b)] = (b, [], [], [])
                g[1].append(j)
                g[2].append(slot)
                g[3].append(K)
                continue
        one = np.ascontiguousarray(d, dtype=np.float64)[None]
        alone.append((one, np.array([j]), np.zeros(1, np.int64), np.array([K], np.int64)))
    return [(b, np.array(js), np.array(sl, np.int64), np.array(ks, np.int64))
            for b, js, sl, ks in groups.values()] + alone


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
    S = np.full((N, table_width(n, m)), np.nan)
    for rec, index, slot, rows in record_stores(runs):
        part = np.empty((index.shape[0], S.shape[1]))
        batch_sums(rec, slot, rows, layout.act, layout.ref, layout.cmd, layout.ten,
                   layout.n_pos, part)
        S[index] = part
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
