"""Estimation cores: EKF and UKF against filterpy, the sliding-mode observer on a textbook
system, NEES consistency on a linear system, and seed 001's under-actuated model."""

from __future__ import annotations

import numpy as np
import pytest
from scipy.stats import chi2

from cdprkit.control.base import pack_robot
from cdprkit.dynamics import underactuated as U
from cdprkit.dynamics._kernels import (
    forward_accel_into,
    plant_ws_size,
    twist_acc_from_pose_into,
    twist_from_pose_rate,
)
from cdprkit.errors import ConfigError
from cdprkit.estimation import kalman as KF
from cdprkit.estimation import sodtsm as SM
from cdprkit.model import load_robot

TE = 0.01


@pytest.fixture(scope="module")
def seed_model():
    r = load_robot("underactuated4")
    mv = U.model_vector(r)
    u = np.zeros(4)
    x0 = np.r_[r.home_pose, np.zeros(6)]
    assert U.ustar_into(x0, r.home_pose, np.zeros(6), np.zeros(6), mv, u,
                        np.zeros(U.ustar_ws_size(4)))
    return r, mv, u  # u: the static holding tensions at home


def _seed_data(mv, u, steps, seed, n_out):
    """A true trajectory of the seed model (held at home, kicked) and noisy outputs."""
    rng = np.random.default_rng(seed)
    x = np.r_[2.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.02, -0.01, 0.01, 0.05, -0.04, 0.03]
    xs, zs = [], []
    nxt = np.zeros(12)
    for _ in range(steps):
        U.euler_step_into(x, u, TE, mv, nxt, np.zeros(1))
        x = nxt.copy()
        xs.append(x)
        zs.append(x[:n_out] + 1e-3 * rng.standard_normal(n_out))
    return np.array(xs), np.array(zs)


def test_seed_model_equals_newton_euler_kernels(seed_model) -> None:
    r, mv, _ = seed_model
    rob = pack_robot(r)
    rng = np.random.default_rng(3)
    for _ in range(20):
        q = r.home_pose + np.r_[rng.uniform(-0.3, 0.3, 3), rng.uniform(-0.6, 0.6, 3)]
        v = rng.uniform(-1, 1, 6)
        t = rng.uniform(10, 300, 4)
        a = np.zeros(6)
        U.accel_into(q, v, t, mv, a, np.zeros(1))
        nu, nu2, nud, acc = np.zeros(6), np.zeros(6), np.zeros(6), np.zeros(6)
        twist_from_pose_rate(3, q, v, nu)
        forward_accel_into(rob, q, nu, t, np.zeros(6), acc, np.zeros(plant_ws_size(6, 4)))
        twist_acc_from_pose_into(3, q, v, a, nu2, nud)  # nu_dot of our pose acceleration
        np.testing.assert_allclose(nud, acc, rtol=1e-11, atol=1e-9)


def test_seed_jacobian_matches_central_differences(seed_model) -> None:
    _, mv, _ = seed_model
    x = np.r_[2.05, 1.02, 0.97, 0.1, 0.2, -0.15, 0.1, -0.2, 0.3, 0.5, -0.4, 0.2]
    u = np.array([120.0, 130.0, 110.0, 125.0])
    F = np.zeros((12, 12))
    U.jacobian_into(x, u, TE, mv, F, np.zeros(1))
    Fn = np.zeros((12, 12))
    h = 1e-6
    for j in range(12):
        a, b = x.copy(), x.copy()
        a[j] += h
        b[j] -= h
        oa, ob = np.zeros(12), np.zeros(12)
        U.euler_step_into(a, u, TE, mv, oa, np.zeros(1))
        U.euler_step_into(b, u, TE, mv, ob, np.zeros(1))
        Fn[:, j] = (oa - ob) / (2 * h)
    np.testing.assert_allclose(F, Fn, atol=1e-8)
    assert np.abs(F[6:, :6]).max() > 0.1  # the dynamics rows are not trivial


def test_analytic_seed_jacobian_equals_the_complex_step_of_the_whole_model(seed_model) -> None:
    """The analytic cable-wrench Jacobian (``jacobian_into``) against the complex step of the
    whole acceleration (exact to rounding) over random states, tensions and poses."""
    r, mv, _ = seed_model
    rng = np.random.default_rng(4)
    for _ in range(40):
        x = np.r_[r.home_pose + rng.normal(0, [0.1] * 3 + [0.4] * 3), rng.normal(0, 1, 6)]
        u = rng.uniform(5.0, 200.0, 4)
        F, Fc = np.zeros((12, 12)), np.zeros((12, 12))
        U.jacobian_into(x, u, TE, mv, F, np.zeros(1))
        U.jacobian_complex_step_into(x, u, TE, mv, Fc, np.zeros(1))
        np.testing.assert_allclose(F, Fc, rtol=0, atol=1e-13 * np.abs(Fc).max())
        assert np.abs(F[9:, 9:] - np.eye(3)).max() > 0  # the rate partials are not trivial


def test_ustar_holds_the_symmetric_home_pose(seed_model) -> None:
    r, mv, u = seed_model
    a = np.zeros(6)
    U.accel_into(r.home_pose, np.zeros(6), u, mv, a, np.zeros(1))
    np.testing.assert_allclose(a, 0.0, atol=1e-9)
    np.testing.assert_allclose(u, u[0])  # symmetric robot: equal tensions
    assert u[0] * 4 * r.anchors[0, 2] > r.weight  # all four cables carry the weight


def test_model_vector_refuses_a_planar_robot() -> None:
    with pytest.raises(ConfigError, match="6-DOF"):
        U.model_vector(load_robot("planar4"))


@pytest.mark.parametrize("n_out", [6, 12])
def test_ekf_equals_filterpy_on_the_seed_model(seed_model, n_out) -> None:
    from filterpy.kalman import ExtendedKalmanFilter

    _, mv, u = seed_model
    xs, zs = _seed_data(mv, u, 150, 1, n_out)
    N, M = 12, n_out
    H = np.eye(M, N)
    Q = np.diag(np.r_[np.full(6, 1e-6), np.full(6, 1e-4)])
    R = np.eye(M) * 1e-6
    x = xs[0] + 0.01
    P = np.eye(N) * 1e-2
    ref = ExtendedKalmanFilter(dim_x=N, dim_z=M)
    ref.x, ref.P, ref.Q, ref.R = x.copy(), P.copy(), Q, R

    def predict_x(_u=0):
        out = np.zeros(12)
        U.euler_step_into(ref.x, u, TE, mv, out, np.zeros(1))
        ref.x = out

    ref.predict_x = predict_x
    ws = np.zeros(KF.ekf_ws_size(N, M))
    F, xn, hx, innov = np.zeros((N, N)), np.zeros(N), np.zeros(M), np.zeros(M)
    for z in zs[1:]:
        U.jacobian_into(x, u, TE, mv, F, ws)
        U.euler_step_into(x, u, TE, mv, xn, ws)
        x[:] = xn
        KF.ekf_predict(P, F, Q, ws)
        hx[:] = x[:M]
        status, nis = KF.ekf_update(x, P, z, hx, H, R, ws, innov)
        assert status == KF.OK
        ref.F = F.copy()
        U.jacobian_into(ref.x, u, TE, mv, ref.F, ws)
        ref.predict()
        ref.update(z, lambda s: H, lambda s: s[:M])
        np.testing.assert_allclose(x, ref.x, rtol=0, atol=1e-10)
        np.testing.assert_allclose(P, ref.P, rtol=0, atol=1e-10)
        np.testing.assert_allclose(innov, ref.y, rtol=0, atol=1e-10)
        assert nis == pytest.approx(float(ref.y @ np.linalg.solve(ref.S, ref.y)), rel=1e-9)


def test_ukf_equals_filterpy_on_the_seed_model(seed_model) -> None:
    from filterpy.kalman import MerweScaledSigmaPoints, UnscentedKalmanFilter

    _, mv, u = seed_model
    xs, zs = _seed_data(mv, u, 80, 2, 6)
    N, M = 12, 6
    alpha, beta, kappa = 0.5, 2.0, 0.0
    lam, Wm, Wc = KF.merwe_weights(N, alpha, beta, kappa)
    Q = np.diag(np.r_[np.full(6, 1e-6), np.full(6, 1e-4)])
    R = np.eye(M) * 1e-6
    x = xs[0] + 0.01
    P = np.eye(N) * 1e-3

    def fx(s, dt):
        out = np.zeros(12)
        U.euler_step_into(s, u, dt, mv, out, np.zeros(1))
        return out

    pts = MerweScaledSigmaPoints(N, alpha=alpha, beta=beta, kappa=kappa)
    np.testing.assert_allclose(Wm, pts.Wm, rtol=1e-14)
    np.testing.assert_allclose(Wc, pts.Wc, rtol=1e-14)
    ref = UnscentedKalmanFilter(dim_x=N, dim_z=M, dt=TE, hx=lambda s: s[:M].copy(), fx=fx,
                                points=pts)
    ref.x, ref.P, ref.Q, ref.R = x.copy(), P.copy(), Q, R
    ws = np.zeros(KF.ukf_ws_size(N, M, 1, 1))
    innov = np.zeros(M)
    for z in zs[1:]:
        assert KF.ukf_predict(U.euler_step_into, x, P, u, TE, mv, Q, Wm, Wc, lam, ws) == KF.OK
        status, _ = KF.ukf_update(U.pose_output_into, x, P, z, mv, R, Wm, Wc, lam, ws, innov)
        assert status == KF.OK
        ref.predict()
        ref.update(z)
        np.testing.assert_allclose(x, ref.x, rtol=0, atol=1e-10)
        np.testing.assert_allclose(P, ref.P, rtol=0, atol=1e-10)


def test_ekf_update_refuses_a_non_pd_innovation_covariance() -> None:
    x, P = np.zeros(2), np.zeros((2, 2))
    H, R = np.eye(2), -np.eye(2)
    status, nis = KF.ekf_update(x, P, np.ones(2), np.zeros(2), H, R,
                                np.zeros(KF.ekf_ws_size(2, 2)), np.zeros(2))
    assert status == KF.S_NOT_PD and np.isnan(nis)


def _cv_runs(q_scale: float, runs: int = 60, steps: int = 80, seed: int = 7):
    """Linear constant-velocity target, position measured: NEES and NIS per step (runs, K)."""
    dt = 0.1
    F = np.array([[1.0, dt], [0.0, 1.0]])
    q = 0.5
    Q = q * np.array([[dt**3 / 3, dt**2 / 2], [dt**2 / 2, dt]])
    R = np.array([[0.04]])
    H = np.array([[1.0, 0.0]])
    rng = np.random.default_rng(seed)
    Lq = np.linalg.cholesky(Q)
    nees = np.zeros((runs, steps))
    nis = np.zeros((runs, steps))
    ws = np.zeros(KF.ekf_ws_size(2, 1))
    innov = np.zeros(1)
    Qf = Q * q_scale
    for r in range(runs):
        xt = np.array([0.0, 1.0])
        P = np.diag([1.0, 1.0])
        x = xt + np.linalg.cholesky(P) @ rng.standard_normal(2)
        for k in range(steps):
            xt = F @ xt + Lq @ rng.standard_normal(2)
            z = H @ xt + np.sqrt(R[0, 0]) * rng.standard_normal(1)
            x = F @ x
            KF.ekf_predict(P, F, Qf, ws)
            st, nis[r, k] = KF.ekf_update(x, P, z, H @ x, H, R, ws, innov)
            assert st == KF.OK
            e = xt - x
            nees[r, k] = e @ np.linalg.solve(P, e)
    return nees, nis


def test_nees_within_chi_square_bounds_on_a_linear_system() -> None:
    runs, N = 60, 2
    lo, hi = chi2.ppf([0.025, 0.975], N * runs) / runs
    nees, nis = _cv_runs(1.0, runs)
    inside = np.mean((nees.mean(0) >= lo) & (nees.mean(0) <= hi))
    assert inside >= 0.9, inside
    lo1, hi1 = chi2.ppf([0.025, 0.975], runs) / runs
    assert np.mean((nis.mean(0) >= lo1) & (nis.mean(0) <= hi1)) >= 0.9
    # a filter that under-states its process noise 100 times is caught by the same test
    bad, _ = _cv_runs(0.01, runs)
    assert np.mean((bad.mean(0) >= lo) & (bad.mean(0) <= hi)) < 0.5


def test_davila_gains_satisfy_the_theorem() -> None:
    lam, alpha = SM.davila_gains(2.0, 1.5, 0.5)
    assert alpha > 2.0
    assert lam > np.sqrt(2 / (alpha - 2.0)) * (alpha + 2.0) * 1.5 / 0.5
    with pytest.raises(ValueError):
        SM.davila_gains(2.0, 0.9)


def _osc_acc(q, v, u, mp, a, ws):
    a[0] = -q[0]


def _observe_oscillator(te: float) -> tuple[np.ndarray, np.ndarray]:
    from numba import njit

    acc = njit(_osc_acc)
    lam, alpha = SM.davila_gains(0.5)
    xh = np.array([0.0, 2.0])
    t = np.arange(0, 10, te)
    q = 7 / 6 * np.cos(t) - np.cos(2 * t) / 6
    v = -7 / 6 * np.sin(t) + np.sin(2 * t) / 3
    err = np.zeros((t.size, 2))
    ws = np.zeros(2)
    for k in range(t.size):
        err[k] = (q[k] - xh[0], v[k] - xh[1])
        st = SM.sodtsm_update(acc, xh, q[k:k + 1], np.zeros(1), te, np.array([lam]),
                              np.array([alpha]), np.zeros(1), ws)
        assert st == KF.OK
    return t, err


def test_sodtsm_converges_on_a_perturbed_oscillator() -> None:
    """``q'' = -q + w(t)`` with ``w = 0.5 cos 2t`` unknown to the observer (gains for
    ``f+ = 0.5``); the exact solution from ``q(0) = 1, q'(0) = 0`` is
    ``q = 7/6 cos t - cos(2t)/6``. The error vanishes up to the Euler accuracy
    (position O(Te^2), velocity O(Te))."""
    t1, e1 = _observe_oscillator(1e-3)
    t2, e2 = _observe_oscillator(2e-4)
    assert abs(e1[0, 1]) == pytest.approx(2.0)
    late1, late2 = t1 > 5.0, t2 > 5.0
    v1, v2 = np.abs(e1[late1, 1]).max(), np.abs(e2[late2, 1]).max()
    assert v1 < 0.05 and np.abs(e1[late1, 0]).max() < 1e-4
    assert 3.5 < v1 / v2 < 7.0  # five times smaller step, about five times smaller error
