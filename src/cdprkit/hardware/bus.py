"""A Dynamixel bus over the official SDK (``dynamixel_sdk``), by register name and in SI units.

All packet work (framing, CRC/checksum, byte stuffing, group packets) is the SDK's:
:class:`Bus` opens a ``PortHandler`` and a ``PacketHandler`` of the chosen protocol and adds
what a robot needs on top:

* the model's control table (:mod:`.control_table`), found by ping, so that registers are
  read and written by name, in SI units, range-checked before sending;
* EEPROM protection: a write to an EEPROM register while Torque Enable is 1 is refused
  (:class:`~.errors.AccessError`) before it reaches the servo, as the servo itself would;
* retries of failed transfers, with counted failures per motor (:attr:`Bus.stats`);
* status-packet error bits and Hardware Error Status decoded into named errors
  (:mod:`.errors`);
* group transfers: sync write (both protocols), sync read (2.0) and bulk read (1.0);
* operating modes, profiles and PID gains in register units
  (:func:`cdprkit.control.joint_pid.dynamixel_gains_to_si` gives their SI reading).
"""

from __future__ import annotations

import threading
from collections.abc import Iterable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from ..errors import InputError
from .control_table import MODES_P2, ControlTable, Register, table_for
from .errors import (
    AccessError,
    CommError,
    DataRangeError,
    MotorNotFoundError,
    ServoHardwareError,
    StatusPacketError,
    decode_hardware_status,
    decode_p1_error,
    decode_p2_error,
)

#: baud rates a scan tries by default (the MX/X factory default 57600 first)
SCAN_BAUDS = (57600, 1_000_000, 115200, 2_000_000, 3_000_000, 4_000_000, 9600)


@dataclass
class MotorStats:
    """Transfer counts of one motor."""

    transfers: int = 0
    retries: int = 0
    timeouts: int = 0
    corrupt: int = 0
    failures: int = 0  # transfers that failed after every retry
    status_errors: int = 0
    hardware_errors: int = 0

    def as_dict(self) -> dict[str, int]:
        return dict(self.__dict__)


@dataclass
class FoundMotor:
    """A motor found by :meth:`Bus.scan`."""

    id: int
    baud: int
    protocol: int
    model_number: int
    model: str | None


@dataclass
class _Motor:
    id: int
    table: ControlTable
    torque_on: bool | None = None  # last known Torque Enable (None: not read yet)
    stats: MotorStats = field(default_factory=MotorStats)


def _sdk() -> Any:
    import dynamixel_sdk

    return dynamixel_sdk


class Bus:
    """One serial bus (a U2D2 / USB2Dynamixel or a pty of the emulator).

    Parameters
    ----------
    port : str
        Serial device (``/dev/ttyUSB0``, ``COM3``, or the emulator's pty).
    baud : int
        Baud rate (bps), one the SDK accepts (57600, 115200, 1000000, ...).
    protocol : {1, 2}
    retries : int
        Extra attempts after a failed transfer (timeout or corrupt packet).
    latency_ms : float
        The serial adapter's latency (ms) the SDK's packet timeouts allow for: each
        timeout is ``bytes * 10 / baud + 2 * latency_ms + 2 ms`` (SDK default 16, the FTDI
        default latency timer). Raise it on a loaded machine; the SDK keeps it in a module
        global, so it applies to every bus of the process.

    Use as a context manager (``with Bus(port) as bus:``) or call :meth:`open` /
    :meth:`close`. Methods are thread-safe (one lock around every transfer).
    """

    def __init__(self, port: str, baud: int = 57600, protocol: int = 2, retries: int = 2,
                 latency_ms: float = 16.0) -> None:
        if protocol not in (1, 2):
            raise InputError(f"protocol must be 1 or 2, got {protocol!r}")
        if retries < 0:
            raise InputError(f"retries must be >= 0, got {retries}")
        self.port_name = port
        self.baud = int(baud)
        self.protocol = protocol
        self.retries = int(retries)
        if not latency_ms > 0:
            raise InputError(f"latency_ms must be > 0, got {latency_ms!r}")
        self.latency_ms = float(latency_ms)
        self.motors: dict[int, _Motor] = {}
        self._lock = threading.RLock()
        self._port: Any = None
        self._ph: Any = None
        self.bus_stats = MotorStats()  # broadcast / group transfers

    # ------------------------------------------------------------------ port
    def open(self) -> Bus:
        sdk = _sdk()
        if self._port is not None:
            return self
        import dynamixel_sdk.port_handler as sdk_port

        sdk_port.LATENCY_TIMER = self.latency_ms  # read by setPacketTimeout at each transfer
        port = sdk.PortHandler(self.port_name)
        try:
            ok = port.openPort()
        except Exception as e:  # serial.SerialException and OSError
            raise CommError(f"cannot open serial port {self.port_name!r}: {e}") from None
        if not ok:
            raise CommError(f"cannot open serial port {self.port_name!r}")
        if not port.setBaudRate(self.baud):
            port.closePort()
            raise InputError(f"baud rate {self.baud} is not one the Dynamixel SDK supports")
        self._port = port
        self._ph = sdk.PacketHandler(float(self.protocol))
        return self

    def close(self) -> None:
        if self._port is not None:
            try:
                self._port.closePort()
            finally:
                self._port = None

    def __enter__(self) -> Bus:
        return self.open()

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _need_open(self) -> None:
        if self._port is None:
            self.open()

    def set_baud(self, baud: int) -> None:
        """Switch the port to ``baud`` (bps)."""
        self._need_open()
        if not self._port.setBaudRate(int(baud)):
            raise InputError(f"baud rate {baud} is not one the Dynamixel SDK supports")
        self.baud = int(baud)

    # ------------------------------------------------------------------ discovery
    def ping(self, dxl_id: int, attempts: int = 1) -> int | None:
        """Model number of motor ``dxl_id``, or None when nothing answers."""
        sdk = _sdk()
        self._need_open()
        for _ in range(max(1, attempts)):
            with self._lock:
                number, result, _error = self._ph.ping(self._port, int(dxl_id))
            if result == sdk.COMM_SUCCESS:
                return int(number)
        return None

    def scan(self, ids: Iterable[int] = range(0, 253),
             bauds: Sequence[int] | None = None, attempts: int = 2) -> list[FoundMotor]:
        """Ping every ID at every baud rate (the current one when ``bauds`` is None),
        ``attempts`` times before giving up on an ID (a lost status packet is not an absent
        motor).

        Returns the motors found, in (baud, id) order; the port is left at the first baud
        rate with a motor (or the last one tried).
        """
        self._need_open()
        found: list[FoundMotor] = []
        ids = list(ids)
        for baud in (bauds if bauds is not None else [self.baud]):
            self.set_baud(baud)
            for i in ids:
                number = self.ping(i, attempts=attempts)
                if number is not None:
                    try:
                        model: str | None = table_for(number).model
                    except Exception:
                        model = None
                    found.append(FoundMotor(i, baud, self.protocol, number, model))
        if found:
            self.set_baud(found[0].baud)
        return found

    def attach(self, dxl_id: int, model: str | int | None = None) -> ControlTable:
        """Register motor ``dxl_id`` with its control table (pinged for the model when
        ``model`` is None).

        Raises
        ------
        MotorNotFoundError
            Nothing answers the ping (after the retries).
        """
        if model is None:
            number = self.ping(dxl_id, attempts=1 + self.retries)
            if number is None:
                raise MotorNotFoundError(
                    f"motor {dxl_id}: no answer to ping on {self.port_name} at {self.baud} "
                    f"bps, protocol {self.protocol}.0 (check power, wiring, ID, baud rate, "
                    "protocol; `cdpr hw scan` lists what answers)", dxl_id, "timeout")
            model = number
        table = table_for(model)
        if table.protocol != self.protocol:
            raise InputError(f"motor {dxl_id}: model {table.model} speaks Protocol "
                             f"{table.protocol}.0, the bus is Protocol {self.protocol}.0")
        self.motors[int(dxl_id)] = _Motor(int(dxl_id), table)
        return table

    def table(self, dxl_id: int) -> ControlTable:
        m = self.motors.get(int(dxl_id))
        if m is None:
            self.attach(dxl_id)
            m = self.motors[int(dxl_id)]
        return m.table

    @property
    def stats(self) -> dict[str, Any]:
        """Transfer counts per motor id and for group transfers (``"bus"``)."""
        out: dict[str, Any] = {str(i): m.stats.as_dict() for i, m in self.motors.items()}
        out["bus"] = self.bus_stats.as_dict()
        return out

    # ------------------------------------------------------------------ transfers
    def _count(self, st: MotorStats, result: int) -> None:
        sdk = _sdk()
        if result == sdk.COMM_RX_TIMEOUT:
            st.timeouts += 1
        elif result == sdk.COMM_RX_CORRUPT:
            st.corrupt += 1

    def _transfer(self, dxl_id: int, what: str, fn: Any, *args: Any,
                  check: bool = True) -> tuple[Any, int]:
        """Run one SDK call ``fn(port, id, *args)`` with retries; returns (value, error)."""
        sdk = _sdk()
        m = self.motors.get(dxl_id)
        st = m.stats if m is not None else MotorStats()
        result = sdk.COMM_TX_FAIL
        for attempt in range(1 + self.retries):
            if attempt:
                st.retries += 1
            st.transfers += 1
            with self._lock:
                out = fn(self._port, dxl_id, *args)
            if len(out) == 3:
                value, result, error = out
            else:
                value, (result, error) = None, out
            if result == sdk.COMM_SUCCESS:
                if check:
                    self._check_error(dxl_id, int(error), what)
                return value, int(error)
            self._count(st, result)
        st.failures += 1
        text = self._ph.getTxRxResult(result).replace("[TxRxResult] ", "")
        kind = {sdk.COMM_RX_TIMEOUT: "timeout", sdk.COMM_RX_CORRUPT: "corrupt"}.get(result,
                                                                                   "fail")
        raise CommError(f"motor {dxl_id}: {what} failed after {1 + self.retries} attempts "
                        f"({text})", dxl_id, kind)

    def _check_error(self, dxl_id: int, error: int, what: str) -> None:
        if not error:
            return
        m = self.motors.get(dxl_id)
        st = m.stats if m is not None else MotorStats()
        if self.protocol == 2:
            alert, name = decode_p2_error(error)
            if name is not None:
                st.status_errors += 1
                cls = {"access error": AccessError, "data range error": DataRangeError,
                       "data limit error": DataRangeError}.get(name, StatusPacketError)
                raise cls(f"motor {dxl_id}: {what}: the servo answered {name}", dxl_id, [name])
            if alert:
                st.hardware_errors += 1
                faults = self.hardware_faults(dxl_id)
                raise ServoHardwareError(
                    f"motor {dxl_id}: hardware error {', '.join(faults) or '(alert bit)'} "
                    f"(during {what}); the servo has switched its torque off: remove the "
                    "cause, then reboot it or power-cycle", dxl_id, faults)
        else:
            hw, pk = decode_p1_error(error)
            if hw:
                st.hardware_errors += 1
                raise ServoHardwareError(
                    f"motor {dxl_id}: hardware error {', '.join(hw)} (during {what}); the "
                    "servo has switched its torque off", dxl_id, hw)
            if pk:
                st.status_errors += 1
                cls = DataRangeError if ("range" in pk or "angle limit" in pk) else \
                    StatusPacketError
                raise cls(f"motor {dxl_id}: {what}: the servo answered "
                          f"{', '.join(pk)} error", dxl_id, pk)

    def hardware_faults(self, dxl_id: int) -> list[str]:
        """Named bits of Hardware Error Status (2.0; ``[]`` on 1.0, whose faults come in
        every status packet)."""
        if self.protocol != 2:
            return []
        reg = self.table(dxl_id)["hardware_error_status"]
        with self._lock:
            value, result, _ = self._ph.read1ByteTxRx(self._port, dxl_id, reg.address)
        if result != _sdk().COMM_SUCCESS:
            return []
        return decode_hardware_status(int(value))

    def _read_fn(self, size: int) -> Any:
        return {1: self._ph.read1ByteTxRx, 2: self._ph.read2ByteTxRx,
                4: self._ph.read4ByteTxRx}[size]

    def _write_fn(self, size: int) -> Any:
        return {1: self._ph.write1ByteTxRx, 2: self._ph.write2ByteTxRx,
                4: self._ph.write4ByteTxRx}[size]

    # ------------------------------------------------------------------ registers
    def read_raw(self, dxl_id: int, name: str, check: bool = True) -> int:
        """Raw (signed where the register is) value of register ``name`` (``check=False``:
        ignore the status packet's error bits, e.g. to read a faulted servo's registers)."""
        self._need_open()
        reg = self.table(dxl_id)[name]
        value, _ = self._transfer(dxl_id, f"read {name}", self._read_fn(reg.size), reg.address,
                                  check=check)
        raw = reg.decode(int(value))
        if name == "torque_enable":
            self.motors[dxl_id].torque_on = bool(raw)
        return raw

    def read(self, dxl_id: int, name: str) -> float:
        """Register ``name`` of motor ``dxl_id`` in SI units (:attr:`Register.unit`)."""
        return self.table(dxl_id)[name].to_si(self.read_raw(dxl_id, name))

    def _checked(self, dxl_id: int, reg: Register, raw: int) -> int:
        if not reg.writable:
            raise AccessError(f"motor {dxl_id}: register {reg.name} is read-only", dxl_id,
                              ["read-only"])
        lo, hi = reg.bounds()
        if not lo <= raw <= hi:
            raise DataRangeError(f"motor {dxl_id}: {reg.name} = {raw} is outside its range "
                                 f"{lo}..{hi} (register units)", dxl_id, ["range"])
        if reg.area == "EEPROM":
            m = self.motors[dxl_id]
            if m.torque_on is None or m.torque_on:
                self.read_raw(dxl_id, "torque_enable")
            if m.torque_on:
                raise AccessError(f"motor {dxl_id}: {reg.name} is in EEPROM, which can be "
                                  "written only with the torque off (torque_off first)",
                                  dxl_id, ["access error"])
        return raw

    def write_raw(self, dxl_id: int, name: str, raw: int) -> None:
        """Write a raw value (checked against the register's access and range)."""
        self._need_open()
        reg = self.table(dxl_id)[name]
        raw = self._checked(dxl_id, reg, int(raw))
        self._transfer(dxl_id, f"write {name}", self._write_fn(reg.size), reg.address,
                       reg.encode(raw))
        if name == "torque_enable":
            self.motors[dxl_id].torque_on = bool(raw)

    def write(self, dxl_id: int, name: str, value: float) -> None:
        """Write register ``name`` from an SI value (rounded to the nearest unit)."""
        reg = self.table(dxl_id)[name]
        self.write_raw(dxl_id, name, reg.from_si(float(value)))

    # ------------------------------------------------------------------ group transfers
    def sync_write_raw(self, name: str, values: Mapping[int, int]) -> None:
        """One Sync Write packet of register ``name`` to several motors (no status packets)."""
        sdk = _sdk()
        self._need_open()
        if not values:
            return
        ids = list(values)
        reg = self.table(ids[0])[name]
        group = sdk.GroupSyncWrite(self._port, self._ph, reg.address, reg.size)
        for i in ids:
            r = self.table(i)[name]
            if r.address != reg.address or r.size != reg.size:
                raise InputError(f"sync write of {name}: motor {i} has it at another address")
            raw = self._checked(i, r, int(values[i]))
            group.addParam(i, list(reg.encode(raw).to_bytes(reg.size, "little")))
        self.bus_stats.transfers += 1
        with self._lock:
            result = group.txPacket()
        if result != sdk.COMM_SUCCESS:
            self.bus_stats.failures += 1
            raise CommError(f"sync write of {name} to motors {ids} failed "
                            f"({self._ph.getTxRxResult(result)})")

    def sync_write(self, name: str, values: Mapping[int, float]) -> None:
        """:meth:`sync_write_raw` from SI values."""
        self.sync_write_raw(name, {i: self.table(i)[name].from_si(float(v))
                                   for i, v in values.items()})

    def sync_read_raw(self, name: str, ids: Sequence[int]) -> dict[int, int]:
        """Register ``name`` of several motors in one group transfer: Sync Read (2.0) or Bulk
        Read (1.0), retried as a whole; status errors are decoded per motor."""
        return {i: v[name] for i, v in self.sync_read_regs([name], ids).items()}

    def sync_read_regs(self, names: Sequence[str], ids: Sequence[int]
                       ) -> dict[int, dict[str, int]]:
        """Several registers of several motors in one group transfer of the span from the
        lowest to the highest register (e.g. ``present_velocity`` and ``present_position``,
        adjacent on both protocols); raw values per motor and name."""
        ids = [int(i) for i in ids]
        table = self.table(ids[0])
        regs = [table[n] for n in names]
        start = min(r.address for r in regs)
        size = max(r.address + r.size for r in regs) - start
        data = self._group_read(start, size, ids, "read " + ", ".join(names))
        out = {}
        for i in ids:
            b = data[i]
            out[i] = {r.name: r.decode(int.from_bytes(bytes(b[r.address - start:r.address
                                                              - start + r.size]), "little"))
                      for r in regs}
        return out

    def _group_read(self, start: int, size: int, ids: list[int], what: str
                    ) -> dict[int, list[int]]:
        sdk = _sdk()
        self._need_open()
        if self.protocol == 2:
            group = sdk.GroupSyncRead(self._port, self._ph, start, size)
            for i in ids:
                group.addParam(i)
        else:
            group = sdk.GroupBulkRead(self._port, self._ph)
            for i in ids:
                group.addParam(i, start, size)
        missing = ids
        for attempt in range(1 + self.retries):
            if attempt:
                self.bus_stats.retries += 1
            self.bus_stats.transfers += 1
            out: dict[int, list[int]] = {}
            errors: dict[int, int] = {}
            with self._lock:
                if self.protocol == 2:
                    result = group.txPacket()
                else:  # dynamixel-sdk 4.1 GroupBulkRead.txPacket passes 2.0's fast_option
                    group.makeParam()  # to the 1.0 handler: send the group's packet directly
                    result = self._ph.bulkReadTx(self._port, group.param, 3 * len(ids))
                if result == sdk.COMM_SUCCESS:
                    for i in ids:  # the group's rxPacket, keeping each status's error byte
                        data, result, error = self._ph.readRx(self._port, i, size)
                        if result != sdk.COMM_SUCCESS:
                            st = self.motors[i].stats if i in self.motors else self.bus_stats
                            self._count(st, result)
                            break
                        out[i] = list(data[:size])
                        errors[i] = int(error)
                self._port.is_using = False
            if result == sdk.COMM_SUCCESS and len(out) == len(ids):
                for i in ids:
                    self._check_error(i, errors[i], what)
                return out
            missing = [i for i in ids if i not in out]
        self.bus_stats.failures += 1
        first = missing[0] if missing else None
        if first is not None and first in self.motors:
            self.motors[first].stats.failures += 1
        raise CommError(f"motor {first}: group {what} failed after {1 + self.retries} "
                        f"attempts (no status packet from motor(s) {missing})", first,
                        "timeout")

    def sync_read(self, name: str, ids: Sequence[int]) -> dict[int, float]:
        """:meth:`sync_read_raw` in SI units."""
        raw = self.sync_read_raw(name, ids)
        return {i: self.table(i)[name].to_si(v) for i, v in raw.items()}

    # ------------------------------------------------------------------ servo settings
    def torque(self, dxl_id: int, on: bool) -> None:
        self.write_raw(dxl_id, "torque_enable", int(bool(on)))

    def torque_off_all(self, ids: Iterable[int] | None = None) -> list[int]:
        """Switch the torque off on every motor (attached ones by default), best effort:
        one broadcast write, then one write per motor; returns the IDs that did not
        confirm it."""
        sdk = _sdk()
        self._need_open()
        ids = list(self.motors if ids is None else ids)
        failed = []
        addr = 64 if self.protocol == 2 else 24
        with self._lock:
            self._ph.write1ByteTxOnly(self._port, sdk.BROADCAST_ID, addr, 0)
            self._port.is_using = False
        for i in ids:
            ok = False
            for _ in range(1 + self.retries):
                with self._lock:
                    result, _err = self._ph.write1ByteTxRx(self._port, i, addr, 0)
                if result == sdk.COMM_SUCCESS:
                    ok = True
                    break
            if i in self.motors:
                self.motors[i].torque_on = False if ok else None
            if not ok:
                failed.append(i)
        return failed

    def set_mode(self, dxl_id: int, mode: str) -> None:
        """Operating mode by name (``position``, ``extended_position``,
        ``current_based_position``, ``current``, ``velocity``, ``pwm``); Protocol 1.0 MX:
        ``position`` (angle limits 0..4095), ``extended_position`` (multi-turn: both limits
        4095). The torque must be off (EEPROM)."""
        if self.protocol == 2:
            if mode not in MODES_P2:
                raise InputError(f"operating mode {mode!r}: expected one of "
                                 f"{', '.join(MODES_P2)}")
            self.write_raw(dxl_id, "operating_mode", MODES_P2[mode])
            return
        if mode == "position":
            self.write_raw(dxl_id, "cw_angle_limit", 0)
            self.write_raw(dxl_id, "ccw_angle_limit", 4095)
        elif mode == "extended_position":
            self.write_raw(dxl_id, "cw_angle_limit", 4095)
            self.write_raw(dxl_id, "ccw_angle_limit", 4095)
        else:
            raise InputError(f"operating mode {mode!r} on Protocol 1.0: expected position or "
                             "extended_position")

    def set_profile(self, dxl_id: int, velocity: float, acceleration: float) -> None:
        """Trapezoidal profile limits in rad/s and rad/s^2 (0 = unlimited / no profile).

        2.0: Profile Velocity and Profile Acceleration (0.229 rpm, 214.577 rev/min^2 units);
        1.0: Moving Speed (0.114 rpm) and Goal Acceleration (8.583 deg/s^2).
        """
        if self.protocol == 2:
            self.write(dxl_id, "profile_acceleration", acceleration)
            self.write(dxl_id, "profile_velocity", velocity)
        else:
            self.write(dxl_id, "goal_acceleration", acceleration)
            self.write(dxl_id, "moving_speed", velocity)

    def has_watchdog(self, dxl_id: int) -> bool:
        """Whether the model has a Bus Watchdog register (Protocol 2.0 MX(2.0) and X)."""
        return "bus_watchdog" in self.table(dxl_id)

    def set_watchdog(self, dxl_id: int, seconds: float) -> int:
        """Arm the Bus Watchdog (address 98, 20 ms units): with the torque on, the servo stops
        when no instruction packet arrives for ``seconds``; ``0`` disarms it and clears a
        Bus Watchdog Error. A tripped watchdog (-1) is cleared first, as the e-Manual
        requires. Returns the register value written.

        Raises
        ------
        InputError
            The model has no Bus Watchdog, or ``seconds`` is outside 0 and 0.02..2.54 s.
        """
        if not self.has_watchdog(dxl_id):
            raise InputError(f"motor {dxl_id}: {self.table(dxl_id).model} has no Bus "
                             "Watchdog register")
        units = round(float(seconds) / 0.02)
        if seconds < 0 or units > 127 or (seconds > 0 and units < 1):
            raise InputError(f"watchdog period {seconds!r} s: expected 0 (off) or "
                             "0.02..2.54 s (20 ms units, register 1..127)")
        if units and self.read_raw(dxl_id, "bus_watchdog", check=False) == -1:
            self.write_raw(dxl_id, "bus_watchdog", 0)
        self.write_raw(dxl_id, "bus_watchdog", units)
        return units

    def watchdog_tripped(self, ids: Iterable[int]) -> list[int]:
        """IDs among ``ids`` whose Bus Watchdog has tripped (register 98 reads -1)."""
        return [i for i in ids if self.has_watchdog(i)
                and self.read_raw(i, "bus_watchdog", check=False) == -1]

    def set_pid(self, dxl_id: int, p: int, i: int, d: int) -> None:
        """Position PID gains in register units (2.0: Position P/I/D Gain 84/82/80, 0..16383;
        1.0: P/I/D Gain 28/27/26, 0..254). Their SI reading:
        :func:`cdprkit.control.joint_pid.dynamixel_gains_to_si` (2.0) and
        :func:`cdprkit.trajectory.units.p1_pid_internal` (1.0)."""
        names = (("position_p_gain", "position_i_gain", "position_d_gain")
                 if self.protocol == 2 else ("p_gain", "i_gain", "d_gain"))
        for name, v in zip(names, (p, i, d), strict=True):
            self.write_raw(dxl_id, name, int(v))

    def pid_si(self, dxl_id: int) -> dict[str, float]:
        """The servo's position PID gains read back and converted to SI (2.0 only)."""
        from ..control.joint_pid import dynamixel_gains_to_si

        if self.protocol != 2:
            raise InputError("pid_si needs Protocol 2.0 (the 1.0 gains have no SI reading "
                             "in cdprkit; see trajectory.units.p1_pid_internal)")
        t = self.table(dxl_id)
        return dynamixel_gains_to_si(self.read_raw(dxl_id, "position_p_gain"),
                                     self.read_raw(dxl_id, "position_i_gain"),
                                     self.read_raw(dxl_id, "position_d_gain"),
                                     stall_torque=t.stall_torque)
