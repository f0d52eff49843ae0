"""The editable, validated description of a robot (what a robot YAML file contains).

A :class:`RobotSpec` is a pydantic v2 model with ``extra="forbid"``: an unknown field, a
wrong type or a missing value is reported with its field path. Physical consistency
(positive mass, ``t_min < t_max``, distinct anchors, ...) is checked here too, so that
:func:`cdprkit.model.robot.compile_robot` can assume a sane spec.

All quantities are SI (metres, kilograms, seconds, newtons, radians).

File layout (every key is documented on the model that holds it)::

    schema_version: 1
    name: planar4
    motion: planar_point          # planar_point (2T) | planar_rigid (1R2T)
                                  # | spatial_point (3T) | spatial_rigid (6-DOF)
    metadata: {source: ..., description: ..., assumptions: [...]}
    gravity: [0, 0, 0]            # m/s^2, world frame
    platform: {mass: 0.01, com: [0, 0, 0], inertia: [[...], [...], [...]]}
    cable_defaults: {drum_radius: 0.015, ...}   # merged under every cable
    cables:
      - {name: c1, anchor: [x, y], attachment: [x, y], pulley: {radius: 0.02, ...}}
    workspace: {lower: [...], upper: [...]}      # one value per DOF
    home_pose: [...]              # pose where motor angles are zero (default: bounds centre)
"""

from __future__ import annotations

import math
from enum import Enum
from typing import Annotated, Any

import numpy as np
from pydantic import (
    BaseModel,
    ConfigDict,
    Field,
    TypeAdapter,
    ValidationError,
    field_validator,
    model_validator,
)
from pydantic_core import PydanticCustomError

SCHEMA_VERSION = 1


class Motion(str, Enum):
    """The motion type of the platform, which fixes the DOF and the pose layout."""

    planar_point = "planar_point"
    planar_rigid = "planar_rigid"
    spatial_point = "spatial_point"
    spatial_rigid = "spatial_rigid"

    @property
    def n_dof(self) -> int:
        """Number of degrees of freedom (length of a pose vector)."""
        return {"planar_point": 2, "planar_rigid": 3, "spatial_point": 3, "spatial_rigid": 6}[
            self.value
        ]

    @property
    def is_planar(self) -> bool:
        return self.value.startswith("planar")

    @property
    def dof_names(self) -> tuple[str, ...]:
        """Names of the pose components (positions in m, then angles in rad)."""
        return {
            "planar_point": ("x", "y"),
            "planar_rigid": ("x", "y", "phi"),
            "spatial_point": ("x", "y", "z"),
            "spatial_rigid": ("x", "y", "z", "alpha", "beta", "gamma"),
        }[self.value]

    @property
    def n_position(self) -> int:
        """How many leading pose components are positions (the rest are angles)."""
        return 2 if self.is_planar else 3

    @property
    def code(self) -> int:
        """Integer code used by the compiled kernels."""
        return {"planar_point": 0, "planar_rigid": 1, "spatial_point": 2, "spatial_rigid": 3}[
            self.value
        ]


_MOTION_ALIASES = {"2T": "planar_point", "1R2T": "planar_rigid", "3T": "spatial_point",
                   "6DOF": "spatial_rigid", "3R3T": "spatial_rigid"}

Finite = Annotated[float, Field(allow_inf_nan=False)]
Positive = Annotated[float, Field(gt=0, allow_inf_nan=False)]
NonNegative = Annotated[float, Field(ge=0, allow_inf_nan=False)]


def check_schema_version(cls: type, v: int) -> int:
    """The ``schema_version`` validator of every robot file family (cable and linkage)."""
    if v != SCHEMA_VERSION:
        raise ValueError(f"this version is not supported (expected {SCHEMA_VERSION})")
    return v


def field_error(loc: tuple[str | int, ...], msg: str) -> PydanticCustomError:
    """A validation error raised by a model-level check but located at ``loc`` below the model.

    :func:`cdprkit.model.loading.format_validation_error` appends ``loc`` to the model's own
    location, so that the message names the exact field (``cables[1].t_min``).
    """
    return PydanticCustomError("spec_field", msg.replace("{", "(").replace("}", ")"),
                               {"field_loc": tuple(loc)})


class _Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=False, validate_assignment=True)


class Metadata(_Strict):
    """Where the numbers come from and which gaps were filled by assumption."""

    source: str = Field(min_length=1, description="Paper, thesis or data set the robot comes from.")
    description: str = ""
    assumptions: list[str] = Field(default_factory=list,
                                   description="Every value not given by the source.")


class PulleySpec(_Strict):
    """A swivelling idler pulley at the cable exit.

    The cable arrives from the winch along the swivel ``axis`` (unit vector, world frame,
    pointing in the direction the cable travels towards the platform) and touches the
    pulley at the cable's ``anchor`` point. The pulley turns about ``axis`` so that its plane
    contains the platform attachment; ``reference`` is the radial direction (perpendicular
    to ``axis``) at swivel angle zero. The platform should stay on the side the pulley can
    reach (for planar robots: ``reference`` pointing into the workspace).
    """

    radius: Positive = Field(description="Pulley radius (m).")
    axis: list[Finite] = Field(min_length=3, max_length=3,
                               description="Swivel axis, world frame (normalised on compile).")
    reference: list[Finite] = Field(min_length=3, max_length=3,
                                    description="Radial direction at swivel angle 0.")

    @model_validator(mode="after")
    def _frame(self) -> PulleySpec:
        z = np.asarray(self.axis, float)
        x = np.asarray(self.reference, float)
        if np.linalg.norm(z) < 1e-9:
            raise field_error(("axis",), "pulley axis must be a non-zero vector")
        if np.linalg.norm(x) < 1e-9:
            raise field_error(("reference",), "pulley reference must be a non-zero vector")
        z = z / np.linalg.norm(z)
        x_perp = x - (x @ z) * z
        if np.linalg.norm(x_perp) < 1e-6 * np.linalg.norm(x):
            raise field_error(("reference",), "pulley reference must not be parallel to its axis")
        return self


class CableSpec(_Strict):
    """One cable: where it leaves the frame, where it holds the platform, and its winch."""

    name: str | None = None
    anchor: list[Finite] = Field(min_length=2, max_length=3,
                                 description="Cable exit point on the frame, world frame (m).")
    attachment: list[Finite] = Field(min_length=2, max_length=3,
                                     description="Attachment point, platform frame (m).")
    pulley: PulleySpec | None = None
    drum_radius: Positive = Field(description="Winch drum radius (m).")
    winch_inertia: NonNegative = Field(0.0, description="Drum + rotor inertia (kg m^2).")
    winch_damping: NonNegative = Field(0.0, description="Viscous damping at the drum (N m s/rad).")
    gear_ratio: Positive = Field(1.0, description="Motor turns per drum turn.")
    encoder_ticks: Annotated[int, Field(gt=0)] = Field(
        4096, description="Encoder ticks per motor revolution.")
    stiffness_EA: Positive = Field(1.0e5, description="Axial stiffness E*A of the cable (N).")
    damping: NonNegative = Field(0.0, description="Axial damping coefficient per metre (N s).")
    t_min: Positive = Field(description="Minimum tension (N), > 0.")
    t_max: Positive = Field(description="Maximum tension (N), > t_min.")

    @model_validator(mode="after")
    def _limits(self) -> CableSpec:
        if self.t_min >= self.t_max:
            raise field_error(("t_min",), f"t_min ({self.t_min} N) must be smaller than t_max "
                              f"({self.t_max} N)")
        return self


class PlatformSpec(_Strict):
    """Rigid-body parameters of the moving platform (end effector)."""

    mass: Positive = Field(description="Mass (kg), > 0.")
    com: list[Finite] = Field(default_factory=lambda: [0.0, 0.0, 0.0], min_length=3,
                              max_length=3, description="Centre of mass, platform frame (m).")
    inertia: list[list[Finite]] = Field(
        default_factory=lambda: [[0.0] * 3 for _ in range(3)],
        description="Inertia tensor about the centre of mass, platform axes (kg m^2).")

    @field_validator("inertia")
    @classmethod
    def _inertia(cls, v: list[list[float]]) -> list[list[float]]:
        a = np.asarray(v, float)
        if a.shape != (3, 3):
            raise ValueError(f"inertia must be a 3x3 matrix, got shape {a.shape}")
        if not np.allclose(a, a.T, atol=1e-12 * max(1.0, np.abs(a).max())):
            raise ValueError("inertia must be symmetric")
        return v


class WorkspaceSpec(_Strict):
    """Box bounds of the pose, one value per DOF (m for positions, rad for angles)."""

    lower: list[Finite]
    upper: list[Finite]

    @model_validator(mode="after")
    def _order(self) -> WorkspaceSpec:
        if len(self.lower) != len(self.upper):
            raise field_error(("upper",), f"lower and upper must have the same length (got "
                              f"{len(self.lower)} and {len(self.upper)} values)")
        for i, (lo, hi) in enumerate(zip(self.lower, self.upper, strict=True)):
            if not lo < hi:
                raise field_error(("lower", i),
                                  f"lower[{i}] = {lo} must be smaller than upper[{i}] = {hi}")
        return self


class RobotSpec(_Strict):
    """A complete robot description. See the module docstring for the file layout."""

    schema_version: int = Field(SCHEMA_VERSION, description="File format version.")
    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")
    motion: Motion
    metadata: Metadata
    gravity: list[Finite] = Field(default_factory=lambda: [0.0, 0.0, -9.81],
                                  min_length=3, max_length=3,
                                  description="Gravity acceleration, world frame (m/s^2).")
    platform: PlatformSpec
    cables: list[CableSpec] = Field(min_length=1)
    workspace: WorkspaceSpec | None = Field(
        None, description="Pose bounds; default: bounding box of the anchors (positions) "
        "and +-pi/4 (planar rotation) or +-pi/6 (each Euler angle).")
    home_pose: list[Finite] | None = Field(
        None, description="Pose at which every motor angle is zero (default: bounds centre).")

    _version = field_validator("schema_version")(check_schema_version)

    @model_validator(mode="before")
    @classmethod
    def _merge_defaults(cls, data: Any) -> Any:
        """Merge ``cable_defaults`` under every cable and accept motion aliases (2T, 1R2T...)."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        if isinstance(data.get("motion"), str) and data["motion"] in _MOTION_ALIASES:
            data["motion"] = _MOTION_ALIASES[data["motion"]]
        defaults = data.pop("cable_defaults", None)
        if defaults is not None:
            if not isinstance(defaults, dict):
                raise field_error(("cable_defaults",), "must be a mapping of cable fields")
            _check_cable_defaults(defaults)
            cables = data.get("cables")
            if isinstance(cables, list):
                data["cables"] = [
                    {**defaults, **c} if isinstance(c, dict) else c for c in cables]
        return data

    @model_validator(mode="after")
    def _physics(self) -> RobotSpec:
        motion = self.motion
        n = motion.n_dof
        for i, c in enumerate(self.cables):
            for field in ("anchor", "attachment"):
                v = getattr(c, field)
                if not motion.is_planar and len(v) != 3:
                    raise field_error(("cables", i, field), "a spatial robot needs 3 "
                                      f"coordinates, got {len(v)}")
                if motion.is_planar and len(v) == 3 and v[2] != 0.0:
                    raise field_error(("cables", i, field), "a planar robot moves in z = 0; "
                                      f"give 2 coordinates or z = 0 (got z = {v[2]})")
        anchors = np.array([_pad3(c.anchor) for c in self.cables])
        for i in range(len(anchors)):
            for j in range(i + 1, len(anchors)):
                if np.linalg.norm(anchors[i] - anchors[j]) < 1e-9:
                    raise field_error(("cables", j, "anchor"),
                                      f"cables[{i}] and cables[{j}] have coincident anchors "
                                      f"{anchors[i].tolist()}")
        seen: dict[str, int] = {}
        for i, c in enumerate(self.cables):
            if c.name is not None:
                if c.name in seen:
                    raise field_error(("cables", i, "name"), f"cable name {c.name!r} is already "
                                      f"used by cables[{seen[c.name]}]; names must be unique")
                seen[c.name] = i
        inertia = np.asarray(self.platform.inertia, float)
        if motion in (Motion.spatial_rigid, Motion.planar_rigid):
            eig = np.linalg.eigvalsh(inertia)
            if motion is Motion.spatial_rigid and eig.min() <= 0:
                raise field_error(("platform", "inertia"), "must be positive definite for a "
                                  f"rigid platform (eigenvalues {eig.round(6).tolist()})")
            if motion is Motion.planar_rigid and inertia[2, 2] <= 0:
                raise field_error(("platform", "inertia"), "inertia[2][2] (Izz) must be > 0 "
                                  "for a planar rigid platform")
        if self.workspace is not None and len(self.workspace.lower) != n:
            raise field_error(("workspace", "lower"),
                              f"workspace.lower/upper need {n} values for a {motion.value} "
                              f"robot {motion.dof_names}, got {len(self.workspace.lower)}")
        if self.home_pose is not None and len(self.home_pose) != n:
            raise field_error(("home_pose",), f"home_pose needs {n} values {motion.dof_names}, "
                              f"got {len(self.home_pose)}")
        if self.workspace is None:
            box = anchors[:, : motion.n_position]
            lo, hi = box.min(axis=0), box.max(axis=0)
            if np.any(hi - lo < 1e-9):
                flat = [motion.dof_names[k] for k in np.nonzero(hi - lo < 1e-9)[0]]
                raise field_error(("workspace",), f"the anchors' bounding box is flat along "
                                  f"{flat}; give workspace.lower and workspace.upper explicitly")
        if self.home_pose is not None:
            lo, hi = self.default_bounds()
            for k, v in enumerate(self.home_pose):
                if not lo[k] <= v <= hi[k]:
                    raise field_error(("home_pose", k), f"home_pose {motion.dof_names[k]} = {v} "
                                      f"lies outside the workspace bounds [{lo[k]}, {hi[k]}]")
        return self

    def default_bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose bounds (lower, upper), each shape (n_dof,), SI units."""
        if self.workspace is not None:
            return np.array(self.workspace.lower, float), np.array(self.workspace.upper, float)
        motion = self.motion
        anchors = np.array([_pad3(c.anchor) for c in self.cables])[:, : motion.n_position]
        lo, hi = list(anchors.min(axis=0)), list(anchors.max(axis=0))
        n_ang = motion.n_dof - motion.n_position
        ang = math.pi / 4 if motion is Motion.planar_rigid else math.pi / 6
        return np.array(lo + [-ang] * n_ang), np.array(hi + [ang] * n_ang)


def _check_cable_defaults(defaults: dict[str, Any]) -> None:
    """Validate each ``cable_defaults`` entry on its own, so that a typo or a bad value is
    blamed on ``cable_defaults.<field>`` rather than on every cable that inherits it."""
    for key, value in defaults.items():
        info = CableSpec.model_fields.get(key) if isinstance(key, str) else None
        if info is None:
            raise field_error(("cable_defaults", str(key)), "unknown cable field (check the "
                              f"spelling; cable fields: {', '.join(CableSpec.model_fields)})")
        try:
            TypeAdapter(Annotated[info.annotation, *info.metadata]).validate_python(value)
        except ValidationError as e:
            msg = e.errors()[0]["msg"].removeprefix("Value error, ")
            raise field_error(("cable_defaults", key), f"{msg} (got {value!r})") from None


def _pad3(v: list[float]) -> list[float]:
    """A 2- or 3-vector as a 3-vector (z = 0 for planar input)."""
    return [float(x) for x in v] + [0.0] * (3 - len(v))
