"""Compiled plant kernels (numba, allocation-free): equations of motion and integrators.

Plant state vector ``x`` (float64), ``n`` DOF, ``m`` cables::

    q (n) | nu (n) | [theta (m) | theta_dot (m)]  (elastic only) | [z (m)]  (servo only)

``q`` the pose (positions, Z-Y-X Euler angles / planar phi), ``nu = (v, omega)`` the twist of
the platform frame origin in the world frame, ``theta`` the drum angles (rad, zero at home,
positive paying cable out; the unstretched length is ``L0 = L_home + r theta``), ``z`` the
servo integrators (rad s).

Plant config ``pc`` (float64): ``[plant, command_kind, kp, ki, kd, tau_stall, omega_noload]``
with plant codes :data:`RIGID` (tension sources, no winch), :data:`RIGID_WINCH` (seed 000
eqs. 8-14) and :data:`ELASTIC` (axial springs + winch states); servo gains in motor units
(N m/rad, N m/(rad s), N m s/rad), stall torque (N m), no-load speed (rad/s).

Sign convention: motor torque ``tau`` > 0 reels cable in. Drum torque is ``g tau`` (gear ratio
``g``, motor angle = ``g theta``); winch inertia ``J`` and damping ``C`` are referred to the drum.

The scratch ``ws`` has length :func:`plant_ws_size`; after :func:`rhs_into` it holds, at the
offsets of :func:`_views`, the cable lengths, speeds, tensions, motor torques and slack flags
of that evaluation.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._views import borrow, view2d  # view2d also re-exported from here
from ..kinematics import _kernels as _kin
from ..kinematics._kernels import _column, pose_to_frame

#: every plant kernel compiles with numpy's error model: a division by a zero cable length
#: gives inf/NaN (the loops then stop with "cable length <= 0" or "non-finite state") instead
#: of raising ZeroDivisionError out of compiled code; inlined kernels take their caller's
#: flags, so the callers (the simulation loops) use the same model
_kernel = njit(cache=True, error_model="numpy")
_kernel_inline = njit(cache=True, inline="always", error_model="numpy")

# inlined builds of the kinematics kernels (same source, compiled into the callers: a
# non-inlined numba call with array arguments costs ~30 ns of reference counting)
cable_one = njit(inline="always", error_model="numpy")(_kin.cable_one.py_func)
_cholesky_solve = njit(inline="always", error_model="numpy")(_kin._cholesky_solve.py_func)


@_kernel_inline
def ik_into(motion: int, q: np.ndarray, geom: np.ndarray, L: np.ndarray, U: np.ndarray,
            W: np.ndarray, p: np.ndarray, R: np.ndarray, bw: np.ndarray) -> None:
    """Inlined :func:`cdprkit.kinematics._kernels.ik_into` (same kernels)."""
    pose_to_frame(motion, q, p, R)
    for i in range(geom.shape[0]):
        L[i] = cable_one(geom, i, p, R, U[i], bw)
        _column(motion, U[i], bw, W, i)

RIGID = 0
RIGID_WINCH = 1
ELASTIC = 2
PLANT_NAMES = ("rigid", "rigid_winch", "elastic")

CMD_TENSION = 0
CMD_TORQUE = 1
CMD_MOTOR_ANGLE = 2
CMD_LENGTH = 3

FD_EPS = 1e-6  # time step (s) of the central difference for pulley cable accelerations


def state_size(n: int, m: int, plant: int, servo: bool) -> int:
    """Length of the plant state vector."""
    return 2 * n + (2 * m if plant == ELASTIC else 0) + (m if servo else 0)


def plant_ws_size(n: int, m: int) -> int:
    """Length of the scratch :func:`rhs_into` needs (the evaluation views of :func:`_views`,
    then the run constants of :func:`plant_setup`)."""
    return _point_base(n, m) + POINT_HEAD + POINT_FIELDS * m


#: header of the run constants (:func:`plant_setup`): ``[path, A (6: a00 a01 a02 a11 a12
#: a22), b (3)]`` (``path`` 1 for the point-mass path, 0 for the general one; ``A`` and ``b``
#: the command-independent part of the last point-mass evaluation, for the reuse)
POINT_HEAD = 16
#: per-cable run constants and point-mass evaluation values, ``m`` each: ``a - b`` (3),
#: ``J / r^2``, ``C / r^2``, cable force and motor torque per unit command (``1, r / g`` for
#: tension commands, ``g / r, 1`` for torques), ``u`` (3)
POINT_FIELDS = 10


@_kernel_inline
def _point_base(n: int, m: int) -> int:
    return 12 * m + 2 * n * m + 3 * n * n + 6 * n + 48


@_kernel_inline
def _views(ws: np.ndarray, n: int, m: int):
    o = 0
    L = ws[o:o + m]
    o += m
    ld = ws[o:o + m]
    o += m
    t = ws[o:o + m]
    o += m
    tau = ws[o:o + m]
    o += m
    slack = ws[o:o + m]
    o += m
    lvp = ws[o:o + m]
    o += m
    U = view2d(ws[o:o + 3 * m], m, 3)
    o += 3 * m
    W = view2d(ws[o:o + n * m], n, m)
    o += n * m
    A = view2d(ws[o:o + n * n], n, n)
    o += n * n
    b = ws[o:o + n]
    o += n
    acc = ws[o:o + n]
    o += n
    qd = ws[o:o + n]
    o += n
    h = ws[o:o + n]
    o += n
    p = ws[o:o + 3]
    o += 3
    R = view2d(ws[o:o + 9], 3, 3)
    o += 9
    bw = ws[o:o + 3]
    o += 3
    sc = ws[o:o + 24]  # fd scratch: p2(3) R2(9) u2(3) u3(3) bw2(3) e(3)
    o += 24
    q2 = ws[o:o + n]
    o += n
    ntmp = ws[o:o + n]
    o += n
    A0 = view2d(ws[o:o + n * n], n, n)
    return L, ld, t, tau, slack, lvp, U, W, A, b, acc, qd, h, p, R, bw, sc, q2, ntmp, A0


# --------------------------------------------------------------------------- platform


@_kernel
def platform_mass_into(motion: int, R: np.ndarray, mass: float, com: np.ndarray,
                       inertia: np.ndarray, M: np.ndarray) -> None:
    """Platform mass matrix ``M`` (n, n) in twist coordinates of the frame origin.

    Notes
    -----
    With ``c = R com`` (world) and ``I_c = R I R^T`` (about the centre of mass, world axes),
    Newton-Euler about the origin gives (e.g. Featherstone, *Rigid Body Dynamics Algorithms*,
    2008, eq. 2.63)::

        M = [[m 1, -m [c]x], [m [c]x, I_c - m [c]x [c]x]]

    restricted to the robot's DOF (planar rigid: rows/columns ``v_x, v_y, omega_z``; the
    constraint forces act only in the dropped directions, so the kept rows are exact).
    """
    n = M.shape[0]
    for a in range(n):
        for b_ in range(n):
            M[a, b_] = 0.0
    if motion == 0 or motion == 2:
        for a in range(n):
            M[a, a] = mass
        return
    c0 = R[0, 0] * com[0] + R[0, 1] * com[1] + R[0, 2] * com[2]
    c1 = R[1, 0] * com[0] + R[1, 1] * com[1] + R[1, 2] * com[2]
    c2 = R[2, 0] * com[0] + R[2, 1] * com[1] + R[2, 2] * com[2]
    if motion == 1:
        M[0, 0] = mass
        M[1, 1] = mass
        M[0, 2] = -mass * c1
        M[2, 0] = -mass * c1
        M[1, 2] = mass * c0
        M[2, 1] = mass * c0
        M[2, 2] = inertia[2, 2] + mass * (c0 * c0 + c1 * c1)
        return
    # I_c world = R I R^T
    for a in range(3):
        for b_ in range(3):
            s = 0.0
            for k in range(3):
                for j in range(3):
                    s += R[a, k] * inertia[k, j] * R[b_, j]
            M[3 + a, 3 + b_] = s
    # - m [c]x [c]x = m (|c|^2 1 - c c^T)
    cc = c0 * c0 + c1 * c1 + c2 * c2
    cv = (c0, c1, c2)
    for a in range(3):
        M[a, a] = mass
        for b_ in range(3):
            M[3 + a, 3 + b_] += mass * ((cc if a == b_ else 0.0) - cv[a] * cv[b_])
    # m [c]x block (lower-left) and its transpose -m [c]x (upper-right)
    M[3, 1] = -mass * c2
    M[3, 2] = mass * c1
    M[4, 0] = mass * c2
    M[4, 2] = -mass * c0
    M[5, 0] = -mass * c1
    M[5, 1] = mass * c0
    for a in range(3):
        for b_ in range(3):
            M[b_, 3 + a] = M[3 + a, b_]


@_kernel
def platform_bias_into(motion: int, R: np.ndarray, mass: float, com: np.ndarray,
                       inertia: np.ndarray, gravity: np.ndarray, nu: np.ndarray,
                       h: np.ndarray) -> None:
    """Bias wrench ``h`` (n,): velocity products minus gravity, so ``M nu_dot + h = W t + w``.

    Notes
    -----
    ``h = [m w x (w x c) - m g ; w x I_c w + m c x (w x (w x c)) - c x m g]`` restricted to
    the DOF (``w`` angular velocity, ``c = R com``); ``w`` external wrench without gravity.
    """
    c0 = R[0, 0] * com[0] + R[0, 1] * com[1] + R[0, 2] * com[2]
    c1 = R[1, 0] * com[0] + R[1, 1] * com[1] + R[1, 2] * com[2]
    c2 = R[2, 0] * com[0] + R[2, 1] * com[1] + R[2, 2] * com[2]
    g0 = mass * gravity[0]
    g1 = mass * gravity[1]
    g2 = mass * gravity[2]
    if motion == 0:
        h[0] = -g0
        h[1] = -g1
        return
    if motion == 2:
        h[0] = -g0
        h[1] = -g1
        h[2] = -g2
        return
    if motion == 1:
        w2 = nu[2] * nu[2]
        h[0] = -mass * w2 * c0 - g0
        h[1] = -mass * w2 * c1 - g1
        h[2] = -(c0 * g1 - c1 * g0)
        return
    w0, w1, w2_ = nu[3], nu[4], nu[5]
    # a = w x (w x c)
    x0 = w1 * c2 - w2_ * c1
    x1 = w2_ * c0 - w0 * c2
    x2 = w0 * c1 - w1 * c0
    a0 = w1 * x2 - w2_ * x1
    a1 = w2_ * x0 - w0 * x2
    a2 = w0 * x1 - w1 * x0
    h[0] = mass * a0 - g0
    h[1] = mass * a1 - g1
    h[2] = mass * a2 - g2
    # I_c w with I_c = R I R^T: R (I (R^T w))
    r0 = R[0, 0] * w0 + R[1, 0] * w1 + R[2, 0] * w2_
    r1 = R[0, 1] * w0 + R[1, 1] * w1 + R[2, 1] * w2_
    r2 = R[0, 2] * w0 + R[1, 2] * w1 + R[2, 2] * w2_
    s0 = inertia[0, 0] * r0 + inertia[0, 1] * r1 + inertia[0, 2] * r2
    s1 = inertia[1, 0] * r0 + inertia[1, 1] * r1 + inertia[1, 2] * r2
    s2 = inertia[2, 0] * r0 + inertia[2, 1] * r1 + inertia[2, 2] * r2
    i0 = R[0, 0] * s0 + R[0, 1] * s1 + R[0, 2] * s2
    i1 = R[1, 0] * s0 + R[1, 1] * s1 + R[1, 2] * s2
    i2 = R[2, 0] * s0 + R[2, 1] * s1 + R[2, 2] * s2
    h[3] = w1 * i2 - w2_ * i1 + mass * (c1 * a2 - c2 * a1) - (c1 * g2 - c2 * g1)
    h[4] = w2_ * i0 - w0 * i2 + mass * (c2 * a0 - c0 * a2) - (c2 * g0 - c0 * g2)
    h[5] = w0 * i1 - w1 * i0 + mass * (c0 * a1 - c1 * a0) - (c0 * g1 - c1 * g0)


@_kernel_inline
def pose_rate_from_twist(motion: int, q: np.ndarray, nu: np.ndarray, qd: np.ndarray) -> None:
    """``q_dot = G(q)^{-1} nu`` (Z-Y-X Euler rates for the 6-DOF case)."""
    n = q.shape[0]
    for a in range(n):
        qd[a] = nu[a]
    if motion == 3:
        ca, sa = np.cos(q[3]), np.sin(q[3])
        cb, sb = np.cos(q[4]), np.sin(q[4])
        wx, wy, wz = nu[3], nu[4], nu[5]
        gd = (ca * wx + sa * wy) / cb
        qd[4] = -sa * wx + ca * wy
        qd[5] = gd
        qd[3] = wz + sb * gd


@_kernel_inline
def _euler_rate_map(ca: float, sa: float, cb: float, sb: float, ad: float, bd: float,
                    gd: float):
    """The angular part of ``G(q) q_dot`` for Z-Y-X Euler angles (alpha about z, beta about y,
    gamma about x; ``ca = cos alpha`` ...): the angular velocity of the Euler rates
    ``(ad, bd, gd)``, world frame."""
    return -sa * bd + ca * cb * gd, ca * bd + sa * cb * gd, ad - sb * gd


@_kernel_inline
def twist_from_pose_rate(motion: int, q: np.ndarray, qd: np.ndarray, nu: np.ndarray) -> None:
    """Twist ``nu = G(q) q_dot`` (n,) of the pose rate ``q_dot`` (the velocity part of
    :func:`twist_acc_from_pose_into`; Z-Y-X Euler rates to the angular velocity for the 6-DOF
    case, the identity otherwise)."""
    n = q.shape[0]
    for a in range(n):
        nu[a] = qd[a]
    if motion == 3:
        ca, sa = np.cos(q[3]), np.sin(q[3])
        cb, sb = np.cos(q[4]), np.sin(q[4])
        nu[3], nu[4], nu[5] = _euler_rate_map(ca, sa, cb, sb, qd[3], qd[4], qd[5])


@_kernel
def twist_acc_from_pose_into(motion: int, q: np.ndarray, qd: np.ndarray, qdd: np.ndarray,
                             nu: np.ndarray, nud: np.ndarray) -> None:
    """Twist ``nu = G q_dot`` and its derivative ``nu_dot = G q_ddot + G_dot q_dot``."""
    n = q.shape[0]
    for a in range(n):
        nu[a] = qd[a]
        nud[a] = qdd[a]
    if motion == 3:
        ca, sa = np.cos(q[3]), np.sin(q[3])
        cb, sb = np.cos(q[4]), np.sin(q[4])
        ad, bd, gd = qd[3], qd[4], qd[5]
        nu[3], nu[4], nu[5] = _euler_rate_map(ca, sa, cb, sb, ad, bd, gd)
        g3, g4, g5 = _euler_rate_map(ca, sa, cb, sb, qdd[3], qdd[4], qdd[5])
        nud[3] = g3 - ca * ad * bd + (-sa * ad * cb - ca * sb * bd) * gd
        nud[4] = g4 - sa * ad * bd + (ca * ad * cb - sa * sb * bd) * gd
        nud[5] = g5 - cb * bd * gd


# --------------------------------------------------------------------------- cables


@_kernel
def cable_state_into(motion: int, q: np.ndarray, nu: np.ndarray, geom: np.ndarray,
                     ws: np.ndarray, with_lvp: bool) -> None:
    """IK plus cable speeds ``l_dot = -W^T nu`` and (optionally) the velocity-product part
    ``lvp`` of the cable acceleration, ``l_ddot = -W^T nu_dot + lvp``.

    Notes
    -----
    For a point exit, with ``B = p + R b`` and ``B_dot = v + w x Rb``:
    ``lvp = (|B_dot|^2 - (u . B_dot)^2) / L - u . (w x (w x Rb))`` (differentiate
    ``l_dot = -u . B_dot`` with ``u_dot = -(B_dot - u (u . B_dot)) / L``). For a swivel pulley
    ``u_dot`` is taken by a central difference of the IK along ``q_dot`` (step ``FD_EPS`` s).
    """
    n = q.shape[0]
    m = geom.shape[0]
    q, nu, geom, ws = borrow(q), borrow(nu), borrow(geom), borrow(ws)
    (L, ld, _t, _tau, _slack, lvp, U, W, _A, _b, _acc, qd, _h, p, R, bw, sc, q2,
     _ntmp, _A0) = _views(ws, n, m)
    ik_into(motion, q, geom, L, U, W, p, R, bw)
    for i in range(m):
        s = 0.0
        for a in range(n):
            s -= W[a, i] * nu[a]
        ld[i] = s
    if not with_lvp:
        return
    v0 = nu[0]
    v1 = nu[1]
    v2 = nu[2] if motion >= 2 else 0.0
    w0 = 0.0
    w1 = 0.0
    w2 = 0.0
    if motion == 1:
        w2 = nu[2]
    elif motion == 3:
        w0, w1, w2 = nu[3], nu[4], nu[5]
    has_pulley = False
    for i in range(m):
        if geom[i, 6] > 0.0:
            has_pulley = True
    if has_pulley:
        pose_rate_from_twist(motion, q, nu, qd)
    for i in range(m):
        # Rb for this cable
        b0 = R[0, 0] * geom[i, 3] + R[0, 1] * geom[i, 4] + R[0, 2] * geom[i, 5]
        b1 = R[1, 0] * geom[i, 3] + R[1, 1] * geom[i, 4] + R[1, 2] * geom[i, 5]
        b2 = R[2, 0] * geom[i, 3] + R[2, 1] * geom[i, 4] + R[2, 2] * geom[i, 5]
        Bd0 = v0 + w1 * b2 - w2 * b1
        Bd1 = v1 + w2 * b0 - w0 * b2
        Bd2 = v2 + w0 * b1 - w1 * b0
        x0 = w1 * b2 - w2 * b1
        x1 = w2 * b0 - w0 * b2
        x2 = w0 * b1 - w1 * b0
        c0 = w1 * x2 - w2 * x1
        c1 = w2 * x0 - w0 * x2
        c2 = w0 * x1 - w1 * x0
        u0, u1, u2 = U[i, 0], U[i, 1], U[i, 2]
        centr = u0 * c0 + u1 * c1 + u2 * c2
        if geom[i, 6] <= 0.0:
            uB = u0 * Bd0 + u1 * Bd1 + u2 * Bd2
            BB = Bd0 * Bd0 + Bd1 * Bd1 + Bd2 * Bd2
            lvp[i] = (BB - uB * uB) / L[i] - centr
        else:
            p2 = sc[0:3]
            R2 = view2d(sc[3:12], 3, 3)
            u2v = sc[12:15]
            u3v = sc[15:18]
            bw2 = sc[18:21]
            for a in range(n):
                q2[a] = q[a] + FD_EPS * qd[a]
            pose_to_frame(motion, q2, p2, R2)
            cable_one(geom, i, p2, R2, u2v, bw2)
            for a in range(n):
                q2[a] = q[a] - FD_EPS * qd[a]
            pose_to_frame(motion, q2, p2, R2)
            cable_one(geom, i, p2, R2, u3v, bw2)
            ud = 0.0
            ud += (u2v[0] - u3v[0]) * Bd0
            ud += (u2v[1] - u3v[1]) * Bd1
            ud += (u2v[2] - u3v[2]) * Bd2
            lvp[i] = -ud / (2.0 * FD_EPS) - centr


# --------------------------------------------------------------------------- right-hand side


@_kernel_inline
def _servo_torque(pc: np.ndarray, sp: float, ang: float, spd: float, z: float) -> float:
    """Servo motor torque (reel-in positive) and whether it saturated (sign trick: returns
    the torque; saturation is detected by the caller comparing with the unsaturated value)."""
    u = pc[2] * (sp - ang) + pc[3] * z - pc[4] * spd  # torque in the +angle direction
    ts = pc[5]
    if u > ts:
        u = ts
    elif u < -ts:
        u = -ts
    w0 = pc[6]
    if w0 > 0.0 and u * spd > 0.0:
        lim = ts * max(0.0, 1.0 - abs(spd) / w0)
        if abs(u) > lim:
            u = lim if u > 0 else -lim
    return -u


@_kernel
def plant_setup(rob: np.ndarray, pc: np.ndarray, ws: np.ndarray) -> None:
    """Choose the evaluation path of a run once and store its per-cable constants in ``ws``.

    The point-mass path (:func:`_rhs_point`) serves translating platforms (motion codes 0 and
    2: ``R = 1``, no centre-of-mass offset, ``M = m 1``) with point exits on the ``rigid`` and
    ``rigid_winch`` plants under tension or torque commands; every other case takes the
    general path of :func:`_rhs`. Same equations; results may differ in the last bits.
    Every evaluation into ``ws`` (:func:`_rhs`) needs this call first (the public
    :func:`rhs_into`, :func:`integrate` and the simulation loops make it).
    """
    rob, pc, ws = borrow(rob), borrow(pc), borrow(ws)
    motion = int(rob[0])
    n = int(rob[1])
    m = int(rob[2])
    plant = int(pc[0])
    kind = int(pc[1])
    o = _point_base(n, m)
    g = view2d(rob[19:19 + 16 * m], m, 16)
    c = 19 + 16 * m
    ok = ((motion == 0 or motion == 2) and (plant == RIGID or plant == RIGID_WINCH)
          and (kind == CMD_TENSION or kind == CMD_TORQUE) and rob[3] > 0.0)
    for i in range(m):
        if not g[i, 6] <= 0.0:
            ok = False
    for j in range(POINT_HEAD):
        ws[o + j] = 0.0
    ws[o] = 1.0 if ok else 0.0
    k = _point_consts(rob, ws)
    for i in range(m):
        rd = rob[c + i]
        r2 = rd * rd
        k[0, i] = g[i, 0] - g[i, 3]
        k[1, i] = g[i, 1] - g[i, 4]
        k[2, i] = g[i, 2] - g[i, 5]
        k[3, i] = rob[c + m + i] / r2
        k[4, i] = rob[c + 2 * m + i] / r2
        # cable force and motor torque per unit command (exactly 1 for the identity)
        k[5, i] = 1.0 if kind == CMD_TENSION else rob[c + 3 * m + i] / rd
        k[6, i] = rd / rob[c + 3 * m + i] if kind == CMD_TENSION else 1.0


@_kernel_inline
def _point_cable(k: np.ndarray, i: int, q0: float, q1: float, q2: float, v0: float,
                 v1: float, v2: float, vv: float):
    """Cable ``i`` of the point-mass path at position ``q`` and velocity ``v`` (``vv = |v|^2``):
    its length ``L``, ``1 / L``, unit vector ``u`` (platform to exit), ``u . v`` and
    ``(|v|^2 - (u . v)^2) / L``."""
    c0 = k[0, i] - q0
    c1 = k[1, i] - q1
    c2 = k[2, i] - q2
    Li = np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
    r = 1.0 / Li
    e0 = c0 * r
    e1 = c1 * r
    e2 = c2 * r
    uv = e0 * v0 + e1 * v1 + e2 * v2
    return Li, e0, e1, e2, uv, (vv - uv * uv) * r


@_kernel_inline
def _add_outer3(a00: float, a01: float, a02: float, a11: float, a12: float, a22: float,
                dj: float, e0: float, e1: float, e2: float):
    """The symmetric 3 x 3 ``A`` (upper triangle) plus ``dj e e^T``."""
    return (a00 + dj * e0 * e0, a01 + dj * e0 * e1, a02 + dj * e0 * e2,
            a11 + dj * e1 * e1, a12 + dj * e1 * e2, a22 + dj * e2 * e2)


@_kernel_inline
def _solve_sym2(a00: float, a01: float, a11: float, b0: float, b1: float):
    """``A^-1 b`` for the symmetric 2 x 2 ``A`` by the adjugate; NaN unless ``A`` is
    positive definite."""
    det = a00 * a11 - a01 * a01
    if a00 > 0.0 and det > 0.0:
        idet = 1.0 / det
        return (a11 * b0 - a01 * b1) * idet, (a00 * b1 - a01 * b0) * idet
    return np.nan, np.nan


@_kernel_inline
def _solve_sym3(a00: float, a01: float, a02: float, a11: float, a12: float, a22: float,
                b0: float, b1: float, b2: float):
    """``A^-1 b`` for the symmetric 3 x 3 ``A`` by the adjugate; NaN unless ``A`` is
    positive definite (Sylvester's criterion)."""
    c00 = a11 * a22 - a12 * a12
    c01 = a02 * a12 - a01 * a22
    c02 = a01 * a12 - a02 * a11
    c11 = a00 * a22 - a02 * a02
    c12 = a01 * a02 - a00 * a12
    c22 = a00 * a11 - a01 * a01
    det = a00 * c00 + a01 * c01 + a02 * c02
    if a00 > 0.0 and c22 > 0.0 and det > 0.0:
        idet = 1.0 / det
        return ((c00 * b0 + c01 * b1 + c02 * b2) * idet, (c01 * b0 + c11 * b1 + c12 * b2) * idet,
                (c02 * b0 + c12 * b1 + c22 * b2) * idet)
    return np.nan, np.nan, np.nan


@_kernel_inline
def _point_accel2(k: np.ndarray, m: int, mass: float, b0: float, b1: float, cmd: np.ndarray,
                  q0: float, q1: float, v0: float, v1: float):
    """Acceleration of the planar point mass at ``(q, v)`` on the ``rigid_winch`` point path
    (the equations of :func:`_rhs_point`, without the cable signals): ``k`` the run constants
    of :func:`plant_setup` (POINT_FIELDS, m), ``(b0, b1) = w_ext + m g``. Scalars in and
    out, so that the fused :func:`_rk4_point` keeps the whole step in registers."""
    vv = v0 * v0 + v1 * v1
    a00 = mass
    a11 = mass
    a01 = 0.0
    for i in range(m):
        c0 = k[0, i] - q0
        c1 = k[1, i] - q1
        c2 = k[2, i] - 0.0
        r = 1.0 / np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        e0 = c0 * r
        e1 = c1 * r
        uv = e0 * v0 + e1 * v1
        lv = (vv - uv * uv) * r
        dj = k[3, i]
        f = k[5, i] * cmd[i] + (dj * lv - k[4, i] * uv)
        b0 += e0 * f
        b1 += e1 * f
        a00 += dj * e0 * e0
        a01 += dj * e0 * e1
        a11 += dj * e1 * e1
    return _solve_sym2(a00, a01, a11, b0, b1)


@_kernel_inline
def _point_accel3(k: np.ndarray, m: int, mass: float, b0: float, b1: float, b2: float,
                  cmd: np.ndarray, q0: float, q1: float, q2: float, v0: float, v1: float,
                  v2: float):
    """:func:`_point_accel2` of the spatial point mass (3 x 3 solve)."""
    vv = v0 * v0 + v1 * v1 + v2 * v2
    a00 = mass
    a11 = mass
    a22 = mass
    a01 = 0.0
    a02 = 0.0
    a12 = 0.0
    for i in range(m):
        _, e0, e1, e2, uv, lv = _point_cable(k, i, q0, q1, q2, v0, v1, v2, vv)
        dj = k[3, i]
        f = k[5, i] * cmd[i] + (dj * lv - k[4, i] * uv)
        b0 += e0 * f
        b1 += e1 * f
        b2 += e2 * f
        a00, a01, a02, a11, a12, a22 = _add_outer3(a00, a01, a02, a11, a12, a22, dj, e0, e1, e2)
    return _solve_sym3(a00, a01, a02, a11, a12, a22, b0, b1, b2)


@_kernel_inline
def _point_consts(rob: np.ndarray, ws: np.ndarray):
    """Run constants of the point path: ``k`` (POINT_FIELDS, m) from :func:`plant_setup`."""
    n = int(rob[1])
    m = int(rob[2])
    o = _point_base(n, m)
    return view2d(ws[o + POINT_HEAD:o + POINT_HEAD + POINT_FIELDS * m], POINT_FIELDS, m)


@_kernel
def _point_stage(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                 xdot: np.ndarray, ws: np.ndarray) -> None:
    """:func:`_rhs_point` of a ``rigid_winch`` plant without the cable signals and without
    keeping anything for a reuse: the same numbers in one lean pass over the cables."""
    x, cmd, wext, rob, xdot, ws = borrow(x), borrow(cmd), borrow(wext), borrow(rob), \
        borrow(xdot), borrow(ws)
    n = int(rob[1])
    m = int(rob[2])
    k = _point_consts(rob, ws)
    mass = rob[3]
    if n == 2:
        xdot[2], xdot[3] = _point_accel2(k, m, mass, wext[0] + mass * rob[16],
                                         wext[1] + mass * rob[17], cmd, x[0], x[1], x[2], x[3])
        xdot[0] = x[2]
        xdot[1] = x[3]
        return
    xdot[3], xdot[4], xdot[5] = _point_accel3(k, m, mass, wext[0] + mass * rob[16],
                                              wext[1] + mass * rob[17],
                                              wext[2] + mass * rob[18], cmd, x[0], x[1], x[2],
                                              x[3], x[4], x[5])
    xdot[0] = x[3]
    xdot[1] = x[4]
    xdot[2] = x[5]


@_kernel_inline
def _rk4_point(x: np.ndarray, h: float, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
               ws: np.ndarray, iws: np.ndarray, k1_ready: bool) -> None:
    """:func:`rk4_step` on the point-mass ``rigid_winch`` path, fused: the four stages of
    classical RK4 (``k2 = f(x + h/2 k1)``, ``k3 = f(x + h/2 k2)``, ``k4 = f(x + h k3)``,
    ``x += h/6 (k1 + 2 k2 + 2 k3 + k4)``) with the stage states and slopes in local
    scalars instead of the scratch ``iws`` (about half the time of the staged version: no
    stores and reloads on the dependency chain between stages). Same operations in the same
    order, so the same numbers as the staged RK4. With ``k1_ready`` the slope ``k1 = f(x)``
    is read from ``iws[:S]``.
    """
    n = int(rob[1])
    m = int(rob[2])
    k = _point_consts(rob, ws)
    mass = rob[3]
    b0 = wext[0] + mass * rob[16]
    b1 = wext[1] + mass * rob[17]
    hh = 0.5 * h
    if n == 2:
        q0, q1, v0, v1 = x[0], x[1], x[2], x[3]
        if k1_ready:
            a0, a1 = iws[2], iws[3]
        else:
            a0, a1 = _point_accel2(k, m, mass, b0, b1, cmd, q0, q1, v0, v1)
        p0, p1 = q0 + hh * v0, q1 + hh * v1
        w0, w1 = v0 + hh * a0, v1 + hh * a1
        c0, c1 = _point_accel2(k, m, mass, b0, b1, cmd, p0, p1, w0, w1)
        p0, p1 = q0 + hh * w0, q1 + hh * w1
        u0, u1 = v0 + hh * c0, v1 + hh * c1
        d0, d1 = _point_accel2(k, m, mass, b0, b1, cmd, p0, p1, u0, u1)
        p0, p1 = q0 + h * u0, q1 + h * u1
        z0, z1 = v0 + h * d0, v1 + h * d1
        e0, e1 = _point_accel2(k, m, mass, b0, b1, cmd, p0, p1, z0, z1)
        x[0] = q0 + h / 6.0 * (v0 + 2.0 * w0 + 2.0 * u0 + z0)
        x[1] = q1 + h / 6.0 * (v1 + 2.0 * w1 + 2.0 * u1 + z1)
        x[2] = v0 + h / 6.0 * (a0 + 2.0 * c0 + 2.0 * d0 + e0)
        x[3] = v1 + h / 6.0 * (a1 + 2.0 * c1 + 2.0 * d1 + e1)
        return
    b2 = wext[2] + mass * rob[18]
    q0, q1, q2, v0, v1, v2 = x[0], x[1], x[2], x[3], x[4], x[5]
    if k1_ready:
        a0, a1, a2 = iws[3], iws[4], iws[5]
    else:
        a0, a1, a2 = _point_accel3(k, m, mass, b0, b1, b2, cmd, q0, q1, q2, v0, v1, v2)
    w0, w1, w2 = v0 + hh * a0, v1 + hh * a1, v2 + hh * a2
    c0, c1, c2 = _point_accel3(k, m, mass, b0, b1, b2, cmd, q0 + hh * v0, q1 + hh * v1,
                               q2 + hh * v2, w0, w1, w2)
    u0, u1, u2 = v0 + hh * c0, v1 + hh * c1, v2 + hh * c2
    d0, d1, d2 = _point_accel3(k, m, mass, b0, b1, b2, cmd, q0 + hh * w0, q1 + hh * w1,
                               q2 + hh * w2, u0, u1, u2)
    z0, z1, z2 = v0 + h * d0, v1 + h * d1, v2 + h * d2
    e0, e1, e2 = _point_accel3(k, m, mass, b0, b1, b2, cmd, q0 + h * u0, q1 + h * u1,
                               q2 + h * u2, z0, z1, z2)
    x[0] = q0 + h / 6.0 * (v0 + 2.0 * w0 + 2.0 * u0 + z0)
    x[1] = q1 + h / 6.0 * (v1 + 2.0 * w1 + 2.0 * u1 + z1)
    x[2] = q2 + h / 6.0 * (v2 + 2.0 * w2 + 2.0 * u2 + z2)
    x[3] = v0 + h / 6.0 * (a0 + 2.0 * c0 + 2.0 * d0 + e0)
    x[4] = v1 + h / 6.0 * (a1 + 2.0 * c1 + 2.0 * d1 + e1)
    x[5] = v2 + h / 6.0 * (a2 + 2.0 * c2 + 2.0 * d2 + e2)


@_kernel
def _rhs_point(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
               pc: np.ndarray, xdot: np.ndarray, ws: np.ndarray, kin_ready: bool,
               signals: bool) -> None:
    """:func:`_rhs` for a translating platform (see :func:`plant_setup`), in one pass over
    the cables with the run constants.

    With ``c_i = (a_i - b_i) - p``, ``L_i = |c_i|``, ``u_i = c_i / L_i``, ``v`` the platform
    velocity: ``l_dot_i = -u_i . v``, ``lvp_i = (|v|^2 - (u_i . v)^2) / L_i``, and
    ``(m 1 + sum_i D_J,i u_i u_i^T) a = sum_i u_i f_i + w_ext + m g`` with the cable force
    ``f_i = g tau_i / r + D_J,i lvp_i + D_C,i l_dot_i`` (``rigid``: ``f_i = max(t_i, 0)``, no
    winch terms, ``a = b / m``), solved in closed form (2 x 2 or 3 x 3 adjugate). Without
    ``signals`` the cable signals in ``ws`` (tensions, torques, slack) are not written.
    """
    x, cmd, wext, rob = borrow(x), borrow(cmd), borrow(wext), borrow(rob)
    pc, xdot, ws = borrow(pc), borrow(xdot), borrow(ws)
    n = int(rob[1])
    m = int(rob[2])
    winch = int(pc[0]) == RIGID_WINCH
    L = ws[0:m]
    ld = ws[m:2 * m]
    t = ws[2 * m:3 * m]
    tau = ws[3 * m:4 * m]
    slack = ws[4 * m:5 * m]
    lvp = ws[5 * m:6 * m]
    o = _point_base(n, m)
    hd = ws[o:o + POINT_HEAD]
    k = _point_consts(rob, ws)
    three = n == 3
    q0 = x[0]
    q1 = x[1]
    q2 = x[2] if three else 0.0
    v0 = x[n]
    v1 = x[n + 1]
    v2 = x[n + 2] if three else 0.0
    mass = rob[3]
    if kin_ready:
        a00, a01, a02, a11, a12, a22 = hd[1], hd[2], hd[3], hd[4], hd[5], hd[6]
        b0, b1, b2 = hd[7], hd[8], hd[9]
        for i in range(m):
            f = k[5, i] * cmd[i]
            if not winch:
                slack[i] = 1.0 if f <= 0.0 else 0.0
                f = f if f > 0.0 else 0.0
                t[i] = f
            tau[i] = k[6, i] * cmd[i]
            b0 += k[7, i] * f
            b1 += k[8, i] * f
            b2 += k[9, i] * f
    else:
        vv = v0 * v0 + v1 * v1 + v2 * v2
        a00 = mass
        a11 = mass
        a22 = mass
        a01 = 0.0
        a02 = 0.0
        a12 = 0.0
        # command-independent part (kept for the reuse), then with the cable forces
        c0_ = wext[0] + mass * rob[16]
        c1_ = wext[1] + mass * rob[17]
        c2_ = wext[2] + mass * rob[18] if three else 0.0
        b0 = c0_
        b1 = c1_
        b2 = c2_
        for i in range(m):
            Li, e0, e1, e2, uv, lv = _point_cable(k, i, q0, q1, q2, v0, v1, v2, vv)
            L[i] = Li
            ld[i] = -uv
            lvp[i] = lv
            k[7, i] = e0
            k[8, i] = e1
            k[9, i] = e2
            f = k[5, i] * cmd[i]
            if signals:
                tau[i] = k[6, i] * cmd[i]
            if winch:
                dj = k[3, i]
                g = dj * lv - k[4, i] * uv
                if signals:
                    c0_ += e0 * g
                    c1_ += e1 * g
                    c2_ += e2 * g
                f += g
                a00, a01, a02, a11, a12, a22 = _add_outer3(a00, a01, a02, a11, a12, a22,
                                                           dj, e0, e1, e2)
            else:
                if signals:
                    slack[i] = 1.0 if f <= 0.0 else 0.0
                f = f if f > 0.0 else 0.0
                if signals:
                    t[i] = f
            b0 += e0 * f
            b1 += e1 * f
            b2 += e2 * f
        if signals:
            hd[1], hd[2], hd[3], hd[4], hd[5], hd[6] = a00, a01, a02, a11, a12, a22
            if winch:
                hd[7], hd[8], hd[9] = c0_, c1_, c2_
            else:
                hd[7], hd[8], hd[9] = (wext[0] + mass * rob[16], wext[1] + mass * rob[17],
                                       wext[2] + mass * rob[18] if three else 0.0)
    if not winch:
        acc0 = b0 / mass
        acc1 = b1 / mass
        acc2 = b2 / mass
    elif three:
        acc0, acc1, acc2 = _solve_sym3(a00, a01, a02, a11, a12, a22, b0, b1, b2)
    else:
        acc0, acc1 = _solve_sym2(a00, a01, a11, b0, b1)
        acc2 = 0.0
    if winch and signals:
        for i in range(m):
            f = k[5, i] * cmd[i]
            s = lvp[i] - (k[7, i] * acc0 + k[8, i] * acc1 + k[9, i] * acc2)
            ti = f + k[3, i] * s + k[4, i] * ld[i]
            t[i] = ti
            slack[i] = 1.0 if ti <= 0.0 else 0.0
    xdot[0] = v0
    xdot[1] = v1
    xdot[n] = acc0
    xdot[n + 1] = acc1
    if three:
        xdot[2] = v2
        xdot[5] = acc2


@_kernel_inline
def _rhs(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
         pc: np.ndarray, xdot: np.ndarray, ws: np.ndarray, kin_ready: bool,
         signals: bool = True) -> None:
    """The plant right-hand side on the path :func:`plant_setup` chose for ``ws``: the
    point-mass :func:`_rhs_point` or the general :func:`_rhs_general` (equations there)."""
    x, cmd, wext, rob = borrow(x), borrow(cmd), borrow(wext), borrow(rob)
    pc, xdot, ws = borrow(pc), borrow(xdot), borrow(ws)
    if ws[_point_base(int(rob[1]), int(rob[2]))] == 1.0:
        if not (signals or kin_ready) and int(pc[0]) == RIGID_WINCH:
            _point_stage(x, cmd, wext, rob, xdot, ws)
        else:
            _rhs_point(x, cmd, wext, rob, pc, xdot, ws, kin_ready, signals)
    else:
        _rhs_general(x, cmd, wext, rob, pc, xdot, ws, kin_ready)


@_kernel
def _rhs_general(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                 pc: np.ndarray, xdot: np.ndarray, ws: np.ndarray, kin_ready: bool) -> None:
    """Time derivative ``xdot`` of the plant state under command ``cmd`` (m,) (held).

    Parameters
    ----------
    x, xdot : (S,) state and its derivative (layout in the module docstring).
    cmd : (m,) command; its meaning is ``pc[1]`` (tension N, torque N m, motor angle rad,
        length m).
    wext : (n,) external wrench on the platform (N, N m), world frame, excluding gravity.
    rob : packed robot (``cdprkit.control.base.pack_robot``), the true plant.
    pc : plant config (module docstring). ws : (plant_ws_size(n, m),) scratch, prepared by
        :func:`plant_setup` for this ``rob`` and ``pc`` (it picks the point-mass path
        :func:`_rhs_point` or this general one, :func:`_rhs`); holds the cable signals of
        this evaluation on return.
    kin_ready : the command-independent part (IK, cable speeds and velocity products, mass
        matrix, bias wrench) is already in ``ws`` from an evaluation at the same ``x`` (the
        loop measures ``x_k`` and then evaluates ``k1`` there under the new command).
    signals (of :func:`_rhs`) : write the cable signals (tensions, torques, slack) into
        ``ws``; false for the intermediate integrator stages (the point-mass path then skips
        them, this one always writes them).

    Notes
    -----
    Platform (all plants): ``M(q) nu_dot + h(q, nu) = W(q) t + w_ext``.

    ``rigid``: ``t = max(cmd, 0)`` (tension sources; torque commands give ``t = g tau / r``).

    ``rigid_winch`` (seed 000 eqs. 8-14, with the drum angle ``theta = (L - L_home)/r``, i.e.
    seed 000's ``beta = -theta``): the drum obeys ``J theta_dd + C theta_d = r t - g tau``
    (seed 000 eq. 11 with ``beta = -theta``), so ``t = (g tau + J theta_dd + C theta_d) / r``
    (eq. 12). Rigid cables give ``theta_d = l_dot / r`` and
    ``theta_dd = (-W^T nu_dot + lvp) / r`` (eq. 14), and substituting::

        (M + W D_J W^T) nu_dot = W (g tau / r + D_J lvp + D_C l_dot) + w_ext - h

    with ``D_J = diag(J / r^2)``, ``D_C = diag(C / r^2)``: seed 000's
    ``M(X) X_dd + N(X, X_d) = S(X) tau`` with ``S = W diag(g / r)``. A negative ``t`` is
    flagged slack (the inextensible model cannot go slack; it keeps the value).

    ``elastic``: unstretched length ``L0 = L_home + r theta``, strain ``e = (L - L0) / L0``;
    potential ``V = EA (L - L0)^2 / (2 L0)`` while stretched. Platform-side tension
    ``t = dV/dL + d_c (l_dot - r theta_d) / L0 = EA e + ...`` (clipped at 0, zero when
    ``L <= L0``); the drum sees the generalised force ``-dV/dL0 = t_s (1 + e / 2)`` (``t_s``
    the spring part) plus the same damping force, so that the undamped model is exactly
    conservative (Lagrange's equations of ``V``); ``J theta_dd = r f_drum - g tau - C theta_d``.
    """
    # no reference counting of the many views below (the caller owns the arrays)
    x, cmd, wext, rob = borrow(x), borrow(cmd), borrow(wext), borrow(rob)
    pc, xdot, ws = borrow(pc), borrow(xdot), borrow(ws)
    motion = int(rob[0])
    n = int(rob[1])
    m = int(rob[2])
    plant = int(pc[0])
    kind = int(pc[1])
    mass = rob[3]
    com = rob[4:7]
    inertia = view2d(rob[7:16], 3, 3)
    grav = rob[16:19]
    o = 19 + 16 * m
    geom = view2d(rob[19:o], m, 16)
    rd = rob[o:o + m]
    Jw = rob[o + m:o + 2 * m]
    Cw = rob[o + 2 * m:o + 3 * m]
    gr = rob[o + 3 * m:o + 4 * m]
    Lh = rob[o + 6 * m:o + 7 * m]
    EA = rob[o + 7 * m:o + 8 * m]
    cd = rob[o + 8 * m:o + 9 * m]
    q = x[0:n]
    nu = x[n:2 * n]
    (L, ld, t, tau, slack, lvp, _U, W, A, b, acc, _qd, h, _p, R, _bw, _sc, _q2,
     _ntmp, A0) = _views(ws, n, m)
    if not kin_ready:
        cable_state_into(motion, q, nu, geom, ws, plant == RIGID_WINCH)
        platform_mass_into(motion, R, mass, com, inertia, A0)
        platform_bias_into(motion, R, mass, com, inertia, grav, nu, h)
    for a in range(n):
        for c in range(n):
            A[a, c] = A0[a, c]
    so = 2 * n + (2 * m if plant == ELASTIC else 0)
    # motor torques
    for i in range(m):
        if plant == ELASTIC:
            th = x[2 * n + i]
            thd = x[2 * n + m + i]
        else:
            th = (L[i] - Lh[i]) / rd[i]
            thd = ld[i] / rd[i]
        if kind == CMD_TENSION:
            tau[i] = rd[i] * cmd[i] / gr[i]
        elif kind == CMD_TORQUE:
            tau[i] = cmd[i]
        else:
            sp = cmd[i] if kind == CMD_MOTOR_ANGLE else gr[i] * (cmd[i] - Lh[i]) / rd[i]
            e = sp - gr[i] * th
            tau[i] = _servo_torque(pc, sp, gr[i] * th, gr[i] * thd, x[so + i])
            xdot[so + i] = e
    for a in range(n):
        b[a] = wext[a] - h[a]
    if plant == RIGID:
        for i in range(m):
            ti = cmd[i] if kind == CMD_TENSION else gr[i] * tau[i] / rd[i]
            slack[i] = 1.0 if ti <= 0.0 else 0.0
            t[i] = ti if ti > 0.0 else 0.0
            for a in range(n):
                b[a] += W[a, i] * t[i]
    elif plant == RIGID_WINCH:
        for i in range(m):
            r2 = rd[i] * rd[i]
            dj = Jw[i] / r2
            fi = gr[i] * tau[i] / rd[i] + dj * lvp[i] + Cw[i] / r2 * ld[i]
            for a in range(n):
                b[a] += W[a, i] * fi
                for c in range(n):
                    A[a, c] += dj * W[a, i] * W[c, i]
    else:
        for i in range(m):
            L0 = Lh[i] + rd[i] * x[2 * n + i]
            L0d = rd[i] * x[2 * n + m + i]
            st = L[i] - L0
            if st > 0.0 and L0 > 0.0:
                ts = EA[i] * st / L0
                td = cd[i] * (ld[i] - L0d) / L0
                ti = ts + td
                if ti < 0.0:
                    ti = 0.0
                    td = -ts
                fdrum = ts * (1.0 + 0.5 * st / L0) + td
                slack[i] = 0.0
            else:
                ti = 0.0
                fdrum = 0.0
                slack[i] = 1.0
            t[i] = ti
            for a in range(n):
                b[a] += W[a, i] * ti
            xdot[2 * n + i] = x[2 * n + m + i]
            xdot[2 * n + m + i] = (rd[i] * fdrum - gr[i] * tau[i] - Cw[i] * x[2 * n + m + i]) \
                / Jw[i]
    if (motion == 0 or motion == 2) and plant != RIGID_WINCH:
        for a in range(n):
            acc[a] = b[a] / mass
    else:
        ok = _cholesky_solve(A, b, acc)
        if not ok:
            for a in range(n):
                acc[a] = np.nan
    if plant == RIGID_WINCH:
        for i in range(m):
            s = lvp[i]
            for a in range(n):
                s -= W[a, i] * acc[a]
            thdd = s / rd[i]
            ti = (gr[i] * tau[i] + Jw[i] * thdd + Cw[i] * ld[i] / rd[i]) / rd[i]
            t[i] = ti
            slack[i] = 1.0 if ti <= 0.0 else 0.0
    pose_rate_from_twist(motion, q, nu, xdot[0:n])
    for a in range(n):
        xdot[n + a] = acc[a]


@_kernel
def rhs_into(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
             pc: np.ndarray, xdot: np.ndarray, ws: np.ndarray) -> None:
    """Time derivative of the plant state (see :func:`_rhs` for the equations); any ``ws``
    (runs :func:`plant_setup` first)."""
    plant_setup(rob, pc, ws)
    _rhs(x, cmd, wext, rob, pc, xdot, ws, False)


@_kernel_inline
def rhs_prepared_into(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                      pc: np.ndarray, xdot: np.ndarray, ws: np.ndarray) -> None:
    """:func:`rhs_into` into a ``ws`` that :func:`plant_setup` already prepared for this
    ``rob`` and ``pc`` (the loops: once per run). Same numbers."""
    _rhs(x, cmd, wext, rob, pc, xdot, ws, False)


@_kernel_inline
def rhs_reuse_into(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                   pc: np.ndarray, xdot: np.ndarray, ws: np.ndarray) -> None:
    """:func:`rhs_into` at the ``x`` of the previous evaluation into the same ``ws`` (only
    the command changed): reuses its IK, mass matrix and bias wrench. Same numbers."""
    _rhs(x, cmd, wext, rob, pc, xdot, ws, True)


# --------------------------------------------------------------------------- integrators


def integrator_ws_size(S: int) -> int:
    """Scratch length of :func:`rk4_step` / :func:`semi_implicit_euler_step`."""
    return 5 * S


@_kernel_inline
def rk4_step(x: np.ndarray, h: float, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
             pc: np.ndarray, ws: np.ndarray, iws: np.ndarray, k1_ready: bool) -> None:
    """One classical Runge-Kutta step of length ``h`` (s), in place.

    ``iws`` (5 S,) holds ``k1 | k2 | k3 | k4 | x_tmp``; with ``k1_ready`` the caller already
    evaluated ``k1 = f(x)`` into ``iws[:S]`` (the loop records the signals of that call). The
    point-mass ``rigid_winch`` path runs the fused :func:`_rk4_point` instead (same numbers;
    it only reads ``iws[:S]``).
    """
    if ws[_point_base(int(rob[1]), int(rob[2]))] == 1.0 and int(pc[0]) == RIGID_WINCH:
        _rk4_point(x, h, cmd, wext, rob, ws, iws, k1_ready)  # the fused point-mass path
        return
    S = x.shape[0]
    xt = iws[4 * S:5 * S]
    for stage in range(4):
        k = iws[stage * S:(stage + 1) * S]
        if stage == 0:
            if k1_ready:
                continue
            for j in range(S):
                xt[j] = x[j]
        else:
            c = h if stage == 3 else 0.5 * h
            kp = iws[(stage - 1) * S:stage * S]
            for j in range(S):
                xt[j] = x[j] + c * kp[j]
        _rhs(xt, cmd, wext, rob, pc, k, ws, False, False)
    for j in range(S):
        x[j] += h / 6.0 * (iws[j] + 2.0 * iws[S + j] + 2.0 * iws[2 * S + j] + iws[3 * S + j])


@_kernel_inline
def semi_implicit_euler_step(x: np.ndarray, h: float, cmd: np.ndarray, wext: np.ndarray,
                             rob: np.ndarray, pc: np.ndarray, ws: np.ndarray, iws: np.ndarray,
                             k1_ready: bool) -> None:
    """Symplectic (semi-implicit) Euler: velocities first, then positions with the new ones.

    ``nu += h nu_dot(x)``, ``theta_d += h theta_dd(x)``; then ``q += h G(q)^{-1} nu_new``,
    ``theta += h theta_d_new``; servo integrators ``z += h e(x)``.
    """
    S = x.shape[0]
    n = int(rob[1])
    m = int(rob[2])
    k1 = iws[0:S]
    if not k1_ready:
        _rhs(x, cmd, wext, rob, pc, k1, ws, False, False)
    elastic = int(pc[0]) == ELASTIC
    for a in range(n):
        x[n + a] += h * k1[n + a]
    if elastic:
        for i in range(m):
            x[2 * n + m + i] += h * k1[2 * n + m + i]
            x[2 * n + i] += h * x[2 * n + m + i]
    qd = iws[S:S + n]
    pose_rate_from_twist(int(rob[0]), x[0:n], x[n:2 * n], qd)
    for a in range(n):
        x[a] += h * qd[a]
    so = 2 * n + (2 * m if elastic else 0)
    for j in range(so, S):
        x[j] += h * k1[j]


@_kernel
def integrate(x: np.ndarray, h: float, nsub: int, method: int, cmd: np.ndarray,
              wext: np.ndarray, rob: np.ndarray, pc: np.ndarray, ws: np.ndarray,
              iws: np.ndarray, k1_ready: bool) -> None:
    """``nsub`` substeps of length ``h``; ``method`` 0 RK4, 1 semi-implicit Euler; any ``ws``
    (runs :func:`plant_setup` first; ``k1_ready`` needs ``ws`` prepared already)."""
    if not k1_ready:
        plant_setup(rob, pc, ws)
    integrate_prepared(x, h, nsub, method, cmd, wext, rob, pc, ws, iws, k1_ready)


@_kernel_inline
def integrate_prepared(x: np.ndarray, h: float, nsub: int, method: int, cmd: np.ndarray,
                       wext: np.ndarray, rob: np.ndarray, pc: np.ndarray, ws: np.ndarray,
                       iws: np.ndarray, k1_ready: bool) -> None:
    """:func:`integrate` into a ``ws`` prepared by :func:`plant_setup` (the loops). The
    intermediate evaluations leave the cable signals in ``ws`` unspecified. ``method`` 2
    (``solve_ivp``) leaves ``x`` unchanged: the Python loop integrates with scipy."""
    for s in range(nsub):
        ready = k1_ready and s == 0
        if method == 0:
            rk4_step(x, h, cmd, wext, rob, pc, ws, iws, ready)
        elif method == 1:
            semi_implicit_euler_step(x, h, cmd, wext, rob, pc, ws, iws, ready)
        # method 2 (solve_ivp): the Python loop integrates the period


@_kernel
def forward_accel_into(rob: np.ndarray, q: np.ndarray, nu: np.ndarray, tensions: np.ndarray,
                       wext: np.ndarray, acc: np.ndarray, ws: np.ndarray) -> None:
    """Platform acceleration ``nu_dot`` (n,) for given cable tensions (rigid cables, no
    winch): ``M nu_dot = W t + w_ext - h``."""
    n = int(rob[1])
    x = np.empty(2 * n)
    x[:n] = q
    x[n:] = nu
    xdot = np.empty(2 * n)
    pc = np.zeros(7)
    rhs_into(x, tensions, wext, rob, pc, xdot, ws)
    for a in range(n):
        acc[a] = xdot[n + a]
