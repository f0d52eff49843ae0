"""`cdpr hw` and the real-time runner against the emulator in its own process (the CLI's
`cdpr hw emulate`), through the unmodified SDK: scan, calibrate/home, run a trajectory,
faults ending in a clean state, interrupts."""

from __future__ import annotations

import json
import signal
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from cdprkit.cli import main
from hw_helpers import BAUD, EmulatorProcess, deadline, default_sigint, subprocess_env  # noqa: F401

SCENARIO = """\
schema_version: 1
name: hw-infinity
robot: rehab1r2t
duration: {duration}
control_rate: 500.0
plant: {{model: rigid_winch}}
controller: {{type: joint_pid, output: servo}}
trajectory: {{type: infinity, axis: x, width: 0.08, height: 0.04, period: 3.0}}
"""


@pytest.fixture
def emulator(request):
    procs = []

    def start(*args: str) -> EmulatorProcess:
        e = EmulatorProcess(*args)
        procs.append(e)
        return e

    yield start
    for e in procs:
        if e.proc.poll() is None:
            assert e.stop() == 0  # SIGTERM: a clean exit


LATENCY = "60"  # ms: generous packet timeouts, the test machine may be loaded


def _cli(capsys, *argv: str) -> tuple[int, dict]:
    if argv[0] == "hw":
        argv = (*argv, "--latency", LATENCY)
    code = main(list(argv))
    cap = capsys.readouterr()
    out = cap.out.strip()
    if code == 2:
        print(cap.err)
    return code, (json.loads(out.splitlines()[-1]) if out else {})


def _torque(port: str, protocol: int = 2) -> list[int]:
    from cdprkit.hardware import Bus

    with Bus(port, baud=int(BAUD), protocol=protocol, latency_ms=float(LATENCY)) as bus:
        return [bus.read_raw(i, "torque_enable", check=False) for i in (1, 2, 3, 4)]


def _calibrate(capsys, port: str, tmp_path: Path, protocol: str = "2") -> Path:
    cal = tmp_path / "rehab1r2t.calibration.json"
    code, out = _cli(capsys, "hw", "home", "rehab1r2t", "--port", port, "--baud", BAUD,
                     "--calibration", str(cal), "--protocol", protocol, "--json")
    assert code == 0 and out["action"] == "calibrated"
    return cal


def _scenario(tmp_path: Path, duration: float = 3.0) -> Path:
    f = tmp_path / "sc.yaml"
    f.write_text(SCENARIO.format(duration=duration))
    return f


def test_emulate_scan_home_torque_off(emulator, capsys, tmp_path):
    emu = emulator()
    assert emu.info["model_number"] == 311
    code, out = _cli(capsys, "hw", "scan", "--port", emu.port, "--baud", BAUD, "--ids", "0-6",
                     "--json")
    assert code == 0 and [m["id"] for m in out["motors"]] == [1, 2, 3, 4]
    cal = _calibrate(capsys, emu.port, tmp_path)
    data = json.loads(cal.read_text())
    assert data["zero_ticks"] == [1024, 1536, 2048, 2560]  # the emulator's drum zeros
    code, out = _cli(capsys, "hw", "home", "rehab1r2t", "--port", emu.port, "--baud", BAUD,
                     "--calibration", str(cal), "--json")
    assert code == 0 and out["action"] == "checked" and out["max_error"] < 1e-4
    data["direction"][0] = -1  # a drum wound the other way: kept by a recalibration
    cal.write_text(json.dumps(data))
    code, out = _cli(capsys, "hw", "home", "rehab1r2t", "--port", emu.port, "--baud", BAUD,
                     "--calibration", str(cal), "--recalibrate", "--json")
    assert code == 0 and out["action"] == "calibrated"
    assert json.loads(cal.read_text())["direction"] == [-1, 1, 1, 1]
    code, out = _cli(capsys, "hw", "torque-off", "--port", emu.port, "--baud", BAUD,
                     "--ids", "1-4", "--json")
    assert code == 0 and out["unconfirmed"] == []


@pytest.mark.parametrize("protocol", ["2", "1"])
def test_a_trajectory_runs_and_the_pose_follows(emulator, capsys, tmp_path, protocol):
    emu = emulator("--protocol", protocol)
    cal = _calibrate(capsys, emu.port, tmp_path, protocol)
    run_dir = tmp_path / "run"
    pid = "240,100,600" if protocol == "2" else "32,0,8"  # 1.0 gains are 0..254
    code, out = _cli(capsys, "hw", "run", str(_scenario(tmp_path)), "--port", emu.port,
                     "--baud", BAUD, "--calibration", str(cal), "--rate", "40", "--pid",
                     pid, "--out", str(run_dir), "--protocol", protocol, "--json")
    assert code == 0, out
    assert out["termination"]["reason"] == "completed"
    meta = json.loads((run_dir / "metadata.json").read_text())
    assert meta["source"] == "hardware" and meta["torque_off"]["confirmed"]
    assert meta["timing"]["periods"] == 121
    from cdprkit.runs import read_run_dir

    run = read_run_dir(run_dir)
    assert len(run) == 121
    for axis in ("x", "y"):
        err = np.abs(run[axis] - run[f"{axis}_ref"])
        assert err.max() < 0.01, axis  # m: the servo lags the 40 Hz setpoints
    assert np.ptp(run["x"]) > 0.05  # the platform really moved along the path
    code, met = _cli(capsys, "analyze", str(run_dir), "--json")
    assert code == 0 and met["n_samples"] == 121
    assert _torque(emu.port, int(protocol)) == [0, 0, 0, 0]
    # back home under the servos, then the lengths agree with the IK at home
    code, out = _cli(capsys, "hw", "home", "rehab1r2t", "--port", emu.port, "--baud", BAUD,
                     "--calibration", str(cal), "--protocol", protocol, "--move", "--json")
    assert code == 0 and out["action"] == "moved and checked" and out["max_error"] < 2e-3


@pytest.mark.parametrize("fault, reason, motor, text", [
    (("--hw-error", "2:overload:120"), "hardware_error", 2, "overload"),
    (("--lose", "3:120"), "lost_motor", 3, "motor 3"),
])
def test_faults_end_in_a_clean_state(emulator, capsys, tmp_path, fault, reason, motor, text):
    clean = emulator()
    cal = _calibrate(capsys, clean.port, tmp_path)
    clean.stop()
    emu = emulator(*fault)
    run_dir = tmp_path / "run"
    code, out = _cli(capsys, "hw", "run", str(_scenario(tmp_path)), "--port", emu.port,
                     "--baud", BAUD, "--calibration", str(cal), "--rate", "40", "--out",
                     str(run_dir), "--json")
    assert code == 1
    term = out["termination"]
    assert term["reason"] == reason and term["motor"] == motor and text in term["message"]
    from cdprkit.runs import read_run_dir

    run = read_run_dir(run_dir)  # the log up to the fault is intact
    assert 0 < len(run) < 121
    meta = json.loads((run_dir / "metadata.json").read_text())
    assert meta["termination"]["reason"] == reason
    if reason == "hardware_error":  # every motor answers: all torques are off
        assert _torque(emu.port) == [0, 0, 0, 0]
        assert meta["torque_off"]["confirmed"]
    else:  # the lost motor cannot confirm; the others are off
        assert meta["torque_off"]["unconfirmed_ids"] == [3]


@pytest.mark.parametrize("sig", [signal.SIGINT, signal.SIGTERM])
def test_a_signal_keeps_the_log_and_switches_torque_off(emulator, capsys, tmp_path, sig):
    emu = emulator()
    cal = _calibrate(capsys, emu.port, tmp_path)
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cdprkit", "hw", "run",
                             str(_scenario(tmp_path, 20.0)), "--port", emu.port, "--baud",
                             BAUD, "--calibration", str(cal), "--rate", "40", "--out",
                             str(run_dir), "--latency", LATENCY], env=subprocess_env(),
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            preexec_fn=default_sigint)  # even when the suite runs in the background
    t_start = time.monotonic()
    t_end = t_start + 240
    while not list((run_dir / "timeseries").glob("part-*.parquet")):
        assert time.monotonic() < t_end and proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    time.sleep(0.5)
    t_sig = time.monotonic()
    proc.send_signal(sig)
    rc = proc.wait(timeout=30)  # a lost signal: the run goes on, and this times out
    err = proc.stderr.read()
    meta_file = run_dir / "metadata.json"
    term = json.loads(meta_file.read_text()).get("termination") if meta_file.exists() else None
    seen = (f"exit {rc} {time.monotonic() - t_sig:.2f} s after the signal, sent "
            f"{t_sig - t_start:.2f} s after the start; termination {term}; stderr: {err}")
    assert rc == 130, seen
    assert "interrupted" in err
    meta = json.loads((run_dir / "metadata.json").read_text())
    assert meta["termination"]["reason"] == "interrupted"
    from cdprkit.runs import read_run_dir

    assert len(read_run_dir(run_dir)) >= 40
    assert _torque(emu.port) == [0, 0, 0, 0]


def test_a_crashed_host_leaves_motors_stopped_by_the_watchdog(emulator, capsys, tmp_path):
    """SIGKILL: no torque-off, no cleanup; the Bus Watchdog the runner armed stops the
    motors (on a clean exit it is disarmed: see the end of this test)."""
    from cdprkit.hardware import Bus

    emu = emulator()
    cal = _calibrate(capsys, emu.port, tmp_path)
    run_dir = tmp_path / "run"
    proc = subprocess.Popen([sys.executable, "-m", "cdprkit", "hw", "run",
                             str(_scenario(tmp_path, 20.0)), "--port", emu.port, "--baud",
                             BAUD, "--calibration", str(cal), "--rate", "40", "--watchdog",
                             "1.0", "--out", str(run_dir), "--latency", LATENCY],
                            env=subprocess_env(), stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    t_end = time.monotonic() + 240
    while not list((run_dir / "timeseries").glob("part-*.parquet")):
        assert time.monotonic() < t_end and proc.poll() is None, proc.stderr.read()
        time.sleep(0.1)
    time.sleep(0.5)
    assert proc.poll() is None, proc.stderr.read()
    proc.kill()  # the host crashes mid-run
    assert proc.wait(timeout=30) == -signal.SIGKILL
    time.sleep(1.5)  # the watchdog period (1 s) passes
    with Bus(emu.port, baud=int(BAUD), latency_ms=float(LATENCY)) as bus:
        ids = [1, 2, 3, 4]
        assert [bus.read_raw(i, "bus_watchdog", check=False) for i in ids] == [-1] * 4
        assert [bus.read_raw(i, "torque_enable", check=False) for i in ids] == [1] * 4
        seen = []
        for _ in range(6):  # one second after the trip
            seen.append([bus.read_raw(i, "present_position") for i in ids])
            time.sleep(0.2)
    import pandas as pd

    parts = sorted((run_dir / "timeseries").glob("part-*.parquet"))
    rec = pd.concat([pd.read_parquet(f) for f in parts])
    ang = rec[[f"motor_angle_c{j}" for j in ids]].to_numpy()
    w = 10  # rows: 0.25 s at 40 Hz
    running = np.max(np.abs(ang[w:] - ang[:-w])) / (2 * np.pi / 4096) * 40 / w  # ticks/s
    still = np.ptp(np.array(seen), axis=0).max()
    # the servos hold where they stopped (a small settling of the servo loop remains),
    # while the path moved them hundreds of ticks per second
    assert running > 300 and still < 0.1 * running, (running, still)
    # a clean run afterwards clears the error, arms the watchdog and disarms it at the end
    code, out = _cli(capsys, "hw", "home", "rehab1r2t", "--port", emu.port, "--baud", BAUD,
                     "--calibration", str(cal), "--move", "--json")
    assert code == 0, out  # --move clears the tripped watchdog, else the goals are refused
    code, out = _cli(capsys, "hw", "run", str(_scenario(tmp_path, 0.5)), "--port", emu.port,
                     "--baud", BAUD, "--calibration", str(cal), "--rate", "40", "--out",
                     str(tmp_path / "run2"), "--json")
    assert code == 0, out
    meta = json.loads((tmp_path / "run2" / "metadata.json").read_text())
    assert meta["hardware"]["watchdog"]["registers"] == {str(i): 25 for i in ids}
    with Bus(emu.port, baud=int(BAUD), latency_ms=float(LATENCY)) as bus:
        assert [bus.read_raw(i, "bus_watchdog") for i in ids] == [0] * 4
