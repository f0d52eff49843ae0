"""Study latifi-rehab on the emulated servos (`cdpr study latifi-rehab --quick --port P`)."""

from __future__ import annotations

import math
from pathlib import Path

import pytest

from cdprkit.studies import latifi_rehab as L
from hw_helpers import BAUD, EmulatorProcess, deadline  # noqa: F401


def test_quick_study_runs_on_the_emulated_servos(tmp_path, capsys):
    """`cdpr study latifi-rehab --quick --port P`: the quick cases through the real-time
    runner on the emulator (its own process), scored like the simulated runs."""
    import json

    from cdprkit.cli import main
    from cdprkit.hardware import Bus

    emu = EmulatorProcess()
    try:
        out_dir = tmp_path / "study"
        code = main(["study", "latifi-rehab", "--quick", "--port", emu.port, "--baud", BAUD,
                     "--latency", "150", "--out", str(out_dir), "--json"])
        cap = capsys.readouterr()
        assert code == 0, cap.err
        res = json.loads(cap.out.strip().splitlines()[-1])
        with Bus(emu.port, baud=int(BAUD), latency_ms=150) as bus:
            torque = [bus.read_raw(i, "torque_enable") for i in (1, 2, 3, 4)]
            watchdog = [bus.read_raw(i, "bus_watchdog") for i in (1, 2, 3, 4)]
    finally:
        assert emu.stop() == 0
    rows = res["rows"]
    assert [r["case"] for r in rows] == list(L.QUICK_CASES)
    for r in rows:
        assert r["source"] == "hardware"
        assert r["duration"] == pytest.approx(L.HW_QUICK_SECONDS)  # the truncated runs
        assert all(math.isfinite(r[f"{m}_{a}"]) for m in L.METRICS for a in L.AXES)
        assert r["ISE_x"] > 0
        mse = r["MSE_x"] + r["MSE_y"]  # m^2: the platform followed the 20 cm paths
        assert mse < (1e-4 if r["via_points"] == 400 else 2e-3), r  # 1 cm / 4.5 cm rms
    assert torque == [0, 0, 0, 0] and watchdog == [0, 0, 0, 0]
    report = Path(res["report"]).read_text(encoding="utf-8")
    assert "on the hardware runs" in report and "truncated runs" in report


def test_a_fault_during_a_case_stops_the_study_with_exit_1(tmp_path, capsys):
    from cdprkit.cli import main
    from cdprkit.hardware import Bus

    emu = EmulatorProcess("--hw-error", "2:overload:150")
    try:
        code = main(["study", "latifi-rehab", "--quick", "--port", emu.port, "--baud", BAUD,
                     "--latency", "150", "--out", str(tmp_path / "study"), "--json"])
        err = capsys.readouterr().err
        with Bus(emu.port, baud=int(BAUD), latency_ms=150) as bus:
            torque = [bus.read_raw(i, "torque_enable", check=False) for i in (1, 2, 3, 4)]
    finally:
        assert emu.stop() == 0
    assert code == 1, err
    assert "study case 2" in err and "hardware_error" in err and "motor 2" in err
    assert torque == [0, 0, 0, 0]
    assert not (tmp_path / "study").exists() or not any((tmp_path / "study").iterdir())
