"""The 3-[P-2(US)] linkage robot (library ``p2us3``): IK + Jacobian, one dynamics step.

Peers: a straightforward NumPy implementation of the same equations (what one writes without
cdprkit: per-pose vector algebra, ``numpy.linalg.solve``) and, for the dynamics step,
MuJoCo's ``mj_step`` (RK4) on the MJCF twin of ``tests/linkage_mujoco.py`` (carriages, link
bodies on universal joints, platform, ``connect`` equalities closing the chains). cdprkit's
kernels run inside a compiled loop over ``k`` poses / steps (``items``; the steps in the library's
open-loop kernel ``simulate_open_loop``, which records each state), as in the simulator;
single thread everywhere (MuJoCo steps one model serially). The closed-loop cases time the
simulator's compiled loop (plant family ``p2us3``) per control period, recording included.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
from numba import njit

from _harness import Case
from cdprkit.dynamics import _linkage as DK
from cdprkit.kinematics import _linkage as KK
from cdprkit.model import load_robot


@njit(cache=False)  # the loop inlines the kernel: a disk cache would not see its edits
def _ik_loop(P, rob, q, W, bd, J):
    s = 0.0
    for k in range(P.shape[0]):
        KK.ik_jacobian_into(P[k], rob, q, W, bd, J)
        s += J[0, 0]
    return s


# ------------------------------------------------------------------ NumPy peer

def numpy_ik_jacobian(r, p):
    """IK (eq. 2) and J = B^-1 A (eq. 3) of one pose with NumPy."""
    d = p + r.attachment - r.rail_origin
    t = np.einsum("ij,ij->i", d, r.direction)
    s = r.branch * np.sqrt(r.length ** 2 - np.einsum("ij,ij->i", d, d) + t * t)
    q = t + s
    W = d - q[:, None] * r.direction
    return q, W / (-s)[:, None]


def numpy_rhs(r, x, tau):
    """Platform-space dynamics (eq. 8) with NumPy: the constant M_f projected with S_p."""
    p, pd = x[:3], x[3:]
    d = p + r.attachment - r.rail_origin
    t = np.einsum("ij,ij->i", d, r.direction)
    s = r.branch * np.sqrt(r.length ** 2 - np.einsum("ij,ij->i", d, d) + t * t)
    q = t + s
    W = d - q[:, None] * r.direction
    J = W / (-s)[:, None]
    qd = J @ pd
    sig = np.sum((pd[None] - r.direction * qd[:, None]) ** 2, axis=1)
    b0 = sig / (-s)
    m2, i2 = 2 * r.link_mass, 2 * r.link_inertia
    al, be = m2 / 4 + i2 / r.length ** 2, m2 / 4 - i2 / r.length ** 2
    Mqq = np.diag(r.carriage_mass + al)
    Mqp = be[:, None] * r.direction
    mP = r.mass + al.sum()
    Mp = J.T @ Mqq @ J + J.T @ Mqp + Mqp.T @ J + mP * np.eye(3)
    g = r.gravity
    Gq = -(r.carriage_mass + m2 / 2) * (r.direction @ g)
    Gp = -(r.mass + m2.sum() / 2) * g
    hp = J.T @ (Mqq @ b0 + Gq) + Mqp.T @ b0 + Gp
    fr = -r.viscous * qd - r.coulomb * np.tanh(qd / r.coulomb_velocity)
    acc = np.linalg.solve(Mp, J.T @ (np.clip(tau, r.f_min, r.f_max) + fr) - hp)
    return np.concatenate([pd, acc])


def numpy_rk4(r, x, h, tau):
    k1 = numpy_rhs(r, x, tau)
    k2 = numpy_rhs(r, x + 0.5 * h * k1, tau)
    k3 = numpy_rhs(r, x + 0.5 * h * k2, tau)
    k4 = numpy_rhs(r, x + h * k3, tau)
    return x + h / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


# ------------------------------------------------------------------ cases

def cases(quick: bool) -> list[Case]:
    r = load_robot("p2us3")
    rob = np.ascontiguousarray(r.rob)
    rng = np.random.default_rng(0)
    k = 100 if quick else 2000
    P = np.ascontiguousarray(r.lower + (r.upper - r.lower) * rng.random((k, 3)))
    q, W, bd, J = np.empty(3), np.empty((3, 3)), np.empty(3), np.empty((3, 3))
    rows = list(P)

    def numpy_ik_all():
        for p in rows:
            numpy_ik_jacobian(r, p)

    out = [
        Case("linkage.ik_jacobian", lambda: _ik_loop(P, rob, q, W, bd, J), peer="numpy",
             peer_fn=numpy_ik_all, items=k, target="<= 1 us per pose"),
    ]
    h = 1e-3
    n = 20 if quick else 1000
    tau = np.full(3, 6.18)
    wext = np.zeros(3)
    ws = np.zeros(DK.WS_SIZE)
    x0 = np.concatenate([r.home_pose, [0.01, 0.0, 0.0]])

    def numpy_steps():
        x = x0.copy()
        for _ in range(n):
            x = numpy_rk4(r, x, h, tau)

    # the library's open-loop kernel (cached; what dynamics.linkage.simulate calls): n RK4
    # steps under a held force, each state recorded
    taus = np.ascontiguousarray(np.tile(tau, (n, 1)))
    states = np.empty((n + 1, 6))

    def open_loop():
        return DK.simulate_open_loop(x0.copy(), h, n, taus, wext, rob, ws, states)

    out.append(Case("linkage.rk4_step", open_loop, peer="numpy", peer_fn=numpy_steps, items=n,
                    target="one plant step of the <= 2 us closed-loop period"))
    from cdprkit.sim import prepare, run_prepared

    steps = 200 if quick else 4000
    for ctrl in ("feedback_linearization", "asmc"):
        prep = prepare({"name": "bench", "robot": "p2us3", "duration": (steps - 1) / 1000.0,
                        "control_rate": 1000.0, "plant": {"model": "rigid"},
                        "controller": {"type": ctrl},
                        "trajectory": {"type": "spiral", "amplitude": 0.04, "period": 2.0,
                                       "center": [0.0, 0.0, 0.2], "duration": 4.0}})
        out.append(Case(f"linkage.closed_loop_step_{ctrl}",
                        lambda prep=prep: run_prepared(prep), items=steps,
                        target="<= 2 us per period (plant RK4 + controller + record)"))
    try:
        import mujoco

        sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests"))
        from linkage_mujoco import linkage_mjcf
    except ImportError:  # mujoco is a test dependency only
        return out
    model = mujoco.MjModel.from_xml_string(linkage_mjcf(r, h))
    data = mujoco.MjData(model)
    data.ctrl[:] = tau

    def mj():
        mujoco.mj_resetData(model, data)
        data.ctrl[:] = tau
        for _ in range(n):
            mujoco.mj_step(model, data)

    out.append(Case("linkage.rk4_step_vs_mujoco",
                    open_loop, peer="mujoco",
                    peer_fn=mj, items=n, target="mj_step (RK4) on the MJCF twin"))
    return out
