"""One emulated servo's control table: memory, EEPROM/RAM semantics, access and range checks.

The memory is the model's control table (:mod:`cdprkit.hardware.control_table`) filled with
the e-Manual's initial values. A write is checked per register it covers: read-only
registers give an access error; EEPROM registers give an access error while Torque Enable is
1 (Protocol 2.0 firmwares); values outside a register's range give a data range error
(``goal_position`` outside the position limits in position mode: a data limit error); while
the Bus Watchdog has tripped (register 98 = -1) writes to the goal registers give a data range
error.
"""

from __future__ import annotations

from ..control_table import ControlTable

# Protocol 2.0 error numbers (status packet ERROR byte, bits 0-6)
ERR_RESULT_FAIL, ERR_INSTRUCTION, ERR_CRC, ERR_RANGE, ERR_LENGTH, ERR_LIMIT, ERR_ACCESS = \
    range(1, 8)
#: registers that a Bus Watchdog Error makes read-only (e-Manual, Bus Watchdog(98))
GOAL_VALUES = frozenset({"goal_pwm", "goal_current", "goal_velocity", "goal_position"})
# Protocol 1.0 error bits
P1_INSTRUCTION, P1_RANGE, P1_CHECKSUM, P1_ANGLE = 0x40, 0x08, 0x10, 0x02


class MotorMemory:
    """Control-table bytes of one servo with the firmware's write rules.

    Parameters
    ----------
    table : ControlTable
    dxl_id : int
    """

    def __init__(self, table: ControlTable, dxl_id: int) -> None:
        self.table = table
        self.mem = bytearray(table.size + 1)
        for r in table.registers.values():
            self.set(r.name, r.default)
        self.set("id", dxl_id)
        self.by_address = table.by_address()
        self.registered: tuple[int, bytes] | None = None  # REG_WRITE waiting for ACTION
        #: latched hardware faults (2.0 Hardware Error Status bits; 1.0 status error bits)
        self.fault_bits = 0

    @property
    def id(self) -> int:
        return self.get("id")

    def get(self, name: str) -> int:
        r = self.table[name]
        u = int.from_bytes(self.mem[r.address:r.address + r.size], "little")
        return r.decode(u)

    def set(self, name: str, raw: int) -> None:
        """Set a register without checks (the firmware's own updates)."""
        r = self.table[name]
        self.mem[r.address:r.address + r.size] = r.encode(int(raw)).to_bytes(r.size, "little")

    def read(self, address: int, length: int) -> bytes | None:
        """``length`` bytes from ``address`` (None when outside the table)."""
        if address < 0 or length < 0 or address + length > len(self.mem):
            return None
        return bytes(self.mem[address:address + length])

    def check_write(self, address: int, data: bytes) -> int:
        """The error a write would get (0: none) under the rules above (2.0 numbering;
        :meth:`p1_error` maps it)."""
        end = address + len(data)
        if address < 0 or end > len(self.mem) or not data:
            return ERR_ACCESS
        torque = self.get("torque_enable") if "torque_enable" in self.table else 0
        for a in range(address, end):
            r = self.by_address.get(a)
            if r is None:
                continue
            if r.access != "RW":
                return ERR_ACCESS
            if r.area == "EEPROM" and torque and self.table.protocol == 2:
                return ERR_ACCESS
            if a + r.size > end:
                return ERR_LENGTH  # a register only partly covered
            u = int.from_bytes(data[a - address:a - address + r.size], "little")
            raw = r.decode(u)
            lo, hi = r.bounds()
            if (r.name == "torque_enable" and raw == 1 and self.fault_bits):
                return ERR_RESULT_FAIL  # torque cannot come on while a fault is latched
            if not lo <= raw <= hi:
                return ERR_RANGE
            if r.name in GOAL_VALUES and self._watchdog_error():
                return ERR_RANGE  # Bus Watchdog Error: the goals are read-only
            if r.name == "goal_position" and self._position_limited():
                mn, mx = self._limits()
                if not mn <= raw <= mx:
                    return ERR_LIMIT
        return 0

    def _watchdog_error(self) -> bool:
        return "bus_watchdog" in self.table and self.get("bus_watchdog") == -1

    def _position_limited(self) -> bool:
        if self.table.protocol == 2:
            return self.get("operating_mode") in (3,)
        return not (self.get("cw_angle_limit") == 4095 and self.get("ccw_angle_limit") == 4095)

    def _limits(self) -> tuple[int, int]:
        if self.table.protocol == 2:
            return self.get("min_position_limit"), self.get("max_position_limit")
        return self.get("cw_angle_limit"), self.get("ccw_angle_limit")

    def write(self, address: int, data: bytes) -> int:
        """Write if :meth:`check_write` allows it; returns the error (0: written)."""
        err = self.check_write(address, data)
        if not err:
            self.mem[address:address + len(data)] = data
        return err

    def multi_turn(self) -> bool:
        """Extended-position (multi-turn) mode."""
        if self.table.protocol == 2:
            return self.get("operating_mode") != 3
        return self.get("cw_angle_limit") == 4095 and self.get("ccw_angle_limit") == 4095

    @staticmethod
    def p1_error(err: int) -> int:
        """Protocol 1.0 error bits of a 2.0 error number."""
        return {ERR_RANGE: P1_RANGE, ERR_LIMIT: P1_ANGLE, ERR_CRC: P1_CHECKSUM}.get(
            err, P1_INSTRUCTION if err else 0)
