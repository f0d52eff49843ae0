"""Unit conversions for motor speeds and accelerations, in one place.

Inside cdprkit speeds are rad/s and accelerations rad/s^2. The papers and the Dynamixel
control table use rpm, rev/min^2 and *profile units*: on the MX-64 with Protocol 2.0 one
Profile Velocity unit is 0.229 rpm and one Profile Acceleration unit is 214.577 rev/min^2
(ROBOTIS e-Manual, MX-64(2.0) control table, addresses 108 and 112).

Seed 002's settings are exact multiples of those units: 229 rpm = 1000 velocity units,
37.45 rad/s^2 = 21 457.7 rev/min^2 = 100 acceleration units; 22.9 rpm = 100 units and
3.745 rad/s^2 = 10 units (cases 1-3, Table 6).
"""

from __future__ import annotations

import math

import numpy as np

RPM = 2 * math.pi / 60.0
"""1 rpm in rad/s."""
REV_PER_MIN2 = 2 * math.pi / 3600.0
"""1 rev/min^2 in rad/s^2."""
DXL_MX64_VELOCITY_UNIT_RPM = 0.229
DXL_MX64_ACCELERATION_UNIT_REV_MIN2 = 214.577


def rpm_to_rad_s(rpm: object) -> np.ndarray:
    """Speed in rpm to rad/s (any shape)."""
    return np.asarray(rpm, float) * RPM


def rad_s_to_rpm(w: object) -> np.ndarray:
    """Speed in rad/s to rpm (any shape)."""
    return np.asarray(w, float) / RPM


def rev_min2_to_rad_s2(a: object) -> np.ndarray:
    """Acceleration in rev/min^2 to rad/s^2."""
    return np.asarray(a, float) * REV_PER_MIN2


def rad_s2_to_rev_min2(a: object) -> np.ndarray:
    """Acceleration in rad/s^2 to rev/min^2."""
    return np.asarray(a, float) / REV_PER_MIN2


def dxl_velocity_to_rad_s(units: object) -> np.ndarray:
    """MX-64 (Protocol 2.0) Profile Velocity units (0.229 rpm each) to rad/s."""
    return np.asarray(units, float) * DXL_MX64_VELOCITY_UNIT_RPM * RPM


def rad_s_to_dxl_velocity(w: object) -> np.ndarray:
    """rad/s to the nearest MX-64 Profile Velocity units (int64)."""
    return np.rint(np.asarray(w, float) / (DXL_MX64_VELOCITY_UNIT_RPM * RPM)).astype(np.int64)


def dxl_acceleration_to_rad_s2(units: object) -> np.ndarray:
    """MX-64 Profile Acceleration units (214.577 rev/min^2 each) to rad/s^2."""
    return np.asarray(units, float) * DXL_MX64_ACCELERATION_UNIT_REV_MIN2 * REV_PER_MIN2


def rad_s2_to_dxl_acceleration(a: object) -> np.ndarray:
    """rad/s^2 to the nearest MX-64 Profile Acceleration units (int64)."""
    return np.rint(np.asarray(a, float)
                   / (DXL_MX64_ACCELERATION_UNIT_REV_MIN2 * REV_PER_MIN2)).astype(np.int64)
