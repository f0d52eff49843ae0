"""Seed 001's scenario options in the loop (sinusoidal sensor noise, state disturbance), the
estimator status hook (its own stop reason) and the estimator aux columns (NIS, innovation)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdprkit.control.base import build_controller, meas_size
from cdprkit.dynamics.underactuated import sinusoid_noise
from cdprkit.errors import ConfigError
from cdprkit.estimation.base import build_estimator
from cdprkit.estimation.offline import estimate_recorded
from cdprkit.layouts import EST_AUX, MEAS, NOISE_TONES, STOP_REASONS, StopReason
from cdprkit.model import load_robot
from cdprkit.model.packing import pack_robot
from cdprkit.sim.loop import prepare, simulate

BASE = {"robot": "planar4", "duration": 0.2, "control_rate": 500.0,
        "plant": {"model": "rigid", "integrator": "rk4"},
        "controller": {"type": "cartesian_pd", "kp": 900.0, "kd": 60.0},
        "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0}, "seed": 3}
SINES = {"kind": "sinusoids", "band": [10.0, 140.0], "amplitude": 0.03, "relative": True}


def _recording_controller():
    """The planar4 PD controller as a Python object that keeps every measurement it reads."""
    ctrl = build_controller(BASE["controller"], load_robot("planar4"))
    seen: list[np.ndarray] = []
    py = type(ctrl).step.py_func

    def step(t, dt, meas, ref, params, state, rob, ws, out):
        seen.append(meas.copy())
        py(t, dt, meas, ref, params, state, rob, ws, out)

    class PyCtrl:
        kind = ctrl.kind
        params = ctrl.params
        workspace_size = ctrl.workspace_size
        aux_names = ctrl.aux_names
        initial_state = ctrl.initial_state

    PyCtrl.step = staticmethod(step)
    return PyCtrl(), seen


def _truth(run, robot):
    """The true pose and cable lengths of every recorded row (what the sensors see)."""
    q = np.stack([run[d] for d in robot.dof_names], axis=1)
    L = np.stack([run[f"length_{c}"] for c in robot.cable_names], axis=1)
    return q, L


@pytest.mark.parametrize("relative", [True, False])
def test_the_loops_sinusoidal_noise_is_the_pure_functions(relative) -> None:
    robot = load_robot("planar4")
    n, m = robot.n_dof, robot.n_cables
    amp = 0.03 if relative else 1e-3
    sc = {**BASE, "sensors": {"noise": {**SINES, "amplitude": amp, "relative": relative},
                              "seed": 11}}
    ctrl, seen = _recording_controller()
    run = simulate(sc, controller=ctrl)
    assert run.termination["completed"]
    meas = np.array(seen)
    K = len(run)
    s = sinusoid_noise(K, meas_size(n, m), 1.0 / sc["control_rate"], (10.0, 140.0),
                       NOISE_TONES, seed=11)
    q, L = _truth(run, robot)
    ol = MEAS.offset("lengths", n, m)
    if relative:
        want_q, want_L = q * (1 + amp * s[:, :n]), L * (1 + amp * s[:, ol:ol + m])
    else:
        want_q, want_L = q + amp * s[:, :n], L + amp * s[:, ol:ol + m]
    np.testing.assert_allclose(meas[:, :n], want_q, rtol=1e-13, atol=1e-15)
    np.testing.assert_allclose(meas[:, ol:ol + m], want_L, rtol=1e-13, atol=1e-15)
    assert np.abs(meas[:, :n] - q).max() > 0.1 * amp * (np.abs(q).max() if relative else 1)
    # another seed, other tones
    ctrl2, seen2 = _recording_controller()
    simulate({**sc, "sensors": {**sc["sensors"], "seed": 12}}, controller=ctrl2)
    assert not np.allclose(np.array(seen2)[:, :n], meas[:, :n])


def test_the_sinusoidal_noise_only_on_the_fields_named_and_with_gaussian_off() -> None:
    robot = load_robot("planar4")
    n, m = robot.n_dof, robot.n_cables
    ctrl, seen = _recording_controller()
    run = simulate({**BASE, "sensors": {"noise": {**SINES, "fields": ["lengths"]}}},
                   controller=ctrl)
    meas = np.array(seen)
    q, L = _truth(run, robot)
    ol = MEAS.offset("lengths", n, m)
    np.testing.assert_array_equal(meas[:, :n], q)  # the pose is exact
    assert not np.allclose(meas[:, ol:ol + m], L, rtol=1e-4, atol=0)


def test_bad_noise_and_disturbance_sections_name_the_field() -> None:
    cases = [({"sensors": {"noise": {"kind": "sinusoids"}}}, "sensors.noise.amplitude"),
             ({"sensors": {"noise": {**SINES, "band": [50.0, 10.0]}}}, "sensors.noise.band"),
             ({"sensors": {"noise": {**SINES, "pose": 1e-3}}}, "sensors.noise.pose"),
             ({"sensors": {"noise": {"band": [1.0, 2.0]}}}, "sensors.noise.band"),
             ({"sensors": {"noise": {"kind": "pink"}}}, "sensors.noise.kind"),
             ({"disturbance": {"kind": "state"}}, "disturbance.lambda"),
             ({"disturbance": {"lambda": 1.0}}, "disturbance.lambda"),
             ({"disturbance": {"kind": "state", "lambda": 1.0, "wrench": [1.0, 0.0]}},
              "disturbance.wrench"),
             ({"disturbance": {"kind": "state", "lambda": [1.0, 2.0, 3.0]}},
              "disturbance.lambda: expected one number or 4 values")]
    for extra, where in cases:
        with pytest.raises(ConfigError, match=where.replace(".", r"\.")):
            prepare({**BASE, **extra})


def test_the_state_disturbance_enters_as_documented() -> None:
    """``x_{k+1} = x(t_k + dt) + dt tau_d`` on [pose, twist]: the first period (same state,
    same measurement, same command) differs by exactly ``dt lambda``; with a PD controller
    the pose then settles off the reference in the direction of lambda."""
    dt = 1.0 / BASE["control_rate"]
    lam = np.array([0.4, -0.2, 1.5, 3.0])
    a = simulate(BASE)
    b = simulate({**BASE, "disturbance": {"kind": "state", "lambda": lam.tolist()}})
    c = simulate({**BASE, "disturbance": {"kind": "state", "lambda": 0.7}})
    cols = ["x", "y", "v_x", "v_y"]
    for run, tau in ((b, lam), (c, np.full(4, 0.7))):
        d1 = np.array([run[k][1] - a[k][1] for k in cols])
        np.testing.assert_allclose(d1, dt * tau, rtol=1e-9, atol=1e-15)
        np.testing.assert_array_equal([run[k][0] for k in cols], [a[k][0] for k in cols])
    # steady offset: the PD loop's q = q_ref + (dt lambda_q ...) > 0 for lambda > 0
    late = slice(len(c) // 2, None)
    assert np.mean(c["x"][late] - a["x"][late]) > 0
    assert np.mean(c["y"][late] - a["y"][late]) > 0
    # the compiled and the Python loop agree with the disturbance, the noise and an EKF
    sc = {**BASE, "disturbance": {"kind": "state", "lambda": 0.7},
          "sensors": {"noise": SINES}, "estimator": {"kind": "ekf"}}
    np.testing.assert_array_equal(simulate(sc).data, simulate(sc, compiled=False).data)


@pytest.mark.parametrize("est", [{"kind": "alpha_beta"}, {"kind": "ekf"}, {"kind": "ukf"},
                                 {"kind": "sodtsm", "accel_bound": 1.0}])
def test_every_estimator_runs_with_the_new_options(est) -> None:
    sc = {**BASE, "duration": 0.1, "disturbance": {"kind": "state", "lambda": 0.5},
          "sensors": {"noise": SINES}, "estimator": est}
    run = simulate(sc, compiled=False)  # the Python loop: no compile per estimator
    assert run.termination["completed"], run.termination
    has_aux = est["kind"] != "alpha_beta"
    assert ("nis" in run.columns) == has_aux and ("innovation_norm" in run.columns) == has_aux
    if has_aux:
        assert np.all(np.isfinite(run["innovation_norm"][1:]))
        assert np.all(run["innovation_norm"][1:] > 0)  # the noise is seen


def test_a_covariance_losing_positive_definiteness_has_its_own_stop_reason() -> None:
    # accel_std = 1e160 passes validation, but Q ~ s^2 dt overflows at the first prediction:
    # the update finds no Cholesky factor, the step writes NaN, the loop stops at k = 0 and
    # the status hook names the reason
    sc = {**BASE, "estimator": {"kind": "ekf", "accel_std": 1e160}}
    for run in (simulate(sc), simulate(sc, compiled=False)):
        term = run.termination
        assert not term["completed"] and term["time"] == 0.0 and len(run) == 0
        assert term["reason"] == STOP_REASONS[StopReason.COVARIANCE_NOT_PD]
        assert term["message"] == ("estimator ekf: innovation covariance not positive "
                                   "definite at t = 0 s")


def test_a_forced_failure_mid_run_keeps_the_rows_computed() -> None:
    """The EKF's own step, with its covariance broken (a negative variance) before the step
    at t = 0.1 s: the run stops there with the covariance reason, the 50 rows before kept."""
    import dataclasses

    from cdprkit.estimation.ekf import EKF, ekf_loop_step
    from cdprkit.sim.loop import run_prepared

    p = prepare({**BASE, "estimator": {"kind": "ekf"}})
    N = 4

    def broken_step(t, dt, meas, cmd, params, state, rob, ws, out):
        if t >= 0.1 - 1e-12:
            state[N] = -1.0  # P[0, 0] < 0
        ekf_loop_step(t, dt, meas, cmd, params, state, rob, ws, out)

    class Broken(EKF):
        step = staticmethod(broken_step)

    est = Broken(p.estimator.config, p.robot)
    run = run_prepared(dataclasses.replace(p, estimator=est))
    term = run.termination
    assert term["reason"] == STOP_REASONS[StopReason.COVARIANCE_NOT_PD]
    assert term["time"] == pytest.approx(0.1) and len(run) == 50
    assert term["message"].startswith("estimator ekf: ") and "t = 0.1 s" in term["message"]
    np.testing.assert_array_equal(run.data, simulate(p.scenario).data[:50])


@pytest.mark.parametrize("kind", ["ekf", "ukf"])
def test_the_status_hook_on_a_forced_failure(kind) -> None:
    robot = load_robot("planar4")
    n = robot.n_dof
    N = 2 * n
    est = build_estimator({"kind": kind}, robot)
    meas = np.zeros(MEAS.size(n, robot.n_cables))
    state = est.initial_state(meas, np.zeros(3 * n))
    assert est.failure(state) is None and state.shape[0] == est.n_state
    assert np.isnan(state[-2:]).all()  # no update yet: NIS and innovation norm unknown
    state[N:N + N * N] = np.diag(np.r_[np.full(N - 1, 1e-4), -1.0]).ravel()  # P not PD
    out = np.zeros_like(meas)
    est.step(0.0, 0.01, meas, np.zeros(4), est.params, state, pack_robot(robot),
             np.zeros(est.workspace_size), out)
    assert np.isnan(out[:N]).all()
    reason, text = est.failure(state)
    assert reason == StopReason.COVARIANCE_NOT_PD and "positive definite" in text
    # a non-finite estimate with a healthy covariance is not a covariance failure
    state = est.initial_state(meas, np.zeros(3 * n))
    state[-EST_AUX.size()] = 3
    assert est.failure(state)[0] == StopReason.BAD_ESTIMATE


def test_recorded_nis_equals_the_offline_filters() -> None:
    """The loop's ``nis`` and ``innovation_norm`` columns equal those of the same filter run
    offline (``cdpr estimate``'s :func:`estimate_recorded`) on the same measurements (no
    sensor noise: the measured pose is the recorded true pose), and the NIS equals
    ``nu^T S^-1 nu`` from filterpy's ``KalmanFilter`` on those data."""
    from filterpy.kalman import KalmanFilter

    from cdprkit.estimation import _loopmodel as LM

    est_cfg = {"kind": "ekf", "measure": ["pose"], "accel_std": 2.0,
               "meas_std": {"pose": 1e-3}, "p0_std": 0.01}
    run = simulate({**BASE, "estimator": est_cfg})
    assert run.termination["completed"]
    robot = load_robot("planar4")
    est = build_estimator(est_cfg, robot)
    names, vals, term = estimate_recorded(run.columns, run.data, robot, est)
    assert term["completed"] and names[-2:] == ["nis", "innovation_norm"]
    # offline, dt = t[k] - t[k-1] differs from 1 / rate by rounding: equal to ~1e-12
    np.testing.assert_allclose(vals[:, -2], run["nis"], rtol=1e-9, atol=0)
    np.testing.assert_allclose(vals[:, -1], run["innovation_norm"], rtol=1e-9, atol=0)
    n = robot.n_dof
    kf = KalmanFilter(dim_x=2 * n, dim_z=n)
    F, Qm = np.zeros((2 * n, 2 * n)), np.zeros((2 * n, 2 * n))
    dt = 1.0 / BASE["control_rate"]
    LM.cv_matrices(dt, est.params, F, Qm)
    kf.F, kf.Q, kf.H, kf.R = F, Qm, np.eye(n, 2 * n), np.eye(n) * 1e-6
    z = np.stack([run[d] for d in robot.dof_names], axis=1)
    v0 = est.initial_state(prepare({**BASE, "estimator": est_cfg}).raw_meas0, np.zeros(6))
    kf.x, kf.P = v0[:2 * n].copy(), np.eye(2 * n) * 1e-4
    for k in range(len(run)):
        kf.predict()
        kf.update(z[k])
        nis = float(kf.y @ np.linalg.solve(kf.S, kf.y))
        assert run["nis"][k] == pytest.approx(nis, rel=1e-8)
        assert run["innovation_norm"][k] == pytest.approx(np.linalg.norm(kf.y), rel=1e-8)


def test_run_directories_hold_the_aux_columns_and_the_stop_message(tmp_path, capsys) -> None:
    from cdprkit.cli import main
    from cdprkit.runs import read_run_dir

    for name, est, want in (("ok", {"kind": "ekf"}, 0),
                            ("bad", {"kind": "ekf", "accel_std": 1e160}, 1)):
        scen = tmp_path / f"{name}.json"
        scen.write_text(json.dumps({**BASE, "estimator": est}))
        out = tmp_path / name
        code = main(["simulate", str(scen), "--out", str(out), "--no-plots", "--json"])
        capsys.readouterr()
        assert code == want  # 1: stopped early, "no answer"
        meta = json.loads((out / "metadata.json").read_text())
        if want == 0:
            back = read_run_dir(out)
            assert {"nis", "innovation_norm", "x_hat"} <= set(back.columns)
            assert np.all(np.isfinite(back["nis"]))
        else:
            assert meta["termination"]["reason"] == STOP_REASONS[StopReason.COVARIANCE_NOT_PD]
            assert meta["termination"]["message"].startswith("estimator ekf:")


def test_batches_record_the_aux_columns_apply_the_disturbance_and_the_status_hook() -> None:
    from cdprkit.sim.loop import simulate_batch

    opts = {"disturbance": {"kind": "state", "lambda": 0.7}, "sensors": {"noise": SINES}}
    variants = [{**BASE, **opts, "seed": 1, "estimator": {"kind": "ekf"}},
                {**BASE, "seed": 2, "estimator": {"kind": "ekf"}},
                {**BASE, **opts, "estimator": {"kind": "ekf", "accel_std": 1e160}}]
    runs = simulate_batch(variants)
    for v, run in zip(variants, runs, strict=True):
        one = simulate(v)
        assert run.columns == one.columns and "nis" in run.columns
        np.testing.assert_array_equal(run.data, one.data)
        assert run.termination == one.termination
    assert runs[2].termination["reason"] == STOP_REASONS[StopReason.COVARIANCE_NOT_PD]
    assert runs[2].termination["message"].startswith("estimator ekf:")
