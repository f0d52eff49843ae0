"""A Dynamixel bus on a pseudo-terminal, served to the unmodified SDK.

:class:`Emulator` opens a pty pair (``os.openpty``, raw mode), keeps the master side and
hands out the slave's device name as the serial port. A thread parses the instruction
packets (:mod:`.packets`), answers as the servos would (:mod:`.motor`: control-table memory
with EEPROM/RAM rules; model numbers: MX-64(2.0) 311, MX-64 (1.0) 310, XM430-W350 1020) and
moves the simulated robot behind the motors (:mod:`.plant`).

Timing: a status packet leaves ``Return Delay Time`` (register 9 / 5, 2 us units) after the
instruction's last byte, and the bytes take ``10 / baud`` s each (8N1), both at the
configured baud rate; the motors of a sync/bulk read answer one after the other. A client
whose port is set to another baud rate (the pty reports the speed the client set) is not
understood, as on a real bus, so a scan over baud rates finds the motors only at theirs.

Fault injection (:class:`Faults`, changeable while serving): dropped and corrupted status
packets at a rate, absent motors, late motors (extra delay per packet), a motor lost after
``N`` status packets, a hardware error latched after ``N`` status packets (Hardware Error
Status bit and the alert bit on 2.0, the status error bit on 1.0; the torque goes off as the
Shutdown register prescribes), and latency spikes at a rate.

Operating modes behind the motors (2.0): the position modes drive the servo model of the
plant (position, extended position, and current-based position, whose torque is limited to
``kt |Goal Current|``); **current mode** (Operating Mode 0) drives the plant with motor
torques ``kt * Goal Current`` (clipped to Current Limit; ``kt`` the model's
:attr:`~cdprkit.hardware.control_table.ControlTable.torque_constant`) when every motor is in
it (a mix of current and position modes is emulated as position control). Present Position
is multi-turn in every mode but position mode.

**Bus Watchdog** (2.0, address 98, 20 ms units; e-Manual "Bus Watchdog"): while Torque
Enable is 1 and the register is 1..127, a motor whose bus has carried no instruction packet
for that long stops (position modes hold the present angle, current mode outputs no current)
and sets the register to -1 (Bus Watchdog Error); the goal registers (Goal PWM, Current,
Velocity, Position) then answer writes with a data range error until 0 is written to the
register. The torque stays on, as on the servo.
"""

from __future__ import annotations

import os
import random
import select
import sys
import termios
import threading
import time
import tty
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ...errors import InputError
from ...model import Robot, load_robot
from ..control_table import TICK_RAD, ControlTable, table_for
from ..errors import HW_ERROR_BITS, P1_ERROR_BITS
from . import packets as P
from .motor import ERR_CRC, ERR_INSTRUCTION, MotorMemory
from .plant import PlantSim

FAULT_NAMES = tuple(HW_ERROR_BITS.values())


@dataclass
class Faults:
    """Injected faults; every field may be changed while the emulator serves.

    Attributes
    ----------
    drop_rate, corrupt_rate : float
        Probability that a status packet is not sent / has one byte flipped.
    absent : set of int
        Motors that never answer.
    late : dict id -> s
        Extra delay of every status packet of that motor.
    lose_after : dict id -> int
        The motor stops answering after this many status packets.
    hw_error : dict id -> (fault, int)
        Latch hardware fault ``fault`` (one of :data:`FAULT_NAMES`) after this many status
        packets of that motor.
    spike_rate, spike : float
        Probability of a latency spike per status packet, and its length (s).
    seed : int
    """

    drop_rate: float = 0.0
    corrupt_rate: float = 0.0
    absent: set[int] = field(default_factory=set)
    late: dict[int, float] = field(default_factory=dict)
    lose_after: dict[int, int] = field(default_factory=dict)
    hw_error: dict[int, tuple[str, int]] = field(default_factory=dict)
    spike_rate: float = 0.0
    spike: float = 0.1
    seed: int = 0

    def check(self) -> None:
        for name in ("drop_rate", "corrupt_rate", "spike_rate"):
            v = getattr(self, name)
            if not 0.0 <= v <= 1.0:
                raise InputError(f"fault {name} must be in [0, 1], got {v}")
        for i, (fault, _n) in self.hw_error.items():
            if fault not in FAULT_NAMES:
                raise InputError(f"hardware fault {fault!r} of motor {i}: expected one of "
                                 f"{', '.join(FAULT_NAMES)}")


@dataclass
class _Servo:
    mem: MotorMemory
    cable: int
    zero: int  # encoder ticks at motor angle 0 (the home pose)
    profile: Any = None
    answered: int = 0


class Emulator:
    """Emulated Dynamixel servos of ``robot`` on a pty.

    Parameters
    ----------
    robot : Robot or str
    ids : sequence of int, optional
        Motor IDs, one per cable in cable order (default ``1..m``).
    protocol : {1, 2}
    baud : int
        Baud rate of the bus (bps); the motors' Baud Rate registers are set to it.
    model : str, optional
        Control-table model (default ``MX-64(2.0)`` on 2.0, ``MX-64`` on 1.0).
    faults : Faults, optional
    zero_ticks : sequence of int, optional
        Encoder reading of each motor at the home pose (default ``1024 + 512 k``): the drum
        zeros that calibration has to find.
    pose : (n,) array_like, optional
        Initial pose of the simulated platform (default home).
    """

    def __init__(self, robot: Robot | str, ids: list[int] | None = None, protocol: int = 2,
                 baud: int = 57600, model: str | None = None, faults: Faults | None = None,
                 zero_ticks: list[int] | None = None, pose: object | None = None) -> None:
        self.robot = robot if isinstance(robot, Robot) else load_robot(robot)
        m = self.robot.n_cables
        ids = list(range(1, m + 1)) if ids is None else [int(i) for i in ids]
        if len(ids) != m or len(set(ids)) != m or not all(0 <= i <= 252 for i in ids):
            raise InputError(f"--ids: robot {self.robot.name!r} has {m} cables: expected {m} "
                             f"distinct motor IDs in 0..252, got {ids}")
        if protocol not in (1, 2):
            raise InputError(f"--protocol must be 1 or 2, got {protocol}")
        self.protocol = protocol
        self.table: ControlTable = table_for(model or ("MX-64(2.0)" if protocol == 2
                                                       else "MX-64"))
        if self.table.protocol != protocol:
            raise InputError(f"model {self.table.model} speaks Protocol {self.table.protocol}"
                             f".0, not {protocol}.0")
        from dynamixel_sdk import PortHandler

        if PortHandler("").getCFlagBaud(int(baud)) <= 0:
            raise InputError(f"--baud {baud}: not a baud rate the Dynamixel SDK supports")
        self.baud = int(baud)
        self.faults = faults or Faults()
        self.faults.check()
        zeros = [1024 + 512 * k for k in range(m)] if zero_ticks is None else list(zero_ticks)
        if len(zeros) != m:
            raise InputError(f"zero_ticks needs {m} values")
        self.plant = PlantSim(self.robot, pose)
        self.plant.set_motor_limits(self.table.stall_torque, self.table.no_load_speed)
        from ..control_table import register_for_baud
        from .plant import Profile

        self.servos: dict[int, _Servo] = {}
        for k, i in enumerate(ids):
            mem = MotorMemory(self.table, i)
            mem.set("baud_rate", register_for_baud(protocol, self.baud))
            s = _Servo(mem, k, int(zeros[k]))
            s.profile = Profile(float(self.plant.motor_angles[k]))
            self.servos[i] = s
        self._apply_gains()
        self._rng = random.Random(self.faults.seed)
        self.counts = {"packets": 0, "bad_crc": 0, "answered": 0, "dropped": 0,
                       "corrupted": 0, "spikes": 0, "ignored_baud": 0,
                       "watchdog_trips": 0}
        self._t0 = time.monotonic()
        self._stop = threading.Event()
        self._thread: threading.Thread | None = None
        self._master = self._slave = -1
        self.port = ""
        self.error: BaseException | None = None
        self._switch: float | None = None
        self._lock = threading.Lock()
        self._last_inst = 0.0  # time (s since start) of the last instruction packet
        self._sync_registers(0.0)

    # ------------------------------------------------------------------ lifecycle
    def start(self) -> str:
        """Open the pty and serve in a daemon thread; returns the port name."""
        self._master, self._slave = os.openpty()
        tty.setraw(self._master)
        tty.setraw(self._slave)
        self.port = os.ttyname(self._slave)
        self._t0 = time.monotonic()
        self.plant.t = 0.0
        # in the client's process the SDK spins on the port while it waits for a status
        # packet; a short GIL switch interval lets this thread answer in time
        self._switch = sys.getswitchinterval()
        sys.setswitchinterval(min(self._switch, 2e-4))
        self._thread = threading.Thread(target=self._serve, name="dxl-emulator", daemon=True)
        self._thread.start()
        return self.port

    def stop(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
        for fd in (self._master, self._slave):
            if fd >= 0:
                try:
                    os.close(fd)
                except OSError:
                    pass
        self._master = self._slave = -1
        if self._switch is not None:
            sys.setswitchinterval(self._switch)
            self._switch = None

    def __enter__(self) -> Emulator:
        self.start()
        return self

    def __exit__(self, *exc: object) -> None:
        self.stop()

    def now(self) -> float:
        return time.monotonic() - self._t0

    # ------------------------------------------------------------------ introspection
    def true_pose(self) -> np.ndarray:
        """The simulated platform's pose now (m, rad)."""
        with self._lock:
            self._advance(self.now())
            return self.plant.pose

    def torque_on(self) -> dict[int, bool]:
        return {i: bool(s.mem.get("torque_enable")) for i, s in self.servos.items()}

    def watchdog_tripped(self) -> dict[int, bool]:
        """Per motor: Bus Watchdog Error (register 98 = -1)."""
        if self.protocol != 2:
            return {i: False for i in self.servos}
        with self._lock:
            self._check_watchdog(self.now())
            return {i: s.mem.get("bus_watchdog") == -1 for i, s in self.servos.items()}

    # ------------------------------------------------------------------ plant coupling
    def _apply_gains(self) -> None:
        from ...control.joint_pid import dynamixel_gains_to_si

        if self.protocol == 2:
            g = [dynamixel_gains_to_si(s.mem.get("position_p_gain"),
                                       s.mem.get("position_i_gain"),
                                       s.mem.get("position_d_gain"),
                                       stall_torque=self.table.stall_torque)
                 for s in self.servos.values()]
        else:
            # 1.0: the e-Manual's internal gains Kp = P/8, Ki = I*1000/2048 (per s),
            # Kd = D*4/1000 (s) (trajectory.units.p1_pid_internal), on the same torque per
            # tick as 2.0 with 100 % = 1023 (Max Torque): through dynamixel_gains_to_si with
            # table values that give exactly Kp c, Ki c and Kd c (an emulator assumption)
            from ...trajectory.units import p1_pid_internal

            cyc = 1e-3
            g = []
            for s in self.servos.values():
                k = p1_pid_internal(s.mem.get("p_gain"), s.mem.get("i_gain"),
                                    s.mem.get("d_gain"))
                g.append(dynamixel_gains_to_si(128 * k["kp"], 65536 * k["ki"] * cyc,
                                               16 * k["kd"] / cyc, pwm_full=1023.0,
                                               cycle=cyc, stall_torque=self.table.stall_torque))
        self.plant.set_gains(*(float(np.mean([x[k] for x in g])) for k in ("kp", "ki", "kd")))

    def _profile_limits(self, s: _Servo) -> tuple[float, float]:
        mem = self.table
        if self.protocol == 2:
            return (mem["profile_velocity"].to_si(s.mem.get("profile_velocity")),
                    mem["profile_acceleration"].to_si(s.mem.get("profile_acceleration")))
        return (mem["moving_speed"].to_si(s.mem.get("moving_speed")),
                mem["goal_acceleration"].to_si(s.mem.get("goal_acceleration")))

    def _goal_angle(self, s: _Servo) -> float:
        return (s.mem.get("goal_position") - s.zero) * TICK_RAD

    def _current_mode(self) -> bool:
        """Every motor in current mode (2.0 Operating Mode 0): torques drive the plant."""
        return self.protocol == 2 and all(s.mem.get("operating_mode") == 0
                                          for s in self.servos.values())

    def _goal_torques(self) -> np.ndarray:
        """Motor torques (N m, reel-in positive) of the Goal Current registers: the servo
        turns towards +ticks (paying out) under positive current; a tripped watchdog
        outputs none."""
        t = self.table
        out = np.zeros(len(self.servos))
        for s in self.servos.values():
            if s.mem.get("bus_watchdog") == -1:
                continue
            lim = s.mem.get("current_limit")
            raw = max(-lim, min(lim, s.mem.get("goal_current")))
            out[s.cable] = -t.torque_constant * t["goal_current"].to_si(raw)
        return out

    def _torque_limit(self) -> float:
        """Servo-model torque limit (N m): the stall torque, or in current-based position
        mode ``kt |Goal Current|`` (the smallest of the motors': one servo model)."""
        t = self.table
        lim = t.stall_torque
        if self.protocol == 2:
            for s in self.servos.values():
                if s.mem.get("operating_mode") == 5:
                    cur = min(abs(s.mem.get("goal_current")), s.mem.get("current_limit"))
                    lim = min(lim, t.torque_constant * t["goal_current"].to_si(cur))
        return lim

    def _check_watchdog(self, now: float) -> None:
        """Trip the Bus Watchdog of every armed motor whose bus has been silent longer than
        its period (the plant is first brought to the moment it tripped)."""
        if self.protocol != 2:
            return
        for s in self.servos.values():
            wd = s.mem.get("bus_watchdog")
            if wd <= 0 or not s.mem.get("torque_enable"):
                continue
            t_trip = self._last_inst + wd * 0.02
            if now <= t_trip:
                continue
            self._advance(t_trip)
            s.mem.set("bus_watchdog", -1)
            self.counts["watchdog_trips"] += 1
            # stop: hold the present angle (position modes; current mode: no current)
            s.profile.start = s.profile.goal = float(self.plant.motor_angles[s.cable])
            s.profile.T = 0.0

    def _advance(self, now: float) -> None:
        """Bring the plant to ``now`` under the servos' profiles (or goal currents)."""
        servos = list(self.servos.values())
        self.plant.holding = not all(s.mem.get("torque_enable") for s in servos)
        if self._current_mode():
            self.plant.set_command_kind("torque")
            try:
                self.plant.advance(now, self._goal_torques())
            except FloatingPointError:
                for s in servos:
                    self._latch(s, "overload")
            self._sync_registers(now)
            return
        self.plant.set_command_kind("motor_angle")
        self.plant.set_motor_limits(self._torque_limit(), self.table.no_load_speed)

        def setpoints(t: np.ndarray) -> np.ndarray:
            """(steps, m) motor-angle setpoints at the times ``t`` (steps,)."""
            out = np.empty((t.shape[0], len(servos)))
            for s in servos:
                out[:, s.cable] = s.profile.at(t)
            return out

        def constant(t0: float, t1: float) -> bool:
            return not any(s.profile.moving(t0) for s in servos)

        try:
            self.plant.advance(now, setpoints, constant)
        except FloatingPointError:
            for s in servos:  # as an overloaded servo would: torque off, fault latched
                self._latch(s, "overload")
        self._sync_registers(now)

    def _sync_registers(self, now: float) -> None:
        ang = self.plant.motor_angles
        spd = self.plant.motor_speeds
        tq = self.plant.torques
        kt = self.table.torque_constant
        for s in self.servos.values():
            k = s.cable
            ticks = s.zero + round(ang[k] / TICK_RAD)
            if not s.mem.multi_turn():
                ticks %= 4096
            t = self.table
            if self.protocol == 2:
                s.mem.set("present_position", ticks)
                s.mem.set("present_velocity", t["present_velocity"].from_si(spd[k]))
                cur = -tq[k] / kt if s.mem.get("torque_enable") else 0.0
                if s.mem.get("torque_enable") and self._current_mode():
                    cur = -self._goal_torques()[k] / kt
                lim = t["present_current"].bounds()
                s.mem.set("present_current", max(lim[0], min(lim[1],
                                                             t["present_current"].from_si(cur))))
                s.mem.set("moving", int(s.profile.moving(now) or abs(spd[k]) > 0.02))
                s.mem.set("position_trajectory", s.zero + round(s.profile.at(now)
                                                                    / TICK_RAD))
                s.mem.set("realtime_tick", int(now * 1000) % 32768)
                s.mem.set("hardware_error_status", s.mem.fault_bits)
            else:
                s.mem.set("present_position", ticks)
                sp = t["present_speed"].from_si(abs(spd[k]))
                s.mem.set("present_speed", min(sp, 1023) | (1024 if spd[k] < 0 else 0))
                s.mem.set("moving", int(s.profile.moving(now)))

    def _after_write(self, s: _Servo, address: int, length: int, now: float) -> None:
        names = {r.name for r in self.table.registers.values()
                 if r.address < address + length and address < r.address + r.size}
        if names & {"position_p_gain", "position_i_gain", "position_d_gain", "p_gain",
                    "i_gain", "d_gain"}:
            self._apply_gains()
        if "torque_enable" in names and s.mem.get("torque_enable"):
            s.profile.start = s.profile.goal = float(self.plant.motor_angles[s.cable])
            s.profile.T = 0.0
        if names & {"goal_position", "torque_enable"} and s.mem.get("torque_enable"):
            v, a = self._profile_limits(s)
            s.profile.retarget(now, self._goal_angle(s), v, a)

    def _latch(self, s: _Servo, fault: str) -> None:
        if self.protocol == 2:
            bit = {v: k for k, v in HW_ERROR_BITS.items()}[fault]
        else:
            bit = {v: k for k, v in P1_ERROR_BITS.items()}.get(fault, 5)
        s.mem.fault_bits |= 1 << bit
        s.mem.set("torque_enable", 0)
        self.plant.holding = True

    # ------------------------------------------------------------------ serving
    def _client_baud_ok(self) -> bool:
        code = getattr(termios, f"B{self.baud}", None)
        if code is None:
            return True
        try:
            return termios.tcgetattr(self._slave)[4] == code
        except termios.error:
            return True

    def _serve(self) -> None:
        parser = P.Parser(self.protocol)
        try:
            while not self._stop.is_set():
                r, _, _ = select.select([self._master], [], [], 0.005)
                if not r:
                    with self._lock:
                        self._check_watchdog(self.now())
                    continue
                try:
                    data = os.read(self._master, 4096)
                except OSError:
                    if self._stop.is_set():
                        return
                    time.sleep(0.01)
                    continue
                t_in = time.monotonic()
                if not self._client_baud_ok():
                    self.counts["ignored_baud"] += len(data)
                    parser.buf.clear()
                    continue
                for pkt in parser.feed(data):
                    self.counts["packets"] += 1
                    t_end = t_in + len(pkt.raw) * 10.0 / self.baud
                    with self._lock:
                        replies = self._handle(pkt, t_end - self._t0)
                    self._send(replies, t_end)
        except BaseException as e:
            self.error = e

    def _send(self, replies: list[tuple[_Servo, bytes]], t_end: float) -> None:
        t = t_end
        f = self.faults
        for s, pkt in replies:
            i = s.mem.id
            delay = s.mem.get("return_delay_time") * 2e-6 + f.late.get(i, 0.0)
            if f.spike_rate and self._rng.random() < f.spike_rate:
                delay += f.spike
                self.counts["spikes"] += 1
            t += delay + len(pkt) * 10.0 / self.baud
            if f.drop_rate and self._rng.random() < f.drop_rate:
                self.counts["dropped"] += 1
                continue
            if f.corrupt_rate and self._rng.random() < f.corrupt_rate:
                b = bytearray(pkt)
                b[-3] ^= 0x5A
                pkt = bytes(b)
                self.counts["corrupted"] += 1
            wait = t - time.monotonic()
            if wait > 0:
                time.sleep(wait)
            try:
                os.write(self._master, pkt)
            except OSError:
                return
            self.counts["answered"] += 1

    def _answers(self, s: _Servo) -> bool:
        """Whether motor ``s`` answers at all now (absent / lost faults)."""
        f = self.faults
        i = s.mem.id
        if i in f.absent:
            return False
        n = f.lose_after.get(i)
        return n is None or s.answered < n

    def _status(self, s: _Servo, err: int, params: bytes = b"") -> tuple[_Servo, bytes] | None:
        f = self.faults
        i = s.mem.id
        if not self._answers(s):
            return None
        s.answered += 1
        hw = f.hw_error.get(i)
        if hw is not None and s.answered > hw[1] and not s.mem.fault_bits:
            self._latch(s, hw[0])
        if self.protocol == 2:
            e = err | (0x80 if s.mem.fault_bits else 0)
            return s, P.status2(i, e, params)
        e = (MotorMemory.p1_error(err) if err < 8 else err) | s.mem.fault_bits
        return s, P.encode1(i, e & 0x7F, params)

    def _level_ok(self, s: _Servo, inst: str) -> bool:
        """Status Return Level: 0 ping only, 1 ping and read, 2 all."""
        level = s.mem.get("status_return_level")
        return inst == "ping" or (inst == "read" and level >= 1) or level >= 2

    def _handle(self, pkt: P.Packet, now: float) -> list[tuple[_Servo, bytes]]:
        self._check_watchdog(now)
        self._advance(now)
        if pkt.ok:
            self._last_inst = now
        out: list[tuple[_Servo, bytes] | None] = []
        two = self.protocol == 2
        target = self.servos.get(pkt.id)
        if not pkt.ok:
            self.counts["bad_crc"] += 1
            if target is not None:
                out.append(self._status(target, ERR_CRC))
            return [o for o in out if o is not None]
        name = P.INST_NAMES.get(pkt.inst)
        prm = pkt.params
        a2 = (lambda o: prm[o] | (prm[o + 1] << 8)) if two else (lambda o: prm[o])
        w = 2 if two else 1  # width of address/length fields
        try:
            if name == "ping":
                if pkt.id == P.BROADCAST and two:
                    for s in sorted(self.servos.values(), key=lambda s: s.mem.id):
                        out.append(self._ping(s))
                elif target is not None:
                    out.append(self._ping(target))
            elif name == "read" and target is not None:
                out.append(self._read(target, a2(0), a2(w)))
            elif name in ("write", "reg_write") and target is not None:
                addr, data = a2(0), bytes(prm[w:])
                if name == "write":
                    err = target.mem.write(addr, data)
                    if not err:
                        self._after_write(target, addr, len(data), now)
                else:
                    err = target.mem.check_write(addr, data)
                    if not err:
                        target.mem.registered = (addr, data)
                        target.mem.set("registered_instruction" if two else "registered", 1)
                if self._level_ok(target, "write"):
                    out.append(self._status(target, err))
            elif name in ("write", "reg_write") and pkt.id == P.BROADCAST:
                for s in self.servos.values():
                    addr, data = a2(0), bytes(prm[w:])
                    if name == "write" and not s.mem.write(addr, data):
                        self._after_write(s, addr, len(data), now)
                    elif name == "reg_write" and not s.mem.check_write(addr, data):
                        s.mem.registered = (addr, data)
            elif name == "action":
                for s in ([target] if target is not None else
                          list(self.servos.values()) if pkt.id == P.BROADCAST else []):
                    if s.mem.registered is not None:
                        addr, data = s.mem.registered
                        s.mem.registered = None
                        s.mem.set("registered_instruction" if two else "registered", 0)
                        if not s.mem.write(addr, data):
                            self._after_write(s, addr, len(data), now)
                    if pkt.id != P.BROADCAST and self._level_ok(s, "action"):
                        out.append(self._status(s, 0))
            elif name == "sync_write":
                addr, length = a2(0), a2(w)
                step = 1 + length
                body = prm[2 * w:]
                for o in range(0, len(body) - step + 1, step):
                    s = self.servos.get(body[o])
                    data = bytes(body[o + 1:o + step])
                    if s is not None and not s.mem.write(addr, data):
                        self._after_write(s, addr, length, now)
            elif name == "sync_read" and two:
                addr, length = a2(0), a2(2)
                for i in prm[4:]:
                    s = self.servos.get(i)
                    if s is not None:
                        out.append(self._read(s, addr, length))
            elif name == "bulk_read":
                if two:
                    for o in range(0, len(prm) - 4, 5):
                        s = self.servos.get(prm[o])
                        if s is not None:
                            out.append(self._read(s, prm[o + 1] | (prm[o + 2] << 8),
                                                  prm[o + 3] | (prm[o + 4] << 8)))
                else:
                    for o in range(1, len(prm) - 2, 3):
                        s = self.servos.get(prm[o + 1])
                        if s is not None:
                            out.append(self._read(s, prm[o + 2], prm[o]))
            elif name == "bulk_write" and two:
                o = 0
                while o + 5 <= len(prm):
                    i, addr, length = prm[o], a2(o + 1), a2(o + 3)
                    data = bytes(prm[o + 5:o + 5 + length])
                    s = self.servos.get(i)
                    if s is not None and not s.mem.write(addr, data):
                        self._after_write(s, addr, length, now)
                    o += 5 + length
            elif name == "reboot" and two and target is not None:
                target.mem.fault_bits = 0
                target.mem.set("torque_enable", 0)
                target.mem.set("hardware_error_status", 0)
                target.mem.set("bus_watchdog", 0)
                out.append(self._status(target, 0))
            elif target is not None:
                out.append(self._status(target, ERR_INSTRUCTION))
        except IndexError:  # a packet too short for its instruction
            if target is not None:
                out.append(self._status(target, 5 if two else 0x40))
        return [o for o in out if o is not None]

    def _ping(self, s: _Servo) -> tuple[_Servo, bytes] | None:
        if self.protocol == 2:
            n = self.table.model_number
            return self._status(s, 0, bytes([n & 0xFF, n >> 8,
                                             s.mem.get("firmware_version")]))
        return self._status(s, 0)

    def _read(self, s: _Servo, addr: int, length: int) -> tuple[_Servo, bytes] | None:
        data = s.mem.read(addr, length)
        if not self._level_ok(s, "read"):
            return None
        if data is None:
            return self._status(s, 7 if self.protocol == 2 else 0x40)
        return self._status(s, 0, data)
