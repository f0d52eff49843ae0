"""One compiled controller step: sliding mode (seed 000) + tension distribution, 8 cables.

Robot: library ``larm8`` (spatial point platform, 8 cables, the winch model of seed 000).
``ours`` runs the numba step ``smc_step`` 1000 times inside a compiled loop (the way the
simulator calls it, so the Python call overhead is not counted); the peer is the same step
written in plain NumPy (IK, structure matrix, model, closed-form tension distribution with
clamping, drum terms), called from Python once per step, what one writes without cdprkit.
"""

from __future__ import annotations

import numpy as np
from numba import njit

from _harness import Case
from cdprkit.control import build_controller, meas_offsets, meas_size, pack_robot
from cdprkit.control.smc import smc_step
from cdprkit.model import load_robot

STEPS = 1000


@njit  # not cached: numba's disk cache mishandles dispatcher arguments (a stale index
# entry after the step is recompiled raises on save)
def _loop(step, N, meas, ref, params, state, rob, ws, out):
    for k in range(N):
        step(k * 1e-3, 1e-3, meas, ref, params, state, rob, ws, out)
    return out[0]


def numpy_smc_step(meas: np.ndarray, ref: np.ndarray, A: np.ndarray, B: np.ndarray,
                   g: dict[str, float | np.ndarray]) -> np.ndarray:
    """Plain NumPy twin of ``smc_step`` for a spatial point platform (winch model on)."""
    n = 3
    m = A.shape[0]
    q, qd = meas[:n], meas[n:2 * n]
    e, ed = q - ref[:n], qd - ref[n:2 * n]
    s = g["c1"] * e + g["c2"] * ed
    sd = -g["k"] * s - g["q"] * np.sign(s)
    a = ref[2 * n:] + (sd - g["c1"] * ed) / g["c2"]
    c = A - (q + B)
    L = np.linalg.norm(c, axis=1)
    U = c / L[:, None]
    W = U.T
    f = g["mass"] * a - g["mass"] * g["gravity"]
    tmin, tmax = g["tmin"], g["tmax"]
    tm = 0.5 * (tmin + tmax)
    free = np.ones(m, bool)
    t = tm.copy()
    fr = f.copy()
    for _ in range(m - n + 1):
        Wf = W[:, free]
        t[free] = tm[free] + Wf.T @ np.linalg.solve(Wf @ Wf.T, fr - Wf @ tm[free])
        viol = np.where(free, np.maximum(tmin - t, t - tmax), 0.0)
        i = int(np.argmax(viol))
        if viol[i] <= 0 or free.sum() <= n:
            break
        t[i] = tmin[i] if t[i] < tmin[i] else tmax[i]
        free[i] = False
        fr = fr - W[:, i] * t[i]
    ld = -(W.T @ qd)
    lvp = (qd @ qd - (U @ qd) ** 2) / L
    dj, dc = g["J"] / g["r"] ** 2, g["C"] / g["r"] ** 2
    return t + dj * (W.T @ a - lvp) - dc * ld


def cases(quick: bool) -> list[Case]:
    robot = load_robot("larm8")
    n, m = robot.n_dof, robot.n_cables
    ctrl = build_controller({"type": "smc"}, robot)
    rob = pack_robot(robot)
    off = meas_offsets(n, m)
    meas = np.zeros(meas_size(n, m))
    q = np.array([0.03, -0.02, 0.01])
    meas[off["pose"]] = q
    meas[off["pose_rate"]] = [0.1, 0.05, -0.02]
    ref = np.concatenate([q + 1e-3, [0.12, 0.04, 0.0], [0.5, -0.3, 0.1]])
    state = ctrl.initial_state(meas, ref)
    ws = np.zeros(ctrl.workspace_size)
    out = np.zeros(m + len(ctrl.aux_names))
    params = ctrl.params

    def ours() -> None:
        _loop(smc_step, STEPS, meas, ref, params, state, rob, ws, out)

    A = np.ascontiguousarray(robot.anchors)
    B = np.ascontiguousarray(robot.attachments)
    g = {"c1": 55000.0, "c2": 150.0, "k": 150.0, "q": 100.0, "mass": robot.mass,
         "gravity": np.asarray(robot.gravity), "tmin": np.asarray(robot.t_min, float),
         "tmax": np.asarray(robot.t_max, float), "J": np.asarray(robot.winch_inertia),
         "C": np.asarray(robot.winch_damping), "r": np.asarray(robot.drum_radius)}

    def peer() -> None:
        for _ in range(STEPS):
            numpy_smc_step(meas, ref, A, B, g)

    return [Case("control.smc_step_8_cables", ours, peer="numpy", peer_fn=peer, items=STEPS,
                 target="<= 3 us per step")]
