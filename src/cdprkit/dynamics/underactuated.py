"""Seed 001's under-actuated 12-state model: Lagrange dynamics, Euler discretisation, u*.

A. Thabet et al. (seed 001) model a 6-DOF platform on 4 cables (sec. 3): pose
``q = [x, y, z, alpha, beta, gamma]`` (Z-Y-X Euler angles), state ``x = [q, q_dot]`` (12,),
kinetic energy ``T = m |p_dot|^2 / 2 + omega^T I_W omega / 2``, potential ``V = m g z``
(eq. 13), generalised forces of the cable tensions ``J^T u`` (eq. 14), and the explicit Euler
discretisation with ``Te = 0.01 s`` (eqs. 16-18, ``A = I_12 + Te ...``). The equations
(15)-(18) themselves are lost in the text; this module writes them out:

* Lagrange's equations in the pose coordinates, ``M_q(q) q_ddot + C(q, q_dot) q_dot + G(q) =
  Q(q) u``, with ``M_q = E_6^T diag(m 1, I_W) E_6`` (``E_6 = diag(1, E)``, ``omega = E
  [alpha_dot, beta_dot, gamma_dot]``, ``I_W = R I R^T``) are ``E_6^T`` times the Newton-Euler
  equations of the body about its centre of mass; since ``E_6`` is invertible away from
  ``cos beta = 0`` they have the same solutions, so :func:`accel_into` solves Newton-Euler
  (cheaper) and converts ``omega_dot`` to Euler-angle accelerations;
* ``u`` are the cable tensions (N, > 0 pulls); their generalised force is
  ``Q u = E_6^T W u`` with the structure matrix ``W = [u_i ; (R b_i) x u_i]``. The paper's
  ``J`` of eq. 8 maps ``q_dot`` to cable speeds, ``l_dot = J q_dot = -W^T E_6 q_dot``, so
  ``Q = -J^T``: the seed's ``J^T u`` with ``u`` the tensions read as pulling forces;
* the centre of mass is the platform origin (the seed's ``R1`` sits at the centre of
  gravity), so :func:`model_vector` refuses a robot with a non-zero ``com``.

Discrete model (:func:`euler_step_into`): ``x_{k+1} = x_k + Te [q_dot_k ; q_ddot(x_k, u_k)]
+ Te tau_d``, with the disturbance ``tau_d`` (12,) of sec. 5 (``tau_d = lambda 1_12``,
:func:`state_disturbance`). Its Jacobian ``F = I + Te df/dx`` (:func:`jacobian_into`) is
exact to rounding: the kinematic rows are written analytically and the acceleration rows
are the analytic derivative of the cable wrench through the rotational equations plus the
complex-step derivative (Squire & Trapp, *SIAM Review* 40(1), 1998) of the rotational
part at a fixed torque (no subtractive cancellation; the step is 1e-30);
:func:`jacobian_complex_step_into` (the complex step of the whole acceleration) is its
oracle.

Control law u* (sec. 4, eqs. 21-22, :func:`ustar_into`): computed torque on the estimate,
``Q* = M_q(q^) (Kp (q_d - q^) - Kd q_dot^) + C(q^, q_dot^) q_dot^ + G(q^)``, then
``u* = (Q)^+ Q*`` with the Moore-Penrose pseudo-inverse of the 6 x 4 matrix ``Q = E_6^T W``
(the least-squares tensions, ``(Q^T Q)^{-1} Q^T``). The seed's remark writes
``J^T (J J^T)^{-1}``, which is the pseudo-inverse of ``J`` (4 x 6); the pseudo-inverse of
``J^T`` it needs is its transpose ``(J J^T)^{-1} J``, which is what is used here (with
``J = -Q^T``, up to the sign of ``u``).

Model vector ``mv`` (:func:`model_vector`)::

    [m_cables, mass, gravity (3), I (9), I^-1 (9), anchors (m*3), attachments (m*3)]

(body inertia about the centre of mass in platform axes, row major; SI units).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._views import view2d
from ..errors import ConfigError
from ..kinematics._kernels import _cholesky_solve
from ..model.robot import Robot

_k = njit(cache=True, error_model="numpy")

N_STATE = 12
N_POSE = 6
MV_HEADER = 23
CS_STEP = 1e-30  #: complex step of :func:`jacobian_into`


def model_vector(robot: Robot) -> np.ndarray:
    """Pack a 6-DOF robot into the model vector of this module (see the module docstring).

    Raises
    ------
    ConfigError
        If the robot is not a spatial rigid body (6 DOF), has pulleys, or its centre of mass
        is not the platform origin.
    """
    if robot.n_dof != 6:
        raise ConfigError(f"robot {robot.name!r}: the seed-001 model needs a 6-DOF platform, "
                          f"got {robot.n_dof} DOF")
    if np.any(np.asarray(robot.com) != 0.0):
        raise ConfigError(f"robot {robot.name!r}: the seed-001 model puts the platform origin "
                          f"at the centre of mass; platform.com must be [0, 0, 0]")
    if robot.has_pulleys:
        raise ConfigError(f"robot {robot.name!r}: the seed-001 model has point cable exits "
                          f"(no pulleys)")
    inertia = np.asarray(robot.inertia, float)
    return np.ascontiguousarray(np.concatenate([
        [robot.n_cables, robot.mass], robot.gravity, inertia.ravel(),
        np.linalg.inv(inertia).ravel(), np.asarray(robot.anchors).ravel(),
        np.asarray(robot.attachments).ravel()]), dtype=np.float64)


@njit(cache=True, inline="always", error_model="numpy")
def _zyx(ca, sa, cb, sb, cg, sg):
    """The nine entries (row by row) of ``R = Rz(alpha) Ry(beta) Rx(gamma)`` from the
    cosines and sines of the angles; generic in the scalar type (float or complex)."""
    return (ca * cb, ca * sb * sg - sa * cg, ca * sb * cg + sa * sg,
            sa * cb, sa * sb * sg + ca * cg, sa * sb * cg - ca * sg,
            -sb, cb * sg, cb * cg)


@njit(cache=True, inline="always", error_model="numpy")
def _rot_accel(ca, sa, cb, sb, cg, sg, v3, v4, v5, t0, t1, t2, mv):
    """Euler-angle accelerations (3 scalars) at the angles of cosines / sines ``ca .. sg``
    and rates ``v3 .. v5`` under the torque ``t`` about the centre of mass (world frame):
    ``omega_dot = R I^-1 R^T (t - omega x R I R^T omega)``, then
    ``theta_ddot = E^-1 (omega_dot - E_dot theta_dot)``. Linear in ``t``; generic in the
    scalar type (complex for the complex-step derivatives of :func:`jacobian_into`)."""
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _zyx(ca, sa, cb, sb, cg, sg)
    # angular velocity of the Euler rates (world frame) and its velocity-product part
    w0 = -sa * v4 + ca * cb * v5
    w1 = ca * v4 + sa * cb * v5
    w2 = v3 - sb * v5
    e0 = -ca * v3 * v4 + (-sa * v3 * cb - ca * sb * v4) * v5
    e1 = -sa * v3 * v4 + (ca * v3 * cb - sa * sb * v4) * v5
    e2 = -cb * v4 * v5
    # I_W omega = R I R^T omega
    b0 = r00 * w0 + r10 * w1 + r20 * w2
    b1 = r01 * w0 + r11 * w1 + r21 * w2
    b2 = r02 * w0 + r12 * w1 + r22 * w2
    i0 = mv[5] * b0 + mv[6] * b1 + mv[7] * b2
    i1 = mv[8] * b0 + mv[9] * b1 + mv[10] * b2
    i2 = mv[11] * b0 + mv[12] * b1 + mv[13] * b2
    h0 = r00 * i0 + r01 * i1 + r02 * i2
    h1 = r10 * i0 + r11 * i1 + r12 * i2
    h2 = r20 * i0 + r21 * i1 + r22 * i2
    # omega_dot = R I^-1 R^T (tau - omega x I_W omega)
    g0 = t0 - (w1 * h2 - w2 * h1)
    g1 = t1 - (w2 * h0 - w0 * h2)
    g2 = t2 - (w0 * h1 - w1 * h0)
    b0 = r00 * g0 + r10 * g1 + r20 * g2
    b1 = r01 * g0 + r11 * g1 + r21 * g2
    b2 = r02 * g0 + r12 * g1 + r22 * g2
    i0 = mv[14] * b0 + mv[15] * b1 + mv[16] * b2
    i1 = mv[17] * b0 + mv[18] * b1 + mv[19] * b2
    i2 = mv[20] * b0 + mv[21] * b1 + mv[22] * b2
    d0 = r00 * i0 + r01 * i1 + r02 * i2 - e0
    d1 = r10 * i0 + r11 * i1 + r12 * i2 - e1
    d2 = r20 * i0 + r21 * i1 + r22 * i2 - e2
    # E theta_ddot = omega_dot - E_dot theta_dot  ->  Euler accelerations
    gdd = (ca * d0 + sa * d1) / cb
    bdd = -sa * d0 + ca * d1
    add = d2 + sb * gdd
    return add, bdd, gdd


@_k
def _accel(q0, q1, q2, q3, q4, q5, v3, v4, v5, u, mv):
    """Pose acceleration (6 scalars) at pose ``q`` and Euler rates ``v3..v5`` for tensions
    ``u`` (the translational rates do not enter). Generic in the scalar type (float or
    complex, for the complex-step Jacobian)."""
    m = int(mv[0])
    mass = mv[1]
    ca, sa = np.cos(q3), np.sin(q3)
    cb, sb = np.cos(q4), np.sin(q4)
    cg, sg = np.cos(q5), np.sin(q5)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _zyx(ca, sa, cb, sb, cg, sg)
    f0 = f1 = f2 = t0 = t1 = t2 = 0.0 * q0
    oa = MV_HEADER
    ob = MV_HEADER + 3 * m
    for i in range(m):
        bx, by, bz = mv[ob + 3 * i], mv[ob + 3 * i + 1], mv[ob + 3 * i + 2]
        w0 = r00 * bx + r01 * by + r02 * bz
        w1 = r10 * bx + r11 * by + r12 * bz
        w2 = r20 * bx + r21 * by + r22 * bz
        c0 = mv[oa + 3 * i] - q0 - w0
        c1 = mv[oa + 3 * i + 1] - q1 - w1
        c2 = mv[oa + 3 * i + 2] - q2 - w2
        s = u[i] / np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        c0, c1, c2 = s * c0, s * c1, s * c2
        f0 += c0
        f1 += c1
        f2 += c2
        t0 += w1 * c2 - w2 * c1
        t1 += w2 * c0 - w0 * c2
        t2 += w0 * c1 - w1 * c0
    add, bdd, gdd = _rot_accel(ca, sa, cb, sb, cg, sg, v3, v4, v5, t0, t1, t2, mv)
    return (f0 / mass + mv[2], f1 / mass + mv[3], f2 / mass + mv[4], add, bdd, gdd)


@_k
def accel_into(q: np.ndarray, v: np.ndarray, u: np.ndarray, mv: np.ndarray, a: np.ndarray,
               ws: np.ndarray) -> None:
    """Pose acceleration ``a`` (6,) (m/s^2, rad/s^2) at pose ``q`` (6,), pose rate ``v`` (6,)
    and tensions ``u`` (m,) N. ``ws`` is unused (the callback signature of the observers)."""
    r = _accel(q[0], q[1], q[2], q[3], q[4], q[5], v[3], v[4], v[5], u, mv)
    for i in range(6):
        a[i] = r[i]


@_k
def euler_step_into(x: np.ndarray, u: np.ndarray, Te: float, mv: np.ndarray,
                    out: np.ndarray, ws: np.ndarray) -> None:
    """Discrete model without disturbance: ``out = x + Te [q_dot ; q_ddot(x, u)]`` (12,)."""
    r = _accel(x[0], x[1], x[2], x[3], x[4], x[5], x[9], x[10], x[11], u, mv)
    for i in range(6):
        out[i] = x[i] + Te * x[6 + i]
        out[6 + i] = x[6 + i] + Te * r[i]


@_k
def jacobian_into(x: np.ndarray, u: np.ndarray, Te: float, mv: np.ndarray,
                  F: np.ndarray, ws: np.ndarray) -> None:
    """``F = d x_{k+1} / d x_k`` (12, 12) of :func:`euler_step_into`, exact to rounding.

    Rows 0-5 (``q + Te q_dot``): ``[I  Te I]``. Rows 6-11, ``I + Te d a / d x``, with the
    cable wrench differentiated analytically: per cable, ``c = a_i - p - w`` (``w = R b_i``),
    ``f = u_i c / |c|``, so ``df = (u_i / |c|) (I - c^ c^T) dc`` with ``dc = -dp`` for the
    position and ``dc = -k_j x w`` for an Euler angle (``dR/d theta_j = [k_j]x R``, ``k_j``
    the columns of ``E``: ``z``, ``Rz(alpha) y``, the first column of ``R``), and the torque
    ``dt = dw x f + w x df``. The acceleration is ``f / m + g`` (translation) and
    ``theta_ddot = r(theta, theta_dot, t)``, linear in ``t`` with
    ``dr/dt = E^-1 R I^-1 R^T`` (:func:`_rot_accel`); the remaining partials of ``r`` at
    fixed ``t`` (3 angles, 3 rates: no cable terms) are complex-step derivatives (Squire &
    Trapp 1998). ``ws`` is unused (the callback signature). About 3 times cheaper than the
    complex step of the whole acceleration (:func:`jacobian_complex_step_into`, the test
    oracle), which evaluates the cable loop 9 times in complex arithmetic.
    """
    for i in range(12):
        for j in range(12):
            F[i, j] = 1.0 if i == j else 0.0
    for i in range(6):
        F[i, 6 + i] = Te
    m = int(mv[0])
    mass = mv[1]
    q0, q1, q2, q3, q4, q5 = x[0], x[1], x[2], x[3], x[4], x[5]
    v3, v4, v5 = x[9], x[10], x[11]
    ca, sa = np.cos(q3), np.sin(q3)
    cb, sb = np.cos(q4), np.sin(q4)
    cg, sg = np.cos(q5), np.sin(q5)
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _zyx(ca, sa, cb, sb, cg, sg)
    # rotation axes of the Euler angles (world frame): d(R b)/d theta_j = k_j x (R b)
    kb0, kb1 = -sa, ca
    kg0, kg1, kg2 = r00, r10, r20
    t0 = t1 = t2 = 0.0
    oa = MV_HEADER
    ob = MV_HEADER + 3 * m
    for i in range(m):
        bx, by, bz = mv[ob + 3 * i], mv[ob + 3 * i + 1], mv[ob + 3 * i + 2]
        w0 = r00 * bx + r01 * by + r02 * bz
        w1 = r10 * bx + r11 * by + r12 * bz
        w2 = r20 * bx + r21 * by + r22 * bz
        c0 = mv[oa + 3 * i] - q0 - w0
        c1 = mv[oa + 3 * i + 1] - q1 - w1
        c2 = mv[oa + 3 * i + 2] - q2 - w2
        il = 1.0 / np.sqrt(c0 * c0 + c1 * c1 + c2 * c2)
        c0, c1, c2 = il * c0, il * c1, il * c2  # unit vector
        s = u[i] * il
        f0, f1, f2 = u[i] * c0, u[i] * c1, u[i] * c2
        t0 += w1 * f2 - w2 * f1
        t1 += w2 * f0 - w0 * f2
        t2 += w0 * f1 - w1 * f0
        for j in range(6):
            # dw (world), dc = -dp - dw
            if j < 3:
                dw0 = dw1 = dw2 = 0.0
                dc0 = -1.0 if j == 0 else 0.0
                dc1 = -1.0 if j == 1 else 0.0
                dc2 = -1.0 if j == 2 else 0.0
            else:
                if j == 3:
                    k0, k1, k2 = 0.0, 0.0, 1.0
                elif j == 4:
                    k0, k1, k2 = kb0, kb1, 0.0
                else:
                    k0, k1, k2 = kg0, kg1, kg2
                dw0 = k1 * w2 - k2 * w1
                dw1 = k2 * w0 - k0 * w2
                dw2 = k0 * w1 - k1 * w0
                dc0, dc1, dc2 = -dw0, -dw1, -dw2
            p = c0 * dc0 + c1 * dc1 + c2 * dc2
            df0 = s * (dc0 - c0 * p)
            df1 = s * (dc1 - c1 * p)
            df2 = s * (dc2 - c2 * p)
            F[6, j] += df0
            F[7, j] += df1
            F[8, j] += df2
            F[9, j] += dw1 * f2 - dw2 * f1 + w1 * df2 - w2 * df1
            F[10, j] += dw2 * f0 - dw0 * f2 + w2 * df0 - w0 * df2
            F[11, j] += dw0 * f1 - dw1 * f0 + w0 * df1 - w1 * df0
    cm = Te / mass
    for j in range(6):
        F[6, j] *= cm
        F[7, j] *= cm
        F[8, j] *= cm
        # d theta_ddot = E^-1 R I^-1 R^T dt (rows 9-11 held dt)
        y0, y1, y2 = F[9, j], F[10, j], F[11, j]
        b0 = r00 * y0 + r10 * y1 + r20 * y2
        b1 = r01 * y0 + r11 * y1 + r21 * y2
        b2 = r02 * y0 + r12 * y1 + r22 * y2
        i0 = mv[14] * b0 + mv[15] * b1 + mv[16] * b2
        i1 = mv[17] * b0 + mv[18] * b1 + mv[19] * b2
        i2 = mv[20] * b0 + mv[21] * b1 + mv[22] * b2
        d0 = r00 * i0 + r01 * i1 + r02 * i2
        d1 = r10 * i0 + r11 * i1 + r12 * i2
        d2 = r20 * i0 + r21 * i1 + r22 * i2
        gdd = (ca * d0 + sa * d1) / cb
        F[9, j] = Te * (d2 + sb * gdd)
        F[10, j] = Te * (-sa * d0 + ca * d1)
        F[11, j] = Te * gdd
    # the partials of theta_ddot at fixed torque: complex step in the angles and the rates
    h = CS_STEP
    za, zb, zg = complex(q3, h), complex(q4, h), complex(q5, h)
    _cs_rot(F, 3, Te, h, _rot_accel(np.cos(za), np.sin(za), cb, sb, cg, sg, v3, v4, v5,
                                    t0, t1, t2, mv))
    _cs_rot(F, 4, Te, h, _rot_accel(ca, sa, np.cos(zb), np.sin(zb), cg, sg, v3, v4, v5,
                                    t0, t1, t2, mv))
    _cs_rot(F, 5, Te, h, _rot_accel(ca, sa, cb, sb, np.cos(zg), np.sin(zg), v3, v4, v5,
                                    t0, t1, t2, mv))
    _cs_rot(F, 9, Te, h, _rot_accel(ca, sa, cb, sb, cg, sg, complex(v3, h), v4, v5,
                                    t0, t1, t2, mv))
    _cs_rot(F, 10, Te, h, _rot_accel(ca, sa, cb, sb, cg, sg, v3, complex(v4, h), v5,
                                     t0, t1, t2, mv))
    _cs_rot(F, 11, Te, h, _rot_accel(ca, sa, cb, sb, cg, sg, v3, v4, complex(v5, h),
                                     t0, t1, t2, mv))


@njit(cache=True, inline="always", error_model="numpy")
def _cs_rot(F, j, Te, h, r):
    """Add ``Te Im(r) / h`` to rows 9-11 of column ``j`` of ``F``."""
    c = Te / h
    F[9, j] += c * np.imag(r[0])
    F[10, j] += c * np.imag(r[1])
    F[11, j] += c * np.imag(r[2])


@_k
def jacobian_complex_step_into(x: np.ndarray, u: np.ndarray, Te: float, mv: np.ndarray,
                               F: np.ndarray, ws: np.ndarray) -> None:
    """:func:`jacobian_into` by the complex step of the whole acceleration (the test oracle).

    Rows 0-5 (``q + Te q_dot``) analytically; rows 6-11 from the complex-step derivative of
    the acceleration, ``d a / d x_j = Im a(x + i h e_j) / h`` (exact to rounding).
    """
    for i in range(12):
        for j in range(12):
            F[i, j] = 1.0 if i == j else 0.0
    for i in range(6):
        F[i, 6 + i] = Te
    # one complex argument per call: the other arguments stay real, so only what depends on
    # the perturbed coordinate is evaluated in complex arithmetic (9 specialisations)
    h = CS_STEP
    q0, q1, q2, q3, q4, q5 = x[0], x[1], x[2], x[3], x[4], x[5]
    v3, v4, v5 = x[9], x[10], x[11]
    _cs_col(F, 0, Te, h, _accel(complex(q0, h), q1, q2, q3, q4, q5, v3, v4, v5, u, mv))
    _cs_col(F, 1, Te, h, _accel(q0, complex(q1, h), q2, q3, q4, q5, v3, v4, v5, u, mv))
    _cs_col(F, 2, Te, h, _accel(q0, q1, complex(q2, h), q3, q4, q5, v3, v4, v5, u, mv))
    _cs_col(F, 3, Te, h, _accel(q0, q1, q2, complex(q3, h), q4, q5, v3, v4, v5, u, mv))
    _cs_col(F, 4, Te, h, _accel(q0, q1, q2, q3, complex(q4, h), q5, v3, v4, v5, u, mv))
    _cs_col(F, 5, Te, h, _accel(q0, q1, q2, q3, q4, complex(q5, h), v3, v4, v5, u, mv))
    _cs_col(F, 9, Te, h, _accel(q0, q1, q2, q3, q4, q5, complex(v3, h), v4, v5, u, mv))
    _cs_col(F, 10, Te, h, _accel(q0, q1, q2, q3, q4, q5, v3, complex(v4, h), v5, u, mv))
    _cs_col(F, 11, Te, h, _accel(q0, q1, q2, q3, q4, q5, v3, v4, complex(v5, h), u, mv))


@njit(cache=True, inline="always", error_model="numpy")
def _cs_col(F, j, Te, h, r):
    """Add ``Te Im(r) / h`` to rows 6-11 of column ``j`` of ``F``."""
    c = Te / h  # constant indices: r may mix real and complex entries
    F[6, j] += c * np.imag(r[0])
    F[7, j] += c * np.imag(r[1])
    F[8, j] += c * np.imag(r[2])
    F[9, j] += c * np.imag(r[3])
    F[10, j] += c * np.imag(r[4])
    F[11, j] += c * np.imag(r[5])



def ustar_ws_size(m: int) -> int:
    """Scratch length of :func:`ustar_into` for ``m`` cables."""
    return 6 * m + m * m + m


@_k
def ustar_into(xh: np.ndarray, qd: np.ndarray, kp: np.ndarray, kd: np.ndarray,
               mv: np.ndarray, u: np.ndarray, ws: np.ndarray) -> bool:
    """The control law u* (tensions, N) from the estimate ``xh`` (12,) to the pose ``qd`` (6,).

    ``a = Kp (q_d - q^) - Kd q_dot^`` (pose accelerations; ``kp`` 1/s^2, ``kd`` 1/s, per
    coordinate), ``Q* = E_6^T (M_nu (E_6 a + E_6_dot q_dot^) + h_nu)`` (the pose-coordinate
    Lagrange force ``M_q a + C q_dot + G``), ``u* = (Q^T Q)^{-1} Q^T Q*`` with
    ``Q = E_6^T W`` (6, m). Returns False when ``Q^T Q`` is singular (``u`` then undefined).
    """
    m = int(mv[0])
    mass = mv[1]
    A = view2d(ws[0:6 * m], 6, m)
    AtA = view2d(ws[6 * m:6 * m + m * m], m, m)
    rhs = ws[6 * m + m * m:6 * m + m * m + m]
    a0 = kp[0] * (qd[0] - xh[0]) - kd[0] * xh[6]
    a1 = kp[1] * (qd[1] - xh[1]) - kd[1] * xh[7]
    a2 = kp[2] * (qd[2] - xh[2]) - kd[2] * xh[8]
    a3 = kp[3] * (qd[3] - xh[3]) - kd[3] * xh[9]
    a4 = kp[4] * (qd[4] - xh[4]) - kd[4] * xh[10]
    a5 = kp[5] * (qd[5] - xh[5]) - kd[5] * xh[11]
    v3, v4, v5 = xh[9], xh[10], xh[11]
    ca, sa = np.cos(xh[3]), np.sin(xh[3])
    cb, sb = np.cos(xh[4]), np.sin(xh[4])
    cg, sg = np.cos(xh[5]), np.sin(xh[5])
    r00, r01, r02, r10, r11, r12, r20, r21, r22 = _zyx(ca, sa, cb, sb, cg, sg)
    # omega, omega_dot* = E a_ang + E_dot theta_dot
    w0 = -sa * v4 + ca * cb * v5
    w1 = ca * v4 + sa * cb * v5
    w2 = v3 - sb * v5
    d0 = -sa * a4 + ca * cb * a5 - ca * v3 * v4 + (-sa * v3 * cb - ca * sb * v4) * v5
    d1 = ca * a4 + sa * cb * a5 - sa * v3 * v4 + (ca * v3 * cb - sa * sb * v4) * v5
    d2 = a3 - sb * a5 - cb * v4 * v5
    # n* = I_W omega_dot* + omega x I_W omega  (I_W = R I R^T)
    b0 = r00 * w0 + r10 * w1 + r20 * w2
    b1 = r01 * w0 + r11 * w1 + r21 * w2
    b2 = r02 * w0 + r12 * w1 + r22 * w2
    c0 = r00 * d0 + r10 * d1 + r20 * d2
    c1 = r01 * d0 + r11 * d1 + r21 * d2
    c2 = r02 * d0 + r12 * d1 + r22 * d2
    i0 = mv[5] * b0 + mv[6] * b1 + mv[7] * b2
    i1 = mv[8] * b0 + mv[9] * b1 + mv[10] * b2
    i2 = mv[11] * b0 + mv[12] * b1 + mv[13] * b2
    j0 = mv[5] * c0 + mv[6] * c1 + mv[7] * c2
    j1 = mv[8] * c0 + mv[9] * c1 + mv[10] * c2
    j2 = mv[11] * c0 + mv[12] * c1 + mv[13] * c2
    h0 = r00 * i0 + r01 * i1 + r02 * i2
    h1 = r10 * i0 + r11 * i1 + r12 * i2
    h2 = r20 * i0 + r21 * i1 + r22 * i2
    n0 = r00 * j0 + r01 * j1 + r02 * j2 + w1 * h2 - w2 * h1
    n1 = r10 * j0 + r11 * j1 + r12 * j2 + w2 * h0 - w0 * h2
    n2 = r20 * j0 + r21 * j1 + r22 * j2 + w0 * h1 - w1 * h0
    # Q* = E_6^T [m (a_lin - g) ; n*]  (E^T rows: [0, 0, 1], [-sa, ca, 0], [ca cb, sa cb, -sb])
    Q0 = mass * (a0 - mv[2])
    Q1 = mass * (a1 - mv[3])
    Q2 = mass * (a2 - mv[4])
    Q3 = n2
    Q4 = -sa * n0 + ca * n1
    Q5 = ca * cb * n0 + sa * cb * n1 - sb * n2
    oa = MV_HEADER
    ob = MV_HEADER + 3 * m
    for i in range(m):
        bx, by, bz = mv[ob + 3 * i], mv[ob + 3 * i + 1], mv[ob + 3 * i + 2]
        p0 = r00 * bx + r01 * by + r02 * bz
        p1 = r10 * bx + r11 * by + r12 * bz
        p2 = r20 * bx + r21 * by + r22 * bz
        e0 = mv[oa + 3 * i] - xh[0] - p0
        e1 = mv[oa + 3 * i + 1] - xh[1] - p1
        e2 = mv[oa + 3 * i + 2] - xh[2] - p2
        s = 1.0 / np.sqrt(e0 * e0 + e1 * e1 + e2 * e2)
        e0, e1, e2 = s * e0, s * e1, s * e2
        m0 = p1 * e2 - p2 * e1
        m1 = p2 * e0 - p0 * e2
        m2 = p0 * e1 - p1 * e0
        A[0, i] = e0
        A[1, i] = e1
        A[2, i] = e2
        A[3, i] = m2
        A[4, i] = -sa * m0 + ca * m1
        A[5, i] = ca * cb * m0 + sa * cb * m1 - sb * m2
    for i in range(m):
        rhs[i] = (A[0, i] * Q0 + A[1, i] * Q1 + A[2, i] * Q2 + A[3, i] * Q3 + A[4, i] * Q4
                  + A[5, i] * Q5)
        for j in range(m):
            s = 0.0
            for k in range(6):
                s += A[k, i] * A[k, j]
            AtA[i, j] = s
    return _cholesky_solve(AtA, rhs, u)


def state_disturbance(lam: float, n_state: int = N_STATE) -> np.ndarray:
    """Seed 001's disturbance ``tau_d = lambda 1`` (n_state,), added as ``Te tau_d`` per step
    (units of the state per second: m/s on positions, m/s^2 on velocities, SI)."""
    return np.full(n_state, float(lam))


def sinusoid_noise(n_steps: int, n_out: int, dt: float, band: tuple[float, float] = (10.0, 140.0),
                   n_tones: int = 5, seed: int = 0) -> np.ndarray:
    """Unit sums of sinusoids ``s`` (n_steps, n_out), ``|s| <= 1``, sampled at ``dt``.

    ``s_c(k dt) = (1 / K) sum_j sin(2 pi f_cj k dt + phi_cj)`` with ``K = n_tones``
    frequencies ``f_cj`` uniform in ``band`` (Hz) and phases uniform in ``[0, 2 pi)``, drawn
    per output channel from ``numpy.random.default_rng(seed)``. Seed 001's output noise
    ("sinusoidal signal with variable frequencies between 10 Hz and 140 Hz and amplitude +-3 %
    of the real value of y") is ``y (1 + a s)`` (:func:`relative_noise`). The sampled
    sequence equals that of the aliases :func:`aliased_frequency` (tones above the Nyquist
    frequency ``1 / (2 dt)`` fold back; a tone near ``1 / dt`` becomes a slow drift).
    """
    f, phi = noise_tones(n_out, band, n_tones, seed)
    t = np.arange(n_steps) * dt
    return np.sin(2 * np.pi * f[None, :, :] * t[:, None, None] + phi[None, :, :]).mean(axis=2)


def noise_tones(n_out: int, band: tuple[float, float] = (10.0, 140.0), n_tones: int = 5,
                seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Frequencies (Hz) and phases (rad), each (n_out, n_tones), of :func:`sinusoid_noise`."""
    lo, hi = float(band[0]), float(band[1])
    if not 0 <= lo <= hi or n_tones < 1:
        raise ConfigError(f"noise band {band!r}: need 0 <= low <= high and n_tones >= 1")
    rng = np.random.default_rng(seed)
    return (rng.uniform(lo, hi, (n_out, n_tones)),
            rng.uniform(0.0, 2 * np.pi, (n_out, n_tones)))


def aliased_frequency(f: np.ndarray | float, fs: float) -> np.ndarray:
    """Apparent frequency (Hz) in ``[0, fs/2]`` of a tone ``f`` sampled at ``fs``:
    ``|f - fs round(f / fs)|``."""
    f = np.asarray(f, float)
    return np.abs(f - fs * np.round(f / fs))


def relative_noise(y: np.ndarray, s: np.ndarray, amplitude: float) -> np.ndarray:
    """``y (1 + amplitude s)``: noise relative to the true output (seed 001, sec. 5.2)."""
    return y * (1.0 + amplitude * s)


@_k
def pose_output_into(x: np.ndarray, mv: np.ndarray, z: np.ndarray, ws: np.ndarray) -> None:
    """Output ``y = q`` (6,): the measured pose (the reading of seed 001 used by the study)."""
    for i in range(6):
        z[i] = x[i]


@_k
def state_output_into(x: np.ndarray, mv: np.ndarray, z: np.ndarray, ws: np.ndarray) -> None:
    """Output ``y = x`` (12,): the full state (``C = I_12``)."""
    for i in range(12):
        z[i] = x[i]
