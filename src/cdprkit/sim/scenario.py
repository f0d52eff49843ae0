"""Scenario files: robot, plant, actuator, controller, trajectory, disturbances, sensors.

All values SI (angles in rad). Example::

    schema_version: 1
    name: planar4-pd
    robot: planar4                 # library name or path (relative to the scenario file)
    duration: 2.0                  # s
    control_rate: 1000.0           # Hz
    plant: {model: rigid_winch, integrator: rk4, substeps: 1}
    controller: {type: cartesian_pd, kp: 400, kd: 40}
    trajectory: {type: circle, radius: 0.05, period: 2.0}
    disturbance: {wrench: [0.0, 0.0], start: 0.5, stop: 1.0}
    sensors: {noise: {pose: 1e-5}, quantize_encoders: false, delay_steps: 0}
    model_errors: {mass_scale: 1.0, anchor_std: 0.0}
    seed: 1                        # default of sensors.seed and model_errors.seed

Every number must be finite (``.nan`` and ``.inf`` are refused, naming the field), except
``disturbance.stop``, whose default ``.inf`` means "never stops".
"""

from __future__ import annotations

import functools
import math
import re
from pathlib import Path
from typing import Any, Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator, model_validator

from ..dynamics.plants import ActuatorConfig, PlantConfig
from ..errors import ConfigError, SimulationError
from ..model.loading import read_yaml, validate_model
from ..model.spec import field_error

SCHEMA_VERSION = 1
#: the form of a ``record`` entry (a column or group name; the names themselves depend on the
#: robot and controller and are checked by :func:`cdprkit.sim.prepare`)
_RECORD_NAME = re.compile(r"[A-Za-z_][A-Za-z0-9_]*")


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)


def _first_non_finite(value: Any, loc: tuple[str | int, ...] = ()
                      ) -> tuple[tuple[str | int, ...], Any] | None:
    """Location and value of the first non-finite number in a nested mapping / sequence.

    Parameters
    ----------
    value : Any
        A number, mapping, list, tuple or array (other values are skipped).
    loc : tuple
        The location of ``value`` (keys and indices).

    Returns
    -------
    tuple or None
        ``(location, number)``, or ``None`` when every number is finite.
    """
    t = type(value)  # the types of parsed YAML first (exact types: the checks below are slow)
    if t is str or t is int or t is bool or value is None:
        return None
    if t is float:
        return None if math.isfinite(value) else (loc, value)
    if t is dict or t is list:
        for k, v in (value.items() if t is dict else enumerate(value)):
            found = _first_non_finite(v, (*loc, k))
            if found is not None:
                return found
        return None
    if isinstance(value, bool | np.bool_):
        return None
    if isinstance(value, float | np.floating | complex | np.complexfloating):
        return None if np.isfinite(value) else (loc, value)
    if isinstance(value, np.ndarray):
        if value.dtype.kind not in "fc":
            return None
        bad = np.argwhere(~np.isfinite(value))
        if bad.size == 0:
            return None
        idx = tuple(int(i) for i in bad[0])
        return loc + idx, value[idx].item()
    if isinstance(value, dict):
        items = value.items()
    elif isinstance(value, list | tuple):
        items = enumerate(value)
    else:
        return None
    for k, v in items:
        found = _first_non_finite(v, (*loc, k))
        if found is not None:
            return found
    return None


def _refuse_non_finite(value: dict[str, Any] | None) -> None:
    """Raise a validation error at the first non-finite number inside a free mapping."""
    found = _first_non_finite(value)
    if found is not None:
        loc, v = found
        raise field_error(loc, f"must be a finite number (got {v!r})")


_WRENCH_FIELDS = ("wrench", "start", "stop", "amplitude", "frequency", "file")


class Disturbance(_Strict):
    """``kind: wrench`` (default): external wrench (N, N m; world frame; gravity excluded) on
    the platform, the sum of:

    * ``wrench`` during ``[start, stop)`` (``stop`` > ``start``; default ``.inf``: never
      stops);
    * ``amplitude sin(2 pi frequency t)``;
    * the table of ``file``: a CSV file with a header row, first column ``t`` (s, strictly
      increasing), then one column per DOF in the robot's DOF order (``t,fx,fy`` for a planar
      point mass), interpolated linearly in time and zero before the first and after the last
      row; a relative path is relative to the scenario file (:func:`load_scenario`).

    ``kind: state``: seed 001's disturbance on the state (sec. 5), ``tau_d = lambda 1``
    added to the plant state ``[pose, twist]`` as ``dt tau_d`` after every control period
    (``x_{k+1} = x(t_k + dt) + dt tau_d``); ``lambda`` one number or ``2n`` values (pose
    then twist; m/s, rad/s on the pose, m/s^2, rad/s^2 on the twist).
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False, populate_by_name=True,
                              serialize_by_alias=True)
    kind: Literal["wrench", "state"] = Field(
        "wrench", description="wrench: a force on the platform; state: tau_d on the state")
    lambda_: float | list[float] | None = Field(
        None, alias="lambda", description="kind state: tau_d = lambda 1 (one number or 2n "
        "values; m/s, rad/s on the pose, m/s^2, rad/s^2 on the twist)",
        json_schema_extra={"unit": "state units/s"})

    wrench: list[float] | None = Field(
        None, description="Constant wrench, one value per DOF (N, N m).")
    start: float = Field(0.0, description="s, when the constant wrench starts")
    stop: float = Field(math.inf, allow_inf_nan=True, description="s; .inf: never stops")
    amplitude: list[float] | None = Field(
        None, description="Amplitude of the sinusoidal wrench, one value per DOF (N, N m).")
    frequency: float = Field(1.0, gt=0, description="Hz, of the sinusoidal wrench")
    file: str | None = Field(None, min_length=1,
                             description="CSV of the wrench over time (t, one column per DOF)")

    @field_validator("stop")
    @classmethod
    def _stop(cls, v: float) -> float:
        if math.isnan(v) or v == -math.inf:
            raise ValueError("must be a finite time (s) or .inf (never stops)")
        return v

    @model_validator(mode="after")
    def _window(self) -> Disturbance:
        if self.kind == "state":
            if self.lambda_ is None:
                raise field_error(("lambda",), "kind state needs lambda (one number or 2n "
                                  "values, SI per second)")
            defaults = type(self).model_fields
            given = [f for f in _WRENCH_FIELDS if getattr(self, f) != defaults[f].default]
            if given:
                raise field_error((given[0],), "applies to kind wrench; this disturbance is "
                                  "kind state (give lambda only)")
        elif self.lambda_ is not None:
            raise field_error(("lambda",), "applies to kind state (add kind: state)")
        if self.stop <= self.start:
            raise field_error(("stop",), f"must be greater than disturbance.start = "
                              f"{self.start:g} s (got {self.stop:g})")
        return self


_NOISE_STD_FIELDS = ("pose", "pose_rate", "twist", "lengths", "speeds", "tensions",
                     "motor_angles", "motor_speeds")
_SINUSOID_FIELDS = ("band", "amplitude", "relative", "fields")
MeasField = Literal["pose", "pose_rate", "twist", "lengths", "speeds", "tensions",
                    "motor_angles", "motor_speeds"]


class Variation(_Strict):
    """One parameter change of the plant during the run (``plant.variation`` is a list of
    them, in increasing ``at``): from ``at`` on, the platform carries ``payload`` kg more
    than the robot file says and the rail friction (viscous and Coulomb) is the file's times
    ``friction_scale``. A field left out keeps its value from the previous change (at first
    the robot file's: payload 0, friction_scale 1). Unknown to the controller's model (see
    ``model_errors`` for the model's own errors). Linkage robots (p2us3) only."""

    at: float = Field(ge=0, description="s, time of the change")
    payload: float | None = Field(None, description="kg, added to the platform from `at` on "
                                  "(negative: lighter; the platform mass stays > 0)")
    friction_scale: float | None = Field(
        None, ge=0, description="factor on the robot file's rail friction from `at` on")

    @model_validator(mode="after")
    def _something(self) -> Variation:
        if self.payload is None and self.friction_scale is None:
            raise field_error((), f"the change at {self.at:g} s needs payload or "
                              "friction_scale")
        return self


class ScenarioPlant(PlantConfig):
    """``plant:`` section of a scenario: the plant model and its parameter changes.

    ``stable_step`` also takes YAML booleans: ``off`` / ``false`` / ``no`` mean ``"off"`` and
    ``on`` / ``true`` / ``yes`` mean ``"error"`` (the check on, as by default).
    """

    variation: list[Variation] = Field(
        default_factory=list, description="parameter changes during the run, e.g. [{at: 2.0, "
        "payload: 0.6, friction_scale: 1.5}] (linkage robots only)")

    @field_validator("variation")
    @classmethod
    def _ordered(cls, v: list[Variation]) -> list[Variation]:
        for i in range(1, len(v)):
            if v[i].at <= v[i - 1].at:
                raise field_error((i, "at"), f"the changes must be in increasing time: "
                                  f"{v[i].at:g} s follows {v[i - 1].at:g} s")
        return v


@functools.cache
def _sinusoid_defaults(cls: type[BaseModel]) -> dict[str, Any]:
    """The defaults of the ``kind: sinusoids`` fields of ``cls`` (computed once: pydantic's
    ``get_default`` inspects the default factory's signature on every call)."""
    return {f: cls.model_fields[f].get_default(call_default_factory=True)
            for f in _SINUSOID_FIELDS}


class Noise(_Strict):
    """Measurement noise.

    ``kind: gaussian`` (default): Gaussian noise, a standard deviation per measured field (SI).

    ``kind: sinusoids`` (seed 001, sec. 5.2): on every measured channel ``c`` of the fields
    ``fields`` (default: all), the mean ``s_c`` of :data:`~cdprkit.layouts.NOISE_TONES`
    sinusoids with frequencies uniform in ``band`` (Hz) and phases uniform in ``[0, 2 pi)``,
    drawn per channel from ``sensors.seed``; the channel reads ``y (1 + amplitude s_c)``
    (``relative``, the default) or ``y + amplitude s_c`` (SI). Tones above half the
    control rate alias (:func:`cdprkit.dynamics.underactuated.aliased_frequency`).
    """

    kind: Literal["gaussian", "sinusoids"] = Field(
        "gaussian", description="gaussian (standard deviations per field) or sinusoids")
    band: list[float] = Field(
        default_factory=lambda: [10.0, 140.0],
        description="kind sinusoids: [low, high] Hz of the tone frequencies",
        json_schema_extra={"unit": "Hz"})
    amplitude: float | None = Field(None, ge=0, description="kind sinusoids: the amplitude a "
                                    "(1 when relative, else SI)",
                                    json_schema_extra={"unit": "1 or SI"})
    relative: bool = Field(True, description="kind sinusoids: y (1 + a s) (else y + a s)")
    fields: list[MeasField] | None = Field(
        None, description="kind sinusoids: measured fields with this noise; default all")

    pose: float = Field(0.0, ge=0, description="m or rad, per pose component")
    pose_rate: float = Field(0.0, ge=0, description="m/s or rad/s, per pose-rate component")
    twist: float = Field(0.0, ge=0, description="m/s or rad/s, per twist component")
    lengths: float = Field(0.0, ge=0, description="m, per cable length")
    speeds: float = Field(0.0, ge=0, description="m/s, per cable speed")
    tensions: float = Field(0.0, ge=0, description="N, per cable tension")
    motor_angles: float = Field(0.0, ge=0, description="rad, per motor angle")
    motor_speeds: float = Field(0.0, ge=0, description="rad/s, per motor speed")

    @model_validator(mode="after")
    def _kind_fields(self) -> Noise:
        if self.kind == "sinusoids":
            std = [f for f in _NOISE_STD_FIELDS if getattr(self, f) != 0.0]
            if std:
                raise field_error((std[0],), "a Gaussian standard deviation applies to kind "
                                  "gaussian; this noise is kind sinusoids (band, amplitude, "
                                  "relative, fields)")
            if len(self.band) != 2 or not 0.0 <= self.band[0] <= self.band[1]:
                raise field_error(("band",), f"expected [low, high] Hz with 0 <= low <= "
                                  f"high, got {self.band}")
            if self.amplitude is None:
                raise field_error(("amplitude",), "kind sinusoids needs an amplitude (0.03: "
                                  "+-3 % of the signal when relative)")
        else:
            defaults = _sinusoid_defaults(type(self))
            extra = [f for f in _SINUSOID_FIELDS if getattr(self, f) != defaults[f]]
            if extra:
                raise field_error((extra[0],), "applies to kind sinusoids (add kind: "
                                  "sinusoids)")
        return self


class Sensors(_Strict):
    """Sensor model: which fields are measured (``provide``; default all), noise, encoder
    quantisation (the robot's ``encoder_ticks``; 4096 ticks = 0.088 deg for the MX-64),
    lengths/speeds from the encoders, delay in control periods. A field not provided reads
    NaN; a controller (or estimator) that needs it is refused before the run."""

    provide: list[Literal["pose", "pose_rate", "twist", "lengths", "speeds", "tensions",
                          "motor_angles", "motor_speeds"]] | None = Field(
        None, description="measured fields; default: all of them")
    noise: Noise = Field(default_factory=Noise, description="Measurement noise: Gaussian "
                         "standard deviations or sums of sinusoids (kind).")
    quantize_encoders: bool = Field(False, description="Round motor angles to encoder ticks.")
    lengths_from_encoders: bool = Field(
        False, description="Measure lengths and speeds from the (quantised) motor angles.")
    delay_steps: int = Field(0, ge=0, description="Measurement delay in control periods.",
                             json_schema_extra={"unit": "control periods"})
    seed: int = Field(0, ge=0, description="noise seed; default: the scenario's seed",
                      json_schema_extra={"unit": "1"})


class ModelErrors(_Strict):
    """Errors of the controller's model w.r.t. the plant (seed 004's kinematic uncertainty)."""

    mass_scale: float = Field(1.0, gt=0, description="Controller's mass / true mass.",
                              json_schema_extra={"unit": "1"})
    friction_scale: float = Field(1.0, ge=0, description="Controller's rail friction / the "
                                  "robot file's (linkage robots)",
                                  json_schema_extra={"unit": "1"})
    inertia_scale: float = Field(1.0, gt=0, description="Controller's inertia / true one.",
                                 json_schema_extra={"unit": "1"})
    anchor_std: float = Field(0.0, ge=0, description="m, Gaussian per anchor coordinate")
    anchor_scale: float = Field(1.0, gt=0, description="scale of the anchor coordinates",
                                json_schema_extra={"unit": "1"})
    seed: int = Field(0, ge=0, description="anchor-error seed; default: the scenario's seed",
                      json_schema_extra={"unit": "1"})


class Initial(_Strict):
    """Initial plant state; default: the reference at t = 0."""

    pose: list[float] | None = Field(None, description="Initial pose (m, rad).")
    twist: list[float] | None = Field(None, description="Initial twist (m/s, rad/s).")


class Stop(_Strict):
    """Divergence limits: the pose bounds widened by ``bounds_margin`` times their span."""

    bounds_margin: float = Field(
        0.5, ge=0, description="Widening of the pose bounds, as a fraction of their span.",
        json_schema_extra={"unit": "1"})


class Scenario(_Strict):
    """A closed-loop simulation scenario (``cdpr simulate SCENARIO.yaml``).

    ``seed`` is the default of ``sensors.seed`` (measurement noise) and
    ``model_errors.seed`` (anchor errors): a seed given in those sections wins.
    """

    schema_version: int = Field(SCHEMA_VERSION, description="File format version.")
    name: str = Field("scenario", description="Names the run (default run directory).")
    robot: str = Field(description="Library robot name or robot YAML path (relative to the "
                       "scenario file).")
    duration: float = Field(gt=0, description="s, simulated time")
    control_rate: float = Field(1000.0, gt=0, description="Hz")
    plant: ScenarioPlant = Field(default_factory=ScenarioPlant, description="Plant model.")
    actuator: ActuatorConfig = Field(default_factory=ActuatorConfig,
                                     description="Position servo of the winches.")
    controller: dict[str, Any] = Field(default_factory=lambda: {"type": "feedforward"},
                                       description="Controller section (see Controllers).")
    estimator: dict[str, Any] = Field(
        default_factory=lambda: {"kind": "none"},
        description="state estimator between the sensors and the controller "
                    "(docs/architecture.md); kind none: the controller reads the sensors")
    trajectory: dict[str, Any] | None = Field(
        None, description="Reference trajectory (see Trajectories); none: hold the initial "
        "pose.")
    initial: Initial = Field(default_factory=Initial, description="Initial state.")
    disturbance: Disturbance = Field(default_factory=Disturbance,
                                     description="External wrench.")
    sensors: Sensors = Field(default_factory=Sensors, description="Sensor model.")
    model_errors: ModelErrors = Field(default_factory=ModelErrors,
                                      description="Controller model errors.")
    stop: Stop = Field(default_factory=Stop, description="Divergence limits.")
    trajectory_end: Literal["warn", "refuse", "hold", "loop"] = Field(
        "warn", description="what the reference does when `duration` outlasts a trajectory "
        "that does not end at rest: warn (hold its end pose, with a warning that the "
        "reference velocity steps to zero there), refuse (refuse the scenario), hold (hold "
        "the end pose, as asked), loop (start the trajectory over; it must end where and "
        "as it starts). A trajectory that ends at rest is held in every case but loop")
    seed: int = Field(0, ge=0, description="default of sensors.seed and model_errors.seed",
                      json_schema_extra={"unit": "1"})
    record: list[str] | None = Field(
        None, min_length=1, description="the recorded columns: column names (t, x, "
        "tension_c1, ...) and column groups (pose, pose_ref, twist, twist_ref, length, "
        "speed, tension, torque, motor_angle, motor_speed, slack, cmd, ctrl, estimate; "
        "linkage robots: q, qd, force, cmd); t is always recorded; default: every column")

    @field_validator("record")
    @classmethod
    def _record(cls, v: list[str] | None) -> list[str] | None:
        if v is None:
            return v
        seen: set[str] = set()
        for i, name in enumerate(v):
            if not _RECORD_NAME.fullmatch(name):
                raise field_error((i,), f"must be a column or group name (letters, digits, "
                                  f"underscores), got {name!r}")
            if name in seen:
                raise field_error((i,), f"{name!r} is listed twice")
            seen.add(name)
        return v

    @field_validator("schema_version")
    @classmethod
    def _version(cls, v: int) -> int:
        if v != SCHEMA_VERSION:
            raise ValueError(f"unsupported schema_version {v}; this cdprkit reads "
                             f"{SCHEMA_VERSION}")
        return v

    @field_validator("controller")
    @classmethod
    def _ctrl(cls, v: dict[str, Any]) -> dict[str, Any]:
        if "type" not in v:
            raise ValueError("needs a `type` (see docs/controllers.md)")
        _refuse_non_finite(v)
        return v

    @field_validator("estimator")
    @classmethod
    def _est(cls, v: dict[str, Any]) -> dict[str, Any]:
        if "kind" not in v:
            raise ValueError("needs a `kind` (none, alpha_beta, ...: see docs/estimation.md)")
        _refuse_non_finite(v)
        return v

    @field_validator("trajectory")
    @classmethod
    def _traj(cls, v: dict[str, Any] | None) -> dict[str, Any] | None:
        _refuse_non_finite(v)
        return v

    @model_validator(mode="after")
    def _seeds(self) -> Scenario:
        # the top-level seed is the default of the per-section seeds not given explicitly
        if "seed" not in self.sensors.model_fields_set:
            self.sensors = self.sensors.model_copy(update={"seed": self.seed})
        if "seed" not in self.model_errors.model_fields_set:
            self.model_errors = self.model_errors.model_copy(update={"seed": self.seed})
        return self


def reference_times(sc: Scenario, trajectory: Any, times: np.ndarray) -> np.ndarray:
    """The trajectory times at which to evaluate the reference at the control ``times``.

    Applies :attr:`Scenario.trajectory_end` when ``sc.duration`` outlasts the trajectory
    (by more than half a control period): ``hold`` keeps the times (the trajectory holds
    its end pose), ``loop`` wraps them modulo the trajectory's duration; ``refuse`` raises
    and ``warn`` (the default) warns, unless the trajectory ends at rest (its rate and
    acceleration zero at the end), so that the reference never steps silently.

    Parameters
    ----------
    sc : Scenario
    trajectory : Trajectory
        With ``duration`` (s) and ``evaluate(t) -> (pose, rate, acceleration)``.
    times : ndarray (K,)
        Control times (s).

    Raises
    ------
    SimulationError
        ``refuse`` with a trajectory that does not end at rest, or ``loop`` with one that
        does not end where (and as) it starts; the message names ``trajectory_end``.
    """
    T = float(trajectory.duration)
    if sc.duration <= T + 0.5 / sc.control_rate:
        return times
    if sc.trajectory_end == "hold":
        return times
    q, v, a = trajectory.evaluate(np.array([0.0, T]))
    scale = 1.0 + float(np.max(np.abs(q)))
    if sc.trajectory_end == "loop":
        if not (np.allclose(q[0], q[1], atol=1e-9 * scale)
                and np.allclose(v[0], v[1], atol=1e-9 * scale)):
            raise SimulationError(
                f"trajectory_end: loop needs a trajectory that ends where and as it starts; "
                f"this one ends at {np.round(q[1], 6).tolist()} with rate "
                f"{np.round(v[1], 6).tolist()}, it starts at {np.round(q[0], 6).tolist()} "
                f"with rate {np.round(v[0], 6).tolist()} (use trajectory_end: hold)")
        return np.mod(times, T)
    if np.allclose(v[1], 0.0, atol=1e-9 * scale) and np.allclose(a[1], 0.0, atol=1e-6 * scale):
        return times  # ends at rest: holding its end pose is smooth
    verb = "would step" if sc.trajectory_end == "refuse" else "steps"
    msg = (f"duration = {sc.duration:g} s outlasts the trajectory ({T:g} s), which does not "
           f"end at rest: its reference velocity {verb} "
           f"to zero at t = {T:g} s. Shorten duration, lengthen the trajectory (cycles, "
           "duration), or say what should happen: trajectory_end: hold (stop there) or loop "
           "(start over)")
    if sc.trajectory_end == "refuse":
        raise SimulationError(msg)
    import warnings

    warnings.warn(msg, UserWarning, stacklevel=2)
    return times


def set_dotted(data: dict[str, Any], key: str, value: Any) -> None:
    """``data['a']['b'] = value`` for ``key = 'a.b'`` (creating mappings on the way)."""
    parts = key.split(".")
    d = data
    for p in parts[:-1]:
        if d.get(p) is None:
            d[p] = {}
        if not isinstance(d[p], dict):
            raise ConfigError(f"--set {key}: {p!r} is not a mapping")
        d = d[p]
    d[parts[-1]] = value


def parse_overrides(items: list[str]) -> list[tuple[str, Any]]:
    """``["a.b=1", "c=[1, 2]"]`` -> pairs; values parsed as YAML."""
    import yaml

    out = []
    for it in items:
        if "=" not in it:
            raise ConfigError(f"--set {it!r}: expected key=value (dotted key)")
        k, v = it.split("=", 1)
        try:
            out.append((k.strip(), yaml.safe_load(v)))
        except yaml.YAMLError as e:
            raise ConfigError(f"--set {it!r}: value is not valid YAML: {e}") from None
    return out


def load_scenario(path: str | Path, overrides: list[str] | None = None) -> Scenario:
    """Read, override and validate a scenario file (errors name the file and field path).

    Parameters
    ----------
    path : str or Path
        The scenario YAML file.
    overrides : list of str, optional
        ``dotted.key=value`` items (values parsed as YAML), applied before validation.

    Returns
    -------
    Scenario
        With a relative ``robot`` path (``*.yaml``) and a relative ``disturbance.file``
        resolved against the scenario file's folder (also when set by an override); a
        ``disturbance.file`` that does not exist is refused.
    """
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top level")
    for k, v in parse_overrides(overrides or []):
        set_dotted(data, k, v)
    rob = data.get("robot")
    if isinstance(rob, str) and rob.endswith((".yaml", ".yml")) and not Path(rob).is_absolute():
        data["robot"] = str((path.parent / rob).resolve())
    dist = data.get("disturbance")
    f = dist.get("file") if isinstance(dist, dict) else None
    if isinstance(f, str) and f:
        if not Path(f).is_absolute():
            dist["file"] = f = str((path.parent / f).resolve())
        if not Path(f).is_file():
            raise ConfigError(f"{path}: disturbance.file: file not found: {f} (a relative "
                              "path is relative to the scenario file)")
    return validate_model(Scenario, data, str(path))


def scenario_from_dict(data: dict[str, Any], source: str = "scenario") -> Scenario:
    """Validate a scenario given as a mapping (errors name ``source`` and the field path).

    Parameters
    ----------
    data : dict
        The scenario's fields; relative paths (``robot``, ``disturbance.file``) are relative
        to the working directory.
    source : str
        What the errors call the scenario.

    Returns
    -------
    Scenario
    """
    return validate_model(Scenario, data, source)
