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
    sensors: {noise: {pose: 1e-5}, quantize_encoders: false, delay_steps: 0, seed: 1}
    model_errors: {mass_scale: 1.0, anchor_std: 0.0, seed: 0}
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..dynamics.plants import ActuatorConfig, PlantConfig
from ..errors import ConfigError
from ..model.loading import read_yaml, validate_model

SCHEMA_VERSION = 1


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class Disturbance(_Strict):
    """External wrench (N, N m; world frame; gravity excluded) on the platform:
    ``wrench`` during ``[start, stop)`` plus ``amplitude sin(2 pi frequency t)``."""

    wrench: list[float] | None = None
    start: float = 0.0
    stop: float = float("inf")
    amplitude: list[float] | None = None
    frequency: float = Field(1.0, gt=0)


class Noise(_Strict):
    """Gaussian noise standard deviations per measured field (SI)."""

    pose: float = Field(0.0, ge=0)
    pose_rate: float = Field(0.0, ge=0)
    twist: float = Field(0.0, ge=0)
    lengths: float = Field(0.0, ge=0)
    speeds: float = Field(0.0, ge=0)
    tensions: float = Field(0.0, ge=0)
    motor_angles: float = Field(0.0, ge=0)
    motor_speeds: float = Field(0.0, ge=0)


class Sensors(_Strict):
    """Sensor model: noise, encoder quantisation (the robot's ``encoder_ticks``; 4096 ticks =
    0.088 deg for the MX-64), lengths/speeds from the encoders, delay in control periods."""

    noise: Noise = Field(default_factory=Noise)
    quantize_encoders: bool = False
    lengths_from_encoders: bool = False
    delay_steps: int = Field(0, ge=0)
    seed: int = 0


class ModelErrors(_Strict):
    """Errors of the controller's model w.r.t. the plant (seed 004's kinematic uncertainty)."""

    mass_scale: float = Field(1.0, gt=0)
    inertia_scale: float = Field(1.0, gt=0)
    anchor_std: float = Field(0.0, ge=0, description="m, Gaussian per anchor coordinate")
    anchor_scale: float = Field(1.0, gt=0, description="scale of the anchor coordinates")
    seed: int = 0


class Initial(_Strict):
    """Initial plant state; default: the reference at t = 0."""

    pose: list[float] | None = None
    twist: list[float] | None = None


class Stop(_Strict):
    """Divergence limits: the pose bounds widened by ``bounds_margin`` times their span."""

    bounds_margin: float = Field(0.5, ge=0)


class Scenario(_Strict):
    """A closed-loop simulation scenario (``cdpr simulate SCENARIO.yaml``)."""

    schema_version: int = SCHEMA_VERSION
    name: str = "scenario"
    robot: str
    duration: float = Field(gt=0)
    control_rate: float = Field(1000.0, gt=0, description="Hz")
    plant: PlantConfig = Field(default_factory=PlantConfig)
    actuator: ActuatorConfig = Field(default_factory=ActuatorConfig)
    controller: dict[str, Any] = Field(default_factory=lambda: {"type": "feedforward"})
    trajectory: dict[str, Any] | None = None
    initial: Initial = Field(default_factory=Initial)
    disturbance: Disturbance = Field(default_factory=Disturbance)
    sensors: Sensors = Field(default_factory=Sensors)
    model_errors: ModelErrors = Field(default_factory=ModelErrors)
    stop: Stop = Field(default_factory=Stop)
    seed: int = 0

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
        return v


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
    """Read, override and validate a scenario file (errors name the file and field path)."""
    path = Path(path)
    data = read_yaml(path)
    if not isinstance(data, dict):
        raise ConfigError(f"{path}: expected a mapping of fields at the top level")
    for k, v in parse_overrides(overrides or []):
        set_dotted(data, k, v)
    rob = data.get("robot")
    if isinstance(rob, str) and rob.endswith((".yaml", ".yml")) and not Path(rob).is_absolute():
        data["robot"] = str((path.parent / rob).resolve())
    return validate_model(Scenario, data, str(path))


def scenario_from_dict(data: dict[str, Any], source: str = "scenario") -> Scenario:
    return validate_model(Scenario, data, source)
