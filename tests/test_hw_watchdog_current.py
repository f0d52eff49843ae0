"""Bus Watchdog and current mode on the emulator (`cdpr hw emulate` in its own process, so
that timing does not depend on this process' GIL), through the unmodified SDK."""

from __future__ import annotations

import time

import numpy as np
import pytest

from cdprkit.hardware import Bus
from cdprkit.hardware.calibration import calibrate
from cdprkit.hardware.errors import DataRangeError
from cdprkit.hardware.runner import HardwareOptions, run_hardware
from cdprkit.kinematics import ik, motor_angles_from_lengths
from cdprkit.model import load_robot
from hw_helpers import EmulatorProcess, deadline  # noqa: F401

RB = load_robot("rehab1r2t")
IDS = [1, 2, 3, 4]
BAUD = 1_000_000


@pytest.fixture
def emu():
    e = EmulatorProcess()
    yield e
    assert e.stop() == 0


def _reg(bus: Bus, name: str) -> list[int]:
    return [bus.read_raw(i, name, check=False) for i in IDS]


def _positions(bus: Bus) -> np.ndarray:
    return np.array([bus.read_raw(i, "present_position") for i in IDS])


def test_a_stalled_host_makes_the_motors_stop(emu):
    with Bus(emu.port, baud=BAUD, latency_ms=150) as bus:
        for i in IDS:
            bus.attach(i)
            bus.set_mode(i, "extended_position")
            bus.set_profile(i, 0.3, 2.0)  # slow: the move takes seconds
        cal = calibrate(RB, IDS, _positions(bus))
        goal = cal.ticks(motor_angles_from_lengths(
            RB, ik(RB, RB.home_pose + np.array([0.03, 0.0, 0.0])).lengths))
        start = _positions(bus)
        assert np.max(np.abs(goal - start)) > 300  # ticks to go
        for i in IDS:
            assert bus.set_watchdog(i, 0.1) == 5  # 20 ms units
            bus.torque(i, True)
        bus.sync_write_raw("goal_position", dict(zip(IDS, map(int, goal), strict=True)))
        time.sleep(0.6)  # the host stalls: no instruction packet for 0.6 s
        assert bus.watchdog_tripped(IDS) == IDS
        assert [bus.read_raw(i, "bus_watchdog") for i in IDS] == [-1] * 4
        a = _positions(bus)
        time.sleep(0.5)
        b = _positions(bus)
        assert np.max(np.abs(b - a)) <= 3  # stopped (the servos hold, torque on)
        assert _reg(bus, "torque_enable") == [1] * 4
        moved = np.abs(a - start)
        assert np.all(moved < 0.5 * np.abs(goal - start))  # well short of the goal
        # the goal registers are read-only until the watchdog is cleared (range error)
        with pytest.raises(DataRangeError, match="data range error"):
            bus.write_raw(1, "goal_position", int(goal[0]))
        for i in IDS:
            bus.set_watchdog(i, 0)
        bus.sync_write_raw("goal_position", dict(zip(IDS, map(int, goal), strict=True)))
        t_end = time.monotonic() + 20
        while np.max(np.abs(_positions(bus) - goal)) > 3:  # now the move completes
            assert time.monotonic() < t_end
            time.sleep(0.1)
        assert bus.watchdog_tripped(IDS) == []


def test_current_mode_drives_the_plant_and_limits_are_checked(emu, tmp_path):
    sc = {"robot": "rehab1r2t", "duration": 2.0, "plant": {"model": "rigid_winch"},
          "controller": {"type": "joint_pid", "output": "torque"},
          "trajectory": {"type": "infinity", "axis": "x", "width": 0.06, "height": 0.03,
                         "period": 2.0}}
    with Bus(emu.port, baud=BAUD, latency_ms=150) as bus:
        for i in IDS:
            bus.attach(i)
            bus.set_mode(i, "extended_position")
        cal = calibrate(RB, IDS, _positions(bus))
        run = run_hardware(sc, bus, cal, HardwareOptions(rate=50), out_dir=tmp_path / "a")
        assert run.termination["reason"] == "completed", run.termination
        hw = run.metadata["hardware"]
        assert hw["mode"] == "current" and hw["watchdog"]["registers"] == {
            str(i): 25 for i in IDS}  # 5 periods at 50 Hz, at least 0.5 s
        # the platform followed the path under current commands alone
        assert np.ptp(run["x"]) > 0.03
        assert np.max(np.abs(run["x"] - run["x_ref"])) < 0.01
        tau = np.stack([run[f"cmd_{c}"] for c in RB.cable_names], axis=1)
        assert np.all(tau > 0)  # reel-in torques: the cables stay taut
        # a clean exit disarms the watchdog; the torque is off
        assert [bus.read_raw(i, "bus_watchdog") for i in IDS] == [0] * 4
        assert [bus.read_raw(i, "operating_mode") for i in IDS] == [0] * 4
        assert _reg(bus, "torque_enable") == [0] * 4
        # a Current Limit below the commanded currents: refused before anything is sent
        for i in IDS:
            bus.write_raw(i, "current_limit", 10)  # 33.6 mA
        home = cal.ticks(motor_angles_from_lengths(RB, ik(RB, RB.home_pose).lengths))
        for i, g in zip(IDS, home, strict=True):  # back home (start tolerance 1 cm)
            bus.set_mode(i, "extended_position")
            bus.write_raw(i, "goal_position", int(g))
            bus.torque(i, True)
        time.sleep(1.5)
        run = run_hardware(sc, bus, cal, HardwareOptions(rate=50), out_dir=tmp_path / "b")
        term = run.termination
        assert term["reason"] == "limit" and "exceeds its Current Limit" in term["message"]
        assert "nothing sent" in term["message"]
        assert [bus.read_raw(i, "goal_current") for i in IDS] == [0] * 4
        assert _reg(bus, "torque_enable") == [0] * 4


def test_current_based_position_caps_the_servo_current(emu):
    from cdprkit.hardware.runner import move_to_pose

    sc = {"robot": "rehab1r2t", "duration": 2.0, "plant": {"model": "rigid_winch"},
          "controller": {"type": "joint_pid", "output": "servo"},
          "trajectory": {"type": "infinity", "axis": "x", "width": 0.06, "height": 0.03,
                         "period": 2.0}}
    err, goal = {}, {}
    with Bus(emu.port, baud=BAUD, latency_ms=150) as bus:
        for i in IDS:
            bus.attach(i)
            bus.set_mode(i, "extended_position")
        cal = calibrate(RB, IDS, _positions(bus))
        for cap in (None, 0.02):  # A: the Current Limit (6.5 A), then 20 mA
            move_to_pose(bus, RB, cal, RB.home_pose)
            run = run_hardware(sc, bus, cal, HardwareOptions(
                rate=50, mode="current_based_position", goal_current=cap, pid=(240, 100, 600)))
            assert run.termination["reason"] == "completed", run.termination
            assert run.metadata["hardware"]["mode"] == "current_based_position"
            err[cap] = float(np.max(np.abs(run["x"] - run["x_ref"])))
            goal[cap] = _reg(bus, "goal_current")
    assert goal[None] == [1941] * 4 and goal[0.02] == [6] * 4  # 3.36 mA units
    assert err[None] < 0.01 and err[0.02] > 2 * err[None]  # the capped servos lag behind
