"""The 3-[P-2(US)] translational parallel robot: YAML schema, compiled robot, packed layout.

cdprkit's first robot family that is not driven by cables (seed 003, Mazare & Taghizadeh,
Modares Mechanical Engineering 16(10), 2016). Three prismatic actuators (carriages on
rails) each drive a parallelogram of two universal-spherical (US) links that hold a
translating platform. The parallelograms keep the platform's orientation fixed, so the pose
is the platform reference point ``p = (x, y, z)`` (3 DOF, pose layout of a spatial point).

Geometry of leg ``i`` (world frame, SI)::

    carriage point   c_i = a_i + q_i u_i          (a_i rail origin, u_i unit rail direction)
    platform point   P_i = p + b_i                (b_i attachment, platform frame = world axes)
    link vector      w_i = P_i - c_i,  |w_i| = L_i                                        (1)

``c_i`` and ``P_i`` are the mid-points of the two US joint pairs of the parallelogram (the
links are ``spacing`` apart along the parallelogram axis; the two links of one leg are
parallel, have the same end velocities and so act as one link in (1) and in the dynamics).

File layout (``family: p2us3`` selects this schema; files without ``family`` are cable
robots)::

    schema_version: 1
    family: p2us3
    name: p2us3
    metadata: {source: ..., description: ..., assumptions: [...]}
    gravity: [0, 0, -9.81]
    branch: plus                  # assembly branch of every leg, eq. (2) of kinematics.linkage
    platform: {mass: 0.3}
    actuator_defaults: {...}      # merged under every actuator (like cable_defaults)
    actuators:
      - name: a1
        rail_origin: [x, y, z]    # a_i, where q_i = 0 (m)
        direction: [0, 0, 1]      # u_i (normalised on compile)
        stroke: [0.10, 0.85]      # q_min, q_max (m)
        attachment: [x, y, z]     # b_i, platform frame (m)
        carriage_mass: 0.5        # kg
        viscous: 5.0              # N s/m
        coulomb: 1.0              # N
        coulomb_velocity: 0.005   # m/s, tanh smoothing of the Coulomb term
        force_limit: [-60, 60]    # actuator force limits (N), both signs allowed
        parallelogram: {length: 0.35, spacing: 0.06, link_mass: 0.05, link_inertia: 5.1e-4}
    workspace: {lower: [...], upper: [...]}
    home_pose: [0, 0, 0.25]

Everything a physical check can refuse is refused here with the field named (rails that
coincide, a zero direction, a stroke or force range in the wrong order, a link inertia no
rod of that mass and length can have, links too short to reach the rails from the home pose,
a home pose outside the strokes or at a singularity).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any, Literal

import numpy as np
from pydantic import Field, field_validator, model_validator

from ..errors import CdprError
from ..layouts import Layout
from .spec import (
    SCHEMA_VERSION,
    Finite,
    Metadata,
    Motion,
    NonNegative,
    Positive,
    WorkspaceSpec,
    _Strict,
    check_schema_version,
    field_error,
)

FAMILY = "p2us3"
N_LEGS = 3

# ----------------------------------------------------------------------------- schema


class ParallelogramSpec(_Strict):
    """The two parallel US links of one leg (identical links)."""

    length: Positive = Field(description="Link length L between the U and S joint centres (m).")
    spacing: Positive = Field(description="Distance between the two links (m). It does not "
                              "enter the kinematics or the dynamics (both links have the same "
                              "end velocities); it is kept for drawings and checked < length.")
    link_mass: NonNegative = Field(description="Mass of ONE link (kg).")
    link_inertia: NonNegative | None = Field(
        None, description="Transverse inertia of ONE link about its centre of mass (kg m^2); "
        "default: uniform slender rod, m L^2 / 12. The inertia about the link's own axis is "
        "neglected (slender link).")

    @model_validator(mode="after")
    def _rod(self) -> ParallelogramSpec:
        if self.spacing >= self.length:
            raise field_error(("spacing",), f"spacing ({self.spacing} m) must be smaller than "
                              f"the link length ({self.length} m)")
        if self.link_inertia is not None:
            cap = self.link_mass * self.length ** 2 / 4.0
            if self.link_inertia > cap * (1 + 1e-9):
                raise field_error(("link_inertia",), f"{self.link_inertia} kg m^2 exceeds "
                                  f"m L^2 / 4 = {cap:.6g} kg m^2, the most a link of mass "
                                  f"{self.link_mass} kg and length {self.length} m with its "
                                  "centre of mass at the middle can have")
        return self

    def transverse_inertia(self) -> float:
        """Transverse inertia of one link about its centre of mass (kg m^2)."""
        if self.link_inertia is not None:
            return float(self.link_inertia)
        return float(self.link_mass * self.length ** 2 / 12.0)


class ActuatorSpec(_Strict):
    """One prismatic actuator (carriage on a rail) and its parallelogram."""

    name: str | None = None
    rail_origin: list[Finite] = Field(min_length=3, max_length=3,
                                      description="Rail point where q = 0, world frame (m).")
    direction: list[Finite] = Field(min_length=3, max_length=3,
                                    description="Rail direction u (normalised on compile).")
    stroke: list[Finite] = Field(min_length=2, max_length=2,
                                 description="[q_min, q_max] along the rail (m).")
    attachment: list[Finite] = Field(min_length=3, max_length=3,
                                     description="Parallelogram mid-point on the platform, "
                                     "platform frame (m).")
    carriage_mass: NonNegative = Field(description="Carriage + moving actuator mass (kg).")
    viscous: NonNegative = Field(0.0, description="Viscous friction of the rail (N s/m).")
    coulomb: NonNegative = Field(0.0, description="Coulomb friction of the rail (N).")
    coulomb_velocity: Positive = Field(0.005, description="Smoothing speed v_c of the Coulomb "
                                       "term F_c tanh(q_dot / v_c) (m/s).")
    force_limit: list[Finite] = Field(min_length=2, max_length=2,
                                      description="[f_min, f_max] actuator force (N).")
    parallelogram: ParallelogramSpec

    @model_validator(mode="after")
    def _ranges(self) -> ActuatorSpec:
        if np.linalg.norm(self.direction) < 1e-9:
            raise field_error(("direction",), "rail direction must be a non-zero vector")
        if not self.stroke[0] < self.stroke[1]:
            raise field_error(("stroke",), f"stroke [q_min, q_max] needs q_min < q_max, got "
                              f"{self.stroke}")
        if not self.force_limit[0] < self.force_limit[1]:
            raise field_error(("force_limit",), "force_limit [f_min, f_max] needs f_min < "
                              f"f_max, got {self.force_limit}")
        if self.force_limit[0] > 0 or self.force_limit[1] < 0:
            raise field_error(("force_limit",), "force_limit must contain 0 (an actuator "
                              f"that cannot be switched off), got {self.force_limit}")
        return self


class LinkagePlatformSpec(_Strict):
    """The translating platform (its orientation is held by the parallelograms)."""

    mass: Positive = Field(description="Platform + payload mass (kg).")


class LinkageSpec(_Strict):
    """A complete 3-[P-2(US)] robot description (see the module docstring)."""

    schema_version: int = Field(SCHEMA_VERSION, description="File format version.")
    family: Literal["p2us3"] = Field(description="Robot family: p2us3.")
    name: str = Field(min_length=1, pattern=r"^[A-Za-z0-9_.\-]+$")
    metadata: Metadata
    gravity: list[Finite] = Field(default_factory=lambda: [0.0, 0.0, -9.81],
                                  min_length=3, max_length=3,
                                  description="Gravity acceleration, world frame (m/s^2).")
    branch: Literal["plus", "minus"] = Field(
        "plus", description="Assembly branch of every leg: plus puts the carriage further "
        "along +u than the foot of the perpendicular from the platform point to the rail.")
    platform: LinkagePlatformSpec
    actuators: list[ActuatorSpec] = Field(min_length=N_LEGS, max_length=N_LEGS)
    workspace: WorkspaceSpec
    home_pose: list[Finite] | None = Field(
        None, min_length=3, max_length=3,
        description="Reference pose (x, y, z) (default: centre of the workspace box).")

    _version = field_validator("schema_version")(check_schema_version)

    @model_validator(mode="before")
    @classmethod
    def _merge_defaults(cls, data: Any) -> Any:
        """Merge ``actuator_defaults`` under every actuator (nested ``parallelogram`` too)."""
        if not isinstance(data, dict):
            return data
        data = dict(data)
        defaults = data.pop("actuator_defaults", None)
        if defaults is not None:
            if not isinstance(defaults, dict):
                raise ValueError("actuator_defaults must be a mapping of actuator fields")
            acts = data.get("actuators")
            if isinstance(acts, list):
                merged = []
                for a in acts:
                    if not isinstance(a, dict):
                        merged.append(a)
                        continue
                    m = {**defaults, **a}
                    pd, pa = defaults.get("parallelogram"), a.get("parallelogram")
                    if isinstance(pd, dict) and isinstance(pa, dict):
                        m["parallelogram"] = {**pd, **pa}
                    merged.append(m)
                data["actuators"] = merged
        return data

    @model_validator(mode="after")
    def _geometry(self) -> LinkageSpec:
        if len(self.workspace.lower) != 3:
            raise field_error(("workspace", "lower"), "workspace.lower/upper need 3 values "
                              f"(x, y, z), got {len(self.workspace.lower)}")
        seen: dict[str, int] = {}
        for i, a in enumerate(self.actuators):
            if a.name is not None:
                if a.name in seen:
                    raise field_error(("actuators", i, "name"), f"actuator name {a.name!r} is "
                                      f"already used by actuators[{seen[a.name]}]")
                seen[a.name] = i
        for i in range(N_LEGS):
            for j in range(i + 1, N_LEGS):
                ai, aj = self.actuators[i], self.actuators[j]
                ui, uj = _unit(ai.direction), _unit(aj.direction)
                d = np.subtract(aj.rail_origin, ai.rail_origin)
                if abs(abs(ui @ uj) - 1) < 1e-12 and np.linalg.norm(d - (d @ ui) * ui) < 1e-9:
                    raise field_error(("actuators", j, "rail_origin"), f"actuators[{i}] and "
                                      f"actuators[{j}] run on the same rail line")
        lo, hi = self.bounds()
        home = self.home()
        for k in range(3):
            if not lo[k] <= home[k] <= hi[k]:
                raise field_error(("home_pose", k), f"home_pose {'xyz'[k]} = {home[k]} lies "
                                  f"outside the workspace bounds [{lo[k]}, {hi[k]}]")
        sgn = 1.0 if self.branch == "plus" else -1.0
        W = np.empty((3, 3))
        for i, a in enumerate(self.actuators):
            u = _unit(a.direction)
            d = home + np.asarray(a.attachment) - np.asarray(a.rail_origin)
            t = float(d @ u)
            perp = float(np.linalg.norm(d - t * u))
            L = a.parallelogram.length
            if perp >= L:
                raise field_error(("actuators", i, "parallelogram", "length"),
                                  f"links of {L} m cannot reach the rail from the home pose "
                                  f"{home.tolist()}: the platform point is {perp:.6g} m from "
                                  "the rail line (links too short to reach the rail)")
            s = math.sqrt(L * L - perp * perp)
            q = t + sgn * s
            if not a.stroke[0] <= q <= a.stroke[1]:
                raise field_error(("actuators", i, "stroke"), f"at the home pose the carriage "
                                  f"sits at q = {q:.6g} m on the {self.branch} branch, outside "
                                  f"the stroke {a.stroke}")
            if s < 1e-3 * L:
                raise field_error(("home_pose",), f"leg {i} is perpendicular to its rail at the "
                                  "home pose (type-1 singularity)")
            W[i] = d - q * u
        L3 = np.prod([a.parallelogram.length for a in self.actuators])
        if abs(np.linalg.det(W)) < 1e-6 * L3:
            raise field_error(("home_pose",), "the three links are coplanar at the home pose "
                              "(type-2 singularity); move home_pose or the rails")
        return self

    def bounds(self) -> tuple[np.ndarray, np.ndarray]:
        """Pose bounds (lower, upper), each (3,), metres."""
        return np.array(self.workspace.lower, float), np.array(self.workspace.upper, float)

    def home(self) -> np.ndarray:
        """Home pose (3,), metres."""
        lo, hi = self.bounds()
        return np.array(self.home_pose, float) if self.home_pose is not None else 0.5 * (lo + hi)


def _unit(v: list[float]) -> np.ndarray:
    a = np.asarray(v, float)
    return a / np.linalg.norm(a)


# ----------------------------------------------------------------------------- packed layout

#: Packed robot vector ``rob`` of the linkage family (float64), read by the compiled kernels
#: of kinematics/statics/dynamics/control for this family. Per-leg fields hold 3 values (leg
#: i at index i) or 9 for the (3, 3) row-major arrays (leg i in row i). Sizes are constants
#: (the family has n = m = 3), so the offsets below are plain ints.
LINKAGE_ROB = Layout("rob", [
    ("motion", 1, "-", "motion code of the pose layout: 2 (spatial point, x y z), as for the "
     "cable robots (the loop reads it)"),
    ("n", 1, "-", "number of DOF (3)"),
    ("m", 1, "-", "number of actuators (3)"),
    ("tag", 1, "-", "family tag FAMILY_TAG (not present in a cable robot's vector)"),
    ("branch", 1, "-", "assembly branch of every leg: +1 plus, -1 minus"),
    ("mode", 1, "-", "sign of det A at the home pose: FK's working assembly mode"),
    ("mass", 1, "kg", "platform mass"),
    ("gravity", 3, "m/s^2", "gravity acceleration, world frame"),
    ("rail_origin", 9, "m", "rail origins a_i (q_i = 0), rows"),
    ("direction", 9, "-", "unit rail directions u_i, rows"),
    ("attachment", 9, "m", "platform attachments b_i, rows"),
    ("length", 3, "m", "link lengths L_i"),
    ("link_mass", 3, "kg", "mass of BOTH links of leg i"),
    ("link_inertia", 3, "kg m^2", "transverse inertia of BOTH links about their centres"),
    ("carriage_mass", 3, "kg", "carriage masses"),
    ("viscous", 3, "N s/m", "rail viscous friction"),
    ("coulomb", 3, "N", "rail Coulomb friction"),
    ("coulomb_velocity", 3, "m/s", "Coulomb smoothing speeds v_c"),
    ("q_min", 3, "m", "stroke lower ends"),
    ("q_max", 3, "m", "stroke upper ends"),
    ("f_min", 3, "N", "actuator force lower limits"),
    ("f_max", 3, "N", "actuator force upper limits"),
    ("lower", 3, "m", "pose lower bounds"),
    ("upper", 3, "m", "pose upper bounds"),
    ("home_pose", 3, "m", "home pose"),
])
ROB_TAG = LINKAGE_ROB.offset("tag")
ROB_N = LINKAGE_ROB.offset("n")
ROB_M = LINKAGE_ROB.offset("m")
ROB_BRANCH = LINKAGE_ROB.offset("branch")
ROB_MODE = LINKAGE_ROB.offset("mode")
ROB_MASS = LINKAGE_ROB.offset("mass")
ROB_GRAVITY = LINKAGE_ROB.offset("gravity")
ROB_ORIGIN = LINKAGE_ROB.offset("rail_origin")
ROB_DIR = LINKAGE_ROB.offset("direction")
ROB_ATTACH = LINKAGE_ROB.offset("attachment")
ROB_LENGTH = LINKAGE_ROB.offset("length")
ROB_LINK_MASS = LINKAGE_ROB.offset("link_mass")
ROB_LINK_INERTIA = LINKAGE_ROB.offset("link_inertia")
ROB_CARRIAGE = LINKAGE_ROB.offset("carriage_mass")
ROB_VISCOUS = LINKAGE_ROB.offset("viscous")
ROB_COULOMB = LINKAGE_ROB.offset("coulomb")
ROB_COULOMB_V = LINKAGE_ROB.offset("coulomb_velocity")
ROB_Q_MIN = LINKAGE_ROB.offset("q_min")
ROB_Q_MAX = LINKAGE_ROB.offset("q_max")
ROB_F_MIN = LINKAGE_ROB.offset("f_min")
ROB_F_MAX = LINKAGE_ROB.offset("f_max")
ROB_LOWER = LINKAGE_ROB.offset("lower")
ROB_UPPER = LINKAGE_ROB.offset("upper")
ROB_HOME = LINKAGE_ROB.offset("home_pose")
ROB_SIZE = LINKAGE_ROB.size()
#: value of ``rob[ROB_TAG]``
FAMILY_TAG = 10.0


# ----------------------------------------------------------------------------- compiled robot


class FamilyError(CdprError, AttributeError):
    """A cable-robot quantity was asked of a linkage robot (a command that does not apply).

    Also an ``AttributeError``, so that ``hasattr`` probes stay false; the CLI prints it as
    a user error (exit code 2).
    """


def _ro(a: Any) -> np.ndarray:
    arr = np.array(a, dtype=float)
    arr.setflags(write=False)
    return arr


@dataclass(frozen=True, eq=False)
class LinkageRobot:
    """A compiled 3-[P-2(US)] robot. All arrays are read-only, SI units, leg ``i`` in row ``i``.

    Attributes
    ----------
    name : robot name; family : ``"p2us3"``; motion : ``Motion.spatial_point`` (pose x, y, z).
    rail_origin, direction, attachment : (3, 3) ``a_i``, unit ``u_i``, ``b_i`` (m).
    length : (3,) link lengths (m); spacing : (3,) parallelogram spacing (m).
    link_mass, link_inertia : (3,) mass (kg) and transverse inertia (kg m^2) of ONE link.
    carriage_mass, viscous, coulomb, coulomb_velocity : (3,) kg, N s/m, N, m/s.
    q_min, q_max : (3,) strokes (m); f_min, f_max : (3,) force limits (N).
    mass : platform mass (kg); gravity : (3,) m/s^2.
    branch : +1 (``plus``) or -1; mode : sign of det A at home (FK's working mode).
    lower, upper, home_pose : (3,) pose bounds and home pose (m); home_joints : (3,) (m).
    rob : (ROB_SIZE,) packed vector for the kernels (offsets ``ROB_*`` of this module).
    """

    name: str
    rail_origin: np.ndarray
    direction: np.ndarray
    attachment: np.ndarray
    length: np.ndarray
    spacing: np.ndarray
    link_mass: np.ndarray
    link_inertia: np.ndarray
    carriage_mass: np.ndarray
    viscous: np.ndarray
    coulomb: np.ndarray
    coulomb_velocity: np.ndarray
    q_min: np.ndarray
    q_max: np.ndarray
    f_min: np.ndarray
    f_max: np.ndarray
    mass: float
    gravity: np.ndarray
    branch: int
    mode: int
    lower: np.ndarray
    upper: np.ndarray
    home_pose: np.ndarray
    home_joints: np.ndarray
    rob: np.ndarray
    actuator_names: tuple[str, ...]
    metadata: dict[str, Any] = field(repr=False)
    spec: LinkageSpec = field(repr=False)
    family: str = FAMILY
    motion: Motion = Motion.spatial_point
    #: simulation only: ``(time s, added payload kg, friction scale)``, the plant's platform
    #: mass and rail friction change at ``time`` during a run (:meth:`with_variation`)
    variation: tuple[float, float, float] | None = None

    @property
    def n_dof(self) -> int:
        return 3

    @property
    def n_actuators(self) -> int:
        return N_LEGS

    @property
    def dof_names(self) -> tuple[str, ...]:
        return ("x", "y", "z")

    @property
    def n_cables(self) -> int:
        """Number of actuators ``m`` (the simulator's name for it)."""
        return N_LEGS

    @property
    def cable_names(self) -> tuple[str, ...]:
        """Actuator names (the simulator's name for them)."""
        return self.actuator_names

    @property
    def encoder_ticks(self) -> np.ndarray:
        """(3,) pseudo ticks per "revolution" so that the simulator's encoder quantum
        ``2 pi / ticks`` is the linear encoder resolution, 1 um (quantisation is refused for
        this family by its plant preparation; the value only fills the sensor vector)."""
        return np.full(N_LEGS, 2 * math.pi / 1e-6)

    @property
    def moving_mass(self) -> float:
        """Platform + carriages + links (kg)."""
        return float(self.mass + self.carriage_mass.sum() + 2 * self.link_mass.sum())

    def with_changes(self, **changes: Any) -> LinkageRobot:
        """A new robot compiled from a copy of the spec with top-level fields replaced."""
        data = self.spec.model_dump()
        data.update(changes)
        return compile_linkage(LinkageSpec.model_validate(data))

    def with_variation(self, time: float, payload: float = 0.0,
                       friction_scale: float = 1.0) -> LinkageRobot:
        """This robot as a plant whose platform gains ``payload`` kg and whose rail friction
        is scaled by ``friction_scale`` at ``time`` s of a simulation (time-varying parameters,
        unknown to a controller's model; the robot file is unchanged). A scenario file says
        the same (and more: several changes) with ``plant.variation``; a run refuses both
        together."""
        from dataclasses import replace

        from ..errors import InputError

        vals = (float(time), float(payload), float(friction_scale))
        if not all(math.isfinite(v) for v in vals) or vals[0] < 0 or vals[2] < 0 or \
                self.mass + vals[1] <= 0:
            raise InputError(f"variation: expected time >= 0, payload > -{self.mass} kg and "
                             f"friction_scale >= 0, got {vals}")
        return replace(self, variation=vals)

    def __getattr__(self, name: str) -> Any:
        # only called for attributes a LinkageRobot does not have: the cable-robot ones
        # (n_cables, geom, anchors, cable_names, ...) asked by a cable-only routine
        if name.startswith("__"):
            raise AttributeError(name)
        raise FamilyError(f"robot {self.name!r} is a p2us3 linkage robot (prismatic actuators "
                          f"and parallelograms, no cables): this operation needs the cable-"
                          f"robot quantity {name!r} and does not apply to it; see "
                          "docs/robots-rigid.md for what the p2us3 family supports")


def pack_linkage(r: LinkageRobot | dict[str, Any]) -> np.ndarray:
    """The packed vector (:data:`LINKAGE_ROB`) of a robot (or of a dict with its fields)."""
    g = (lambda k: getattr(r, k)) if not isinstance(r, dict) else r.__getitem__
    vals: dict[str, Any] = {f: g(f) for f in LINKAGE_ROB.names
                            if f not in ("motion", "tag", "n", "m", "link_mass", "link_inertia")}
    return LINKAGE_ROB.pack(motion=float(Motion.spatial_point.code), tag=FAMILY_TAG, n=3,
                            m=N_LEGS,
                            link_mass=2.0 * np.asarray(g("link_mass")),
                            link_inertia=2.0 * np.asarray(g("link_inertia")), **vals)


def compile_linkage(spec: LinkageSpec) -> LinkageRobot:
    """Compile a validated :class:`LinkageSpec` into a frozen :class:`LinkageRobot`."""
    acts = spec.actuators
    col = lambda f: np.array([f(a) for a in acts], float)  # noqa: E731
    origin = col(lambda a: a.rail_origin)
    u = np.array([_unit(a.direction) for a in acts])
    attach = col(lambda a: a.attachment)
    length = col(lambda a: a.parallelogram.length)
    lo, hi = spec.bounds()
    home = spec.home()
    branch = 1 if spec.branch == "plus" else -1
    d = home + attach - origin
    t = np.einsum("ij,ij->i", d, u)
    perp2 = np.einsum("ij,ij->i", d, d) - t * t
    qh = t + branch * np.sqrt(length ** 2 - perp2)
    W = d - qh[:, None] * u
    mode = 1 if np.linalg.det(W) > 0 else -1
    fields: dict[str, Any] = dict(
        rail_origin=origin, direction=u, attachment=attach, length=length,
        spacing=col(lambda a: a.parallelogram.spacing),
        link_mass=col(lambda a: a.parallelogram.link_mass),
        link_inertia=col(lambda a: a.parallelogram.transverse_inertia()),
        carriage_mass=col(lambda a: a.carriage_mass), viscous=col(lambda a: a.viscous),
        coulomb=col(lambda a: a.coulomb), coulomb_velocity=col(lambda a: a.coulomb_velocity),
        q_min=col(lambda a: a.stroke[0]), q_max=col(lambda a: a.stroke[1]),
        f_min=col(lambda a: a.force_limit[0]), f_max=col(lambda a: a.force_limit[1]),
        mass=float(spec.platform.mass), gravity=np.array(spec.gravity, float), branch=branch,
        mode=mode, lower=lo, upper=hi, home_pose=home, home_joints=qh)
    rob = pack_linkage(fields)
    ro = {k: (_ro(v) if isinstance(v, np.ndarray) else v) for k, v in fields.items()}
    return LinkageRobot(name=spec.name, rob=_ro(rob),
                        actuator_names=tuple(a.name or f"a{i + 1}" for i, a in enumerate(acts)),
                        metadata=spec.metadata.model_dump(), spec=spec.model_copy(deep=True),
                        **ro)
