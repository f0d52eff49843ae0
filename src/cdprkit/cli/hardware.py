"""``cdpr hw``: scan, home, run, torque-off and emulate Dynamixel servos."""

from __future__ import annotations

import signal
import threading
from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import InputError
from ._common import Interrupted, console, print_json, robot_arg, table

hw_app = typer.Typer(name="hw", no_args_is_help=True,
                     help="Real servos: scan a Dynamixel bus, calibrate and home, run a "
                          "scenario, switch torque off, emulate a bus on a pty.")

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object (SI units).")]
PortOpt = Annotated[str, typer.Option("--port", help="Serial port (/dev/ttyUSB0, COM3, or the "
                                      "pty of `cdpr hw emulate`).", show_default=False)]
BaudOpt = Annotated[int, typer.Option("--baud", help="Baud rate (bps).")]
ProtoOpt = Annotated[int, typer.Option("--protocol", help="Dynamixel protocol, 1 or 2.")]
LatOpt = Annotated[float, typer.Option(
    "--latency", help="Serial latency (ms) the packet timeouts allow for (SDK default 16).")]
IdsOpt = Annotated[str | None, typer.Option(
    "--ids", help="Motor IDs, one per cable in cable order (default 1..m), e.g. 1,2,3,4.")]


def _ids(text: str | None, m: int | None = None, name: str = "--ids") -> list[int] | None:
    if text is None:
        return list(range(1, m + 1)) if m is not None else None
    out = []
    for part in text.replace(" ", "").split(","):
        if not part:
            continue
        lo, _, hi = part.partition("-")
        try:
            a, b = int(lo), int(hi or lo)
        except ValueError:
            raise InputError(f"{name}: {part!r} is not an ID or a range a-b") from None
        if not (0 <= a <= b <= 252):
            raise InputError(f"{name}: IDs must be in 0..252, got {part!r}")
        out += list(range(a, b + 1))
    if m is not None and len(out) != m:
        raise InputError(f"{name}: the robot has {m} cables: give {m} IDs, got {len(out)}")
    if len(set(out)) != len(out):
        raise InputError(f"{name}: repeated IDs in {text!r}")
    return out


def _bus(port: str, baud: int, protocol: int, retries: int = 2, latency: float = 16.0) -> Any:
    from ..hardware import Bus

    return Bus(port, baud=baud, protocol=protocol, retries=retries, latency_ms=latency).open()


def scan(port: PortOpt, protocol: ProtoOpt = 2,
         baud: Annotated[list[int] | None, typer.Option(
             "--baud", help="Baud rate(s) to try (repeat the option); default 57600.")] = None,
         all_bauds: Annotated[bool, typer.Option(
             "--all-bauds", help="Try every common Dynamixel baud rate.")] = False,
         ids: Annotated[str, typer.Option("--ids", help="IDs to ping (ranges a-b).")] = "0-252",
         latency: LatOpt = 16.0, json_out: JsonOpt = False) -> None:
    """Ping every ID at the given baud rates and list the motors that answer."""
    from ..hardware.bus import SCAN_BAUDS

    bauds = list(SCAN_BAUDS) if all_bauds else (baud or [57600])
    bus = _bus(port, bauds[0], protocol, retries=0, latency=latency)
    try:
        found = bus.scan(_ids(ids, name="--ids") or [], bauds)
    finally:
        bus.close()
    rows = [{"id": f.id, "baud": f.baud, "protocol": f.protocol,
             "model_number": f.model_number, "model": f.model} for f in found]
    if json_out:
        print_json({"port": port, "motors": rows})
    else:
        console.print(table(f"motors on {port}", ["id", "baud", "protocol", "model number",
                                                  "model"],
                            [[r["id"], r["baud"], r["protocol"], r["model_number"],
                              r["model"] or "?"] for r in rows]))
    if not found:
        raise typer.Exit(1)


def torque_off(port: PortOpt, ids: IdsOpt = None, baud: BaudOpt = 57600,
               protocol: ProtoOpt = 2, latency: LatOpt = 16.0, json_out: JsonOpt = False
               ) -> None:
    """Switch the torque off (broadcast, then confirmed per motor)."""
    bus = _bus(port, baud, protocol, latency=latency)
    try:
        want = _ids(ids)
        if want is None:
            want = [f.id for f in bus.scan(range(0, 253))]
        failed = bus.torque_off_all(want)
    finally:
        bus.close()
    if json_out:
        print_json({"port": port, "ids": want, "unconfirmed": failed})
    else:
        console.print(f"torque off on {len(want) - len(failed)} of {len(want)} motors"
                      + (f"; no confirmation from {failed}" if failed else ""))
    if failed:
        raise typer.Exit(1)


def home(robot: Annotated[str, typer.Argument(help="Robot name or YAML file.")],
         port: PortOpt, ids: IdsOpt = None, baud: BaudOpt = 57600, protocol: ProtoOpt = 2,
         calibration: Annotated[Path | None, typer.Option(
             "--calibration", help="Calibration file (default <robot>.calibration.json "
             "beside the robot file, or in the working directory for a library robot).")
         ] = None,
         pose: Annotated[str | None, typer.Option(
             "--pose", help="The known pose of the platform (default: home).")] = None,
         recalibrate: Annotated[bool, typer.Option(
             "--recalibrate", help="Calibrate again even when a calibration file exists.")
         ] = False,
         move: Annotated[bool, typer.Option(
             "--move", help="Drive the motors to the known pose, then check.")] = False,
         tol: Annotated[float, typer.Option("--tol", help="Largest length error (m).")] = 2e-3,
         mode: Annotated[str, typer.Option("--mode", help="Servo operating mode.")
                         ] = "extended_position",
         latency: LatOpt = 16.0, json_out: JsonOpt = False) -> None:
    """Calibrate the drum zeros at a known pose (seed 002 eq. 8), or check them.

    Without a calibration file (or with --recalibrate) the platform must be held at the
    known pose: the encoders are read and the drum zeros written to the calibration file.
    With one, the measured lengths are compared with the IK at the pose (exit 1 when they
    disagree by more than --tol); --move first drives the motors there (clearing a tripped
    Bus Watchdog).
    """

    import numpy as np

    from ..hardware.calibration import (
        calibrate,
        calibration_path,
        check_lengths,
        load_calibration,
    )
    from ._common import parse_numbers

    rb = robot_arg(robot)
    q = None if pose is None else np.asarray(parse_numbers(pose, "--pose"), float)
    if q is not None and q.shape != (rb.n_dof,):
        raise InputError(f"--pose needs {rb.n_dof} values ({', '.join(rb.dof_names)})")
    path = calibration or calibration_path(robot)
    want = _ids(ids, rb.n_cables)
    bus = _bus(port, baud, protocol, latency=latency)
    action = "checked"
    try:
        for i in want:
            bus.attach(i)
        if recalibrate or not path.exists():
            # a recalibration keeps the drums' winding directions of the file
            direction = load_calibration(path, rb).direction if path.exists() else None
            bus.torque_off_all(want)
            for i in want:
                bus.set_mode(i, mode)
            ticks = [bus.read_raw(i, "present_position") for i in want]
            cal = calibrate(rb, want, ticks, q, direction)
            cal.save(path)
            action = "calibrated"
        else:
            cal = load_calibration(path, rb)
            if cal.ids != want and ids is not None:
                raise InputError(f"--ids {want} differ from the calibration's {cal.ids}")
            want = cal.ids
            if move:
                from ..hardware.errors import LimitError
                from ..hardware.runner import move_to_pose

                try:
                    move_to_pose(bus, rb, cal, rb.home_pose if q is None else q)
                except LimitError:
                    pass  # not there in time: the check below reports how far off
                action = "moved and checked"
            ticks = [bus.read_raw(i, "present_position") for i in want]
    finally:
        bus.close()
    chk = check_lengths(rb, cal, ticks, q, tol)
    out = {"robot": rb.name, "calibration": str(path), "action": action, "ids": want,
           "zero_ticks": cal.zero_ticks, "theta0": cal.theta0, **chk}
    if json_out:
        print_json(out)
    else:
        console.print(f"{action}: {path}; largest length error {chk['max_error'] * 1e3:.3g} mm"
                      f" (tolerance {tol * 1e3:.3g} mm)")
    if not chk["ok"]:
        raise typer.Exit(1)


def run(scenario: Annotated[Path, typer.Argument(help="Scenario YAML (as for simulate).")],
        port: PortOpt, out: Annotated[Path | None, typer.Option(
            "--out", help="Run directory (default out/runs/<scenario name>-hw).")] = None,
        baud: BaudOpt = 57600, protocol: ProtoOpt = 2,
        calibration: Annotated[Path | None, typer.Option(
            "--calibration", help="Calibration file (default beside the robot file).")
        ] = None,
        rate: Annotated[float, typer.Option("--rate", help="Control rate on the bus (Hz).")
                        ] = 50.0,
        profile_velocity: Annotated[float, typer.Option(
            "--profile-velocity", help="Servo profile velocity (rad/s; 0 none).")] = 0.0,
        profile_acceleration: Annotated[float, typer.Option(
            "--profile-acceleration", help="Servo profile acceleration (rad/s^2).")] = 0.0,
        pid: Annotated[str | None, typer.Option(
            "--pid", help="Servo position P,I,D gains in register units (e.g. 240,100,600)."
        )] = None,
        retries: Annotated[int, typer.Option("--retries", help="Retries per transfer.")] = 2,
        mode: Annotated[str | None, typer.Option(
            "--mode", help="Servo operating mode: extended_position, position, "
            "current_based_position (position commands) or current (torque and tension "
            "commands); default by the controller's commands.")] = None,
        goal_current: Annotated[float | None, typer.Option(
            "--goal-current", help="Goal Current (A) capping current_based_position mode "
            "(default: the Current Limit).")] = None,
        watchdog: Annotated[float | None, typer.Option(
            "--watchdog", help="Bus Watchdog period (s, 20 ms units; 0 off; default 5 "
            "periods, at least 0.5 s): the servos stop when this host sends nothing for "
            "that long.")] = None,
        latency: LatOpt = 16.0, json_out: JsonOpt = False) -> None:
    """Drive the robot through a scenario with the scenario's controller, on real servos."""
    from ..hardware.calibration import calibration_path, load_calibration
    from ..hardware.runner import HardwareOptions, run_hardware
    from ..model import load_robot
    from ..sim import load_scenario

    sc = load_scenario(scenario)
    rb = load_robot(sc.robot)
    cal = load_calibration(calibration or calibration_path(sc.robot), rb)
    gains = None
    if pid is not None:
        parts = [p for p in pid.split(",") if p.strip()]
        try:
            gains = tuple(int(p) for p in parts)
        except ValueError:
            raise InputError(f"--pid: expected three integers P,I,D, got {pid!r}") from None
        if len(gains) != 3:
            raise InputError(f"--pid: expected three integers P,I,D, got {pid!r}")
    opt = HardwareOptions(rate=rate, profile_velocity=profile_velocity,
                          profile_acceleration=profile_acceleration, pid=gains, mode=mode,
                          goal_current=goal_current, watchdog=watchdog)
    out_dir = out if out is not None else Path("out") / "runs" / f"{sc.name}-hw"
    bus = _bus(port, baud, protocol, retries, latency)
    try:
        res = run_hardware(sc, bus, cal, opt, out_dir=out_dir, robot=rb)
    finally:
        bus.close()
    term = res.termination
    if term["reason"] == "interrupted":
        raise Interrupted(f"stopped at t = {term['time']:.4g} s, torque off; the {len(res)} "
                          f"rows recorded are in {out_dir}")
    summary = {"out_dir": str(out_dir), "termination": term, "timing": res.metadata["timing"],
               "bus": res.metadata["bus"]["stats"],
               "torque_off": res.metadata["torque_off"]}
    if json_out:
        print_json(summary)
    else:
        tm = res.metadata["timing"]
        console.print(f"[bold]{sc.name}[/] on {port}: {term['reason']} at t = "
                      f"{term['time']:.4g} s; jitter max {tm['jitter_max'] * 1e3:.3g} ms, "
                      f"{tm['missed_deadlines']} missed deadlines; torque off; run in "
                      f"{out_dir}" + (f"\n{term['message']}" if term["message"] else ""))
    if not term["completed"]:
        raise typer.Exit(1)


def emulate(robot: Annotated[str, typer.Argument(help="Robot name or YAML file.")],
            ids: IdsOpt = None, protocol: ProtoOpt = 2, baud: BaudOpt = 57600,
            model: Annotated[str | None, typer.Option(
                "--model", help="MX-64(2.0), MX-64 (Protocol 1.0) or XM430-W350.")] = None,
            drop_rate: Annotated[float, typer.Option("--drop-rate")] = 0.0,
            corrupt_rate: Annotated[float, typer.Option("--corrupt-rate")] = 0.0,
            absent: Annotated[str | None, typer.Option(
                "--absent", help="IDs that never answer.")] = None,
            late: Annotated[list[str] | None, typer.Option(
                "--late", help="ID:SECONDS extra delay of a motor (repeatable).")] = None,
            lose: Annotated[list[str] | None, typer.Option(
                "--lose", help="ID:N a motor stops answering after N status packets.")] = None,
            hw_error: Annotated[list[str] | None, typer.Option(
                "--hw-error", help="ID:FAULT:N latch a hardware fault (overload, "
                "overheating, input voltage, ...) after N status packets.")] = None,
            spike_rate: Annotated[float, typer.Option("--spike-rate")] = 0.0,
            spike: Annotated[float, typer.Option("--spike", help="Spike length (s).")] = 0.1,
            seed: Annotated[int, typer.Option("--seed")] = 0,
            json_out: JsonOpt = False) -> None:
    """Serve emulated Dynamixel servos of ROBOT on a pseudo-terminal until stopped."""
    from ..hardware.emulator import Emulator, Faults

    rb = robot_arg(robot)

    def pairs(items: list[str] | None, name: str, parts: int) -> list[list[str]]:
        out = []
        for it in items or []:
            p = it.rsplit(":", parts - 1) if parts == 2 else it.split(":")
            if len(p) != parts:
                form = "ID:VALUE" if parts == 2 else "ID:FAULT:N"
                raise InputError(f"{name} {it!r}: expected {form}")
            out.append(p)
        return out

    try:
        faults = Faults(drop_rate=drop_rate, corrupt_rate=corrupt_rate,
                        absent=set(_ids(absent, name="--absent") or []),
                        late={int(a): float(b) for a, b in pairs(late, "--late", 2)},
                        lose_after={int(a): int(b) for a, b in pairs(lose, "--lose", 2)},
                        hw_error={int(a): (f, int(n)) for a, f, n in
                                  pairs(hw_error, "--hw-error", 3)},
                        spike_rate=spike_rate, spike=spike, seed=seed)
    except ValueError as e:
        raise InputError(f"fault options: {e}") from None
    emu = Emulator(rb, _ids(ids, rb.n_cables), protocol, baud, model, faults)
    stop = threading.Event()

    def _stop(signum: int, frame: object) -> None:
        stop.set()

    old = signal.signal(signal.SIGTERM, _stop)
    port = emu.start()
    info = {"port": port, "robot": rb.name, "ids": list(emu.servos), "protocol": protocol,
            "baud": baud, "model": emu.table.model, "model_number": emu.table.model_number}
    try:
        if json_out:
            print_json(info)
        else:
            console.print(f"emulating {len(emu.servos)} {emu.table.model} servos of "
                          f"{rb.name} on [bold]{port}[/] (Protocol {protocol}.0, {baud} bps); "
                          "Ctrl-C stops")
        while not stop.wait(0.2):
            if emu.error is not None:
                raise emu.error
    except KeyboardInterrupt:
        pass
    finally:
        emu.stop()
        signal.signal(signal.SIGTERM, old)


def register(app: typer.Typer) -> None:
    """Add the ``hw`` command group to ``app``."""
    hw_app.command("scan")(scan)
    hw_app.command("home")(home)
    hw_app.command("run")(run)
    hw_app.command("torque-off")(torque_off)
    hw_app.command("emulate")(emulate)
    app.add_typer(hw_app, name="hw")
