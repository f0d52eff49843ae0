"""Dynamixel control tables as data: address, size, access, area, default and SI scale.

Each :class:`Register` names one entry of a servo's control table (ROBOTIS e-Manual; the
tables below list the entries cdprkit uses, with the e-Manual's addresses and initial
values). ``scale`` is the SI value of one register unit (rad per tick, rad/s per velocity
unit, A per current unit, V, degC, s), so that ``SI = scale * (raw - offset)``; registers
without a physical unit have ``scale = 1``. EEPROM registers can be written only while
Torque Enable is 0 (e-Manual, "Control Table" notes of the 2.0 firmwares); the bus refuses
such a write before sending it, and the emulator answers it with an access error as the
servo does.

Models:

* ``MX-64(2.0)`` (model number 311) and ``XM430-W350`` (1020): Protocol 2.0 layout;
* ``MX-64`` (Protocol 1.0 firmware, model number 310): the 1.0 layout (2-byte positions,
  Moving Speed in 0.114 rpm, Goal Acceleration in 8.583 deg/s^2, P/I/D as single bytes).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Literal

from ..errors import UnknownNameError
from ..trajectory import units as U

TICK_RAD = 2 * math.pi / 4096
"""One encoder tick (MX-64 and XM430: 4096 ticks per revolution) in rad."""


@dataclass(frozen=True)
class Register:
    """One control-table entry.

    Attributes
    ----------
    name : str
        snake_case name (``goal_position``).
    address, size : int
        Byte address and width (1, 2 or 4 bytes, little endian).
    access : ``"R"`` or ``"RW"``
    area : ``"EEPROM"`` or ``"RAM"``
    default : int
        Initial value (e-Manual).
    scale : float
        SI value of one unit (``unit`` names the SI unit).
    unit : str
    signed : bool
        Two's complement (4-byte and 2-byte signed registers of the 2.0 tables).
    lo, hi : int
        Range of valid raw values.
    offset : int
        Raw value of SI zero (Protocol 1.0 ``current``: 2048).
    """

    name: str
    address: int
    size: int
    access: Literal["R", "RW"]
    area: Literal["EEPROM", "RAM"]
    default: int = 0
    scale: float = 1.0
    unit: str = ""
    signed: bool = False
    lo: int | None = None
    hi: int | None = None
    offset: int = 0

    @property
    def writable(self) -> bool:
        return self.access == "RW"

    def bounds(self) -> tuple[int, int]:
        """Valid raw range (``lo``/``hi`` or the full range of the width)."""
        bits = 8 * self.size
        if self.signed:
            full = (-(1 << (bits - 1)), (1 << (bits - 1)) - 1)
        else:
            full = (0, (1 << bits) - 1)
        return (full[0] if self.lo is None else self.lo, full[1] if self.hi is None else self.hi)

    def to_si(self, raw: int) -> float:
        return (raw - self.offset) * self.scale

    def from_si(self, value: float) -> int:
        return round(value / self.scale) + self.offset

    def decode(self, unsigned: int) -> int:
        """The raw value of the ``size`` bytes read as an unsigned integer."""
        if self.signed and unsigned >= 1 << (8 * self.size - 1):
            return unsigned - (1 << (8 * self.size))
        return unsigned

    def encode(self, raw: int) -> int:
        """The unsigned integer of ``size`` bytes that stores ``raw``."""
        return raw & ((1 << (8 * self.size)) - 1)


@dataclass(frozen=True)
class ControlTable:
    """A model's control table: protocol, model number and its registers by name."""

    model: str
    model_number: int
    protocol: int
    registers: dict[str, Register] = field(repr=False)
    #: operating modes of the Operating Mode register (2.0) by name
    modes: dict[str, int] = field(default_factory=dict, repr=False)
    #: 1 A of current per unit is ``registers['present_current'].scale``; stall torque (N m)
    stall_torque: float = 6.0
    no_load_speed: float = 6.6
    #: stall current (A) at 12 V (e-Manual performance table)
    stall_current: float = 4.1

    @property
    def torque_constant(self) -> float:
        """Torque per ampere (N m/A): the linear reading ``stall torque / stall current`` of
        the e-Manual's 12 V performance figures (the real torque-current curve bends
        slightly below it at high load; the current loop is what the servo controls)."""
        return self.stall_torque / self.stall_current

    def __getitem__(self, name: str) -> Register:
        try:
            return self.registers[name]
        except KeyError:
            raise UnknownNameError(f"{self.model} has no register {name!r}; registers: "
                                   f"{', '.join(sorted(self.registers))}") from None

    def __contains__(self, name: str) -> bool:
        return name in self.registers

    def by_address(self) -> dict[int, Register]:
        return {r.address: r for r in self.registers.values()}

    @property
    def size(self) -> int:
        """Bytes spanned by the table (up to the end of the last register)."""
        return max(r.address + r.size for r in self.registers.values())


def _regs(*rows: tuple) -> dict[str, Register]:
    out = {}
    for row in rows:
        r = Register(*row)
        out[r.name] = r
    return out


V = U.DXL_VELOCITY_SI
A = U.DXL_ACCELERATION_SI
E, R = "EEPROM", "RAM"

#: MX-64(2.0) / X series Operating Mode values (address 11)
MODES_P2 = {"current": 0, "velocity": 1, "position": 3, "extended_position": 4,
            "current_based_position": 5, "pwm": 16}


def _p2_table(model: str, number: int, current_unit: float, *, velocity_limit: int,
              current_limit: int, position_p: int, accel_limit: bool,
              stall_torque: float, no_load_speed: float, stall_current: float) -> ControlTable:
    rows = [
        ("model_number", 0, 2, "R", E, number),
        ("model_information", 2, 4, "R", E, 0),
        ("firmware_version", 6, 1, "R", E, 41),
        ("id", 7, 1, "RW", E, 1, 1.0, "", False, 0, 252),
        ("baud_rate", 8, 1, "RW", E, 1, 1.0, "", False, 0, 7),
        ("return_delay_time", 9, 1, "RW", E, 250, U.DXL_RETURN_DELAY_UNIT_S, "s", False, 0, 254),
        ("drive_mode", 10, 1, "RW", E, 0),
        ("operating_mode", 11, 1, "RW", E, 3),
        ("secondary_id", 12, 1, "RW", E, 255),
        ("protocol_type", 13, 1, "RW", E, 2, 1.0, "", False, 1, 2),
        ("homing_offset", 20, 4, "RW", E, 0, TICK_RAD, "rad", True, -1044479, 1044479),
        ("moving_threshold", 24, 4, "RW", E, 10, V, "rad/s", False, 0, 1023),
        ("temperature_limit", 31, 1, "RW", E, 80, 1.0, "degC", False, 0, 100),
        ("max_voltage_limit", 32, 2, "RW", E, 160, 0.1, "V", False, 95, 160),
        ("min_voltage_limit", 34, 2, "RW", E, 95, 0.1, "V", False, 95, 160),
        ("pwm_limit", 36, 2, "RW", E, 885, 1.0, "", False, 0, 885),
        ("current_limit", 38, 2, "RW", E, current_limit, current_unit, "A", False, 0,
         current_limit),
        ("velocity_limit", 44, 4, "RW", E, velocity_limit, V, "rad/s", False, 0, 1023),
        ("max_position_limit", 48, 4, "RW", E, 4095, TICK_RAD, "rad", False, 0, 4095),
        ("min_position_limit", 52, 4, "RW", E, 0, TICK_RAD, "rad", False, 0, 4095),
        ("shutdown", 63, 1, "RW", E, 52),
        ("torque_enable", 64, 1, "RW", R, 0, 1.0, "", False, 0, 1),
        ("led", 65, 1, "RW", R, 0, 1.0, "", False, 0, 1),
        ("status_return_level", 68, 1, "RW", R, 2, 1.0, "", False, 0, 2),
        ("registered_instruction", 69, 1, "R", R, 0),
        ("hardware_error_status", 70, 1, "R", R, 0),
        ("velocity_i_gain", 76, 2, "RW", R, 1920, 1.0, "", False, 0, 16383),
        ("velocity_p_gain", 78, 2, "RW", R, 100, 1.0, "", False, 0, 16383),
        ("position_d_gain", 80, 2, "RW", R, 0, 1.0, "", False, 0, 16383),
        ("position_i_gain", 82, 2, "RW", R, 0, 1.0, "", False, 0, 16383),
        ("position_p_gain", 84, 2, "RW", R, position_p, 1.0, "", False, 0, 16383),
        ("feedforward_2nd_gain", 88, 2, "RW", R, 0, 1.0, "", False, 0, 16383),
        ("feedforward_1st_gain", 90, 2, "RW", R, 0, 1.0, "", False, 0, 16383),
        # signed: the servo sets -1 when it trips (Bus Watchdog Error); 1..127 arm it in
        # 20 ms units, 0 disarms it and clears the error (e-Manual, Bus Watchdog(98))
        ("bus_watchdog", 98, 1, "RW", R, 0, 0.02, "s", True, 0, 127),
        ("goal_pwm", 100, 2, "RW", R, 0, 1.0, "", True, -885, 885),
        ("goal_current", 102, 2, "RW", R, 0, current_unit, "A", True, -current_limit,
         current_limit),
        ("goal_velocity", 104, 4, "RW", R, 0, V, "rad/s", True, -velocity_limit,
         velocity_limit),
        ("profile_acceleration", 108, 4, "RW", R, 0, A, "rad/s^2", False, 0, 32767),
        ("profile_velocity", 112, 4, "RW", R, 0, V, "rad/s", False, 0, 32767),
        ("goal_position", 116, 4, "RW", R, 0, TICK_RAD, "rad", True, -1048575, 1048575),
        ("realtime_tick", 120, 2, "R", R, 0, 1e-3, "s"),
        ("moving", 122, 1, "R", R, 0),
        ("moving_status", 123, 1, "R", R, 0),
        ("present_pwm", 124, 2, "R", R, 0, 1.0, "", True),
        ("present_current", 126, 2, "R", R, 0, current_unit, "A", True),
        ("present_velocity", 128, 4, "R", R, 0, V, "rad/s", True),
        ("present_position", 132, 4, "R", R, 0, TICK_RAD, "rad", True),
        ("velocity_trajectory", 136, 4, "R", R, 0, V, "rad/s", True),
        ("position_trajectory", 140, 4, "R", R, 0, TICK_RAD, "rad", True),
        ("present_input_voltage", 144, 2, "R", R, 120, 0.1, "V"),
        ("present_temperature", 146, 1, "R", R, 30, 1.0, "degC"),
    ]
    if accel_limit:  # MX(2.0) only; the X series has no Acceleration Limit
        rows.append(("acceleration_limit", 40, 4, "RW", E, 32767, A, "rad/s^2", False, 0,
                     32767))
    return ControlTable(model, number, 2, _regs(*rows), dict(MODES_P2), stall_torque,
                        no_load_speed, stall_current)


MX64_P2 = _p2_table("MX-64(2.0)", 311, 3.36e-3, velocity_limit=285, current_limit=1941,
                    position_p=850, accel_limit=True, stall_torque=6.0, no_load_speed=6.6,
                    stall_current=4.1)
"""MX-64T/R/AT/AR with firmware 2.0 (e-Manual "MX-64(2.0)"): Present Current unit 3.36 mA,
Velocity Limit 285 (65 rpm), Current Limit 1941 (6.5 A); stall torque 6.0 N m and stall
current 4.1 A at 12 V, no-load speed 63 rpm."""

XM430_W350 = _p2_table("XM430-W350", 1020, 2.69e-3, velocity_limit=200, current_limit=1193,
                       position_p=800, accel_limit=False, stall_torque=4.1,
                       no_load_speed=46 * U.RPM, stall_current=2.3)
"""XM430-W350 (e-Manual): current unit 2.69 mA, Velocity Limit 200, Current Limit 1193;
stall torque 4.1 N m and stall current 2.3 A at 12 V, no-load speed 46 rpm."""

MX64_P1 = ControlTable("MX-64", 310, 1, _regs(
    ("model_number", 0, 2, "R", E, 310),
    ("firmware_version", 2, 1, "R", E, 36),
    ("id", 3, 1, "RW", E, 1, 1.0, "", False, 0, 253),
    ("baud_rate", 4, 1, "RW", E, 34, 1.0, "", False, 0, 254),
    ("return_delay_time", 5, 1, "RW", E, 250, U.DXL_RETURN_DELAY_UNIT_S, "s", False, 0, 254),
    ("cw_angle_limit", 6, 2, "RW", E, 0, TICK_RAD, "rad", False, 0, 4095),
    ("ccw_angle_limit", 8, 2, "RW", E, 4095, TICK_RAD, "rad", False, 0, 4095),
    ("temperature_limit", 11, 1, "RW", E, 80, 1.0, "degC", False, 0, 99),
    ("min_voltage_limit", 12, 1, "RW", E, 60, 0.1, "V", False, 50, 160),
    ("max_voltage_limit", 13, 1, "RW", E, 160, 0.1, "V", False, 50, 160),
    ("max_torque", 14, 2, "RW", E, 1023, 1.0, "", False, 0, 1023),
    ("status_return_level", 16, 1, "RW", E, 2, 1.0, "", False, 0, 2),
    ("alarm_led", 17, 1, "RW", E, 36),
    ("shutdown", 18, 1, "RW", E, 36),
    ("multi_turn_offset", 20, 2, "RW", E, 0, TICK_RAD, "rad", True, -24576, 24576),
    ("resolution_divider", 22, 1, "RW", E, 1, 1.0, "", False, 1, 4),
    ("torque_enable", 24, 1, "RW", R, 0, 1.0, "", False, 0, 1),
    ("led", 25, 1, "RW", R, 0, 1.0, "", False, 0, 1),
    ("d_gain", 26, 1, "RW", R, 0, 1.0, "", False, 0, 254),
    ("i_gain", 27, 1, "RW", R, 0, 1.0, "", False, 0, 254),
    ("p_gain", 28, 1, "RW", R, 32, 1.0, "", False, 0, 254),
    ("goal_position", 30, 2, "RW", R, 0, TICK_RAD, "rad", True, -28672, 28672),
    ("moving_speed", 32, 2, "RW", R, 0, U.DXL_P1_SPEED_SI, "rad/s", False, 0, 1023),
    ("torque_limit", 34, 2, "RW", R, 1023, 1.0, "", False, 0, 1023),
    ("present_position", 36, 2, "R", R, 0, TICK_RAD, "rad", True),
    ("present_speed", 38, 2, "R", R, 0, U.DXL_P1_SPEED_SI, "rad/s"),
    ("present_load", 40, 2, "R", R, 0),
    ("present_voltage", 42, 1, "R", R, 120, 0.1, "V"),
    ("present_temperature", 43, 1, "R", R, 30, 1.0, "degC"),
    ("registered", 44, 1, "R", R, 0),
    ("moving", 46, 1, "R", R, 0),
    ("lock", 47, 1, "RW", R, 0, 1.0, "", False, 0, 1),
    ("punch", 48, 2, "RW", R, 0, 1.0, "", False, 0, 1023),
    ("current", 68, 2, "RW", R, 2048, 4.5e-3, "A", False, 0, 4095, 2048),
    ("torque_control_mode_enable", 70, 1, "RW", R, 0, 1.0, "", False, 0, 1),
    ("goal_torque", 71, 2, "RW", R, 0, 1.0, "", False, 0, 2047),
    ("goal_acceleration", 73, 1, "RW", R, 0, U.DXL_P1_ACCELERATION_SI, "rad/s^2", False, 0,
     254),
), {}, 6.0, 6.6, 4.1)
"""MX-64 with the Protocol 1.0 firmware (e-Manual "MX-64"): Baud Rate ``2 Mbps / (v + 1)``
(34 = 57 142 bps), multi-turn mode when both angle limits are 4095."""

TABLES = {t.model: t for t in (MX64_P2, XM430_W350, MX64_P1)}
BY_NUMBER = {t.model_number: t for t in TABLES.values()}


def table_for(model: str | int) -> ControlTable:
    """The control table of a model name (``MX-64(2.0)``) or model number (311)."""
    if isinstance(model, int):
        if model in BY_NUMBER:
            return BY_NUMBER[model]
        raise UnknownNameError(f"unknown Dynamixel model number {model}; known: "
                               + ", ".join(f"{t.model_number} ({t.model})"
                                           for t in TABLES.values()))
    if model in TABLES:
        return TABLES[model]
    raise UnknownNameError(f"unknown Dynamixel model {model!r}; known: {', '.join(TABLES)}")


#: Protocol 2.0 Baud Rate register values (address 8) -> bps
BAUD_P2 = {0: 9600, 1: 57600, 2: 115200, 3: 1_000_000, 4: 2_000_000, 5: 3_000_000,
           6: 4_000_000, 7: 4_500_000}


def baud_from_register(protocol: int, value: int) -> int:
    """bps of a Baud Rate register value (2.0: the table above; 1.0: ``2e6 / (v + 1)``)."""
    if protocol == 2:
        return BAUD_P2[value]
    return round(2_000_000 / (value + 1))


def register_for_baud(protocol: int, bps: int) -> int:
    """Baud Rate register value whose rate is nearest ``bps`` (1.0: 57600 -> 34)."""
    if protocol == 2:
        return min(BAUD_P2, key=lambda v: abs(BAUD_P2[v] - bps))
    return max(0, min(254, round(2_000_000 / bps) - 1))
