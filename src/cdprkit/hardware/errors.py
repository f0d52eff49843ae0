"""Named hardware errors, and the decoding of Dynamixel status and hardware-error bits.

Protocol 2.0 status packets carry an *error* byte: bit 7 ``Alert`` (the servo has a hardware
error: read Hardware Error Status, address 70) and in bits 0-6 an error number (1 result
fail, 2 instruction, 3 CRC, 4 data range, 5 data length, 6 data limit, 7 access). Hardware
Error Status bits: 0 input voltage, 2 overheating, 3 motor encoder, 4 electrical shock,
5 overload. Protocol 1.0 status packets carry the bits directly: 0 input voltage, 1 angle
limit, 2 overheating, 3 range, 4 checksum, 5 overload, 6 instruction (ROBOTIS e-Manual,
"Protocol 1.0" and "Protocol 2.0", Status Packet).
"""

from __future__ import annotations

from ..errors import HardwareError

P2_ERROR_NUMBERS = {1: "result fail", 2: "instruction error", 3: "CRC error",
                    4: "data range error", 5: "data length error", 6: "data limit error",
                    7: "access error"}
P2_ALERT = 0x80
HW_ERROR_BITS = {0: "input voltage", 2: "overheating", 3: "motor encoder",
                 4: "electrical shock", 5: "overload"}
P1_ERROR_BITS = {0: "input voltage", 1: "angle limit", 2: "overheating", 3: "range",
                 4: "checksum", 5: "overload", 6: "instruction"}
#: Protocol 1.0 bits that are hardware faults (the rest are packet errors)
P1_HARDWARE_BITS = (0, 2, 5)


class CommError(HardwareError):
    """No status packet (timeout) or a corrupt one, after every retry."""

    def __init__(self, message: str, motor_id: int | None = None, result: str = "") -> None:
        super().__init__(message)
        self.motor_id = motor_id
        self.result = result


class MotorNotFoundError(CommError):
    """A motor does not answer a ping (absent, wrong ID, baud rate or protocol)."""


class MotorLostError(CommError):
    """A motor that answered before stopped answering during a run."""


class StatusPacketError(HardwareError):
    """The servo answered with an instruction error (range, access, CRC, ...)."""

    def __init__(self, message: str, motor_id: int, errors: list[str]) -> None:
        super().__init__(message)
        self.motor_id = motor_id
        self.errors = errors


class AccessError(StatusPacketError):
    """Write to a read-only register, or to EEPROM while torque is on."""


class DataRangeError(StatusPacketError):
    """A value outside the register's range (refused by the bus or by the servo)."""


class ServoHardwareError(HardwareError):
    """The servo reports a hardware fault (overload, overheating, input voltage, ...); the
    servo has switched its torque off (Shutdown register)."""

    def __init__(self, message: str, motor_id: int, faults: list[str]) -> None:
        super().__init__(message)
        self.motor_id = motor_id
        self.faults = faults


class LimitError(HardwareError):
    """A command outside the robot's limits was refused before it was sent."""


class RunStoppedError(HardwareError):
    """A hardware run that a caller needed complete stopped early (a limit, a fault, the
    watchdog, an interrupt); ``reason`` is the run's termination reason. The torque is off."""

    def __init__(self, message: str, reason: str) -> None:
        super().__init__(message)
        self.reason = reason


class WatchdogError(HardwareError):
    """A servo's Bus Watchdog tripped (the host sent nothing for longer than its period);
    the servo has stopped and ignores goals until the watchdog is cleared."""


def decode_p2_error(error: int) -> tuple[bool, str | None]:
    """(alert bit set, name of the error number or None) of a 2.0 status error byte."""
    num = error & 0x7F
    return bool(error & P2_ALERT), (P2_ERROR_NUMBERS.get(num, f"unknown error {num}")
                                    if num else None)


def decode_hardware_status(value: int) -> list[str]:
    """Names of the set bits of Hardware Error Status (2.0, address 70)."""
    return [name for bit, name in HW_ERROR_BITS.items() if value & (1 << bit)]


def decode_p1_error(error: int) -> tuple[list[str], list[str]]:
    """(hardware faults, packet errors) named from a 1.0 status error byte."""
    hw = [P1_ERROR_BITS[b] for b in P1_HARDWARE_BITS if error & (1 << b)]
    pk = [name for b, name in P1_ERROR_BITS.items()
          if b not in P1_HARDWARE_BITS and error & (1 << b)]
    return hw, pk
