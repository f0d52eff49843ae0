"""Compiled dynamics kernels of the 3-[P-2(US)] family (equations in :mod:`.linkage`).

Plant interface (for the simulator's plant-family seam): the state is in **platform
coordinates**, ``x = [p (3), p_dot (3)]`` (m, m/s); the command ``cmd`` (3,) holds the
actuator forces (N, along ``+u_i``, clipped to the force limits); ``wext`` (3,) is an external
force on the platform (N, world frame). Kernels:

* :func:`rhs_into` ``(x, cmd, wext, rob, ws, xdot) -> status``
* :func:`rk4_step_into` ``(x, h, cmd, wext, rob, ws) -> status`` (in place; inlined
  into the loops, :func:`simulate_open_loop` runs it out of line)
* :func:`measure_into` ``(x, cmd, rob, ws, meas) -> status``

``ws`` is scratch of :data:`WS_SIZE` floats (nothing is allocated). Status codes are those of
:mod:`cdprkit.kinematics._linkage` plus :data:`STROKE`.
"""

from __future__ import annotations

import math

import numpy as np
from numba import njit

from .._views import borrow, view2d
from ..kinematics._linkage import (
    OK,
    SINGULAR,
    fk_into,
    ik_into,
    jacobian_into,
    sigma_into,
    solve3_into,
)
from ..model.linkage import (
    ROB_CARRIAGE,
    ROB_COULOMB,
    ROB_COULOMB_V,
    ROB_DIR,
    ROB_F_MAX,
    ROB_F_MIN,
    ROB_GRAVITY,
    ROB_LENGTH,
    ROB_LINK_INERTIA,
    ROB_LINK_MASS,
    ROB_MASS,
    ROB_Q_MAX,
    ROB_Q_MIN,
    ROB_VISCOUS,
)

STROKE = 6  #: a carriage left its stroke (hit an end stop)
#: scratch layout of the kernels below (offsets in ``ws``)
_W, _BD, _J, _Q, _QD, _SIG, _B0, _M, _H, _T, _F, _K = 0, 9, 12, 21, 24, 27, 30, 33, 42, 45, 48, 51
WS_SIZE = _K + 5 * 6  #: scratch length (RK4: four stages and the stage state from _K on)
#: measurement layout (same 3n + 5m = 24 slots as the cable robots; fields reinterpreted):
#: pose | pose_rate | twist (= pose_rate) | joints q | joint rates | actuator forces |
#: joints q | joint rates
MEAS_SIZE = 24


@njit(cache=True, inline="always")
def link_coefficients(rob: np.ndarray, i: int) -> tuple[float, float]:
    """``(alpha_i, beta_i)`` of the kinetic energy of leg ``i``'s links (both together)::

        T_links,i = 1/2 alpha_i (q_dot_i^2 + |p_dot|^2) + beta_i q_dot_i u_i.p_dot
        alpha = m/4 + I/L^2,  beta = m/4 - I/L^2   (m, I: mass and transverse inertia of
        the two links, L their length)
    """
    m = rob[ROB_LINK_MASS + i]
    k = rob[ROB_LINK_INERTIA + i] / (rob[ROB_LENGTH + i] * rob[ROB_LENGTH + i])
    return 0.25 * m + k, 0.25 * m - k


@njit(cache=True, inline="always", error_model="numpy")
def gravity_terms(rob: np.ndarray, i: int) -> float:
    """``dV/dq_i = -(m_c,i + m_links,i / 2) g.u_i`` (N)."""
    o = ROB_DIR + 3 * i
    gu = (rob[ROB_GRAVITY] * rob[o] + rob[ROB_GRAVITY + 1] * rob[o + 1]
          + rob[ROB_GRAVITY + 2] * rob[o + 2])
    return -(rob[ROB_CARRIAGE + i] + 0.5 * rob[ROB_LINK_MASS + i]) * gu


@njit(cache=True, inline="always")
def platform_inertia(rob: np.ndarray) -> tuple[float, float]:
    """``(m_P, m_G)``: the platform-block mass ``m_p + sum alpha_i`` and the gravity mass
    ``m_p + sum m_links,i / 2`` (kg)."""
    mP = rob[ROB_MASS]
    mG = rob[ROB_MASS]
    for i in range(3):
        a, _b = link_coefficients(rob, i)
        mP += a
        mG += 0.5 * rob[ROB_LINK_MASS + i]
    return mP, mG


@njit(cache=True, inline="always", error_model="numpy")
def friction(rob: np.ndarray, i: int, qd: float) -> float:
    """Rail friction force on carriage ``i`` (N): ``-b q_dot - F_c tanh(q_dot / v_c)``."""
    return (-rob[ROB_VISCOUS + i] * qd
            - rob[ROB_COULOMB + i] * math.tanh(qd / rob[ROB_COULOMB_V + i]))


@njit(cache=True, inline="always", error_model="numpy")
def platform_model_into(p: np.ndarray, pd: np.ndarray, rob: np.ndarray, ws: np.ndarray,
                        M: np.ndarray, h: np.ndarray) -> int:
    """Platform-space model ``M_p(p) p_dd + h_p(p, p_dot) = J^T (tau + tau_f) + F``, eq. (8).

    Fills ``ws`` with ``W, B, J, q, q_dot`` (offsets ``_W.._QD``) for the caller. Returns the
    IK status (or :data:`SINGULAR` at a type-1 singularity).
    """
    p, pd, rob, ws = borrow(p), borrow(pd), borrow(rob), borrow(ws)
    W = view2d(ws[_W:_W + 9], 3, 3)
    bd = ws[_BD:_BD + 3]
    J = view2d(ws[_J:_J + 9], 3, 3)
    q = ws[_Q:_Q + 3]
    qd = ws[_QD:_QD + 3]
    st = ik_into(p, rob, q, W, bd)
    for i in range(3):
        if abs(bd[i]) < 1e-9 * rob[ROB_LENGTH + i]:
            st = SINGULAR if st == OK else st
    jacobian_into(W, bd, J)
    mP, mG = platform_inertia(rob)
    for r in range(3):
        h[r] = -mG * rob[ROB_GRAVITY + r]
        for c in range(3):
            M[r, c] = mP if r == c else 0.0
    # M_p = sum_i [mq_i J_i^T J_i + beta_i (J_i^T u_i^T + u_i J_i)] + mP I  (J_i row i of J)
    # h_p = sum_i [J_i^T (mq_i b0_i + G_q,i) + beta_i u_i b0_i] + G_p,  b0_i = sigma_i / B_ii
    for i in range(3):
        a, b = link_coefficients(rob, i)
        mq = rob[ROB_CARRIAGE + i] + a
        o = ROB_DIR + 3 * i
        u0, u1, u2 = rob[o], rob[o + 1], rob[o + 2]
        j0, j1, j2 = J[i, 0], J[i, 1], J[i, 2]
        qdi = j0 * pd[0] + j1 * pd[1] + j2 * pd[2]
        qd[i] = qdi
        w0 = pd[0] - u0 * qdi
        w1 = pd[1] - u1 * qdi
        w2 = pd[2] - u2 * qdi
        b0 = (w0 * w0 + w1 * w1 + w2 * w2) / bd[i]
        gi = mq * b0 + gravity_terms(rob, i)
        M[0, 0] += mq * j0 * j0 + 2.0 * b * j0 * u0
        M[1, 1] += mq * j1 * j1 + 2.0 * b * j1 * u1
        M[2, 2] += mq * j2 * j2 + 2.0 * b * j2 * u2
        m01 = mq * j0 * j1 + b * (j0 * u1 + u0 * j1)
        m02 = mq * j0 * j2 + b * (j0 * u2 + u0 * j2)
        m12 = mq * j1 * j2 + b * (j1 * u2 + u1 * j2)
        M[0, 1] += m01
        M[1, 0] += m01
        M[0, 2] += m02
        M[2, 0] += m02
        M[1, 2] += m12
        M[2, 1] += m12
        h[0] += j0 * gi + b * u0 * b0
        h[1] += j1 * gi + b * u1 * b0
        h[2] += j2 * gi + b * u2 * b0
    return st


@njit(cache=True, inline="always", error_model="numpy")
def joint_model_into(p: np.ndarray, qd_in: np.ndarray, rob: np.ndarray, ws: np.ndarray,
                     M: np.ndarray, h: np.ndarray, pd: np.ndarray) -> int:
    """Joint-space model ``M_q(q) q_dd + h_q(q, q_dot) = tau + tau_f + K^T F``, eq. (7), at the
    platform position ``p`` (from FK of ``q``) and joint rates ``qd_in``; writes ``p_dot``.

    ``M_q = Mqq + Mqp K + K^T Mpq + K^T Mpp K`` and ``h_q = Mqp a0 + K^T (Mpp a0 + G_p) + G_q``
    with ``K = A^-1 B`` and ``a0 = -A^-1 sigma`` (p_dd at q_dd = 0).
    """
    W = view2d(ws[_W:_W + 9], 3, 3)
    bd = ws[_BD:_BD + 3]
    Kt = view2d(ws[_J:_J + 9], 3, 3)  # K^T stored by rows: Kt[i, :] = column i of K
    q = ws[_Q:_Q + 3]
    sig = ws[_SIG:_SIG + 3]
    a0 = ws[_B0:_B0 + 3]
    tmp = ws[_T:_T + 3]
    col = ws[_F:_F + 3]
    st = ik_into(p, rob, q, W, bd)
    for i in range(3):  # column i of K = A^-1 (B e_i) = A^-1 (bd_i e_i)
        for k in range(3):
            tmp[k] = bd[i] if k == i else 0.0
        d = solve3_into(W, tmp, col)
        for k in range(3):
            Kt[i, k] = col[k]
    if abs(d) < 1e-12 * rob[ROB_LENGTH] * rob[ROB_LENGTH + 1] * rob[ROB_LENGTH + 2]:
        st = SINGULAR if st == OK else st
    for k in range(3):
        pd[k] = Kt[0, k] * qd_in[0] + Kt[1, k] * qd_in[1] + Kt[2, k] * qd_in[2]
    sigma_into(W, rob, pd, qd_in, sig)
    solve3_into(W, sig, a0)
    for k in range(3):
        a0[k] = -a0[k]
    mP, mG = platform_inertia(rob)
    for r in range(3):
        ar, br = link_coefficients(rob, r)
        for c in range(3):
            s = rob[ROB_CARRIAGE + r] + ar if r == c else 0.0
            _ac, bc = link_coefficients(rob, c)
            for k in range(3):
                # Mqp K: (beta_r u_r).K[:, c] ; K^T Mpq: K[:, r].(beta_c u_c)
                s += br * rob[ROB_DIR + 3 * r + k] * Kt[c, k]
                s += Kt[r, k] * bc * rob[ROB_DIR + 3 * c + k]
                s += mP * Kt[r, k] * Kt[c, k]
            M[r, c] = s
        s = gravity_terms(rob, r)
        for k in range(3):
            s += br * rob[ROB_DIR + 3 * r + k] * a0[k]
            s += Kt[r, k] * (mP * a0[k] - mG * rob[ROB_GRAVITY + k])
        h[r] = s
    return st


@njit(cache=True, inline="always", error_model="numpy")
def joint_model_from_q(q: np.ndarray, qd: np.ndarray, rob: np.ndarray, ws: np.ndarray,
                       M: np.ndarray, h: np.ndarray, p: np.ndarray, pd: np.ndarray) -> int:
    """:func:`joint_model_into` at the joints ``q`` (closed-form FK first); writes ``p``."""
    st = fk_into(q, rob, p)
    if st != OK:
        for r in range(3):
            h[r] = np.nan
            pd[r] = np.nan
            for c in range(3):
                M[r, c] = np.nan
        return st
    return joint_model_into(p, qd, rob, ws, M, h, pd)


@njit(cache=True, inline="always", error_model="numpy")
def rhs_into(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
             ws: np.ndarray, xdot: np.ndarray) -> int:
    """``x_dot = [p_dot, p_dd]`` of the plant (platform coordinates), eq. (8) solved for
    ``p_dd`` with the clipped actuator forces, the rail friction and the external force."""
    x, cmd, wext, rob, ws, xdot = borrow(x), borrow(cmd), borrow(wext), borrow(rob), \
        borrow(ws), borrow(xdot)
    M = view2d(ws[_M:_M + 9], 3, 3)
    h = ws[_H:_H + 3]
    f = ws[_F:_F + 3]
    acc = ws[_T:_T + 3]
    st = platform_model_into(x[0:3], x[3:6], rob, ws, M, h)
    J = view2d(ws[_J:_J + 9], 3, 3)
    qd = ws[_QD:_QD + 3]
    q = ws[_Q:_Q + 3]
    tau0 = min(max(cmd[0], rob[ROB_F_MIN]), rob[ROB_F_MAX]) + friction(rob, 0, qd[0])
    tau1 = min(max(cmd[1], rob[ROB_F_MIN + 1]), rob[ROB_F_MAX + 1]) + friction(rob, 1, qd[1])
    tau2 = min(max(cmd[2], rob[ROB_F_MIN + 2]), rob[ROB_F_MAX + 2]) + friction(rob, 2, qd[2])
    for r in range(3):
        f[r] = J[0, r] * tau0 + J[1, r] * tau1 + J[2, r] * tau2 + wext[r] - h[r]
    solve3_into(M, f, acc)
    for r in range(3):
        xdot[r] = x[3 + r]
        xdot[3 + r] = acc[r]
    if st == OK:
        for i in range(3):
            if q[i] < rob[ROB_Q_MIN + i] or q[i] > rob[ROB_Q_MAX + i]:
                st = STROKE
    return st


@njit(cache=True, inline="always", error_model="numpy")
def rk4_step_into(x: np.ndarray, h: float, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                  ws: np.ndarray) -> int:
    """One classical RK4 step of :func:`rhs_into` (zero-order hold on ``cmd`` and ``wext``),
    in place; returns the worst stage status (0 when every stage was OK)."""
    x, cmd, wext, rob, ws = borrow(x), borrow(cmd), borrow(wext), borrow(rob), borrow(ws)
    k1 = ws[_K:_K + 6]
    k2 = ws[_K + 6:_K + 12]
    k3 = ws[_K + 12:_K + 18]
    k4 = ws[_K + 18:_K + 24]
    xs = ws[_K + 24:_K + 30]
    st = rhs_into(x, cmd, wext, rob, ws, k1)
    for j in range(6):
        xs[j] = x[j] + 0.5 * h * k1[j]
    st = max(st, rhs_into(xs, cmd, wext, rob, ws, k2))
    for j in range(6):
        xs[j] = x[j] + 0.5 * h * k2[j]
    st = max(st, rhs_into(xs, cmd, wext, rob, ws, k3))
    for j in range(6):
        xs[j] = x[j] + h * k3[j]
    st = max(st, rhs_into(xs, cmd, wext, rob, ws, k4))
    for j in range(6):
        x[j] += h / 6.0 * (k1[j] + 2.0 * k2[j] + 2.0 * k3[j] + k4[j])
    return st


@njit(cache=True, error_model="numpy")
def rhs(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray, ws: np.ndarray,
        xdot: np.ndarray) -> int:
    """Out-of-line :func:`rhs_into`."""
    return rhs_into(x, cmd, wext, rob, ws, xdot)


@njit(cache=True, inline="always", error_model="numpy")
def measure_into(x: np.ndarray, cmd: np.ndarray, rob: np.ndarray, ws: np.ndarray,
                 meas: np.ndarray) -> int:
    """True measurement vector (:data:`MEAS_SIZE`) of state ``x``: pose, pose rate, twist,
    joints, joint rates, applied actuator forces (clipped command), joints, joint rates."""
    W = view2d(ws[_W:_W + 9], 3, 3)
    bd = ws[_BD:_BD + 3]
    J = view2d(ws[_J:_J + 9], 3, 3)
    q = ws[_Q:_Q + 3]
    st = ik_into(x[0:3], rob, q, W, bd)
    jacobian_into(W, bd, J)
    for r in range(3):
        meas[r] = x[r]
        meas[3 + r] = x[3 + r]
        meas[6 + r] = x[3 + r]
        qdr = J[r, 0] * x[3] + J[r, 1] * x[4] + J[r, 2] * x[5]
        meas[9 + r] = q[r]
        meas[12 + r] = qdr
        meas[15 + r] = min(max(cmd[r], rob[ROB_F_MIN + r]), rob[ROB_F_MAX + r])
        meas[18 + r] = q[r]
        meas[21 + r] = qdr
    return st


@njit(cache=True, error_model="numpy")
def measure(x: np.ndarray, cmd: np.ndarray, rob: np.ndarray, ws: np.ndarray,
            meas: np.ndarray) -> int:
    """Out-of-line :func:`measure_into`."""
    return measure_into(x, cmd, rob, ws, meas)


@njit(cache=True, error_model="numpy")
def joint_model(q: np.ndarray, qd: np.ndarray, rob: np.ndarray, ws: np.ndarray, M: np.ndarray,
                h: np.ndarray, p: np.ndarray, pd: np.ndarray) -> int:
    """Out-of-line :func:`joint_model_from_q`."""
    return joint_model_from_q(q, qd, rob, ws, M, h, p, pd)


@njit(cache=True, error_model="numpy")
def platform_model(p: np.ndarray, pd: np.ndarray, rob: np.ndarray, ws: np.ndarray,
                   M: np.ndarray, h: np.ndarray) -> int:
    """Out-of-line :func:`platform_model_into`."""
    return platform_model_into(p, pd, rob, ws, M, h)


@njit(cache=True, error_model="numpy")
def simulate_open_loop(x: np.ndarray, h: float, nsteps: int, cmd: np.ndarray,
                       wext: np.ndarray, rob: np.ndarray, ws: np.ndarray,
                       out: np.ndarray) -> tuple[int, int]:
    """``nsteps`` RK4 steps under the per-step commands ``cmd`` (nsteps, 3).

    ``out`` (nsteps + 1, 6) records the states. Returns ``(steps done, status)``; it stops at
    the first non-OK status."""
    for j in range(6):
        out[0, j] = x[j]
    for k in range(nsteps):
        st = rk4_step_into(x, h, cmd[k], wext, rob, ws)
        for j in range(6):
            out[k + 1, j] = x[j]
        if st != OK:
            return k + 1, st
    return nsteps, OK
