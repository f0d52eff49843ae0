"""The real-time runner: a scenario's controller drives the servos at a fixed rate.

The same scenario file and controller as ``cdpr simulate``: :func:`cdprkit.sim.loop.prepare`
resolves the scenario at the hardware rate (reference, controller parameters, the controller's
robot model); every period the runner

1. reads the motors' present velocity and position in one group transfer (Sync Read on 2.0,
   Bulk Read on 1.0);
2. fills the measurement vector (:func:`cdprkit.control.base.meas_offsets`): motor angles
   from the encoders and the calibration (:mod:`.calibration`), cable lengths
   (:func:`cdprkit.kinematics.lengths_from_motor_angles`), the pose by forward kinematics
   (warm-started at the last pose), pose rate by a backward difference, the twist from it;
   tensions are not measured and are NaN (a controller that uses them gets NaN commands,
   which the limit check refuses: the run stops safely);
3. calls the controller's step;
4. checks every command *before* anything is sent (non-finite values are refused):
   position commands (``MOTOR_ANGLE``, ``LENGTH``) against the length limits (per cable: the
   range of the IK lengths over the workspace box, widened by ``length_margin``); torque
   commands (``TORQUE``, ``TENSION``) against the robot's tension limits (the tension
   ``g tau / r`` a torque holds statically, in ``[t_min, t_max]``) and against each motor's
   Current Limit register;
5. writes the goals in one Sync Write: Goal Position, or in current mode Goal Current
   ``I = -d tau / k_t`` (``tau`` the reel-in torque, ``tau = r t / g`` for a tension, ``d``
   the calibration's direction: positive current turns towards +ticks, paying out for
   ``d = +1``; ``k_t`` the model's torque constant,
   :attr:`cdprkit.hardware.control_table.ControlTable.torque_constant`).

Operating modes (Protocol 2.0): ``extended_position`` (default for position commands),
``position``, ``current_based_position`` (position commands; Goal Current, by default the
Current Limit, caps the servo's current) and ``current`` (default and required for torque
commands). Protocol 1.0 drives position commands only.

Bus Watchdog (2.0, register 98): armed at the start with ``watchdog`` seconds (default
5 control periods, at least 0.5 s, in 20 ms units: a loaded desktop stalls for a few
hundred ms now and then) just before the torque comes on, so that
a host that crashes or stalls leaves motors that stop by themselves; cleared (0) at every
exit the runner itself handles. A period that starts later than the watchdog period reads
the register: a tripped watchdog (-1) stops the run (``watchdog``), since the servos ignore
goals until it is cleared.

Safety: the measured cable lengths must stay inside the same limits as the commands (the
pose from forward kinematics is recorded, not used to stop: with measured, slightly
inconsistent lengths a redundant robot's orientation can be ill-conditioned). Every exit
(the end, an exception, a lost motor, a hardware error, SIGINT, SIGTERM) switches the torque
off on every motor, and the rows recorded so far are in the run directory (Parquet parts
every second), with ``metadata.json`` naming the reason and, for a fault, the motor and the
fault.

Timing: periods start on an absolute schedule ``t0 + k dt``; the start lateness (jitter) and
the periods whose work overran the next start (missed deadlines) are recorded. A period that
starts more than one period late re-anchors the schedule (no burst of catch-up periods); the
recorded time is the period's index times ``dt``, the reference's time.
"""

from __future__ import annotations

import math
import signal
import threading
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import ConfigError, HardwareError
from ..model.robot import Robot
from ..sim.run import twist_names
from .bus import Bus
from .calibration import Calibration
from .errors import CommError, LimitError, MotorLostError, ServoHardwareError, WatchdogError


@dataclass
class HardwareOptions:
    """How the runner drives the bus.

    Attributes
    ----------
    rate : Hz, the control rate on the hardware (the scenario's ``control_rate`` is
        replaced by it).
    mode : servo operating mode, or None: ``extended_position`` (multi-turn drums) for
        position commands, ``current`` for torque and tension commands.
    profile_velocity, profile_acceleration : rad/s, rad/s^2 (0: no profile).
    pid : (P, I, D) position gains in register units, or None to keep the servos' own.
    length_margin : m, widening of the per-cable length limits.
    start_tolerance : m, largest difference between the measured lengths and those of the
        reference's first pose at the start.
    watchdog : s, Bus Watchdog period (0: not armed; ignored on models without one; None:
        5 control periods, at least 0.5 s).
    goal_current : A, Goal Current in ``current_based_position`` mode (None: the Current
        Limit).
    """

    rate: float = 50.0
    mode: str | None = None
    profile_velocity: float = 0.0
    profile_acceleration: float = 0.0
    pid: tuple[int, int, int] | None = None
    length_margin: float = 0.01
    start_tolerance: float = 0.01
    chunk_seconds: float = 1.0
    watchdog: float | None = None
    goal_current: float | None = None


POSITION_MODES = ("extended_position", "position", "current_based_position")
TORQUE_MODES = ("current",)


@dataclass
class Timing:
    """Jitter and missed-deadline statistics of a run."""

    lateness: list[float] = field(default_factory=list)
    work: list[float] = field(default_factory=list)
    missed: int = 0

    def summary(self, dt: float) -> dict[str, Any]:
        late = np.asarray(self.lateness) if self.lateness else np.zeros(1)
        work = np.asarray(self.work) if self.work else np.zeros(1)
        return {"period": dt, "periods": len(self.lateness), "missed_deadlines": self.missed,
                "jitter_mean": float(late.mean()), "jitter_p99": float(np.quantile(late, .99)),
                "jitter_max": float(late.max()), "work_mean": float(work.mean()),
                "work_max": float(work.max())}


#: measurement fields the runner fills (tensions are not measured by position servos)
MEAS_PROVIDED = ("pose", "pose_rate", "twist", "lengths", "speeds", "motor_angles",
                 "motor_speeds")


class _Stop(BaseException):
    """SIGTERM during a run (handled like Ctrl-C)."""


def length_limits(robot: Robot, margin: float, points: int = 5) -> tuple[np.ndarray,
                                                                           np.ndarray]:
    """Per-cable (min, max) cable lengths (m) of the IK over a ``points^n`` grid of the
    workspace box, widened by ``margin``."""
    from ..kinematics import ik

    axes = [np.linspace(lo, hi, points) for lo, hi in zip(robot.lower, robot.upper,
                                                           strict=True)]
    grid = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, robot.n_dof)
    L = ik(robot, grid, check_bounds=False).lengths
    return L.min(axis=0) - margin, L.max(axis=0) + margin


def move_to_pose(bus: Bus, robot: Robot, calibration: Calibration, pose: object,
                 timeout: float = 10.0, tol_ticks: int = 2,
                 profile: tuple[float, float] | None = None) -> np.ndarray:
    """Drive the motors to the IK of ``pose`` under the servos' own position loop and wait
    until every encoder is within ``tol_ticks`` of its goal (a tripped Bus Watchdog is
    cleared first: it refuses goals). ``profile`` (rad/s, rad/s^2; RAM registers) is
    written first when given. Returns the encoder readings; the torque stays on.

    Raises
    ------
    LimitError
        The motors did not get there within ``timeout`` s (the motor farthest off named).
    """
    from ..kinematics import ik, motor_angles_from_lengths

    ids = list(calibration.ids)
    goal = calibration.ticks(motor_angles_from_lengths(
        robot, ik(robot, np.asarray(pose, float), check_bounds=False).lengths))
    for i in ids:
        if bus.protocol == 2 and bus.has_watchdog(i):
            bus.set_watchdog(i, 0)
        if profile is not None:
            bus.set_profile(i, *profile)
    bus.sync_write_raw("goal_position", {i: int(g) for i, g in zip(ids, goal, strict=True)})
    for i in ids:
        bus.torque(i, True)
    t_end = time.monotonic() + timeout
    while True:
        now = np.array([bus.read_raw(i, "present_position") for i in ids])
        off = np.abs(now - goal)
        if off.max() <= tol_ticks:
            return now
        if time.monotonic() > t_end:
            j = int(np.argmax(off))
            raise LimitError(f"motor {ids[j]} is still {int(off[j])} ticks from the pose "
                             f"{np.asarray(pose).tolist()} after {timeout:g} s")
        time.sleep(0.05)


def run_hardware(scenario: Any, bus: Bus, calibration: Calibration,
                 options: HardwareOptions | None = None, out_dir: str | Path | None = None,
                 robot: Robot | None = None) -> Any:
    """Drive the robot through ``scenario`` (a :class:`cdprkit.sim.Scenario` or a dict).

    Returns
    -------
    Run
        The recorded run (``metadata["source"] == "hardware"``); ``termination.reason`` is
        ``completed``, ``interrupted``, ``lost_motor``, ``hardware_error``, ``limit``,
        ``watchdog`` or ``bus_error``. With ``out_dir`` the run directory is written (also
        on a stop).
    """
    from ..control.base import CommandKind, meas_offsets, meas_size
    from ..dynamics import _kernels as DK
    from ..kinematics import fk, lengths_from_motor_angles
    from ..sim import Scenario, scenario_from_dict
    from ..sim.loop import prepare
    from ..sim.run import Run

    opt = options or HardwareOptions()
    if not (math.isfinite(opt.rate) and opt.rate > 0):
        raise ConfigError(f"--rate must be a positive number of Hz, got {opt.rate}")
    sc = scenario if isinstance(scenario, Scenario) else scenario_from_dict(scenario)
    if (sc.estimator or {}).get("kind", "none") != "none":
        raise ConfigError("the hardware runner does not run state estimators yet; remove the "
                          f"scenario's estimator section (kind {sc.estimator['kind']!r})")
    # the plant section is not used on hardware: its step check must not refuse the rate;
    # the servos measure everything but the tensions (prepare refuses a controller that
    # needs them, naming the field)
    sensors = sc.sensors.model_copy(update={"provide": [f for f in MEAS_PROVIDED]})
    sc = sc.model_copy(update={"control_rate": float(opt.rate), "sensors": sensors,
                               "plant": sc.plant.model_copy(update={"substeps": "auto"})})
    p = prepare(sc, robot=robot)
    rb = p.robot
    n, m = rb.n_dof, rb.n_cables
    kind = int(p.controller.kind)
    torque_cmd = kind in (CommandKind.TORQUE, CommandKind.TENSION)
    what = CommandKind(kind).name.lower()
    mode = opt.mode or ("current" if torque_cmd else "extended_position")
    if torque_cmd and (bus.protocol != 2 or mode not in TORQUE_MODES):
        raise ConfigError(f"controller {type(p.controller).__name__} commands {what}s: the "
                          "hardware runner sends them as Goal Current in current mode "
                          f"(Protocol 2.0); got mode {mode!r} on Protocol {bus.protocol}.0. "
                          "For position servos use a controller with motor-angle or length "
                          "commands (e.g. joint_pid with output: servo)")
    if not torque_cmd and mode not in POSITION_MODES:
        raise ConfigError(f"--mode {mode!r}: controller {type(p.controller).__name__} "
                          f"commands {what}s, which need a position mode "
                          f"({', '.join(POSITION_MODES)})")
    if bus.protocol == 1 and mode not in ("extended_position", "position"):
        raise ConfigError(f"--mode {mode!r}: Protocol 1.0 drives position and "
                          "extended_position only")
    wd_period = (min(2.54, 0.02 * math.ceil(max(0.5, 5.0 / opt.rate) / 0.02 - 1e-9))
                 if opt.watchdog is None else float(opt.watchdog))
    if not (math.isfinite(wd_period) and 0 <= wd_period <= 2.54):
        raise ConfigError(f"--watchdog must be 0 (off) or up to 2.54 s, got {wd_period}")
    if 0 < wd_period < 3.0 / opt.rate:
        raise ConfigError(f"--watchdog {wd_period:g} s is shorter than 3 control periods "
                          f"({3.0 / opt.rate:g} s at {opt.rate:g} Hz): ordinary jitter would "
                          "trip it")
    if calibration.robot != rb.name:
        raise ConfigError(f"the calibration is of robot {calibration.robot!r}, the scenario's "
                          f"robot is {rb.name!r}")
    ids = list(calibration.ids)
    lmin, lmax = length_limits(rb, opt.length_margin)
    off = meas_offsets(n, m)
    dt = p.dt
    cols = p.columns
    col = {c: j for j, c in enumerate(cols)}
    twist = twist_names(p.robot.dof_names)  # v_x, v_y, w_z: the simulator's twist columns
    writer = None
    if out_dir is not None:
        from ..runs import RunWriter, open_run_dir, write_scenario

        out_dir = open_run_dir(out_dir, name="--out")
        write_scenario(out_dir, sc.model_dump(mode="json"))
        writer = RunWriter(out_dir, cols)
    saver = _Saver(writer) if writer is not None else None
    rows: list[np.ndarray] = []
    pending: list[np.ndarray] = []
    timing = Timing()
    reason, message, fault_motor = "completed", "", None
    wd_units: dict[int, int] = {}
    wd_tripped: list[int] = []
    current_limit = np.full(m, np.nan)  # A, per motor (torque commands)
    kt = float("nan")
    cmd_limits = {"min": lmin, "max": lmax}
    k = 0
    old_term = None
    in_main = threading.current_thread() is threading.main_thread()
    if in_main:
        def _term(signum: int, frame: object) -> None:
            raise _Stop()
        old_term = signal.signal(signal.SIGTERM, _term)
    try:
        # ---------------------------------------------------------------- setup
        for i in ids:
            if i not in bus.motors:
                bus.attach(i)
        bus.torque_off_all(ids)
        for i in ids:
            if bus.protocol == 2 and bus.has_watchdog(i):
                bus.set_watchdog(i, 0)  # clear an earlier trip: goals are refused until then
            bus.set_mode(i, mode)
            if not torque_cmd:
                bus.set_profile(i, opt.profile_velocity, opt.profile_acceleration)
            if opt.pid is not None:
                bus.set_pid(i, *opt.pid)
        if torque_cmd or mode == "current_based_position":
            tab = bus.table(ids[0])
            kt = tab.torque_constant
            current_limit = np.array([tab["current_limit"].to_si(
                bus.read_raw(i, "current_limit")) for i in ids])
        if mode == "current_based_position":
            want = current_limit if opt.goal_current is None else \
                np.full(m, float(opt.goal_current))
            if np.any(~np.isfinite(want)) or np.any(want <= 0) or np.any(
                    want > current_limit + 1e-12):
                raise ConfigError(f"--goal-current {opt.goal_current} A: expected > 0 and at "
                                  f"most the Current Limit {current_limit.tolist()} A")
            for i, a in zip(ids, want, strict=True):
                bus.write(i, "goal_current", float(a))
        t_lo = rb.drum_radius * rb.t_min / rb.gear_ratio  # N m: torque of t_min, t_max
        t_hi = rb.drum_radius * rb.t_max / rb.gear_ratio
        if torque_cmd:
            cmd_limits = {"torque_min": t_lo, "torque_max": t_hi,
                          "current_limit": current_limit, "torque_constant": kt}
        regs = (["present_velocity", "present_position"] if bus.protocol == 2
                else ["present_position", "present_speed"])
        speed_reg = regs[0] if bus.protocol == 2 else regs[1]

        def read() -> tuple[np.ndarray, np.ndarray]:
            raw = bus.sync_read_regs(regs, ids)
            ticks = np.array([raw[i]["present_position"] for i in ids], float)
            tab = bus.table(ids[0])[speed_reg]
            if bus.protocol == 2:
                spd = np.array([tab.to_si(raw[i][speed_reg]) for i in ids])
            else:  # 1.0: bit 10 is the direction
                spd = np.array([tab.to_si(raw[i][speed_reg] & 1023)
                                * (-1 if raw[i][speed_reg] & 1024 else 1) for i in ids])
            return ticks, spd * np.asarray(calibration.direction)

        ticks, spd = read()
        ang = calibration.motor_angles(ticks)
        L = lengths_from_motor_angles(rb, ang)
        from ..kinematics import ik

        L_start = ik(rb, p.refs[0, :n], check_bounds=False).lengths
        gap = float(np.max(np.abs(L - L_start)))
        if gap > opt.start_tolerance:
            j = int(np.argmax(np.abs(L - L_start)))
            raise LimitError(f"the robot is not at the reference's start: cable "
                             f"{rb.cable_names[j]} (motor {ids[j]}) is {L[j] - L_start[j]:+.4g}"
                             f" m from it (tolerance {opt.start_tolerance:g} m); move it "
                             f"there first (`cdpr hw home {rb.name} --port ... --move`)")
        q = fk(rb, L, guess=p.refs[0, :n], tol=1e-6).pose
        meas = np.zeros(meas_size(n, m))
        qd = np.zeros(n)
        nu = np.zeros(n)
        nuref = np.zeros(n)

        def fill(q: np.ndarray, qd: np.ndarray, L: np.ndarray, ang: np.ndarray,
                 spd: np.ndarray) -> None:
            meas[off["pose"]] = q
            meas[off["pose_rate"]] = qd
            DK.twist_from_pose_rate(rb.motion.code, q, qd, nu)
            meas[off["twist"]] = nu
            meas[off["lengths"]] = L
            meas[off["speeds"]] = rb.drum_radius * spd / rb.gear_ratio
            meas[off["tensions"]] = np.nan
            meas[off["motor_angles"]] = ang
            meas[off["motor_speeds"]] = spd

        fill(q, qd, L, ang, spd)
        ctrl = p.controller
        state = np.ascontiguousarray(ctrl.initial_state(meas.copy(), p.refs[0]), float)
        ws = np.zeros(max(int(ctrl.workspace_size), 1))
        out = np.zeros(p.n_out)
        # load the compiled step (numba cache) now, not inside the first period
        ctrl.step(0.0, dt, meas.copy(), p.refs[0].copy(), p.params.copy(), state.copy(),
                  p.rob_c, ws, out)
        DK.twist_from_pose_rate(rb.motion.code, p.refs[0, :n].copy(), qd, nuref)
        chunk = max(1, int(opt.chunk_seconds / dt))
        if saver is not None:  # the writer thread's imports and first-write setup (~1 s,
            import pyarrow  # holding the GIL) before the loop starts, not in a period
            import pyarrow.parquet

            pyarrow.parquet.write_table(pyarrow.table({"t": np.zeros(2)}),
                                        pyarrow.BufferOutputStream())
        # hold the present position (current mode: no current until the first command),
        # arm the watchdog, then torque on; from here on the bus is never silent for long
        if torque_cmd:
            bus.sync_write_raw("goal_current", {i: 0 for i in ids})
        else:
            bus.sync_write_raw("goal_position", {i: int(t) for i, t in zip(ids, ticks,
                                                                             strict=True)})
        if wd_period > 0:
            for i in ids:
                if bus.protocol == 2 and bus.has_watchdog(i):
                    wd_units[i] = bus.set_watchdog(i, wd_period)
        for i in ids:
            bus.torque(i, True)
        # ---------------------------------------------------------------- loop
        t0 = last_io = time.perf_counter()
        q_prev = q.copy()
        for k in range(p.K):
            due = t0 + k * dt
            now = time.perf_counter()
            if now < due:
                time.sleep(due - now)
                now = time.perf_counter()
            timing.lateness.append(now - due)
            if wd_units and now - last_io > 0.9 * wd_period:  # silent near the period
                wd_tripped = bus.watchdog_tripped(ids)
                if wd_tripped:
                    raise WatchdogError(
                        f"the Bus Watchdog of motor(s) {wd_tripped} tripped at t = "
                        f"{k * dt:.4g} s: this host sent nothing for {now - last_io:.3g} s "
                        f"(watchdog {wd_period:g} s); the motors have stopped")
            if now - due > dt:  # more than a period behind: re-anchor, no catch-up burst
                t0 += now - due
            if k:
                ticks, spd = read()
                ang = calibration.motor_angles(ticks)
                L = lengths_from_motor_angles(rb, ang)
                res = fk(rb, L, guess=q_prev, tol=1e-6)
                q = res.pose
                qd = (q - q_prev) / dt
                fill(q, qd, L, ang, spd)
                bad = (L < lmin) | (L > lmax)
                if np.any(bad):
                    j = int(np.argmax(bad))
                    raise LimitError(f"the measured length of cable {rb.cable_names[j]} "
                                     f"(motor {ids[j]}) = {L[j]:.4g} m at t = {k * dt:.4g} s "
                                     f"left its limits [{lmin[j]:.4g}, {lmax[j]:.4g}] m")
            q_prev = q.copy()
            ref = p.refs[k]
            ctrl.step(k * dt, dt, meas, ref, p.params, state, p.rob_c, ws, out)
            cmd = out[:m].copy()
            if torque_cmd:
                _send_current(bus, rb, calibration, ids, cmd, what, kind, k * dt, t_lo, t_hi,
                              kt, current_limit)
            else:
                target = cmd if kind == CommandKind.MOTOR_ANGLE else \
                    rb.gear_ratio * (cmd - rb.home_lengths) / rb.drum_radius
                _send_position(bus, rb, calibration, ids, target, cmd, k * dt, lmin, lmax)
            last_io = time.perf_counter()
            # record (the simulator's columns)
            row = np.full(len(cols), np.nan)
            row[0] = k * dt
            DK.twist_from_pose_rate(rb.motion.code, ref[:n], ref[n:2 * n], nuref)
            for a, (d, v) in enumerate(zip(rb.dof_names, twist, strict=True)):
                row[col[f"{d}_ref"]] = ref[a]
                row[col[d]] = q[a]
                row[col[v]] = nu[a]
                row[col[f"{v}_ref"]] = nuref[a]
            for c_i, c in enumerate(rb.cable_names):
                row[col[f"length_{c}"]] = L[c_i]
                row[col[f"speed_{c}"]] = meas[off["speeds"]][c_i]
                row[col[f"motor_angle_{c}"]] = ang[c_i]
                row[col[f"motor_speed_{c}"]] = spd[c_i]
                row[col[f"cmd_{c}"]] = cmd[c_i]
            for a, name in enumerate(ctrl.aux_names):
                row[col[f"ctrl_{name}"]] = out[m + a]
            pending.append(row)
            if len(pending) >= chunk:
                block = np.array(pending)
                if saver is not None:
                    saver.put(block)
                rows.append(block)
                pending = []
            done = time.perf_counter()
            timing.work.append(done - now)
            if done > t0 + (k + 1) * dt:
                timing.missed += 1
    except (KeyboardInterrupt, _Stop):
        reason, message = "interrupted", "stopped by the user (SIGINT/SIGTERM)"
    except ServoHardwareError as e:
        reason, message, fault_motor = "hardware_error", str(e), e.motor_id
    except CommError as e:
        lost = MotorLostError(str(e), e.motor_id, e.result)
        reason, message, fault_motor = "lost_motor", str(lost), e.motor_id
    except WatchdogError as e:
        reason, message = "watchdog", str(e)
    except LimitError as e:
        reason, message = "limit", str(e)
    except HardwareError as e:
        reason, message = "bus_error", str(e)
    finally:
        not_off = _safe_torque_off(bus, ids)
        if wd_units:  # the runner is alive: disarm (and clear) the watchdog
            _safe_watchdog_off(bus, list(wd_units))
        if in_main and old_term is not None:
            signal.signal(signal.SIGTERM, old_term)
    if pending:
        block = np.array(pending)
        if saver is not None:
            saver.put(block)
        rows.append(block)
    if saver is not None:
        saver.close()
    data = np.concatenate(rows) if rows else np.zeros((0, len(cols)))
    meta = {"source": "hardware", "scenario": sc.model_dump(mode="json"), "robot": rb.name,
            "controller": type(p.controller).__name__, "command_kind": kind, "dt": dt,
            "bus": {"port": bus.port_name, "baud": bus.baud, "protocol": bus.protocol,
                    "ids": ids, "stats": bus.stats},
            "hardware": {"mode": mode, "profile_velocity": opt.profile_velocity,
                         "profile_acceleration": opt.profile_acceleration,
                         "pid_registers": list(opt.pid) if opt.pid else None,
                         "length_limits": {"min": lmin, "max": lmax},
                         "command_limits": cmd_limits,
                         "watchdog": {"period": wd_period if wd_units else 0.0,
                                      "registers": {str(i): u for i, u in wd_units.items()},
                                      "tripped": wd_tripped}},
            "timing": timing.summary(dt),
            "torque_off": {"confirmed": not not_off, "unconfirmed_ids": not_off},
            "termination": {"reason": reason, "completed": reason == "completed",
                            "time": float(data[-1, 0]) if len(data) else 0.0,
                            "steps": len(data), "message": message,
                            "motor": fault_motor}}
    run = Run(cols, data, meta)
    if out_dir is not None:
        from ..runs import finish_run_dir

        finish_run_dir(out_dir, run, rb.dof_names, plots=False, csv=True)
    return run


class _Saver:
    """Writes the recorded blocks to Parquet parts in a thread, so that disk and import
    latency never delay a control period."""

    def __init__(self, writer: Any) -> None:
        import queue

        self.writer = writer
        self.q: queue.Queue[np.ndarray | None] = queue.Queue()
        self.error: BaseException | None = None
        self.thread = threading.Thread(target=self._work, name="run-writer", daemon=True)
        self.thread.start()

    def _work(self) -> None:
        while True:
            block = self.q.get()
            if block is None:
                return
            try:
                self.writer.write_chunk(block)
            except BaseException as e:  # reported by close()
                self.error = e

    def put(self, block: np.ndarray) -> None:
        self.q.put(block)

    def close(self) -> None:
        self.q.put(None)
        while self.thread.is_alive():
            try:
                self.thread.join()
            except KeyboardInterrupt:  # a second Ctrl-C: still finish the log
                continue
        if self.error is not None:
            raise self.error


def _send_current(bus: Bus, rb: Robot, calibration: Calibration, ids: list[int],
                  cmd: np.ndarray, what: str, kind: int, t: float, t_lo: np.ndarray,
                  t_hi: np.ndarray, kt: float, current_limit: np.ndarray) -> None:
    """Check torque (or tension) commands against the tension limits and the Current Limit
    registers, then one Sync Write of Goal Current (nothing is sent when any is refused).

    ``tau = cmd`` (torque, N m, reel-in positive) or ``r t / g`` (tension, N); the current
    is ``I = -d tau / k_t`` (A; ``d`` the calibration's direction)."""
    from ..control.base import CommandKind

    if not np.all(np.isfinite(cmd)):
        raise LimitError(f"the controller commanded non-finite values at t = {t:.4g} s: "
                         f"{cmd.tolist()}")
    tau = cmd if kind == CommandKind.TORQUE else rb.drum_radius * cmd / rb.gear_ratio
    bad = (tau < t_lo - 1e-12) | (tau > t_hi + 1e-12)
    if np.any(bad):
        j = int(np.argmax(bad))
        tj = rb.gear_ratio[j] * tau[j] / rb.drum_radius[j]
        raise LimitError(f"commanded {what} of cable {rb.cable_names[j]} (motor {ids[j]}) = "
                         f"{cmd[j]:.4g} at t = {t:.4g} s holds a tension of {tj:.4g} N, "
                         f"outside the tension limits [{rb.t_min[j]:.4g}, "
                         f"{rb.t_max[j]:.4g}] N; nothing sent")
    amps = -np.asarray(calibration.direction, float) * tau / kt
    bad = np.abs(amps) > current_limit
    if np.any(bad):
        j = int(np.argmax(bad))
        raise LimitError(f"commanded current of motor {ids[j]} (cable {rb.cable_names[j]}) = "
                         f"{amps[j]:.4g} A at t = {t:.4g} s exceeds its Current Limit "
                         f"{current_limit[j]:.4g} A; nothing sent")
    bus.sync_write("goal_current", dict(zip(ids, amps, strict=True)))


def _send_position(bus: Bus, rb: Robot, calibration: Calibration, ids: list[int],
                   target: np.ndarray, cmd: np.ndarray, t: float, lmin: np.ndarray,
                   lmax: np.ndarray) -> None:
    """Check the motor-angle targets against the length limits, then one Sync Write of the
    goal positions (nothing is sent when any target is refused)."""
    from ..kinematics import lengths_from_motor_angles

    if not np.all(np.isfinite(target)):
        raise LimitError(f"the controller commanded non-finite values at t = {t:.4g} s: "
                         f"{cmd.tolist()}")
    Lc = lengths_from_motor_angles(rb, target)
    bad = (Lc < lmin) | (Lc > lmax)
    if np.any(bad):
        j = int(np.argmax(bad))
        raise LimitError(f"commanded length of cable {rb.cable_names[j]} (motor "
                         f"{ids[j]}) = {Lc[j]:.4g} m at t = {t:.4g} s is outside "
                         f"its limits [{lmin[j]:.4g}, {lmax[j]:.4g}] m; nothing sent")
    goal = calibration.ticks(target)
    bus.sync_write_raw("goal_position", {i: int(g) for i, g in zip(ids, goal, strict=True)})


def _safe_watchdog_off(bus: Bus, ids: list[int]) -> None:
    """Disarm the Bus Watchdog (best effort; the torque is already off)."""
    for i in ids:
        for _ in range(2):
            try:
                bus.set_watchdog(i, 0)
                break
            except KeyboardInterrupt:
                continue
            except Exception:
                break


def _safe_torque_off(bus: Bus, ids: list[int]) -> list[int]:
    """Torque off on every motor, whatever happens (a second Ctrl-C included)."""
    for _ in range(3):
        try:
            return bus.torque_off_all(ids)
        except KeyboardInterrupt:
            continue
        except Exception:  # the port itself failed: nothing more can be sent
            return list(ids)
    return list(ids)
