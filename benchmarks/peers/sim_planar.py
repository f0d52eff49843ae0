"""Hand-written numba peers of the planar closed loop: one RK4 loop and a ``prange`` batch.

What a user writes in an afternoon with numba, without cdprkit: a planar point mass on
rigid cables with winch inertia and damping (seed 000 eqs. 8-14: ``(M + W D_J W^T) a =
W (t + D_J lvp - D_C l_dot) + w_ext + m g``), a Cartesian PD with inverse dynamics and the
improved closed-form tension distribution (clamp the worst cable, re-solve), one RK4 step
per control period with the command held, recording the state and the command of every
period. Written from the equations (the NumPy peer ``bench_sim.NumpyPlanar`` states the
same model), not from cdprkit's kernels; ``bench_sim`` checks both against ``simulate``
before timing. Plain arrays in, no validation, no sensor model, no run metadata.

The numba peers compile with ``error_model="numpy"`` (a division by zero gives inf or nan
instead of a test and a raise per division), as cdprkit's loop kernels do: the same IEEE
quotients without the zero test. Without it the loop peer is much slower than its own
``prange`` batch per run: the batch's gufunc passes numpy's model on to the loop it calls.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit, prange


@njit(cache=True, inline="always", error_model="numpy")
def _cables(q0, q1, a, b, L, U):
    for i in range(a.shape[0]):
        c0 = a[i, 0] - (q0 + b[i, 0])
        c1 = a[i, 1] - (q1 + b[i, 1])
        Li = math.sqrt(c0 * c0 + c1 * c1)
        L[i] = Li
        U[i, 0] = c0 / Li
        U[i, 1] = c1 / Li


@njit(cache=True, inline="always", error_model="numpy")
def _rhs(x, cmd, w, a, b, dj, dc, mass, mg, L, U, out):
    """``out = [v, a]`` of the winch-coupled point mass under cable tensions ``cmd``."""
    _cables(x[0], x[1], a, b, L, U)
    v0, v1 = x[2], x[3]
    A00 = mass
    A01 = 0.0
    A11 = mass
    f0 = w[0] + mg[0]
    f1 = w[1] + mg[1]
    vv = v0 * v0 + v1 * v1
    for i in range(a.shape[0]):
        u0, u1 = U[i, 0], U[i, 1]
        uv = u0 * v0 + u1 * v1
        lvp = (vv - uv * uv) / L[i]
        A00 += dj[i] * u0 * u0
        A01 += dj[i] * u0 * u1
        A11 += dj[i] * u1 * u1
        s = cmd[i] + dj[i] * lvp - dc[i] * uv
        f0 += u0 * s
        f1 += u1 * s
    det = A00 * A11 - A01 * A01
    out[0] = v0
    out[1] = v1
    out[2] = (A11 * f0 - A01 * f1) / det
    out[3] = (A00 * f1 - A01 * f0) / det


@njit(cache=True, inline="always", error_model="numpy")
def _icf(U, f0, f1, tmin, tmax, free, t):
    """Improved closed form ``t = t_m + W^+ (f - W t_m)`` (``W = U^T``, 2 x m), clamping the
    worst violating cable and re-solving with the others."""
    m = U.shape[0]
    for i in range(m):
        t[i] = 0.5 * (tmin[i] + tmax[i])
        free[i] = True
    r0, r1 = f0, f1
    nfree = m
    for _ in range(m - 1):
        G00 = 0.0
        G01 = 0.0
        G11 = 0.0
        e0 = r0
        e1 = r1
        for i in range(m):
            if free[i]:
                tm = 0.5 * (tmin[i] + tmax[i])
                G00 += U[i, 0] * U[i, 0]
                G01 += U[i, 0] * U[i, 1]
                G11 += U[i, 1] * U[i, 1]
                e0 -= U[i, 0] * tm
                e1 -= U[i, 1] * tm
        det = G00 * G11 - G01 * G01
        y0 = (G11 * e0 - G01 * e1) / det
        y1 = (G00 * e1 - G01 * e0) / det
        worst = -1
        vmax = -np.inf
        for i in range(m):
            viol = 0.0
            if free[i]:
                t[i] = 0.5 * (tmin[i] + tmax[i]) + U[i, 0] * y0 + U[i, 1] * y1
                viol = max(tmin[i] - t[i], t[i] - tmax[i])
            if viol > vmax:
                vmax = viol
                worst = i
        if vmax <= 0.0 or nfree <= 2:
            break
        t[worst] = tmin[worst] if t[worst] < tmin[worst] else tmax[worst]
        free[worst] = False
        nfree -= 1
        r0 -= U[worst, 0] * t[worst]
        r1 -= U[worst, 1] * t[worst]


@njit(cache=True, inline="always", error_model="numpy")
def _scratch(m):
    """The loop's scratch: lengths, unit vectors, the four RK4 slopes and the stage state."""
    return (np.empty(m), np.empty((m, 2)), np.empty(4), np.empty(4), np.empty(4), np.empty(4),
            np.empty(4))


@njit(cache=True, inline="always", error_model="numpy")
def _control(x, ref, kp, kd, ff, a, b, mass, mg, tmin, tmax, L, U, free, cmd):
    """The controller of one period: PD with feed-forward, the cables, the tensions ``cmd``."""
    acc0 = ff * ref[4] + kp[0] * (ref[0] - x[0]) + kd[0] * (ref[2] - x[2])
    acc1 = ff * ref[5] + kp[1] * (ref[1] - x[1]) + kd[1] * (ref[3] - x[3])
    _cables(x[0], x[1], a, b, L, U)
    _icf(U, mass * acc0 - mg[0], mass * acc1 - mg[1], tmin, tmax, free, cmd)


@njit(cache=True, inline="always", error_model="numpy")
def _plant(x, cmd, w, h, a, b, dj, dc, mass, mg, L, U, k1, k2, k3, k4, xs, row):
    """The plant of one period: the record ``row`` (state, command), then one RK4 step of
    ``x`` under ``cmd`` (four right-hand sides)."""
    m = a.shape[0]
    for j in range(4):
        row[j] = x[j]
    for i in range(m):
        row[4 + i] = cmd[i]
    _rhs(x, cmd, w, a, b, dj, dc, mass, mg, L, U, k1)
    for j in range(4):
        xs[j] = x[j] + 0.5 * h * k1[j]
    _rhs(xs, cmd, w, a, b, dj, dc, mass, mg, L, U, k2)
    for j in range(4):
        xs[j] = x[j] + 0.5 * h * k2[j]
    _rhs(xs, cmd, w, a, b, dj, dc, mass, mg, L, U, k3)
    for j in range(4):
        xs[j] = x[j] + h * k3[j]
    _rhs(xs, cmd, w, a, b, dj, dc, mass, mg, L, U, k4)
    for j in range(4):
        x[j] = x[j] + h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])


@njit(cache=True, error_model="numpy")
def planar_loop(x0, refs, wext, h, kp, kd, ff, a, b, dj, dc, mass, mg, tmin, tmax, rec):
    """The closed loop over ``rec.shape[0]`` control periods; row ``k`` of ``rec``
    (K, 4 + m) holds the state ``x_k`` (q, v) and the tensions commanded at ``t_k``."""
    m = a.shape[0]
    x = x0.copy()
    cmd = np.empty(m)
    free = np.empty(m, np.bool_)
    L, U, k1, k2, k3, k4, xs = _scratch(m)
    for k in range(rec.shape[0]):
        _control(x, refs[k], kp, kd, ff, a, b, mass, mg, tmin, tmax, L, U, free, cmd)
        _plant(x, cmd, wext[k], h, a, b, dj, dc, mass, mg, L, U, k1, k2, k3, k4, xs, rec[k])


@njit(cache=True, parallel=True, error_model="numpy")
def planar_batch(X0, refs, wext, h, KP, KD, ff, a, b, dj, dc, mass, mg, tmin, tmax, REC):
    """:func:`planar_loop` for ``N`` variants in parallel (``prange``): initial states
    ``X0`` (N, 4), gains ``KP``, ``KD`` (N, 2), records ``REC`` (N, K, 4 + m)."""
    for j in prange(X0.shape[0]):
        planar_loop(X0[j], refs, wext, h, KP[j], KD[j], ff, a, b, dj, dc, mass, mg, tmin,
                    tmax, REC[j])


class PlanarModel:
    """The peer's arrays from a :class:`cdprkit.sim.Prepared` planar run (its robot's
    geometry and inertias, its gains): what a user would type from the robot file."""

    def __init__(self, p) -> None:
        r = p.robot
        assert r.n_dof == 2 and p.controller.kind == 0 and not r.has_pulleys
        self.a = np.ascontiguousarray(np.asarray(r.anchors, float)[:, :2])
        self.b = np.ascontiguousarray(np.asarray(r.attachments, float)[:, :2])
        rd = np.asarray(r.drum_radius, float)
        self.dj = np.asarray(r.winch_inertia, float) / rd**2
        self.dc = np.asarray(r.winch_damping, float) / rd**2
        self.mass = float(r.mass)
        self.mg = self.mass * np.asarray(r.gravity, float)[:2]
        self.tmin = np.asarray(r.t_min, float)
        self.tmax = np.asarray(r.t_max, float)
        g = p.params  # [kp (2) | kd (2) | feed-forward weight]
        self.kp, self.kd, self.ff = g[0:2].copy(), g[2:4].copy(), float(g[4])
        self.m = int(r.n_cables)

    def args(self):
        return (self.a, self.b, self.dj, self.dc, self.mass, self.mg, self.tmin, self.tmax)

    def loop(self, x0, refs, wext, h, rec):
        planar_loop(x0, refs, wext, h, self.kp, self.kd, self.ff, *self.args(), rec)
        return rec

    def batch(self, X0, refs, wext, h, KP, KD, REC):
        planar_batch(X0, refs, wext, h, KP, KD, self.ff, *self.args(), REC)
        return REC


# ------------------------------------------------------------------ the loop's two halves
# Timing harnesses for ``bench_sim_stages``: :func:`planar_loop` split at the command, each half
# run over the states ``X`` (K, 4) of a recorded run (the same inputs as cdprkit's stages).


@njit(cache=True, error_model="numpy")
def control_half(X, refs, kp, kd, ff, a, b, mass, mg, tmin, tmax, CMD):
    """The controller half of :func:`planar_loop` at each recorded state ``X[k]``;
    ``CMD`` (K, m) the commands."""
    m = a.shape[0]
    L = np.empty(m)
    U = np.empty((m, 2))
    free = np.empty(m, np.bool_)
    for k in range(X.shape[0]):
        _control(X[k], refs[k], kp, kd, ff, a, b, mass, mg, tmin, tmax, L, U, free, CMD[k])


@njit(cache=True, error_model="numpy")
def plant_half(X, CMD, wext, h, a, b, dj, dc, mass, mg, rec, XN):
    """The plant half of :func:`planar_loop` from each recorded state under its recorded
    command: the record row into ``rec`` (K, 4 + m), the stepped state into ``XN`` (K, 4)."""
    L, U, k1, k2, k3, k4, xs = _scratch(a.shape[0])
    x = np.empty(4)
    for k in range(X.shape[0]):
        for j in range(4):
            x[j] = X[k, j]
        _plant(x, CMD[k], wext[k], h, a, b, dj, dc, mass, mg, L, U, k1, k2, k3, k4, xs, rec[k])
        for j in range(4):
            XN[k, j] = x[j]
