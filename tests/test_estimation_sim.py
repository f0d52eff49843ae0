"""The ekf, ukf and sodtsm estimators inside ``simulate`` (the loop's estimator stage)."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.errors import ConfigError
from cdprkit.sim.loop import prepare, simulate

BASE = {"robot": "planar4", "duration": 1.0, "control_rate": 500.0,
        "plant": {"model": "rigid", "integrator": "rk4"},
        "controller": {"type": "cartesian_pd", "kp": 900.0, "kd": 60.0},
        "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0}, "seed": 3}


def _err(run, late=100):
    e = np.hypot(run["x_hat"] - run["x"], run["y_hat"] - run["y"])[late:]
    return float(np.sqrt(np.mean(e ** 2)))


def test_ekf_on_cable_lengths_replaces_the_pose_sensor() -> None:
    sc = {**BASE, "sensors": {"provide": ["lengths"], "noise": {"lengths": 1e-4}},
          "estimator": {"kind": "ekf", "measure": ["lengths"], "accel_std": 5.0,
                        "meas_std": {"lengths": 1e-4}}}
    run = simulate(sc)
    assert run.termination["completed"], run.termination
    assert {"x_hat", "y_hat", "v_x_hat", "v_y_hat"} <= set(run.columns)
    assert _err(run) < 2e-4
    track = np.hypot(run["x"] - run["x_ref"], run["y"] - run["y_ref"])[100:]
    assert track.max() < 5e-3  # the controller tracks on the estimate


# each estimator step compiles its own loop (~1 min on a clean checkout): ukf and sodtsm
# inside the loop run with -m slow; their steps are tested directly in test_estimation_loop
@pytest.mark.parametrize("est", [
    pytest.param({"kind": "ukf", "measure": ["pose"], "accel_std": 5.0,
                  "meas_std": {"pose": 1e-3}}, marks=pytest.mark.slow),
    {"kind": "ekf", "measure": ["pose"], "accel_std": 5.0, "meas_std": {"pose": 1e-3}},
    pytest.param({"kind": "sodtsm", "accel_bound": 1.0, "alpha_margin": 2.0, "p": 0.1},
                 marks=pytest.mark.slow)])
def test_pose_filters_beat_the_raw_measurement(est) -> None:
    sc = {**BASE, "sensors": {"provide": ["pose"], "noise": {"pose": 1e-3}}, "estimator": est}
    run = simulate(sc)
    assert run.termination["completed"], run.termination
    assert _err(run) < np.sqrt(2) * 1e-3  # closer to the truth than the 1 mm measurement


def test_compiled_and_python_loops_agree_with_the_ekf() -> None:
    sc = {**BASE, "duration": 0.2, "sensors": {"noise": {"pose": 1e-3}},
          "estimator": {"kind": "ekf"}}
    np.testing.assert_array_equal(simulate(sc).data, simulate(sc, compiled=False).data)


def test_a_measurement_the_sensors_do_not_provide_is_refused() -> None:
    with pytest.raises(ConfigError, match="ekf needs lengths"):
        prepare({**BASE, "sensors": {"provide": ["pose"]},
                 "estimator": {"kind": "ekf", "measure": ["lengths"]}})
    with pytest.raises(ConfigError, match="accel_std"):
        prepare({**BASE, "estimator": {"kind": "ukf", "accel_std": 0.0}})


def test_an_overflowing_covariance_stops_the_run_with_reason_and_time() -> None:
    # accel_std = 1e160 passes validation, but Q ~ s^2 dt overflows at the first prediction:
    # the update finds no Cholesky factor, the step writes NaN and the loop stops
    with pytest.raises(ConfigError, match="p0_std"):
        prepare({**BASE, "estimator": {"kind": "ekf", "p0_std": 1e200}})
    sc = {**BASE, "duration": 0.2, "estimator": {"kind": "ekf", "accel_std": 1e160}}
    run = simulate(sc)
    term = run.termination
    assert not term["completed"] and "positive definiteness" in term["reason"]
    assert term["message"].startswith("estimator ekf: innovation covariance")
    assert term["time"] < 0.01
