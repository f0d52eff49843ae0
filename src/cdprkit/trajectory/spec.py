"""Trajectory configs: one pydantic model per shape, selected by the ``type`` field.

``build_trajectory(spec_or_dict, robot)`` validates a dict (or takes a model) and returns a
:class:`~cdprkit.trajectory.paths.Trajectory` placed in the robot's workspace. Units are SI
and radians (degrees are converted by the CLI, at the edge). Positions of a ``center`` are
the robot's position components (x, y for planar robots, x, y, z for spatial ones); the
default centre is the robot's home pose.

Example (YAML scenario)::

    trajectory: {type: circle, radius: 0.1, period: 20, cycles: 2, plane: xy}
"""

from __future__ import annotations

import math
from pathlib import Path as FsPath
from typing import Annotated, Any, Literal, get_args

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, TypeAdapter, ValidationError, model_validator

from ..errors import ConfigError, InputError, PoseError
from ..model.robot import Robot
from .paths import (
    ConstantPose,
    Harmonic,
    OrientationProfile,
    PlacedPath,
    Placement,
    PointToPoint,
    Polygon,
    SplinePath,
    Trajectory,
)

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Orientation(_Strict):
    """Angle profile (rad) of the orientation components (phi, or alpha/beta/gamma).

    ``angles(t) = offset + amplitude * sin(2 pi t / period + phase) + drift * t / duration``.
    ``offset`` defaults to the home pose angles. Each list has one value per angle (or one
    value, broadcast).
    """

    offset: list[Finite] | None = Field(None, description="rad; default the home angles")
    amplitude: list[Finite] = Field(default_factory=lambda: [0.0], description="rad")
    period: Positive = Field(10.0, description="s")
    phase: list[Finite] = Field(default_factory=lambda: [0.0], description="rad")
    drift: list[Finite] = Field(default_factory=lambda: [0.0],
                                description="rad, total change over the trajectory")


class _Placed(_Strict):
    """Placement and timing common to every geometric shape."""

    center: list[Finite] | None = Field(
        None, description="Centre in the robot's position coordinates (m); default home.")
    plane: Literal["xy", "xz", "yz"] = Field("xy", description="Plane of the shape.")
    rotation: Finite = Field(0.0, description="In-plane rotation about the normal (rad).")
    scale: Positive = Field(1.0, description="Size factor of the shape.",
                            json_schema_extra={"unit": "1"})
    cycles: Positive = Field(1.0, description="Number of laps (duration = cycles * period).",
                             json_schema_extra={"unit": "1"})
    duration: Positive | None = Field(None, description="Overrides cycles * period (s).")
    orientation: Orientation | None = Field(
        None, description="Angle profile (robots with orientation).")

    def lap_time(self) -> float:
        raise NotImplementedError

    def total_time(self) -> float:
        return self.duration if self.duration is not None else self.cycles * self.lap_time()


class _Periodic(_Placed):
    period: Positive | None = Field(None, description="Time of one lap (s).")
    omega: Positive | None = Field(None, description="Angular rate (rad/s) = 2 pi / period.",
                                   json_schema_extra={"unit": "rad/s"})

    @model_validator(mode="after")
    def _one_rate(self) -> _Periodic:
        if self.period is not None and self.omega is not None:
            if not math.isclose(self.period * self.omega, 2 * math.pi, rel_tol=1e-9):
                raise ValueError("give period or omega, not both (period = 2 pi / omega)")
        return self

    def rate(self) -> float:
        if self.omega is not None:
            return self.omega
        return 2 * math.pi / (self.period if self.period is not None else 10.0)

    def lap_time(self) -> float:
        return 2 * math.pi / self.rate()


class CircleSpec(_Periodic):
    """Circle of ``radius`` (m) about the centre, starting at ``center + (r, 0)`` (seeds
    002, 004); counter-clockwise unless ``clockwise``."""

    type: Literal["circle"]
    radius: Positive = Field(0.1, description="m")
    clockwise: bool = Field(False, description="Direction of travel.")


class OvalSpec(_Periodic):
    """Ellipse with full ``width`` (u) and ``height`` (v) in m (seed 002 "oval")."""

    type: Literal["oval"]
    width: Positive = Field(0.2, description="m, full width (u)")
    height: Positive = Field(0.1, description="m, full height (v)")
    clockwise: bool = Field(False, description="Direction of travel.")


class SpiralSpec(_Periodic):
    """Seed 000 spiral: ``u = A cos wt, v = A sin wt, w = z_rate t`` (A = 0.1 m, w = 8
    rad/s, z_rate = 0.22 m/s in the paper). Planar robots drop the w drift."""

    type: Literal["spiral"]
    amplitude: Positive = Field(0.1, description="m, radius A")
    z_rate: Finite = Field(0.0, description="m/s, drift along the plane normal")


class LissajousSpec(_Periodic):
    """``u = A_u cos(f_u w t + p_u)``, ``v = A_v sin(f_v w t + p_v)``, ``w = z_rate t``.

    ``sinusoidal`` is seed 000's case ``f_u = 1, f_v = 2`` (``x = A cos wt, y = A sin 2wt``).
    The path closes after one period when f_u and f_v are integers.
    """

    type: Literal["lissajous", "sinusoidal"]
    amplitude: Positive | None = Field(None, description="Sets both amplitudes (m).")
    amplitude_u: Positive = Field(0.1, description="m")
    amplitude_v: Positive = Field(0.1, description="m")
    freq_u: Positive = Field(1.0, description="Multiple of the rate along u.",
                             json_schema_extra={"unit": "1"})
    freq_v: Positive = Field(2.0, description="Multiple of the rate along v.",
                             json_schema_extra={"unit": "1"})
    phase_u: Finite = Field(0.0, description="rad")
    phase_v: Finite = Field(0.0, description="rad")
    z_rate: Finite = Field(0.0, description="m/s, drift along the plane normal")


class InfinitySpec(_Periodic):
    """Infinity / figure-eight (lemniscate of Gerono) of full ``width`` x ``height`` (m),
    its long lobes along ``axis`` (seed 002 cases 1-8, 20 x 20 cm^2)::

        axis x: u = (W/2) sin wt, v = (H/2) sin 2wt;  axis y: u and v swapped.
    """

    type: Literal["infinity"]
    axis: Literal["x", "y"] = Field("x", description="Axis of the long lobes.")
    width: Positive = Field(0.2, description="m, full width")
    height: Positive = Field(0.2, description="m, full height")


class _PolygonBase(_Placed):
    period: Positive = Field(10.0, description="Time of one lap (s).")
    profile: Literal["smooth", "constant"] = Field(
        "smooth", description="Speed along each side: smooth (rest at corners) or constant.")

    def lap_time(self) -> float:
        return self.period


class SquareSpec(_PolygonBase):
    """Square of ``side`` (m) centred on the centre, traversed counter-clockwise from the
    lower-left corner (seed 000)."""

    type: Literal["square"]
    side: Positive = Field(0.1, description="m")


class RectangleSpec(_PolygonBase):
    """Rectangle ``width`` x ``height`` (m), as the square (seeds 000, 002 case 11)."""

    type: Literal["rectangle"]
    width: Positive = Field(0.2, description="m")
    height: Positive = Field(0.1, description="m")


class TriangleSpec(_PolygonBase):
    """Equilateral triangle of ``side`` (m) centred on its centroid, or the given
    ``vertices`` (k x 2, local u, v in m) (seed 000)."""

    type: Literal["triangle"]
    side: Positive = Field(0.1, description="m")
    vertices: list[list[Finite]] | None = Field(
        None, description="m, k x [u, v] local vertices (overrides side)")


class PointToPointSpec(_Strict):
    """Rest-to-rest move between two full poses (m, rad) in ``duration`` s."""

    type: Literal["point_to_point"]
    start: list[Finite] | None = Field(None, description="Default: the home pose.",
                                       json_schema_extra={"unit": "m, rad"})
    goal: list[Finite] = Field(description="Goal pose (m, rad).")
    duration: Positive = Field(5.0, description="s")
    profile: Literal["cubic", "quintic", "trapezoidal"] = Field(
        "quintic", description="Time law of the move.")
    accel_fraction: Annotated[float, Field(gt=0, le=0.5)] = Field(
        0.25, description="Trapezoidal: fraction of the duration spent accelerating.",
        json_schema_extra={"unit": "1"})


class WaypointsCsvSpec(_Strict):
    """Waypoints from a CSV with a header: ``t`` and the robot's DOF names (missing angles
    take the home pose values; angles in rad)."""

    type: Literal["waypoints_csv"]
    path: str = Field(description="CSV file (t, then DOF columns; angles in rad).")
    interpolation: Literal["cubic", "linear"] = Field("cubic",
                                                      description="Between waypoints.")


class ConstantSpec(_Strict):
    """Hold ``pose`` (default: home) for ``duration`` s."""

    type: Literal["constant"]
    pose: list[Finite] | None = Field(None, description="Pose (m, rad); default home.",
                                      json_schema_extra={"unit": "m, rad"})
    duration: Positive = Field(5.0, description="s")


class ViaPointsSpec(_Strict):
    """Seed 002 via-point motion: sample ``shape`` (another trajectory spec) into ``n`` via
    points (the "seed number") and move between them (see
    :class:`~cdprkit.trajectory.timing.ViaPointTrajectory`). Limits in rad/s and rad/s^2
    (motor) or m/s and m/s^2 (``cartesian``); defaults 229 rpm and 37.45 rad/s^2."""

    type: Literal["via_points"]
    shape: dict[str, Any] = Field(description="The trajectory sampled into via points.")
    n: Annotated[int, Field(ge=2)] = Field(400, description="Number of via points.",
                                           json_schema_extra={"unit": "1"})
    mode: Literal["trapezoidal", "step", "cartesian"] = Field(
        "trapezoidal", description="Motion between via points.")
    v_max: Positive = Field(229 * 2 * math.pi / 60, description="rad/s (m/s: cartesian)")
    a_max: Positive = Field(37.45, description="rad/s^2 (m/s^2: cartesian)")
    sync: bool = Field(False, description="Motors arrive together.")
    step_time: Positive = Field(0.1, description="s, per via point (step mode)")
    dwell: NonNegative = Field(0.0, description="s, rest at each via point")


class RehabSpec(_Strict):
    """Head-neck exercise (seed 002 §3.4) on a planar robot; ``amplitude`` in rad, ``d_c``
    in m, range of motion from seed 002 Table 1 (``active`` or ``passive``)."""

    type: Literal["rehab"]
    exercise: Literal["flexion_extension", "lateral_bending", "circumduction"] = Field(
        description="Seed 002 head-neck exercise.")
    amplitude: Positive = Field(description="rad")
    d_c: Positive = Field(description="m, height of the head's pivot above the plane")
    period: Positive = Field(10.0, description="s")
    cycles: Positive = Field(1.0, description="Number of repetitions.",
                             json_schema_extra={"unit": "1"})
    center: list[Finite] | None = Field(None, description="m; default home")
    rotation: Finite = Field(0.0, description="rad")
    range_of_motion: Literal["active", "passive"] = Field(
        "active", description="Seed 002 Table 1 limits.")


TrajectorySpec = Annotated[
    CircleSpec | OvalSpec | SpiralSpec | LissajousSpec | InfinitySpec | SquareSpec
    | RectangleSpec | TriangleSpec | PointToPointSpec | WaypointsCsvSpec | ConstantSpec
    | ViaPointsSpec | RehabSpec,
    Field(discriminator="type"),
]
"""Discriminated union of every trajectory config (selected by ``type``)."""

_ADAPTER: TypeAdapter[Any] = TypeAdapter(TrajectorySpec)

SHAPES: tuple[str, ...] = tuple(
    name for model in get_args(get_args(TrajectorySpec)[0])
    for name in get_args(model.model_fields["type"].annotation))
"""Every trajectory ``type``, in the order of :data:`TrajectorySpec` (the one list: the CLI
help, the errors and the reference page read it)."""


def parse_trajectory_spec(data: Any) -> Any:
    """Validate a dict into a trajectory spec model; :class:`ConfigError` names the field."""
    if isinstance(data, BaseModel):
        return data
    if isinstance(data, dict) and "type" in data and data["type"] not in SHAPES:
        raise ConfigError(f"trajectory: unknown type {data['type']!r}; known types: "
                          f"{', '.join(SHAPES)}")
    try:
        return _ADAPTER.validate_python(data)
    except ValidationError as e:
        from ..model.loading import format_validation_error

        raise ConfigError(format_validation_error(e, "trajectory")) from None


# --------------------------------------------------------------------------------- build


def _vec(values: list[float] | None, n: int, default: np.ndarray, name: str) -> np.ndarray:
    if values is None:
        return np.array(default, float)
    if len(values) == 1:
        return np.full(n, values[0], float)
    if len(values) != n:
        raise ConfigError(f"trajectory: {name} needs {n} values, got {len(values)}")
    return np.array(values, float)


def _placement(spec: _Placed, robot: Robot) -> Placement:
    n_pos = robot.motion.n_position
    if robot.motion.is_planar and spec.plane != "xy":
        raise ConfigError(f"trajectory: robot {robot.name!r} is planar; plane must be 'xy', "
                          f"got {spec.plane!r}")
    center = _vec(spec.center, n_pos, robot.home_pose[:n_pos], "center")
    return Placement(center=center, plane=spec.plane, rotation=spec.rotation, scale=spec.scale)


def _orientation(spec: _Placed, robot: Robot, duration: float) -> OrientationProfile | None:
    n_ang = robot.n_dof - robot.motion.n_position
    o = spec.orientation
    if o is None:
        return None
    if n_ang == 0:
        raise ConfigError(f"trajectory: robot {robot.name!r} ({robot.motion.value}) has no "
                          "orientation; remove 'orientation'")
    home = robot.home_pose[robot.motion.n_position:]
    return OrientationProfile(
        offset=_vec(o.offset, n_ang, home, "orientation.offset"),
        amplitude=_vec(o.amplitude, n_ang, home, "orientation.amplitude"),
        period=o.period, phase=_vec(o.phase, n_ang, home, "orientation.phase"),
        drift=_vec(o.drift, n_ang, home, "orientation.drift"), duration=duration)


def _shape(spec: Any) -> Any:
    T = spec.total_time()
    if isinstance(spec, _Periodic):
        w = spec.rate()
        if isinstance(spec, CircleSpec | OvalSpec):
            a = (spec.radius, spec.radius) if isinstance(spec, CircleSpec) else (
                spec.width / 2, spec.height / 2)
            sign = 1.0 if spec.clockwise else -1.0
            return Harmonic(a[0], a[1], 1, 1, 0.0, sign * math.pi / 2, w, 0.0, T)
        if isinstance(spec, SpiralSpec):
            A = spec.amplitude
            return Harmonic(A, A, 1, 1, 0.0, -math.pi / 2, w, spec.z_rate, T)
        if isinstance(spec, LissajousSpec):
            au = spec.amplitude if spec.amplitude is not None else spec.amplitude_u
            av = spec.amplitude if spec.amplitude is not None else spec.amplitude_v
            fu, fv = (1.0, 2.0) if spec.type == "sinusoidal" else (spec.freq_u, spec.freq_v)
            return Harmonic(au, av, fu, fv, spec.phase_u, spec.phase_v - math.pi / 2, w,
                            spec.z_rate, T)
        if isinstance(spec, InfinitySpec):
            if spec.axis == "x":
                return Harmonic(spec.width / 2, spec.height / 2, 1, 2, -math.pi / 2,
                                -math.pi / 2, w, 0.0, T)
            return Harmonic(spec.width / 2, spec.height / 2, 2, 1, -math.pi / 2, -math.pi / 2,
                            w, 0.0, T)
    if isinstance(spec, SquareSpec):
        h = spec.side / 2
        verts = [[-h, -h], [h, -h], [h, h], [-h, h]]
    elif isinstance(spec, RectangleSpec):
        a, b = spec.width / 2, spec.height / 2
        verts = [[-a, -b], [a, -b], [a, b], [-a, b]]
    else:
        if spec.vertices is not None:
            verts = spec.vertices
            if len(verts) < 3 or any(len(v) != 2 for v in verts):
                raise ConfigError("trajectory: triangle vertices must be 3 or more [u, v] pairs")
        else:
            r = spec.side / math.sqrt(3)  # circumradius; counter-clockwise from lower left
            verts = [[r * math.cos(math.radians(a)), r * math.sin(math.radians(a))]
                     for a in (210.0, 330.0, 90.0)]
    return _PolygonShape(np.array(verts, float), T, spec.period, spec.profile)


class _PolygonShape(Polygon):
    """A polygon repeated over ``cycles`` laps of ``period`` s (total ``duration``)."""

    def __init__(self, vertices: np.ndarray, duration: float, period: float,
                 profile: str) -> None:
        super().__init__(vertices, duration, profile)
        self.period = period

    def local(self, t: np.ndarray) -> Any:
        lap = Polygon(self.vertices, self.period, self.profile)
        tl = np.mod(t, self.period)
        tl = np.where((t > 0) & (tl == 0.0), self.period, tl)  # end of a lap, not its start
        return lap.local(tl)


def _read_waypoints(path: str, robot: Robot) -> tuple[np.ndarray, np.ndarray]:
    from ..io.csvrun import read_numeric_csv

    p = FsPath(path)
    if not p.is_file():
        raise ConfigError(f"trajectory: waypoints file {path!r} does not exist")
    cols = read_numeric_csv(p, required=["t", *robot.dof_names[:robot.motion.n_position]])
    t = cols["t"]
    if len(t) < 2:
        raise ConfigError(f"{path}: needs at least 2 waypoints")
    q = np.empty((len(t), robot.n_dof))
    for j, name in enumerate(robot.dof_names):
        q[:, j] = cols[name] if name in cols else robot.home_pose[j]
    return t, q


def build_trajectory(spec: Any, robot: Robot) -> Trajectory:
    """Build a trajectory for ``robot`` from a spec model or a plain dict.

    Parameters
    ----------
    spec : dict or TrajectorySpec model
        e.g. ``{"type": "circle", "radius": 0.1, "period": 20}``.
    robot : Robot
        Fixes the DOF order, the default centre (home pose) and the angle components.

    Returns
    -------
    Trajectory
        ``evaluate(t)`` gives pose, rate and acceleration (N, n) in ``robot.dof_names``
        order; ``duration`` in s.

    Raises
    ------
    ConfigError
        Invalid or inconsistent spec (unknown type, wrong number of values, bad plane).
    """
    spec = parse_trajectory_spec(spec)
    names = robot.dof_names
    n = robot.n_dof
    if isinstance(spec, PointToPointSpec):
        start = _vec(spec.start, n, robot.home_pose, "start")
        goal = _vec(spec.goal, n, robot.home_pose, "goal")
        return PointToPoint(start, goal, spec.duration, spec.profile, names,
                            spec.accel_fraction)
    if isinstance(spec, ConstantSpec):
        return ConstantPose(_vec(spec.pose, n, robot.home_pose, "pose"), spec.duration, names)
    if isinstance(spec, ViaPointsSpec):
        from .timing import ViaPointTrajectory, sample_via_points

        inner = build_trajectory(spec.shape, robot)
        _, via = sample_via_points(inner, spec.n)
        return ViaPointTrajectory(robot, via, spec.mode, spec.v_max, spec.a_max, spec.sync,
                                  spec.step_time, spec.dwell)
    if isinstance(spec, RehabSpec):
        from .rehab import RangeOfMotion, rehab_exercise

        return rehab_exercise(robot, spec.exercise, spec.amplitude, spec.d_c, spec.period,
                              spec.cycles, spec.center, spec.rotation,
                              RangeOfMotion.table_1(spec.range_of_motion))
    if isinstance(spec, WaypointsCsvSpec):
        t, q = _read_waypoints(spec.path, robot)
        return SplinePath(t, q, names, spec.interpolation)
    shape = _shape(spec)
    n_pos = robot.motion.n_position
    traj = PlacedPath(shape, _placement(spec, robot), names, n_pos,
                      _orientation(spec, robot, shape.duration), robot.home_pose[n_pos:],
                      name=spec.type)
    return traj


def check_bounds(trajectory: Trajectory, robot: Robot, n_samples: int = 1000,
                 margin: float = 0.0) -> dict[str, Any]:
    """Check that a trajectory stays inside the robot's pose bounds.

    Parameters
    ----------
    trajectory : Trajectory
    robot : Robot
        Bounds ``robot.lower``, ``robot.upper`` (n,), SI units.
    n_samples : int
        Uniform samples over ``[0, duration]`` (the end points included).
    margin : float
        Extra clearance required inside each bound (m or rad).

    Returns
    -------
    dict
        ``{"ok": True, "min": (n,), "max": (n,), "n_samples": int}``.

    Raises
    ------
    PoseError
        The worst violation: component, time, value, the bound and the excess.
    """
    if trajectory.dof_names != robot.dof_names:
        raise InputError(f"trajectory has DOF {trajectory.dof_names}, robot {robot.name!r} "
                         f"has {robot.dof_names}")
    t, q = trajectory.sample(n_samples)
    lo = robot.lower + margin
    hi = robot.upper - margin
    over = q - hi
    under = lo - q
    excess = np.maximum(over, under)
    if np.any(excess > 1e-12):
        i, j = np.unravel_index(int(np.argmax(excess)), excess.shape)
        n_bad = int(np.any(excess > 1e-12, axis=1).sum())
        unit = "m" if j < robot.motion.n_position else "rad"
        name = robot.dof_names[j]
        if over[i, j] >= under[i, j]:
            what = f"exceeds the upper bound {hi[j]:.6g} {unit}"
        else:
            what = f"is below the lower bound {lo[j]:.6g} {unit}"
        raise PoseError(
            f"trajectory leaves the workspace of robot {robot.name!r}: at t = {t[i]:.4g} s, "
            f"{name} = {q[i, j]:.6g} {unit} {what} by {excess[i, j]:.4g} {unit} "
            f"({n_bad} of {n_samples} samples outside); move the centre, shrink the path "
            f"or check the bounds with `cdpr show {robot.name}`")
    return {"ok": True, "min": q.min(axis=0), "max": q.max(axis=0), "n_samples": n_samples}
