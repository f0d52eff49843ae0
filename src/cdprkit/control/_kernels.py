"""Compiled building blocks shared by the built-in controllers (numba, allocation-free).

Every helper reads the controller's packed model robot ``rob``
(:func:`cdprkit.control.base.pack_robot`) through the ``rob_*`` accessors and takes its
scratch from the start of the slice ``ws`` it is given (sizes from the ``*_ws_size``
functions). ``n`` DOF, ``m`` cables, SI units. The heavy kernels (IK, mass matrix, bias
wrench, tension distribution) are called, not inlined, so each controller step stays cheap
to compile.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from .._views import view2d
from ..dynamics._kernels import platform_bias_into, platform_mass_into, twist_acc_from_pose_into
from ..kinematics._kernels import ik_into
from ..statics._kernels import INFEASIBLE, RANK_DEFICIENT, icf_into
from .base import (
    rob_cable,
    rob_com,
    rob_geom,
    rob_gravity,
    rob_inertia,
    rob_m,
    rob_mass,
    rob_motion,
    rob_n,
)

# ----------------------------------------------------------------------------- small pieces


@njit(cache=True, inline="always")
def clip(x: float, lo: float, hi: float) -> float:
    """Saturation ``min(max(x, lo), hi)`` (torque, setpoint and integrator limits)."""
    return min(max(x, lo), hi)


@njit(cache=True, inline="always")
def saturated_icf(W: np.ndarray, f: np.ndarray, t_min: np.ndarray, t_max: np.ndarray,
                  t: np.ndarray, ws: np.ndarray) -> int:
    """Tension command of the improved closed form, always within ``[t_min, t_max]``.

    :func:`cdprkit.statics._kernels.icf_into` (same arguments); when it reports infeasible,
    its last attempt (which may violate the bounds, even go negative) is saturated to
    ``[t_min, t_max]`` (a best-effort command that no longer produces ``f`` exactly); when
    ``W`` is rank deficient (or ``m < n``) ``t`` is the mid-range ``(t_min + t_max) / 2``.
    Non-finite values are left as they are (the loop stops on a non-finite command).

    Returns
    -------
    int
        The ICF status, unchanged: 0 feasible, 1 infeasible (saturated), 2 rank deficient.
    """
    st = icf_into(W, f, t_min, t_max, t, ws)
    if st == INFEASIBLE:
        for i in range(t.shape[0]):
            if t[i] < t_min[i]:
                t[i] = t_min[i]
            elif t[i] > t_max[i]:
                t[i] = t_max[i]
    elif st == RANK_DEFICIENT:
        for i in range(t.shape[0]):
            t[i] = 0.5 * (t_min[i] + t_max[i])
    return st


@njit(cache=True, inline="always")
def pose_error_norm(meas: np.ndarray, ref: np.ndarray, n: int) -> float:
    """Euclidean norm of the pose error, ``|q_ref - q|`` (mixed m / rad).

    Parameters
    ----------
    meas : (3n + 5m,) measurement (pose first). ref : (3n,) reference (pose first).
    n : number of DOF.
    """
    e2 = 0.0
    for a in range(n):
        e = ref[a] - meas[a]
        e2 += e * e
    return np.sqrt(e2)


@njit(cache=True, inline="always")
def pd_accel_into(meas: np.ndarray, ref: np.ndarray, kp: np.ndarray, kd: np.ndarray,
                  ff: float, a: np.ndarray) -> None:
    """Commanded pose acceleration of a Cartesian PD, per axis::

        a = ff q_dd_ref + Kp (q_ref - q) + Kd (q_d_ref - q_d)

    Parameters
    ----------
    meas, ref : measurement and reference vectors (pose, then pose rate, first).
    kp : (n,) 1/s^2. kd : (n,) 1/s. ff : weight of the reference acceleration (0 or 1).
    a : (n,) output (m/s^2, rad/s^2, pose coordinates).
    """
    n = a.shape[0]
    for k in range(n):
        e = ref[k] - meas[k]
        ed = ref[n + k] - meas[n + k]
        a[k] = ff * ref[2 * n + k] + kp[k] * e + kd[k] * ed


@njit(cache=True, inline="always")
def cable_speeds_into(W: np.ndarray, nu: np.ndarray, ld: np.ndarray) -> None:
    """Cable speeds ``l_dot = -W^T nu`` (m,) (m/s) from the structure matrix ``W`` (n, m) and
    the twist ``nu`` (n,)."""
    n, m = W.shape
    for i in range(m):
        s = 0.0
        for a in range(n):
            s -= W[a, i] * nu[a]
        ld[i] = s


@njit(cache=True, inline="always")
def motor_angles_into(rob: np.ndarray, L: np.ndarray, ld: np.ndarray, th: np.ndarray,
                      thd: np.ndarray) -> None:
    """Motor angles and speeds (m,) of cable lengths and speeds on the model winches::

        theta = g (L - L_home) / r,      theta_dot = g l_dot / r

    (rad and rad/s, zero at the home pose, positive paying out; ``r`` drum radius, ``g``
    gear ratio). ``L``, ``ld`` (m,) in m and m/s.
    """
    rd = rob_cable(rob, 0)
    gr = rob_cable(rob, 3)
    Lh = rob_cable(rob, 6)
    for i in range(L.shape[0]):
        th[i] = gr[i] * (L[i] - Lh[i]) / rd[i]
        thd[i] = gr[i] * ld[i] / rd[i]


# ----------------------------------------------------------------------------- model pieces


@njit(cache=True, inline="always")
def ik_ws_size(n: int, m: int) -> int:
    """Scratch of :func:`model_ik`: ``L`` (m), ``U`` (3m), ``W`` (nm), ``p, R, b_w`` (15).

    Compiled, so that steps can place their own scratch after it."""
    return 4 * m + n * m + 15


@njit(cache=True, inline="always")
def ik_views(ws: np.ndarray, n: int, m: int):
    """The layout of :func:`model_ik`'s scratch: views ``L`` (m), ``U`` (m, 3), ``W`` (n, m),
    ``p`` (3), ``R`` (3, 3), ``b_w`` (3) of ``ws`` (:func:`ik_ws_size` entries)."""
    L = ws[0:m]
    U = view2d(ws[m:4 * m], m, 3)
    j = 4 * m
    W = view2d(ws[j:j + n * m], n, m)
    j += n * m
    return L, U, W, ws[j:j + 3], view2d(ws[j + 3:j + 12], 3, 3), ws[j + 12:j + 15]


@njit(cache=True, inline="always")
def model_ik(rob: np.ndarray, q: np.ndarray, ws: np.ndarray):
    """Inverse kinematics of the pose ``q`` (n,) on the model robot, into ``ws``.

    Calls :func:`cdprkit.kinematics._kernels.ik_into`. ``ws`` needs :func:`ik_ws_size`
    entries; the results are views of it.

    Returns
    -------
    L : (m,) cable lengths (m), ``ws[0:m]``.
    U : (m, 3) unit cable vectors (world frame).
    W : (n, m) structure matrix, ``W t + w_ext = 0``, ``l_dot = -W^T nu``.
    R : (3, 3) platform rotation.
    """
    L, U, W, p, R, bw = ik_views(ws, rob_n(rob), rob_m(rob))
    ik_into(rob_motion(rob), q, rob_geom(rob), L, U, W, p, R, bw)
    return L, U, W, R


@njit(cache=True, inline="always")
def ref_cables_ws_size(n: int, m: int) -> int:
    """Scratch of :func:`reference_cables` (compiled, like :func:`ik_ws_size`)."""
    return ik_ws_size(n, m) + 2 * n


@njit(cache=True, inline="always")
def reference_cables(rob: np.ndarray, ref: np.ndarray, ws: np.ndarray,
                     ld: np.ndarray) -> np.ndarray:
    """Model cable lengths and speeds of the reference ``ref = (q, q_dot, q_ddot)``::

        L = L(q_ref),    l_dot = -W(q_ref)^T G(q_ref) q_dot_ref

    Parameters
    ----------
    rob : packed model robot. ref : (3n,) reference vector.
    ws : (:func:`ref_cables_ws_size`,) scratch. ld : (m,) output, cable speeds (m/s).

    Returns
    -------
    ndarray (m,)
        The lengths ``L`` (m), a view of ``ws[0:m]`` (the structure matrix follows as in
        :func:`model_ik`).
    """
    n = rob_n(rob)
    m = rob_m(rob)
    L, _U, W, _R = model_ik(rob, ref[0:n], ws)
    j = ik_ws_size(n, m)
    nu = ws[j:j + n]
    nud = ws[j + n:j + 2 * n]
    twist_acc_from_pose_into(rob_motion(rob), ref[0:n], ref[n:2 * n], ref[2 * n:3 * n], nu, nud)
    cable_speeds_into(W, nu, ld)
    return L


@njit(cache=True, inline="always")
def model_mass_into(rob: np.ndarray, R: np.ndarray, M: np.ndarray) -> None:
    """Model platform mass matrix ``M(q)`` (n, n) at the rotation ``R`` (3, 3)
    (:func:`cdprkit.dynamics._kernels.platform_mass_into` with the packed mass properties)."""
    platform_mass_into(rob_motion(rob), R, rob_mass(rob), rob_com(rob), rob_inertia(rob), M)


@njit(cache=True, inline="always")
def model_bias_into(rob: np.ndarray, R: np.ndarray, nu: np.ndarray, h: np.ndarray) -> None:
    """Model bias wrench ``h(q, nu)`` (n,) (velocity products minus gravity, N and N m) at the
    rotation ``R`` and twist ``nu`` (:func:`cdprkit.dynamics._kernels.platform_bias_into`)."""
    platform_bias_into(rob_motion(rob), R, rob_mass(rob), rob_com(rob), rob_inertia(rob),
                       rob_gravity(rob), nu, h)


@njit(cache=True)
def inverse_dynamics_into(rob: np.ndarray, R: np.ndarray, nu: np.ndarray, nud: np.ndarray,
                          M: np.ndarray, h: np.ndarray, f: np.ndarray) -> None:
    """Cable wrench ``f`` (n,) that gives the model platform the twist rate ``nud``::

        f = M(q) nu_dot + h(q, nu)

    ``R`` (3, 3) the platform rotation at ``q``; ``M`` (n, n) and ``h`` (n,) are outputs too.
    ``nu`` may alias ``f`` (it is read before ``f`` is written). Not inlined: compiled once
    for all the model-based controllers.
    """
    n = f.shape[0]
    model_mass_into(rob, R, M)
    model_bias_into(rob, R, nu, h)
    for a in range(n):
        s = h[a]
        for b in range(n):
            s += M[a, b] * nud[b]
        f[a] = s
