"""p2us3 controllers (feedback linearisation, ASMC) on the compiled plant kernels.

The closed loop of the toolkit lives in ``cdprkit.sim``; these tests couple the plant's RK4
kernel and a controller step by hand (zero-order hold, one RK4 step per control period) only
to check the controllers' equations.
"""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.control.base import build_controller
from cdprkit.dynamics import _linkage as DK
from cdprkit.dynamics.linkage import inverse_dynamics
from cdprkit.errors import ConfigError
from cdprkit.kinematics.linkage import linkage_ik
from cdprkit.model import load_robot

R = load_robot("p2us3")
C = np.array([0.0, 0.0, 0.25])
RAD, W = 0.04, 2 * np.pi * 0.5


def ref_at(t: float) -> np.ndarray:
    c, s = np.cos(W * t), np.sin(W * t)
    p = C + RAD * np.array([c, s, 0.3 * s])
    v = RAD * W * np.array([-s, c, 0.3 * c])
    a = -RAD * W * W * np.array([c, s, 0.3 * s])
    return np.concatenate([p, v, a])


def run(ctrl, plant, T=2.0, dt=1e-3, wext=None, x0=None):
    rob = ctrl.robot.rob
    x = ref_at(0.0)[:6].copy() if x0 is None else np.array(x0, float)
    ws_p = np.zeros(DK.WS_SIZE)
    meas = np.zeros(DK.MEAS_SIZE)
    cmd = np.zeros(3)
    w = np.zeros(3) if wext is None else np.asarray(wext, float)
    ref = ref_at(0.0)
    DK.measure(x, cmd, plant.rob, ws_p, meas)
    state = ctrl.initial_state(meas, ref)
    ws = np.zeros(ctrl.workspace_size)
    out = np.zeros(3 + ctrl.n_aux)
    n = round(T / dt)
    err, aux, forces = np.empty(n), np.empty((n, ctrl.n_aux)), np.empty((n, 3))
    step_out = np.empty((2, 6))
    for k in range(n):
        t = k * dt
        ref = ref_at(t)
        DK.measure(x, cmd, plant.rob, ws_p, meas)
        ctrl.step(t, dt, meas, ref, ctrl.params, state, rob, ws, out)
        cmd = out[:3].copy()
        err[k] = np.linalg.norm(x[:3] - ref[:3])
        aux[k] = out[3:]
        forces[k] = cmd
        # one RK4 step of the library's open-loop kernel (x advanced in place)
        assert DK.simulate_open_loop(x, dt, 1, cmd[None, :], w, plant.rob, ws_p,
                                     step_out)[1] == 0
    return err, aux, forces


def heavier(r, payload):
    return r.with_changes(platform={"mass": r.mass + payload})


def test_feedback_linearization_exact_model_tracks():
    fl = build_controller({"type": "feedback_linearization", "kp": 400, "kd": 40}, R)
    err, aux, forces = run(fl, R)
    assert err.max() < 5e-5  # exact model: only the zero-order hold over 1 ms
    fine = run(fl, R, dt=2.5e-4)[0]
    assert fine.max() < err.max() / 3  # the residual error is the hold's O(dt)
    assert np.all(aux[:, 1] == 0)  # model evaluated at the FK pose
    # feed-forward at t = 0 equals the inverse dynamics of the reference
    tau0 = inverse_dynamics(R, *np.split(ref_at(0.0), 3))
    np.testing.assert_allclose(forces[0], tau0, atol=1e-9)


def test_asmc_exact_model_tracks_and_estimates_small_perturbation():
    a = build_controller({"type": "asmc"}, R)
    err, aux, _ = run(a, R)
    assert err.max() < 2e-4
    assert np.abs(aux[200:, 1:4]).max() < 2.0  # psi_hat of an exact model stays small


def test_asmc_estimates_a_constant_disturbance():
    F = np.array([4.0, -3.0, -6.0])  # external force on the platform (N)
    a = build_controller({"type": "asmc"}, R)
    err, aux, _ = run(a, R, T=2.0, wext=F)
    # with an exact model (friction included) the perturbation of eq. (1) is psi = K^T F
    for t in (1.0, 1.5, 2.0 - 1e-3):
        x = ref_at(t)
        ik = linkage_ik(R, x[:3])
        psi = np.linalg.solve(ik.A, np.diag(ik.B)).T @ F
        np.testing.assert_allclose(aux[round(t / 1e-3), 1:4], psi, atol=0.1)
    assert err[-500:].max() < 5e-4


def test_asmc_beats_feedback_linearization_under_payload_error():
    plant = heavier(R, 0.6)  # 0.6 kg payload unknown to both controllers
    fl = build_controller({"type": "feedback_linearization", "kp": 400, "kd": 40}, R)
    a = build_controller({"type": "asmc"}, R)
    e_fl = run(fl, plant)[0]
    e_a = run(a, plant)[0]
    rms = lambda e: float(np.sqrt(np.mean(e[500:] ** 2)))  # noqa: E731
    assert rms(e_a) < 0.5 * rms(e_fl), (rms(e_a), rms(e_fl))


def test_estimator_ablation_is_worse():
    plant = heavier(R, 0.6)
    on = run(build_controller({"type": "asmc"}, R), plant)[0]
    off = run(build_controller({"type": "asmc", "estimator": False}, R), plant)[0]
    assert np.sqrt(np.mean(on[500:] ** 2)) < np.sqrt(np.mean(off[500:] ** 2))


def test_controllers_refuse_cable_robots_and_bad_gains():
    with pytest.raises(ConfigError, match=r"p2us3 linkage family.*computed_torque"):
        build_controller({"type": "asmc"}, load_robot("planar4"))
    with pytest.raises(ConfigError, match="k_min"):
        build_controller({"type": "asmc", "k_min": 5, "k_max": 1}, R)
    with pytest.raises(ConfigError, match="kp"):
        build_controller({"type": "feedback_linearization", "kp": [1, 2]}, R)
