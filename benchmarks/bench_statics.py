"""Statics of an 8-cable 6-DOF robot (IPAnema 1 geometry): tension distribution, workspace.

Peers: daqp through qpsolvers (the bounded least-distance QP a user would write) and a NumPy
closed form (``np.linalg.pinv``) for one tension distribution; a per-pose
``scipy.optimize.linprog`` feasibility test (at every vertex of the wrench box) for the
wrench-feasible workspace.
"""

from __future__ import annotations

import numpy as np
from numba import njit
from scipy.optimize import linprog

from _harness import Case
from bench_kinematics import robot_8x6
from cdprkit.kinematics import structure_matrix
from cdprkit.statics import _kernels as SK
from cdprkit.statics import evaluate_poses, gravity_wrench, icf_numpy


@njit(cache=True)
def _icf_loop(W: np.ndarray, F: np.ndarray, lo: np.ndarray, hi: np.ndarray, T: np.ndarray,
              ws: np.ndarray) -> int:
    """The simulator's use: one icf_into per step inside compiled code."""
    bad = 0
    for k in range(W.shape[0]):
        bad += SK.icf_into(W[k], F[k], lo, hi, T[k], ws) != 0
    return bad


def _poses(robot: object, N: int, seed: int = 0) -> np.ndarray:
    rng = np.random.default_rng(seed)
    lo = robot.lower.copy()  # type: ignore[attr-defined]
    hi = robot.upper.copy()  # type: ignore[attr-defined]
    lo[3:], hi[3:] = -0.1, 0.1
    return lo + rng.random((N, 6)) * (hi - lo)


def cases(quick: bool) -> list[Case]:
    import qpsolvers

    r = robot_8x6()
    lo, hi = np.array(r.t_min, float), np.array(r.t_max, float)
    q0 = np.array(r.home_pose, float)
    W = np.ascontiguousarray(structure_matrix(r, q0))
    f = np.ascontiguousarray(-gravity_wrench(r, q0))
    t = np.empty(8)
    ws = np.empty(SK.icf_workspace_size(6, 8))
    tm = 0.5 * (lo + hi)
    P = np.eye(8)

    def daqp_qp() -> object:
        return qpsolvers.solve_qp(P, -tm, A=W, b=f, lb=lo, ub=hi, solver="daqp")

    # a smooth trajectory for the in-loop case
    K = 1000
    s = np.linspace(0.0, 1.0, K)[:, None]
    Q = q0 + s * np.array([0.5, 0.3, 0.2, 0.05, -0.05, 0.1])
    Wt = np.ascontiguousarray(structure_matrix(r, Q, check_bounds=False))
    Ft = np.ascontiguousarray(-gravity_wrench(r, Q))
    Tt = np.empty((K, 8))

    def numpy_loop() -> object:
        return [icf_numpy(Wt[k], Ft[k], lo, hi) for k in range(K)]

    box = [10.0, 10.0, 10.0, 0.0, 0.0, 0.0]
    n_ws = 20_000 if quick else 400_000
    Qw = _poses(r, n_ws)
    n_lp = 10 if quick else 20
    Ql = Qw[:n_lp]
    Wl = structure_matrix(r, Ql, check_bounds=False)
    Fl = -gravity_wrench(r, Ql)
    signs = np.array(np.meshgrid(*[[-1.0, 1.0]] * 3, indexing="ij")).reshape(3, -1).T

    def linprog_ws() -> object:
        out = np.empty(n_lp, bool)
        for k in range(n_lp):
            ok = True
            for sg in signs:
                fk = Fl[k].copy()
                fk[:3] += sg * 10.0
                res = linprog(np.zeros(8), A_eq=Wl[k], b_eq=fk, bounds=list(zip(lo, hi,
                              strict=True)), method="highs")
                if res.status != 0:
                    ok = False
                    break
            out[k] = ok
        return out

    def ours_ws(Qx: np.ndarray) -> object:
        return evaluate_poses(r, Qx, "wrench-feasible", method="exact", wrench_box=box)

    return [
        Case("statics.icf_8x6_call", lambda: SK.icf_into(W, f, lo, hi, t, ws),
             "qpsolvers+daqp", daqp_qp, 1, "<= 3 us"),
        Case("statics.icf_8x6_numpy", lambda: SK.icf_into(W, f, lo, hi, t, ws),
             "numpy closed form", lambda: icf_numpy(W, f, lo, hi), 1, "<= 3 us"),
        Case("statics.icf_8x6_in_compiled_loop", lambda: _icf_loop(Wt, Ft, lo, hi, Tt, ws),
             "numpy closed form", numpy_loop, K, "<= 3 us/item"),
        Case("statics.workspace_wrench_feasible_8x6", lambda: ours_ws(Qw), "", None, n_ws,
             ">= 1e5 poses/s"),
        Case("statics.workspace_vs_linprog_8x6", lambda: ours_ws(Ql), "scipy linprog",
             linprog_ws, n_lp, ">= 1e5 poses/s"),
    ]
