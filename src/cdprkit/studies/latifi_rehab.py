"""Study ``latifi-rehab`` (seed 002): the 11 cases of Table 6 on the rehabilitation robot.

Latifi's thesis drives the 1R2T head-neck robot (``rehab1r2t``) with four MX-64 servos in
position mode: a shape is sampled into ``N`` via points (the "seed number"), each motor moves
between the via angles with the servo's trapezoidal profile (229 rpm / 37.45 rad/s^2, or
22.9 rpm / 3.745 rad/s^2 in case 3) or steps to them ("impulse", case 4), and the joint PID of
the servo closes the loop (Table 5 gains, read as the 2.0 register values P = 240, I = 100,
D = 600; see ``docs/hardware.md``). Tables 7 and 8 score the poses measured by OptiTrack with
ISE, IAE, ITAE and MSE per axis.

Here every case is simulated with the same pieces: the via-point trajectory
(:class:`cdprkit.trajectory.timing.ViaPointTrajectory`), the ``joint_pid`` controller in servo
mode, the servo model with the register gains converted by
:func:`cdprkit.control.joint_pid.dynamixel_gains_to_si`, the ``elastic`` cable plant, 500 Hz.
The thesis' third axis "z" (no motion commanded along it) is reported as our ``phi`` (the
in-plane rotation, the planar robot's third coordinate); its units are not stated in the
thesis, so the paper's rows stand beside ours without a unit conversion.

Assumptions (Table 6 gives only the bounding box): infinity shapes are lemniscates of the
given width (along the named axis) and height; case 9 uses the 20 x 20 cm circle (the thesis
ran 20 x 20 and 30 x 30); the "oval" of case 10 is an ellipse of 0.2 m x 0.1 m; the rectangle of
case 11 is 20 x 20 cm. The findings checked:

1. the smallest acceleration (case 3) gives the best steady state: the smallest ISE (x + y);
2. fewer via points give a better transient: ITAE falls from 400 (case 2) to 200 (case 7) to
   100 (case 8) via points.

On hardware (``port``; ``cdpr study latifi-rehab --port P``): the same scenario files and
controller run on the servos at ``port`` through the real-time runner
(:func:`cdprkit.hardware.runner.run_hardware`: extended-position mode, the register gains
written to Position P/I/D Gain, the via-point setpoints sent as Goal Position at ``rate``),
and the recorded runs are scored by the same :func:`_row`, rows marked ``source:
hardware``. Calibration: a calibration file (``calibration``), or, without one, the drum
zeros read at the home pose, where the platform must be when the study starts (as for
``cdpr hw home --recalibrate``). Before each case the servos drive the platform to the case's
first pose (:func:`cdprkit.hardware.runner.move_to_pose`). The quick hardware form runs the
quick cases for their first :data:`HW_QUICK_SECONDS` s only (short enough for CI on the
emulator); its verdicts are computed on those truncated runs and say so.
"""

from __future__ import annotations

import math
import time
from pathlib import Path
from typing import Any

import numpy as np

from .common import Figure, Study, StudyResult, check_run, png, pyplot

NAME = "latifi-rehab"
TITLE = "Seed 002: the 11 cases of Table 6 on the head-neck rehabilitation robot"
RPM = 2 * math.pi / 60
FAST = (229 * RPM, 37.45)
SLOW = (22.9 * RPM, 3.745)
REGISTER_GAINS = (240, 100, 600)
AXES = ("x", "y", "phi")

#: Table 6: case -> (shape spec, via points, profile)
CASES: dict[int, tuple[dict[str, Any], int, str]] = {
    1: ({"type": "infinity", "axis": "y", "width": 0.2, "height": 0.2}, 400, "fast"),
    2: ({"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2}, 400, "fast"),
    3: ({"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2}, 400, "slow"),
    4: ({"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2}, 400, "impulse"),
    5: ({"type": "infinity", "axis": "x", "width": 0.15, "height": 0.2}, 400, "fast"),
    6: ({"type": "infinity", "axis": "x", "width": 0.1, "height": 0.2}, 400, "fast"),
    7: ({"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2}, 200, "fast"),
    8: ({"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2}, 100, "fast"),
    9: ({"type": "circle", "radius": 0.1}, 50, "fast"),
    10: ({"type": "oval", "width": 0.2, "height": 0.1}, 50, "fast"),
    11: ({"type": "rectangle", "width": 0.2, "height": 0.2}, 100, "fast"),
}
QUICK_CASES = (2, 3, 7, 8)
#: s, length of each case of the quick hardware form
HW_QUICK_SECONDS = 3.0
#: rad/s, rad/s^2: servo profile of the moves to each case's first pose
MOVE_PROFILE = (3.0, 20.0)

#: Table 7 (ISE, IAE, ITAE x 10^3) and Table 8 (MSE) as printed; units not stated
PAPER_T7 = {
    1: (109.1, 49.2, 433, 91.7, 65.9, 180., 5.5, 3.5, 8.9),
    2: (79.9, 118.5, 110.1, 84.3, 94.4, 94.0, 3.8, 4.6, 5.7),
    3: (4.42, 12.9, 25.3, 18.2, 27.4, 46.3, 1.1, 1.2, 1.1),
    4: (7.6, 14.6, 56, 24.6, 28.8, 63.1, 1.3, 1.1, 4.0),
    5: (52.2, 54.4, 67.0, 75.6, 65.1, 72.3, 3.8, 3.2, 3.5),
    6: (57.5, 29.5, 33.7, 72.3, 46.3, 46.3, 1.1, 1.1, 1.1),
    7: (124.6, 154.0, 84.5, 74.7, 78.2, 58.7, 1.8, 2.1, 1.6),
    8: (180.0, 204.5, 186.2, 61.0, 65.2, 59.7, 0.7, 0.9, 0.7),
    9: (352.2, 270.5, 78.6, 121.8, 82.4, 50.9, 3.2, 2.2, 1.4),
    10: (86.4, 39.1, 72.0, 86.4, 39.1, 56.6, 2.3, 1.1, 2.0),
    11: (128.1, 143.2, 106.5, 125.5, 135.6, 87.7, 1.1, 1.1, 1.1),
}
PAPER_T8 = {
    1: (0.0198546, 4.54166e-5, 0.000399354), 2: (0.0788248, 0.000109321, 0.00010141),
    3: (0.0796382, 1.18746e-5, 2.33231e-5), 4: (0.0794159, 1.34455e-5, 5.16083e-5),
    5: (0.0790509, 5.01423e-5, 6.17174e-5), 6: (0.0792292, 2.72039e-5, 3.10304e-5),
    7: (0.0784167, 0.000285122, 0.000156169), 8: (0.0776027, 0.000763138, 0.000692195),
    9: (0.145861, 0.000499803, 0.000145248), 10: (0.0655273, 6.25239e-5, 0.000244869),
    11: (0.04491, 8.33048e-5, 5.3809e-5),
}
METRICS = ("ISE", "IAE", "ITAE", "MSE")


def _trajectory(case: int) -> dict[str, Any]:
    shape, n, profile = CASES[case]
    spec: dict[str, Any] = {"type": "via_points", "shape": dict(shape, period=10.0), "n": n}
    if profile == "impulse":
        spec.update(mode="step", step_time=0.1)
    else:
        v, a = FAST if profile == "fast" else SLOW
        spec.update(mode="trapezoidal", v_max=v, a_max=a)
    return spec


def scenario(case: int, rate: float = 500.0) -> dict[str, Any]:
    """The scenario of one case of Table 6 (see the module docstring)."""
    from ..control.joint_pid import dynamixel_gains_to_si
    from ..model import load_robot
    from ..trajectory import build_trajectory

    traj = _trajectory(case)
    T = build_trajectory(traj, load_robot("rehab1r2t")).duration
    gains = dynamixel_gains_to_si(*REGISTER_GAINS)
    return {"schema_version": 1, "name": f"latifi-case{case}", "robot": "rehab1r2t",
            "duration": round(T + 0.5, 3), "control_rate": rate,
            "plant": {"model": "elastic", "integrator": "rk4", "substeps": "auto"},
            "actuator": gains,
            "controller": {"type": "joint_pid", "output": "servo"},
            "trajectory": traj, "trajectory_end": "hold"}


def _row(case: int, run: Any) -> dict[str, Any]:
    from ..analysis.metrics import tracking_metrics

    ref = np.stack([run[f"{a}_ref"] for a in AXES], axis=1)
    act = np.stack([run[a] for a in AXES], axis=1)
    met = tracking_metrics(run.t, ref, act, list(AXES))
    shape, n, profile = CASES[case]
    dims = (f"{shape.get('width', 2 * shape.get('radius', 0)) * 100:g}x"
            f"{shape.get('height', 2 * shape.get('radius', 0)) * 100:g} cm")
    axis = f"-{shape['axis']}" if "axis" in shape else ""
    row: dict[str, Any] = {"case": case, "shape": f"{shape['type']}{axis} {dims}",
                           "via_points": n, "profile": profile,
                           "duration": float(run.t[-1])}
    for m in METRICS:
        for a in AXES:
            row[f"{m}_{a}"] = float(met[m][a])
    return row


def verdicts(rows: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """The thesis' findings, checked on the rows (each with the numbers it rests on)."""
    by = {r["case"]: r for r in rows}
    out = []
    if 2 in by and 3 in by:
        ise = {c: by[c]["ISE_x"] + by[c]["ISE_y"] for c in by}
        best = min(ise, key=ise.get)
        out.append({"finding": "the smallest acceleration (case 3) gives the best steady state "
                               "(smallest ISE x + y)",
                    "holds": best == 3, "case3_vs_case2": ise[3] < ise[2],
                    "numbers": {f"case {c}": ise[c] for c in sorted(ise)},
                    "best_case": best,
                    # ISE integrates over the run: case 3 lasts about 3 times longer; the
                    # time average (MSE) compares the error level itself
                    "best_case_mse": min(by, key=lambda c: by[c]["MSE_x"] + by[c]["MSE_y"]),
                    "durations": {f"case {c}": by[c]["duration"] for c in sorted(by)}})
    if all(c in by for c in (2, 7, 8)):
        itae = {c: by[c]["ITAE_x"] + by[c]["ITAE_y"] for c in (2, 7, 8)}
        out.append({"finding": "fewer via points give a better transient (ITAE x + y falls "
                               "from 400 to 200 to 100 via points)",
                    "holds": itae[8] < itae[7] < itae[2],
                    "numbers": {f"case {c} ({by[c]['via_points']} via points)": itae[c]
                                for c in (2, 7, 8)}})
    return out


def claims(found: list[dict[str, Any]]) -> list[dict[str, str]]:
    """The findings as ``{claim, verdict, evidence}`` rows (verdicts computed, the rule and
    the numbers in the evidence)."""
    out = []
    for f in found:
        nums = ", ".join(f"{k} {v:.3g}" for k, v in f["numbers"].items())
        rule = ("reproduced when case 3 has the smallest ISE x + y of the cases run"
                if "best_case" in f else
                "reproduced when ITAE x + y falls strictly from 400 to 200 to 100 via points")
        out.append({"claim": f["finding"],
                    "verdict": "reproduced" if f["holds"] else "not reproduced",
                    "evidence": f"{rule}; {nums}"})
    return out


def _text(rows: list[dict[str, Any]], found: list[dict[str, Any]],
          hardware: dict[str, Any] | None = None) -> list[str]:
    if hardware is None:
        where = "in simulation"
        text = ["Simulated with the joint_pid servo controller, the MX-64 servo model with "
                "the register gains P, I, D = 240, 100, 600 (SI via dynamixel_gains_to_si), "
                "the elastic cable plant at 500 Hz; metrics in SI units (m^2 s, m s, m s^2, "
                "m^2; phi in rad). The thesis' Tables 7-8 state no units and measure with "
                "OptiTrack; its rows stand beside ours for their ordering, not their values."]
    else:
        where = "on the hardware runs"
        cut = (f" Quick form: each case ran for its first {hardware['case_seconds']:g} s "
               "only, so the findings below are checked on truncated runs."
               if hardware["case_seconds"] else "")
        text = [f"Run on the servos at {hardware['port']} ({hardware['baud']} bps, Protocol "
                f"2.0, motors {hardware['ids']}) by the real-time runner at "
                f"{hardware['rate']:g} Hz: the joint_pid servo controller's goal positions, "
                "the register gains P, I, D = 240, 100, 600 written to the servos; poses "
                "from the encoders by forward kinematics; metrics in SI units (m^2 s, m s, "
                "m s^2, m^2; phi in rad), scored as the simulated runs. The thesis' Tables "
                "7-8 state no units and measure with OptiTrack; its rows stand beside ours "
                "for their ordering, not their values." + cut]
    for f in found:
        nums = ", ".join(f"{k}: {v:.3g}" for k, v in f["numbers"].items())
        verdict = "holds" if f["holds"] else "does not hold"
        extra = ""
        if "best_case" in f and not f["holds"]:
            extra = (f" (the smallest is case {f['best_case']}; case 3 "
                     f"{'is' if f['case3_vs_case2'] else 'is not'} below case 2, which "
                     "differs from it only by the profile)")
        if "best_case_mse" in f:
            durs = ", ".join(f"{k}: {v:.3g} s" for k, v in f["durations"].items())
            extra += (f"; by the time average MSE x + y the best is case {f['best_case_mse']}"
                      f" (run lengths {durs})")
        text.append(f"Finding: {f['finding']} - {verdict} {where}{extra}. {nums}.")
    return text


def _figure(runs: dict[int, Any], label: str = "Simulated") -> Figure:
    plt = pyplot()
    fig, ax = plt.subplots(figsize=(6, 5))
    for c, run in runs.items():
        ax.plot(run["x"], run["y"], lw=0.8, label=f"case {c}")
    c0 = next(iter(runs))
    ax.plot(runs[c0]["x_ref"], runs[c0]["y_ref"], "k--", lw=0.6, label=f"reference {c0}")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_aspect("equal")
    ax.legend(fontsize=7)
    fig.tight_layout()
    return Figure("paths", f"{label} platform paths of the cases (reference dashed)", png(fig))


def _hardware_runs(cases: tuple[int, ...], quick: bool, port: str, baud: int,
                   calibration: str | Path | None, rate: float, latency_ms: float
                   ) -> tuple[dict[int, Any], dict[str, Any]]:
    """Run the cases on the servos at ``port`` (see the module docstring); returns the
    recorded runs and what the report states about the bus."""
    from ..errors import HardwareError
    from ..hardware import Bus
    from ..hardware.calibration import calibrate, load_calibration
    from ..hardware.errors import RunStoppedError
    from ..hardware.runner import HardwareOptions, move_to_pose, run_hardware
    from ..model import load_robot
    from ..trajectory import build_trajectory

    rb = load_robot("rehab1r2t")
    cal = None if calibration is None else load_calibration(calibration, rb)
    ids = list(cal.ids) if cal is not None else list(range(1, rb.n_cables + 1))
    opt = HardwareOptions(rate=rate, pid=REGISTER_GAINS)
    runs: dict[int, Any] = {}
    per_case: dict[str, Any] = {}
    with Bus(port, baud=baud, protocol=2, latency_ms=latency_ms) as bus:
        try:
            for i in ids:
                bus.attach(i)
            bus.torque_off_all(ids)
            for i in ids:
                bus.set_mode(i, "extended_position")
                bus.set_pid(i, *REGISTER_GAINS)
            if cal is None:  # the platform is at the home pose now
                cal = calibrate(rb, ids, [bus.read_raw(i, "present_position") for i in ids])
            for c in cases:
                sc = scenario(c, rate=rate)
                if quick:
                    sc["duration"] = min(sc["duration"], HW_QUICK_SECONDS)
                q0 = build_trajectory(sc["trajectory"], rb).evaluate(np.zeros(1))[0][0]
                move_to_pose(bus, rb, cal, q0, profile=MOVE_PROFILE)
                r = run_hardware(sc, bus, cal, opt, robot=rb)
                term = r.termination
                if not term["completed"]:
                    raise RunStoppedError(f"study case {c} on {port} stopped at t = "
                                          f"{term['time']:.4g} s ({term['reason']}): "
                                          f"{term['message']}", term["reason"])
                used = [f"{a}{s}" for a in AXES for s in ("", "_ref")]
                if not all(np.all(np.isfinite(r[k])) for k in used):
                    raise HardwareError(f"study case {c} on {port}: non-finite poses")
                runs[c] = r
                per_case[str(c)] = {"timing": r.metadata["timing"],
                                    "bus": r.metadata["bus"]["stats"],
                                    "duration": sc["duration"]}
        finally:
            bus.torque_off_all(ids)
    info = {"port": port, "baud": baud, "protocol": 2, "rate": rate, "ids": ids,
            "calibration": str(calibration) if calibration is not None else
            "read at the home pose at the start",
            "case_seconds": HW_QUICK_SECONDS if quick else 0.0, "cases": per_case}
    return runs, info


def run(quick: bool = False, port: str | None = None, baud: int = 57600,
        calibration: str | Path | None = None, rate: float = 50.0,
        latency_ms: float = 16.0) -> StudyResult:
    """Simulate the cases (``quick``: cases 2, 3, 7 and 8, the ones the findings compare),
    or with ``port`` run them on the Dynamixel servos there (Protocol 2.0 at ``baud`` bps,
    the runner at ``rate`` Hz, ``latency_ms`` the serial adapter's latency; ``calibration``
    a calibration file, or None: calibrate at the home pose)."""
    from ..sim import simulate

    t0 = time.perf_counter()
    cases = QUICK_CASES if quick else tuple(CASES)
    rows, runs = [], {}
    hw = None
    if port is not None:
        runs, hw = _hardware_runs(cases, quick, port, int(baud), calibration, float(rate),
                                  float(latency_ms))
        for c in cases:
            rows.append({**_row(c, runs[c]), "source": "hardware"})
    else:
        for c in cases:
            sc = scenario(c)
            r = simulate(sc)
            check_run(r, sc["name"])
            rows.append(_row(c, r))
            runs[c] = r
    found = verdicts(rows)
    paper = [{"case": c, **{f"{m}_{a}": PAPER_T7[c][3 * i + j]
                            for i, m in enumerate(("ISE", "IAE", "ITAE_1e3"))
                            for j, a in enumerate(("x", "y", "z"))},
              **{f"MSE_{a}": PAPER_T8[c][j] for j, a in enumerate(("x", "y", "z"))},
              "units": "not stated in the thesis"} for c in cases]
    columns = ["case", "shape", "via_points", "profile", "duration"] + [
        f"{m}_{a}" for m in METRICS for a in AXES]
    settings: dict[str, Any] = {"register_gains": REGISTER_GAINS,
                                "profiles": {"fast": FAST, "slow": SLOW},
                                "cases": {c: scenario(c) for c in cases}, "findings": found}
    if hw is not None:
        columns.append("source")
        settings["hardware"] = hw
        settings["cases"] = {c: {**scenario(c, rate=hw["rate"]),
                                 "duration": hw["cases"][str(c)]["duration"]} for c in cases}
    return StudyResult(NAME, TITLE, "002", quick, columns, rows, paper,
                       _text(rows, found, hw), settings,
                       [_figure(runs, "Simulated" if hw is None else "Recorded (hardware)")],
                       time.perf_counter() - t0, claims=claims(found))


STUDY = Study(NAME, TITLE, "002",
              "The 11 via-point cases of Table 6 on rehab1r2t (servo model with register PID "
              "gains, trapezoidal profiles), scored as Tables 7-8, with the thesis' findings "
              "checked", run)
