"""One EKF step on seed 001's model: 12 states, 12 measurements (full-state output).

``ours``: :func:`cdprkit.estimation.thabet.ekf_step` (analytic Jacobian of the cable
wrench with a complex step of the rotational part at fixed torque,
:func:`cdprkit.dynamics.underactuated.jacobian_into`; Euler prediction, Joseph update,
allocation-free) run 1000 times in a compiled loop, target <= 5 us per step. Peers on the
same model and data: filterpy's ``ExtendedKalmanFilter`` (predict_x and F from the same
compiled model functions; the filter algebra in NumPy, one Python call per step) and a
hand-written numba EKF with ``@`` and ``np.linalg.inv`` (``benchmarks/peers/ekf_numba.py``,
compiled loop). Both peers call the same model and Jacobian functions as ours, so the ratios
measure the filter, not the model. All three are checked to agree before timing. Single
thread (numba's default for these kernels; no parallel loops).
"""

from __future__ import annotations

import numpy as np
from numba import njit

from _harness import Case
from cdprkit.dynamics import underactuated as U
from cdprkit.estimation.thabet import ekf_step, ekf_step_ws_size
from cdprkit.model import load_robot
from peers.ekf_numba import ekf_step_numpy, loop_numpy

STEPS = 1000
TE = 0.01


@njit
def _loop(N, x, P, u, Z, Te, mv, Q, R, ws, innov):
    s = 0.0
    for k in range(N):
        _st, nis = ekf_step(x, P, u, Z[k % Z.shape[0]], Te, mv, Q, R, ws, innov)
        s += nis
    return s


def setup():
    """Model, holding input, measurement sequence and filter matrices."""
    robot = load_robot("underactuated4")
    mv = U.model_vector(robot)
    u = np.zeros(4)
    x0 = np.r_[robot.home_pose, np.zeros(6)]
    U.ustar_into(x0, robot.home_pose, np.zeros(6), np.zeros(6), mv, u,
                 np.zeros(U.ustar_ws_size(4)))
    rng = np.random.default_rng(0)
    Z = x0 + 1e-3 * rng.standard_normal((64, 12))
    Q = np.diag(np.r_[np.full(6, 1e-6), np.full(6, 1e-4)])
    R = np.eye(12) * 1e-6
    P0 = np.eye(12) * 1e-3
    return mv, u, x0, Z, Q, R, P0


def _filterpy(mv, u, x0, P0, Q, R):
    from filterpy.kalman import ExtendedKalmanFilter

    f = ExtendedKalmanFilter(dim_x=12, dim_z=12)
    f.x, f.P, f.Q, f.R = x0.copy(), P0.copy(), Q, R
    scratch, out, F, H = np.zeros(1), np.zeros(12), np.zeros((12, 12)), np.eye(12)

    def predict_x(_u=0):
        U.euler_step_into(f.x, u, TE, mv, out, scratch)
        f.x = out.copy()

    f.predict_x = predict_x

    def step(z):
        U.jacobian_into(f.x, u, TE, mv, F, scratch)
        f.F = F
        f.predict()
        f.update(z, lambda s: H, lambda s: s)

    return f, step


def check_agreement() -> float:
    """Largest difference of the three EKFs' estimates and covariances over 50 steps."""
    mv, u, x0, Z, Q, R, P0 = setup()
    x, P = x0.copy(), P0.copy()
    ws, innov = np.zeros(ekf_step_ws_size(12)), np.zeros(12)
    f, fstep = _filterpy(mv, u, x0, P0, Q, R)
    xn, Pn = x0.copy(), P0.copy()
    worst = 0.0
    for k in range(50):
        ekf_step(x, P, u, Z[k], TE, mv, Q, R, ws, innov)
        fstep(Z[k])
        xn, Pn = ekf_step_numpy(xn, Pn, u, Z[k], TE, mv, Q, R)
        worst = max(worst, np.abs(x - f.x).max(), np.abs(P - f.P).max(),
                    np.abs(x - xn).max(), np.abs(P - Pn).max())
    return float(worst)


def cases(quick: bool) -> list[Case]:
    err = check_agreement()
    if not err < 1e-10:
        raise AssertionError(f"the EKF peers disagree with cdprkit by {err:g}")
    mv, u, x0, Z, Q, R, P0 = setup()
    x, P = x0.copy(), P0.copy()
    ws, innov = np.zeros(ekf_step_ws_size(12)), np.zeros(12)
    f, fstep = _filterpy(mv, u, x0, P0, Q, R)
    n_fp = 50 if quick else 200

    def ours():
        x[:] = x0
        P[:] = P0
        return _loop(STEPS, x, P, u, Z, TE, mv, Q, R, ws, innov)

    def numba_peer():
        return loop_numpy(STEPS, x0.copy(), P0.copy(), u, Z, TE, mv, Q, R)

    def filterpy_peer():
        f.x, f.P = x0.copy(), P0.copy()
        for k in range(n_fp):
            fstep(Z[k % Z.shape[0]])

    return [
        Case("estimation.ekf_step_12x12", ours, "hand-written numba EKF (np.linalg.inv)",
             numba_peer, items=STEPS, target="<= 5 us per step"),
        Case("estimation.ekf_step_12x12_vs_filterpy", ours, "filterpy ExtendedKalmanFilter",
             lambda: [filterpy_peer() for _ in range(STEPS // n_fp)], items=STEPS,
             target="<= 5 us per step"),
    ]
