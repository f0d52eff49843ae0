"""Compiled reduction of a batch of runs to the tracking and cable metrics, one pass.

The per-run metric table ``out (N, W)`` has ``W = 7 (n + 1) + 3 m`` columns: for each
tracking metric ``q`` of :data:`TRACK` the block ``q * (n + 1) : (q + 1) * (n + 1)`` holds
its value per DOF (``n``) then for the Euclidean norm of the position error (overall);
then for each cable metric ``c`` of :data:`CABLE` the block ``7 (n + 1) + c m`` holds one
value per cable.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange

#: tracking metrics, in the order of the blocks of the metric table
TRACK = ("ise", "iae", "itae", "mse", "rmse", "max_error", "final_error")
#: cable metrics, in the order of their blocks
CABLE = ("effort", "min_tension", "max_tension")


def table_width(n: int, m: int) -> int:
    """Columns of the metric table for ``n`` DOF and ``m`` cables."""
    return len(TRACK) * (n + 1) + len(CABLE) * m


@njit(cache=True, error_model="numpy", nogil=True, parallel=True)
def batch_sums(rec: np.ndarray, slot: np.ndarray, rows: np.ndarray, act: np.ndarray,
               ref: np.ndarray, cmd: np.ndarray, ten: np.ndarray, npos: int,
               out: np.ndarray) -> None:
    """Metric table of ``N`` runs stored in one record array, each run read once, row by
    row, the runs in parallel over numba's threads (each run's sums in the same order as on
    one thread, so the numbers do not depend on the thread count).

    With the sample times ``t_k`` (``k = 0 .. K-1``, ``tau = t - t_0``, ``T = t_{K-1} -
    t_0``) and the trapezoid rule ``int f dt = sum_k w_k f_k``, ``w_k = (t_{k+1} -
    t_{k-1}) / 2`` (``w_0 = (t_1 - t_0) / 2``, ``w_{K-1} = (t_{K-1} - t_{K-2}) / 2``):
    ``ISE = int e^2 dt``, ``IAE = int |e| dt``, ``ITAE = int tau |e| dt``, ``MSE = ISE /
    T``, ``RMSE = sqrt(MSE)``, ``max_error = max |e|``, ``final_error = |e(t_{K-1})|``
    (``e = actual - reference`` per DOF; overall ``|e_pos|``, the Euclidean norm over the
    first ``npos`` DOF), and per cable ``effort = int cmd^2 dt`` and the extremes of the
    plant tension. These are :func:`cdprkit.analysis.metrics.tracking_metrics` (the tests
    check it).

    Parameters
    ----------
    rec : ndarray (B, R, C)
        Record array holding the runs' rows (column 0 the time, s), e.g. the one array of a
        :func:`cdprkit.sim.simulate_batch` whose runs are its views ``rec[b, :K_b]``.
    slot, rows : int arrays (N,)
        Run ``j`` is ``rec[slot[j], :rows[j]]`` (runs may have different lengths).
    act, ref : int arrays (n,)
        Columns of the DOF values and of their references.
    cmd, ten : int arrays (m,)
        Columns of the commands and of the plant tensions.
    npos : int
        The first ``npos`` DOF are positions.
    out : ndarray (N, 7 (n + 1) + 3 m)
        Written (layout in the module docstring); a run with fewer than two rows or any
        non-finite value read gets a row of NaN.
    """
    for j in prange(slot.shape[0]):
        run_metrics(rec[slot[j], :rows[j]], act, ref, cmd, ten, npos, out[j])


@njit(cache=True, error_model="numpy", nogil=True)
def run_metrics(d: np.ndarray, act: np.ndarray, ref: np.ndarray, cmd: np.ndarray,
                ten: np.ndarray, npos: int, o: np.ndarray) -> None:
    """One row ``o`` of the metric table from one run's rows ``d`` (K, C) (see
    :func:`batch_sums`)."""
    n = act.shape[0]
    m = cmd.shape[0]
    b = n + 1
    c0 = 7 * b
    K = d.shape[0]
    o[:] = 0.0
    if K < 2:
        o[:] = np.nan
        return
    for i in range(m):
        o[c0 + m + i] = np.inf
        o[c0 + 2 * m + i] = -np.inf
    check = 0.0
    t0 = d[0, 0]
    for k in range(K):
        t = d[k, 0]
        w = 0.5 * (d[min(k + 1, K - 1), 0] - d[max(k - 1, 0), 0])
        wt = w * (t - t0)
        en2 = 0.0
        for a in range(n):
            e = d[k, act[a]] - d[k, ref[a]]
            ae = abs(e)
            o[a] += w * e * e
            o[b + a] += w * ae
            o[2 * b + a] += wt * ae
            if ae > o[5 * b + a]:
                o[5 * b + a] = ae
            if a < npos:
                en2 += e * e
            check += e
        en = math.sqrt(en2)
        o[n] += w * en2
        o[b + n] += w * en
        o[2 * b + n] += wt * en
        if en > o[5 * b + n]:
            o[5 * b + n] = en
        for i in range(m):
            u = d[k, cmd[i]]
            o[c0 + i] += w * u * u
            tv = d[k, ten[i]]
            if tv < o[c0 + m + i]:
                o[c0 + m + i] = tv
            if tv > o[c0 + 2 * m + i]:
                o[c0 + 2 * m + i] = tv
            check += u + tv
    span = d[K - 1, 0] - t0
    if not (math.isfinite(check) and math.isfinite(span)):
        o[:] = np.nan
        return
    en2 = 0.0
    for a in range(n):
        e = d[K - 1, act[a]] - d[K - 1, ref[a]]
        o[6 * b + a] = abs(e)
        if a < npos:
            en2 += e * e
    o[6 * b + n] = math.sqrt(en2)
    for a in range(b):
        o[3 * b + a] = o[a] / span
        o[4 * b + a] = math.sqrt(o[3 * b + a])
