"""Every packed float64 array the compiled kernels exchange, declared once, with named offsets.

The kernels take a robot, a plant configuration, a sensor configuration, a measurement, a
run status and a record row as flat float64 vectors (numba dispatch cost grows with the
number of arguments, and flat arrays pass unchanged into ``prange`` batches). This module is
the single source of truth for their layouts: each :class:`Layout` lists its fields in order
with a size that is a linear form in the robot's ``n`` (DOF) and ``m`` (cables), from which
offsets, sizes, views, packing and the documentation tables (:meth:`Layout.table`) derive.

Inside compiled code, read a field at ``o = at(ROB_GEOM, n, m)``: the ``*_`` constants are
plain tuples of ints, frozen into the kernels at compile time, and :func:`at` is inlined.

>>> ROB.slices(2, 4)["geom"]
slice(19, 83, None)
>>> at(ROB_GEOM, 2, 4)
19

The enumerations of codes the kernels branch on (motion types, plant models, command kinds,
stop reasons) live here too, so that no kernel compares a bare number.
"""

from __future__ import annotations

import re
from dataclasses import dataclass
from enum import IntEnum

import numpy as np
from numba import njit

# ----------------------------------------------------------------------------- codes


class MotionCode(IntEnum):
    """Motion type of the platform (``Motion.code`` of a robot file)."""

    PLANAR_POINT = 0
    PLANAR_RIGID = 1
    SPATIAL_POINT = 2
    SPATIAL_RIGID = 3


class PlantCode(IntEnum):
    """Plant model of a cable robot (``plant.model`` of a scenario)."""

    RIGID = 0
    RIGID_WINCH = 1
    ELASTIC = 2


class CommandKind(IntEnum):
    """What ``out[:m]`` of a controller step means (one value per actuator).

    TENSION : desired cable tensions (N), >= 0. On the ``rigid`` plant they act directly on the
        platform (an ideal force source); on winch plants they become the motor torque that
        holds that tension statically, ``tau = r t / g``.
    TORQUE : motor shaft torques (N m); positive torque reels cable in (pulls).
    MOTOR_ANGLE : motor shaft angle setpoints (rad, zero at the home pose, positive paying
        out) for the position servo model (seed 002's Dynamixel).
    LENGTH : cable length setpoints (m), converted to motor angles
        ``g (L - L_home) / r`` and sent to the same servo model.
    FORCE : prismatic actuator forces (N) along each actuator's axis, of either sign (a
        linkage robot's carriages, e.g. the p2us3 family), clipped to the force limits.
    """

    TENSION = 0
    TORQUE = 1
    MOTOR_ANGLE = 2
    LENGTH = 3
    FORCE = 4


class StopReason(IntEnum):
    """Why a run ended (``status[reason]``).

    Codes below :data:`FAMILY_STOPS` are the loop's own (shared by every plant family, names
    in :data:`STOP_REASONS`); from :data:`FAMILY_STOPS` on they are reported by a plant
    family's ``measure`` kernel, which may also write ``status[stop_detail]`` (e.g. the index
    of the actuator) and ``status[stop_value]`` (e.g. its position); their names and messages
    are in that family's reason table (:attr:`cdprkit.dynamics.family.PlantFamily.stops`).
    """

    OK = 0
    NONFINITE = 1
    OUT_OF_BOUNDS = 2
    ZERO_LENGTH = 3
    BAD_COMMAND = 4
    INTERRUPTED = 5
    BAD_ESTIMATE = 6
    COVARIANCE_NOT_PD = 7
    #: linkage robots: a carriage reached an end of its stroke (detail: the actuator)
    END_OF_STROKE = 16
    #: linkage robots: a type-1 (serial) singularity, a link perpendicular to its rail
    SINGULAR_TYPE1 = 17
    #: linkage robots: a type-2 (parallel) singularity, the links coplanar (det A = 0)
    SINGULAR_TYPE2 = 18


#: names of the loop's shared stop reasons (codes 0 .. len - 1)
STOP_REASONS = ("completed", "non-finite state", "platform left the bounds", "cable length <= 0",
                "non-finite command", "interrupted", "non-finite estimate",
                "estimator covariance lost positive definiteness")
#: first stop code of the plant families' own reasons
FAMILY_STOPS = 16

# ----------------------------------------------------------------------------- layouts

#: a size or offset as integer coefficients of ``(1, n, m, n m, n n)``
Coef = tuple[int, int, int, int, int]
_TERMS = ("", "n", "m", "nm", "nn")
_TERM_RE = re.compile(r"^\s*(\d*)\s*\*?\s*(nm|nn|n|m)?\s*$")


def _parse(size: str | int) -> Coef:
    """``"3"``, ``"n"``, ``"16m"``, ``"2n + 3m"``, ``"nm"`` -> coefficients."""
    c = [0, 0, 0, 0, 0]
    for term in str(size).split("+"):
        mt = _TERM_RE.match(term)
        if mt is None or not (mt.group(1) or mt.group(2)):
            raise ValueError(f"cannot read the size {size!r}")
        k = int(mt.group(1)) if mt.group(1) else 1
        c[_TERMS.index(mt.group(2) or "")] += k
    return (c[0], c[1], c[2], c[3], c[4])


def _eval(c: Coef, n: int, m: int) -> int:
    return c[0] + c[1] * n + c[2] * m + c[3] * n * m + c[4] * n * n


def _show(c: Coef) -> str:
    parts = [f"{k}{t}" if t and k != 1 else (t or str(k)) for k, t in zip(c, _TERMS, strict=True)
             if k]
    return " + ".join(parts) if parts else "0"


@dataclass(frozen=True)
class FieldSpec:
    """One field of a layout: name, size (a linear form in n, m), unit, meaning."""

    name: str
    size: Coef
    unit: str
    doc: str


class Layout:
    """An ordered list of named fields of a packed float64 vector.

    Parameters
    ----------
    name : str
        Name of the vector (as the kernels' argument is called).
    fields : sequence of (name, size, unit, doc)
        ``size`` an int or a linear form such as ``"16m"``, ``"n"``, ``"2n + 3m"``.
    """

    def __init__(self, name: str, fields: list[tuple[str, str | int, str, str]]) -> None:
        self.name = name
        self.fields = tuple(FieldSpec(f, _parse(s), u, d) for f, s, u, d in fields)
        names = [f.name for f in self.fields]
        if len(set(names)) != len(names):
            raise ValueError(f"layout {name}: duplicate field names")
        self._offset: dict[str, Coef] = {}
        o = (0, 0, 0, 0, 0)
        for f in self.fields:
            self._offset[f.name] = o
            o = tuple(a + b for a, b in zip(o, f.size, strict=True))  # type: ignore[assignment]
        self._size: Coef = o
        self._slices: dict[tuple[int, int], dict[str, slice]] = {}

    @property
    def names(self) -> tuple[str, ...]:
        return tuple(f.name for f in self.fields)

    def coef(self, field: str) -> Coef:
        """Offset of ``field`` as coefficients (for :func:`at` in compiled code)."""
        try:
            return self._offset[field]
        except KeyError:
            raise KeyError(f"layout {self.name} has no field {field!r}; fields: "
                           f"{', '.join(self.names)}") from None

    def size_coef(self) -> Coef:
        return self._size

    def size(self, n: int = 0, m: int = 0) -> int:
        """Length of the vector for a robot with ``n`` DOF and ``m`` cables."""
        return _eval(self._size, n, m)

    def offset(self, field: str, n: int = 0, m: int = 0) -> int:
        return _eval(self.coef(field), n, m)

    def field_size(self, field: str, n: int = 0, m: int = 0) -> int:
        return _eval(self.fields[self.names.index(field)].size, n, m)

    def slices(self, n: int = 0, m: int = 0) -> dict[str, slice]:
        """``{field: slice}`` for a robot of ``n`` DOF and ``m`` cables (cached; do not
        modify the returned mapping)."""
        key = (n, m)
        hit = self._slices.get(key)
        if hit is not None:
            return hit
        out = {}
        for f in self.fields:
            o = _eval(self._offset[f.name], n, m)
            out[f.name] = slice(o, o + _eval(f.size, n, m))
        self._slices[key] = out
        return out

    def pack(self, n: int = 0, m: int = 0, /, **values: object) -> np.ndarray:
        """A new vector with every field from ``values`` (scalars broadcast; all required)."""
        if len(values) != len(self.fields) or not all(k in self._offset for k in values):
            missing = [f for f in self.names if f not in values]
            extra = [k for k in values if k not in self._offset]
            raise ValueError(f"layout {self.name}: missing {missing}, unknown {extra}")
        out = np.concatenate([np.ravel(values[f]) for f in self.names]).astype(np.float64)
        if out.shape[0] != self.size(n, m):
            raise ValueError(f"layout {self.name}: packed {out.shape[0]} values, expected "
                             f"{self.size(n, m)} for n = {n}, m = {m}; sizes: " + ", ".join(
                                 f"{f} {np.size(values[f])}/{self.field_size(f, n, m)}"
                                 for f in self.names))
        return out

    def unpack(self, vec: np.ndarray, n: int = 0, m: int = 0) -> dict[str, np.ndarray]:
        """Views of each field of ``vec``."""
        if vec.shape[0] < self.size(n, m):
            raise ValueError(f"layout {self.name}: vector of {vec.shape[0]} values, expected "
                             f"{self.size(n, m)} for n = {n}, m = {m}")
        return {f: vec[s] for f, s in self.slices(n, m).items()}

    def table(self) -> str:
        """The layout as a Markdown table (offset, size, unit, meaning): the docs use it."""
        rows = ["| field | offset | size | unit | meaning |", "|---|---|---|---|---|"]
        for f in self.fields:
            doc = re.sub(r":\w+:`~?([^`]+)`", r"`\1`", f.doc)
            rows.append(f"| `{f.name}` | {_show(self._offset[f.name])} | {_show(f.size)} | "
                        f"{f.unit} | {doc} |")
        rows.append(f"| (total) | | {_show(self._size)} | | |")
        return "\n".join(rows)


@njit(cache=True, inline="always")
def at(c: tuple, n: int, m: int) -> int:
    """Offset (or size) of coefficients ``c`` for ``n`` DOF and ``m`` cables (compiled)."""
    return c[0] + c[1] * n + c[2] * m + c[3] * n * m + c[4] * n * n


# ----------------------------------------------------------------------------- the robot

#: per-cable fields of the robot vector after the geometry block, in this order
ROB_CABLE_FIELDS = ("drum_radius", "winch_inertia", "winch_damping", "gear_ratio", "t_min",
                    "t_max", "home_lengths", "stiffness_EA", "cable_damping")

#: the packed robot vector ``rob`` (:func:`cdprkit.model.packing.pack_robot`)
ROB = Layout("rob", [
    ("motion", 1, "-", "motion code (:class:`MotionCode`)"),
    ("n", 1, "-", "number of DOF"),
    ("m", 1, "-", "number of cables"),
    ("mass", 1, "kg", "platform mass"),
    ("com", 3, "m", "centre of mass in the platform frame"),
    ("inertia", 9, "kg m^2", "inertia about the centre of mass, platform axes, row major"),
    ("gravity", 3, "m/s^2", "gravity acceleration, world frame"),
    ("geom", "16m", "-", "per-cable geometry, (m, 16) row major: layout :data:`GEOM`"),
    ("drum_radius", "m", "m", "drum radius"),
    ("winch_inertia", "m", "kg m^2", "winch inertia referred to the drum"),
    ("winch_damping", "m", "N m s/rad", "winch viscous damping referred to the drum"),
    ("gear_ratio", "m", "-", "gear ratio g (motor angle = g drum angle)"),
    ("t_min", "m", "N", "minimum admissible tension"),
    ("t_max", "m", "N", "maximum admissible tension"),
    ("home_lengths", "m", "m", "cable lengths at the home pose"),
    ("stiffness_EA", "m", "N", "axial stiffness E A"),
    ("cable_damping", "m", "N s", "axial damping"),
    ("lower", "n", "m, rad", "lower pose bounds"),
    ("upper", "n", "m, rad", "upper pose bounds"),
    ("home_pose", "n", "m, rad", "home pose"),
])
ROB_HEADER = ROB.offset("geom")

#: one row of the per-cable geometry ``Robot.geom`` (m, 16)
GEOM = Layout("geom", [
    ("anchor", 3, "m", "exit point (point model) or pulley centre, world frame"),
    ("attachment", 3, "m", "attachment point, platform frame"),
    ("pulley_radius", 1, "m", "idler pulley radius (0: point exit)"),
    ("pulley_frame", 9, "-", "pulley frame (row major; swivel axis in its third column)"),
])

# ----------------------------------------------------------------------------- plant, sensors

#: the plant configuration ``pc``
PLANT = Layout("pc", [
    ("plant", 1, "-", "plant model (:class:`PlantCode`)"),
    ("command_kind", 1, "-", "controller command kind (:class:`CommandKind`)"),
    ("kp", 1, "N m/rad", "servo proportional gain (motor side)"),
    ("ki", 1, "N m/(rad s)", "servo integral gain"),
    ("kd", 1, "N m s/rad", "servo derivative gain"),
    ("tau_stall", 1, "N m", "servo stall torque (0: unlimited)"),
    ("omega_noload", 1, "rad/s", "servo no-load speed (0: unlimited)"),
])

#: the fields of the measurement vector, in order (each optional: see ``SENSOR.withheld``)
MEAS_FIELDS = ("pose", "pose_rate", "twist", "lengths", "speeds", "tensions", "motor_angles",
               "motor_speeds")

#: the measurement vector ``meas`` a controller (and an estimator) reads
MEAS = Layout("meas", [
    ("pose", "n", "m, rad", "pose (positions, then Z-Y-X Euler angles / planar phi)"),
    ("pose_rate", "n", "m/s, rad/s", "pose-coordinate derivatives"),
    ("twist", "n", "m/s, rad/s", "twist (v, omega) of the platform origin, world frame"),
    ("lengths", "m", "m", "cable lengths"),
    ("speeds", "m", "m/s", "cable speeds"),
    ("tensions", "m", "N", "cable tensions"),
    ("motor_angles", "m", "rad", "motor angles (zero at home, positive paying out)"),
    ("motor_speeds", "m", "rad/s", "motor speeds"),
])

#: the reference vector ``ref`` (pose-coordinate derivatives)
REF = Layout("ref", [
    ("pose", "n", "m, rad", "reference pose"),
    ("pose_rate", "n", "m/s, rad/s", "its first derivative"),
    ("pose_acc", "n", "m/s^2, rad/s^2", "its second derivative"),
])

#: tones per measured channel of the sinusoidal sensor noise (``sensors.noise.kind: sinusoids``)
NOISE_TONES = 5

#: the sensor configuration ``sc``
SENSOR = Layout("sc", [
    ("std", 8, "SI", "Gaussian noise standard deviation per measurement field (MEAS_FIELDS)"),
    ("quantize", 1, "-", "1: quantise motor angles to the encoder ticks"),
    ("delay_steps", 1, "-", "delay in whole control periods"),
    ("lengths_from_encoders", 1, "-", "1: lengths and speeds from the motor encoders"),
    ("withheld", 8, "-", "1: the sensors do not provide this field (it reads NaN)"),
    ("tone_amplitude", 8, "1 or SI", "sinusoidal noise amplitude per measurement field (0: "
     "none; relative to the signal when tone_relative)"),
    ("quantum", "m", "rad", "motor-angle quantum 2 pi / ticks"),
    ("tone_relative", 1, "-", "1: the sinusoidal noise is y (1 + a s), 0: y + a s"),
    ("tone_dt", 1, "s", "control period (the noise at period k is sampled at t = k dt)"),
    ("tone_freq", "15n + 25m", "Hz", "NOISE_TONES frequencies per measurement channel, "
     "(3n + 5m, NOISE_TONES) row major"),
    ("tone_phase", "15n + 25m", "rad", "their phases, same layout"),
])
#: sensor-model switches: any of them non-zero leaves the ideal (copying) sensor path
SENSOR_SWITCHES = SENSOR.offset("quantum")
assert SENSOR.fields[-1].size == tuple(NOISE_TONES * c for c in MEAS.size_coef())

#: the run status ``status``
STATUS = Layout("status", [
    ("reason", 1, "-", "stop reason (:class:`StopReason`)"),
    ("k_stop", 1, "-", "control period at which the run stopped"),
    ("slack_onsets", 1, "-", "number of times a cable went slack"),
    ("slack_steps", 1, "-", "cable-periods spent slack"),
    ("tmax_steps", 1, "-", "cable-periods above t_max"),
    ("tmin_steps", 1, "-", "taut cable-periods below t_min"),
    ("nonfinite_cmd", 1, "-", "(reserved)"),
    ("rows", 1, "-", "rows recorded in this chunk"),
    ("stop_detail", 1, "-", "a plant family's detail of its stop (e.g. the actuator index)"),
    ("stop_value", 1, "SI", "a plant family's value at its stop (e.g. the actuator position)"),
    ("slack_prev", "m", "-", "slack flag of each cable at the previous period"),
])
STATUS_SIZE = STATUS.offset("slack_prev")

#: the tail of every built-in estimator's state (:mod:`cdprkit.estimation`): the loop reads
#: ``status`` when the estimate stops being finite (:class:`StopReason`) and records the
#: fields after it (:data:`EST_AUX_RECORDED`) as columns after the estimate
EST_AUX = Layout("eaux", [
    ("status", 1, "-", "estimator status code (0 ok; ``cdprkit.estimation.kalman.STATUS_TEXT``)"),
    ("nis", 1, "-", "normalised innovation squared nu^T S^-1 nu of the last update (NaN when "
     "the estimator has no innovation covariance)"),
    ("innovation_norm", 1, "SI", "Euclidean norm of the innovation nu = z - h(x-) (the "
     "sliding-mode observer: of its output error y - q^)"),
])
#: the estimator aux fields recorded (one column each, named as the field)
EST_AUX_RECORDED = EST_AUX.names[1:]

#: one recorded row (then ``A`` controller aux signals, then the estimate if any, then the
#: estimator's :data:`EST_AUX_RECORDED` if it has them)
RECORD = Layout("rec", [
    ("t", 1, "s", "time"),
    ("ref_pose", "n", "m, rad", "reference pose"),
    ("pose", "n", "m, rad", "true pose"),
    ("twist", "n", "m/s, rad/s", "true twist"),
    ("ref_twist", "n", "m/s, rad/s", "reference twist"),
    ("lengths", "m", "m", "cable lengths"),
    ("speeds", "m", "m/s", "cable speeds"),
    ("tensions", "m", "N", "cable tensions"),
    ("torques", "m", "N m", "motor torques"),
    ("motor_angles", "m", "rad", "motor angles"),
    ("motor_speeds", "m", "rad/s", "motor speeds"),
    ("slack", "m", "-", "1 when the cable is slack"),
    ("command", "m", "per kind", "the controller command"),
])

# compile-time offsets (tuples of ints) for the kernels: ``at(ROB_GEOM, n, m)``
ROB_MASS = ROB.coef("mass")
ROB_COM = ROB.coef("com")
ROB_INERTIA = ROB.coef("inertia")
ROB_GRAVITY = ROB.coef("gravity")
ROB_GEOM = ROB.coef("geom")
ROB_DRUM_RADIUS = ROB.coef("drum_radius")
ROB_WINCH_INERTIA = ROB.coef("winch_inertia")
ROB_WINCH_DAMPING = ROB.coef("winch_damping")
ROB_GEAR_RATIO = ROB.coef("gear_ratio")
ROB_T_MIN = ROB.coef("t_min")
ROB_T_MAX = ROB.coef("t_max")
ROB_HOME_LENGTHS = ROB.coef("home_lengths")
ROB_EA = ROB.coef("stiffness_EA")
ROB_CABLE_DAMPING = ROB.coef("cable_damping")
ROB_LOWER = ROB.coef("lower")
ROB_UPPER = ROB.coef("upper")
ROB_HOME_POSE = ROB.coef("home_pose")

MEAS_POSE = MEAS.coef("pose")
MEAS_POSE_RATE = MEAS.coef("pose_rate")
MEAS_TWIST = MEAS.coef("twist")
MEAS_LENGTHS = MEAS.coef("lengths")
MEAS_SPEEDS = MEAS.coef("speeds")
MEAS_TENSIONS = MEAS.coef("tensions")
MEAS_MOTOR_ANGLES = MEAS.coef("motor_angles")
MEAS_MOTOR_SPEEDS = MEAS.coef("motor_speeds")
#: size coefficients of each measurement field, in MEAS_FIELDS order
MEAS_FIELD_SIZES = tuple(f.size for f in MEAS.fields)

SC_STD = SENSOR.offset("std")
SC_QUANTIZE = SENSOR.offset("quantize")
SC_DELAY = SENSOR.offset("delay_steps")
SC_FROM_ENCODERS = SENSOR.offset("lengths_from_encoders")
SC_WITHHELD = SENSOR.offset("withheld")
SC_QUANTUM = SENSOR.offset("quantum")
SC_TONE_AMPLITUDE = SENSOR.offset("tone_amplitude")
SC_TONE_RELATIVE = SENSOR.coef("tone_relative")
SC_TONE_DT = SENSOR.coef("tone_dt")
SC_TONE_FREQ = SENSOR.coef("tone_freq")
SC_TONE_PHASE = SENSOR.coef("tone_phase")

PC_PLANT = PLANT.offset("plant")
PC_KIND = PLANT.offset("command_kind")
PC_KP = PLANT.offset("kp")
PC_KI = PLANT.offset("ki")
PC_KD = PLANT.offset("kd")
PC_TAU_STALL = PLANT.offset("tau_stall")
PC_OMEGA_NOLOAD = PLANT.offset("omega_noload")

ST_REASON = STATUS.offset("reason")
ST_K_STOP = STATUS.offset("k_stop")
ST_SLACK_ONSETS = STATUS.offset("slack_onsets")
ST_SLACK_STEPS = STATUS.offset("slack_steps")
ST_TMAX_STEPS = STATUS.offset("tmax_steps")
ST_TMIN_STEPS = STATUS.offset("tmin_steps")
ST_ROWS = STATUS.offset("rows")
ST_STOP_DETAIL = STATUS.offset("stop_detail")
ST_STOP_VALUE = STATUS.offset("stop_value")

GEOM_ANCHOR = GEOM.offset("anchor")
GEOM_ATTACHMENT = GEOM.offset("attachment")
GEOM_PULLEY_RADIUS = GEOM.offset("pulley_radius")
GEOM_PULLEY_FRAME = GEOM.offset("pulley_frame")
GEOM_COLS = GEOM.size()

LAYOUTS = (ROB, GEOM, PLANT, MEAS, REF, SENSOR, STATUS, RECORD, EST_AUX)


def layouts_markdown() -> str:
    """Every layout as a Markdown section (``docs/architecture.md`` holds this text; a test
    checks that it is current: regenerate with ``python -m cdprkit.layouts``)."""
    parts = ["<!-- generated by `python -m cdprkit.layouts`: do not edit by hand -->"]
    for lay in LAYOUTS:
        parts += [f"**`{lay.name}`**", "", lay.table(), ""]
    parts.append("<!-- end of generated layouts -->")
    return "\n".join(parts)


if __name__ == "__main__":  # pragma: no cover
    print(layouts_markdown())

__all__ = ["EST_AUX", "EST_AUX_RECORDED", "FAMILY_STOPS", "GEOM", "LAYOUTS", "MEAS", "MEAS_FIELDS",
           "NOISE_TONES", "PLANT", "RECORD", "REF", "ROB", "SENSOR", "STATUS", "STOP_REASONS",
           "CommandKind", "Layout", "MotionCode", "PlantCode", "StopReason", "at",
           "layouts_markdown"]
