"""The loop estimators (ekf, ukf, sodtsm): contract, oracles, bad input."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.errors import ConfigError
from cdprkit.estimation import _loopmodel as LM
from cdprkit.estimation.base import build_estimator
from cdprkit.layouts import MEAS, MEAS_LENGTHS, at
from cdprkit.model import load_robot
from cdprkit.model.packing import pack_robot

DT = 0.01


def _meas(robot, q, qd):
    n, m = robot.n_dof, robot.n_cables
    meas = np.full(MEAS.size(n, m), np.nan)
    meas[:n] = q
    meas[n:2 * n] = qd
    from cdprkit.kinematics import ik

    ol = at(MEAS_LENGTHS, n, m)
    meas[ol:ol + m] = ik(robot, q).lengths
    return meas


def _run(est, robot, Q, Qd, noise, seed=0):
    rng = np.random.default_rng(seed)
    n = robot.n_dof
    metas = [_meas(robot, q, qd) for q, qd in zip(Q, Qd, strict=True)]
    for mm in metas:
        mm[:n] += noise * rng.standard_normal(n)
        ol = at(MEAS_LENGTHS, n, robot.n_cables)
        mm[ol:ol + robot.n_cables] += noise * rng.standard_normal(robot.n_cables)
    state = est.initial_state(metas[0], np.zeros(3 * n))
    ws = np.zeros(est.workspace_size)
    out = np.zeros_like(metas[0])
    rob = pack_robot(robot)
    outs = []
    for k, mm in enumerate(metas):
        est.step(k * DT, DT, mm, np.zeros(robot.n_cables), est.params, state, rob, ws, out)
        outs.append(out.copy())
    return np.array(outs), state


def _traj(robot, K=300):
    t = np.arange(K) * DT
    n = robot.n_dof
    amp = np.r_[0.05 * np.ones(min(n, 3)), 0.05 * np.ones(max(n - 3, 0))][:n]
    Q = robot.home_pose + amp * np.sin(t)[:, None]
    Qd = amp * np.cos(t)[:, None]
    return Q, Qd


@pytest.mark.parametrize("kind", ["ekf", "ukf"])
def test_kalman_loop_step_equals_filterpy_on_pose(kind) -> None:
    from filterpy.kalman import KalmanFilter

    robot = load_robot("planar4")
    n = robot.n_dof
    est = build_estimator({"kind": kind, "measure": ["pose"], "accel_std": 0.5,
                           "meas_std": {"pose": 2e-3}, "p0_std": 0.05}, robot)
    assert est.needs == ("pose",)
    Q, Qd = _traj(robot, 100)
    outs, _state = _run(est, robot, Q, Qd, 2e-3)
    kf = KalmanFilter(dim_x=2 * n, dim_z=n)
    F = np.zeros((2 * n, 2 * n))
    Qm = np.zeros_like(F)
    LM.cv_matrices(DT, est.params, F, Qm)
    kf.F, kf.Q, kf.H, kf.R = F, Qm, np.eye(n, 2 * n), np.eye(n) * 4e-6
    rng = np.random.default_rng(0)  # the noise stream of _run: n pose, then m lengths
    zs = []
    for q, qd in zip(Q, Qd, strict=True):
        zs.append(_meas(robot, q, qd)[:n] + 2e-3 * rng.standard_normal(n))
        rng.standard_normal(robot.n_cables)
    kf.x = np.r_[zs[0], Qd[0]]
    kf.P = np.eye(2 * n) * 0.05**2
    for k, z in enumerate(zs):
        kf.predict()
        kf.update(z)
        np.testing.assert_allclose(outs[k, :n], kf.x[:n], atol=1e-10)
        np.testing.assert_allclose(outs[k, n:2 * n], kf.x[n:], atol=1e-10)


LIBRARY = ["planar4", "larm8", "rehab1r2t", "arascam", "underactuated4", "ipanema1", "cogiro",
           "kntu_planar"]


@pytest.mark.parametrize("name", LIBRARY)
def test_length_jacobian_matches_finite_differences(name) -> None:
    robot = load_robot(name)
    est = build_estimator({"kind": "ekf", "measure": ["lengths"]}, robot)
    n, m = robot.n_dof, robot.n_cables
    span = np.asarray(robot.upper) - np.asarray(robot.lower)
    x = np.r_[robot.home_pose + 0.05 * span * np.sin(np.arange(1, n + 1)), np.zeros(n)]
    ws = np.zeros(LM.h_ws_size(n, m))
    H = np.zeros((m, 2 * n))
    LM.H_into(x, est.params, H, ws)
    Hn = np.zeros_like(H)
    for j in range(2 * n):
        a, b = x.copy(), x.copy()
        a[j] += 1e-6
        b[j] -= 1e-6
        za, zb = np.zeros(m), np.zeros(m)
        LM.h_into(a, est.params, za, ws)
        LM.h_into(b, est.params, zb, ws)
        Hn[:, j] = (za - zb) / 2e-6
    np.testing.assert_allclose(H, Hn, atol=1e-7 * max(1.0, np.abs(Hn).max()))


@pytest.mark.parametrize("kind,robot_name,measure", [
    ("ekf", "ipanema1", ["lengths"]), ("ukf", "ipanema1", ["lengths"]),
    ("ekf", "planar4", ["pose", "pose_rate"]), ("sodtsm", "planar4", None)])
def test_loop_estimators_track_a_moving_platform(kind, robot_name, measure) -> None:
    robot = load_robot(robot_name)
    n = robot.n_dof
    cfg = {"kind": kind}
    if kind == "sodtsm":
        # |q_ddot| <= 0.05 here; alpha = 1, p = 0.1 keep lam dt small: the Euler observer
        # chatters inside |e| < (lam dt / 2)^2 (docs/estimation.md)
        cfg.update(accel_bound=0.05, alpha_margin=20.0, p=0.1)
    else:
        cfg.update(measure=measure, accel_std=0.5, meas_std={f: 1e-4 for f in measure},
                   p0_std=0.05)
    est = build_estimator(cfg, robot)
    Q, Qd = _traj(robot, 400)
    outs, _ = _run(est, robot, Q, Qd, 1e-4)
    late = slice(300, 400)
    assert np.abs(outs[late, :n] - Q[late]).max() < 5e-3  # lengths: angles to ~ noise / 6 cm
    assert np.sqrt(np.mean((outs[late, n:2 * n] - Qd[late]) ** 2)) < 0.05
    assert np.all(np.isfinite(outs[:, 2 * n:3 * n]))  # twist written


def test_bad_input_names_the_field() -> None:
    robot = load_robot("planar4")
    with pytest.raises(ConfigError, match="accel_std"):
        build_estimator({"kind": "ekf", "accel_std": [1.0, -1.0]}, robot)
    with pytest.raises(ConfigError, match=r"meas_cov.*positive definite"):
        build_estimator({"kind": "ekf", "meas_cov": [[1.0, 2.0], [2.0, 1.0]]}, robot)
    with pytest.raises(ConfigError, match=r"meas_cov.*2 x 2"):
        build_estimator({"kind": "ekf", "meas_cov": [[1.0]]}, robot)
    with pytest.raises(ConfigError, match=r"meas_std.*lengths"):
        build_estimator({"kind": "ekf", "meas_std": {"lengths": 1e-3}}, robot)
    with pytest.raises(ConfigError, match="measure"):
        build_estimator({"kind": "ukf", "measure": ["tensions"]}, robot)
    est = build_estimator({"kind": "ekf", "x0": [0.0, 0.0, 0.0]}, robot)
    with pytest.raises(ConfigError, match=r"estimator.x0: expected 4 values"):
        est.initial_state(np.zeros(MEAS.size(2, 4)), np.zeros(6))
    st = build_estimator({"kind": "sodtsm", "x0": [1.0]}, robot)
    with pytest.raises(ConfigError, match=r"estimator.x0"):
        st.initial_state(np.zeros(MEAS.size(2, 4)), np.zeros(6))


def test_lost_positive_definiteness_gives_nan_and_a_status() -> None:
    robot = load_robot("planar4")
    n = robot.n_dof
    est = build_estimator({"kind": "ekf", "p0_std": 0.01}, robot)
    meas = _meas(robot, robot.home_pose, np.zeros(n))
    state = est.initial_state(meas, np.zeros(3 * n))
    N = 2 * n
    state[N:N + N * N] = -np.eye(N).ravel()  # a broken covariance
    out = np.zeros_like(meas)
    est.step(0.0, DT, meas, np.zeros(4), est.params, state, pack_robot(robot),
             np.zeros(est.workspace_size), out)
    assert np.all(np.isnan(out[:2 * n]))
    assert est.status_code(state) != 0  # status code kept in the state
