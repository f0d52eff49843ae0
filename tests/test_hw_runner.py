"""Runner and calibration pieces that need no timing: refusals, eq. 8/9, limits."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdprkit.errors import ConfigError, InputError
from cdprkit.hardware import Bus
from cdprkit.hardware.calibration import (
    calibrate,
    calibration_path,
    check_lengths,
    load_calibration,
)
from cdprkit.hardware.emulator import Emulator
from cdprkit.hardware.runner import HardwareOptions, length_limits, run_hardware
from cdprkit.kinematics import ik, motor_angles_from_lengths
from cdprkit.model import load_robot
from hw_helpers import deadline  # noqa: F401

RB = load_robot("rehab1r2t")
SC = {"robot": "rehab1r2t", "duration": 1.0, "plant": {"model": "rigid_winch"},
      "controller": {"type": "joint_pid", "output": "servo"}}


def test_calibration_from_a_known_pose_roundtrips(tmp_path):
    q = np.array([0.05, -0.03, 0.0])
    zero = np.array([100, -2000, 3000, 5])
    ang = motor_angles_from_lengths(RB, ik(RB, q).lengths)
    ticks = zero + np.rint(ang / (2 * np.pi / 4096))
    cal = calibrate(RB, [1, 2, 3, 4], ticks, q)
    np.testing.assert_array_equal(cal.zero_ticks, zero)
    # eq. 8: theta = L / r - theta0 with theta the encoder angle
    enc = ticks * 2 * np.pi / 4096
    np.testing.assert_allclose(enc, ik(RB, q).lengths / RB.drum_radius - cal.theta0)
    assert check_lengths(RB, cal, ticks, q)["max_error"] < 3e-5  # one tick of quantisation
    assert not check_lengths(RB, cal, ticks + 200, q)["ok"]
    path = cal.save(tmp_path / "r.calibration.json")
    assert load_calibration(path, RB).zero_ticks == cal.zero_ticks
    with pytest.raises(ConfigError, match="not 'planar4'"):
        load_calibration(path, load_robot("planar4"))
    with pytest.raises(InputError, match="calibrate first"):
        load_calibration(tmp_path / "none.json", RB)
    robot_file = tmp_path / "my.yaml"
    robot_file.write_text("x")
    assert calibration_path(str(robot_file)) == tmp_path / "my.calibration.json"
    assert calibration_path("rehab1r2t").name == "rehab1r2t.calibration.json"


def test_length_limits_cover_the_workspace():
    lo, hi = length_limits(RB, 0.0)
    L = ik(RB, RB.home_pose).lengths
    assert np.all(lo < L) and np.all(L < hi)


def test_runner_refuses_mismatched_modes_watchdogs_and_estimators():
    cal = calibrate(RB, [1, 2, 3, 4], [0, 0, 0, 0])
    bus = Bus("/nonexistent")  # never opened: the refusals come first
    torque = {**SC, "controller": {"type": "joint_pid", "output": "torque"}}
    with pytest.raises(ConfigError, match="Goal Current in current mode"):
        run_hardware(torque, bus, cal, HardwareOptions(mode="extended_position"))
    with pytest.raises(ConfigError, match=r"Protocol 1\.0"):
        run_hardware(torque, Bus("/nonexistent", protocol=1), cal)
    with pytest.raises(ConfigError, match="need a position mode"):
        run_hardware(SC, bus, cal, HardwareOptions(mode="current"))
    with pytest.raises(ConfigError, match="shorter than 3 control periods"):
        run_hardware(SC, bus, cal, HardwareOptions(rate=50, watchdog=0.04))
    with pytest.raises(ConfigError, match="estimator"):
        run_hardware({**SC, "estimator": {"kind": "alpha_beta"}}, bus, cal)


def test_a_command_outside_the_limits_is_never_sent(tmp_path):
    with Emulator("rehab1r2t", baud=1_000_000) as emu, \
            Bus(emu.port, baud=1_000_000, latency_ms=150) as bus:
        for i in (1, 2, 3, 4):
            bus.attach(i)
            bus.set_mode(i, "extended_position")
        ticks = [bus.read_raw(i, "present_position") for i in (1, 2, 3, 4)]
        cal = calibrate(RB, [1, 2, 3, 4], ticks)
        goals = [bus.read_raw(i, "goal_position") for i in (1, 2, 3, 4)]
        # limits shrunk below the home lengths: the first command is refused
        run = run_hardware(SC, bus, cal, HardwareOptions(rate=20, length_margin=-0.4),
                           out_dir=tmp_path / "run")
        assert run.termination["reason"] == "limit"
        assert "commanded length of cable c1 (motor 1)" in run.termination["message"]
        assert "nothing sent" in run.termination["message"]
        assert emu.torque_on() == {1: False, 2: False, 3: False, 4: False}
        # the only goal ever written is the hold at the present position
        assert [bus.read_raw(i, "goal_position") for i in (1, 2, 3, 4)] in (goals, ticks)
    meta = json.loads((tmp_path / "run" / "metadata.json").read_text())
    assert meta["termination"]["reason"] == "limit" and meta["source"] == "hardware"
