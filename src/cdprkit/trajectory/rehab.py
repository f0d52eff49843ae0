"""Head-neck rehabilitation: head rotations <-> points in the robot plane (seed 002 §3.4).

The head pivots about a point at height ``d_c`` above (or below) the plane in which the
planar robot moves. A head rotation ``gamma`` away from neutral points at a spot at distance
``r_c`` from the neutral point (the foot of the pivot on the plane)::

    tan(gamma) = r_c / d_c                      (seed 002, eq. 9)
    gamma = atan(r_c / d_c)                     (seed 002, eq. 10)

The thesis splits the angle "through vector analysis" into a flexion/extension part and a
lateral part without giving the formula; cdprkit uses the per-plane projection, which
inverts exactly::

    p_fe  = d_c tan(gamma_fe)      (sagittal plane: flexion > 0, extension < 0)
    p_lat = d_c tan(gamma_lat)     (frontal plane: lateral bending, right > 0)
    tan^2(gamma) = tan^2(gamma_fe) + tan^2(gamma_lat)

Local plane coordinates are ``u = p_lat``, ``v = p_fe``; a placement (centre = neutral
point, in-plane rotation) puts them in the robot's x-y plane.

Range of motion: seed 002 Table 1 (Moreno et al., 24 subjects), in degrees, total ranges:
full rotation 155.83 (passive and active), lateral movement 39.54 passive / 40.42 active,
cervical flexion/extension 123.98 passive / 120.55 active. The table gives totals only;
cdprkit assumes each range is split evenly about neutral (flexion = extension = total/2,
left = right = total/2), the conservative reading.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Literal

import numpy as np

from ..errors import InputError
from ..model.robot import Robot
from .paths import Harmonic, PlacedPath, Placement, Shape, Triple

TABLE_1_DEG = {
    "full_rotation": {"passive": 155.83, "active": 155.83},
    "lateral": {"passive": 39.54, "active": 40.42},
    "flexion_extension": {"passive": 123.98, "active": 120.55},
}
"""Seed 002 Table 1: head-neck total range of motion (degrees)."""


@dataclass(frozen=True)
class RangeOfMotion:
    """Limits of the head angles (rad, each >= 0): flexion, extension, lateral per side."""

    flexion: float
    extension: float
    lateral: float
    source: str = "custom"

    @classmethod
    def table_1(cls, kind: Literal["active", "passive"] = "active") -> RangeOfMotion:
        """Seed 002 Table 1 limits, each total range split evenly about neutral."""
        if kind not in ("active", "passive"):
            raise InputError(f"range of motion kind must be 'active' or 'passive', got {kind!r}")
        fe = math.radians(TABLE_1_DEG["flexion_extension"][kind]) / 2
        lat = math.radians(TABLE_1_DEG["lateral"][kind]) / 2
        return cls(flexion=fe, extension=fe, lateral=lat, source=f"seed 002 Table 1 ({kind})")


def _dc(d_c: float) -> float:
    if not (np.isfinite(d_c) and d_c > 0):
        raise InputError(f"d_c (distance from the head pivot to the plane) must be > 0 m, "
                         f"got {d_c!r}")
    return float(d_c)


def plane_from_head_angles(gamma_fe: object, gamma_lat: object, d_c: float) -> np.ndarray:
    """Points (..., 2) = (p_lat, p_fe) in m, relative to the neutral point, from head angles.

    Parameters
    ----------
    gamma_fe, gamma_lat : array_like (...)
        Flexion(+)/extension(-) and lateral angles (rad), |angle| < pi/2.
    d_c : float
        Distance from the head pivot to the plane of motion (m).

    Notes
    -----
    ``p = d_c tan(gamma)`` per plane (seed 002 eq. 9).
    """
    d = _dc(d_c)
    fe = np.asarray(gamma_fe, float)
    lat = np.asarray(gamma_lat, float)
    if np.any(np.abs(fe) >= np.pi / 2) or np.any(np.abs(lat) >= np.pi / 2):
        raise InputError("head angles must lie strictly between -90 and 90 degrees")
    return np.stack(np.broadcast_arrays(d * np.tan(lat), d * np.tan(fe)), axis=-1)


def head_angles_from_plane(points: object, d_c: float) -> tuple[np.ndarray, np.ndarray,
                                                                np.ndarray]:
    """Head angles from points (..., 2) = (p_lat, p_fe) relative to the neutral point (m).

    Returns
    -------
    gamma_fe, gamma_lat, gamma : ndarray (...)
        Flexion/extension, lateral and total cone angle ``atan(r_c / d_c)`` (eq. 10), rad.
    """
    d = _dc(d_c)
    p = np.asarray(points, float)
    if p.shape[-1] != 2:
        raise InputError(f"points must have shape (..., 2) = (p_lat, p_fe), got {p.shape}")
    return (np.arctan(p[..., 1] / d), np.arctan(p[..., 0] / d),
            np.arctan(np.hypot(p[..., 0], p[..., 1]) / d))


def check_range_of_motion(gamma_fe: object, gamma_lat: object,
                          rom: RangeOfMotion | None = None) -> None:
    """Raise :class:`InputError` if a head angle exceeds the range of motion.

    The message names the limit (flexion, extension, lateral left/right), its value and the
    excess, in degrees.
    """
    rom = rom or RangeOfMotion.table_1()
    fe = np.atleast_1d(np.asarray(gamma_fe, float))
    lat = np.atleast_1d(np.asarray(gamma_lat, float))
    checks = [("flexion", fe.max(initial=-np.inf), rom.flexion),
              ("extension", -fe.min(initial=np.inf), rom.extension),
              ("lateral bending (right)", lat.max(initial=-np.inf), rom.lateral),
              ("lateral bending (left)", -lat.min(initial=np.inf), rom.lateral)]
    worst = max(checks, key=lambda c: c[1] - c[2])
    name, value, limit = worst
    if value > limit + 1e-12:
        raise InputError(
            f"head motion exceeds the {name} limit of {math.degrees(limit):.2f} deg "
            f"({rom.source}) by {math.degrees(value - limit):.2f} deg (reaches "
            f"{math.degrees(value):.2f} deg); reduce the amplitude or increase d_c")


@dataclass
class HeadAngleShape(Shape):
    """Plane path of harmonic head angles ``gamma(t) = A sin(w t + phase)`` per plane.

    ``p = d_c tan(gamma)``, ``p' = d_c sec^2(gamma) gamma'``,
    ``p'' = d_c sec^2(gamma) (gamma'' + 2 tan(gamma) gamma'^2)``.
    """

    amp_fe: float
    amp_lat: float
    phase_fe: float
    phase_lat: float
    omega: float
    d_c: float
    duration: float

    def local(self, t: np.ndarray) -> Triple:
        cols = []
        for A, ph in ((self.amp_lat, self.phase_lat), (self.amp_fe, self.phase_fe)):
            arg = self.omega * t + ph
            g = A * np.sin(arg)
            gd = A * self.omega * np.cos(arg)
            gdd = -A * self.omega**2 * np.sin(arg)
            sec2 = 1.0 / np.cos(g) ** 2
            cols.append((self.d_c * np.tan(g), self.d_c * sec2 * gd,
                         self.d_c * sec2 * (gdd + 2 * np.tan(g) * gd**2)))
        z = np.zeros_like(t)
        return tuple(np.stack([cols[0][i], cols[1][i], z], axis=1)  # type: ignore[return-value]
                     for i in range(3))


EXERCISES = ("flexion_extension", "lateral_bending", "circumduction")


def rehab_exercise(robot: Robot, exercise: str, amplitude: float, d_c: float,
                   period: float = 10.0, cycles: float = 1.0, center: object | None = None,
                   rotation: float = 0.0, rom: RangeOfMotion | None = None) -> PlacedPath:
    """A head-neck exercise as a planar path for ``robot``.

    Parameters
    ----------
    robot : Robot
        A planar robot (x, y [, phi]); the path lies in its x-y plane.
    exercise : {"flexion_extension", "lateral_bending", "circumduction"}
        Flexion/extension: ``gamma_fe = A sin(w t)``; lateral bending:
        ``gamma_lat = A sin(w t)``; circumduction: a cone of half-angle A, i.e. a circle of
        radius ``d_c tan A`` about the neutral point.
    amplitude : float
        Head angle amplitude A (rad).
    d_c : float
        Pivot-to-plane distance (m).
    period, cycles : float
        Period of one repetition (s) and number of repetitions.
    center : array_like (2,), optional
        Neutral point in the robot plane (m); default the home pose.
    rotation : float
        Angle (rad) from the robot x axis to the lateral (u) axis.
    rom : RangeOfMotion, optional
        Default seed 002 Table 1, active.

    Raises
    ------
    InputError
        The exercise exceeds the range of motion (names the limit and the excess).
    """
    if exercise not in EXERCISES:
        raise InputError(f"unknown exercise {exercise!r}; known: {', '.join(EXERCISES)}")
    if not robot.motion.is_planar:
        raise InputError(f"rehab exercises need a planar robot; {robot.name!r} is "
                         f"{robot.motion.value}")
    if not (period > 0 and cycles > 0):
        raise InputError("period and cycles must be positive")
    d = _dc(d_c)
    w = 2 * math.pi / period
    T = period * cycles
    A = float(amplitude)
    if exercise == "circumduction":
        r = d * math.tan(A)
        shape: Shape = Harmonic(r, r, 1, 1, 0.0, -math.pi / 2, w, 0.0, T)
    elif exercise == "flexion_extension":
        shape = HeadAngleShape(A, 0.0, 0.0, 0.0, w, d, T)
    else:
        shape = HeadAngleShape(0.0, A, 0.0, 0.0, w, d, T)
    tt = np.linspace(0, T, 721)
    p = shape.local(tt)[0][:, :2]
    g_fe, g_lat, _ = head_angles_from_plane(p, d)
    check_range_of_motion(g_fe, g_lat, rom)
    n_pos = robot.motion.n_position
    c = robot.home_pose[:n_pos] if center is None else np.asarray(center, float)
    return PlacedPath(shape, Placement(center=c, rotation=rotation), robot.dof_names, n_pos,
                      None, robot.home_pose[n_pos:], name=exercise)
