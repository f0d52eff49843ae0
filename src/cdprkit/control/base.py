"""The controller interface: typed config -> parameters + explicit state + compiled step.

Every controller, built-in or user-written, has the same four parts (see
``docs/controllers.md`` for the full contract):

1. a **config**: a pydantic model (``extra="forbid"``) with a ``type`` field, registered
   under that name with :func:`register_controller`, so that scenario YAML can select it
   (``controller: {type: cartesian_pd, kp: [...]}``) and an unknown type lists the known ones;
2. a **parameter vector** ``params`` (P,) float64, fixed during a run (gains, limits);
3. an explicit **state vector** ``state`` (S,) float64 (integrators, filters, previous
   errors) from :meth:`Controller.initial_state`; resetting = calling it again;
4. a **step function** with the fixed signature::

       step(t, dt, meas, ref, params, state, rob, ws, out) -> None

   that reads the measurement ``meas`` and the reference ``ref``, updates ``state`` in place
   and writes the command into ``out[:m]`` and its diagnostic signals into ``out[m:]``.
   ``ws`` is scratch of length :attr:`Controller.workspace_size` (so the step allocates
   nothing). A numba ``@njit`` step runs inside the compiled loop (and in batches); any other
   callable with the same signature runs on the Python path, with the same results.

Layouts (``n`` DOF, ``m`` cables), all SI:

* ``meas`` (3n + 5m,): ``pose (n) | pose_rate (n) | twist (n) | lengths (m) | speeds (m) |
  tensions (m) | motor_angles (m) | motor_speeds (m)``; offsets from :func:`meas_offsets`.
* ``ref`` (3n,): ``pose (n) | pose_rate (n) | pose_acc (n)`` (pose-coordinate derivatives).
* ``rob`` (R,): the controller's model of the robot packed by :func:`pack_robot` (possibly
  with parameter errors w.r.t. the plant); read it with the ``rob_*`` accessors below.
* ``out`` (m + A,): command (meaning fixed by :class:`CommandKind`) then ``A`` aux signals
  named :attr:`Controller.aux_names` (recorded as ``ctrl_<name>``).
"""

from __future__ import annotations

import copy
import math
import numbers
from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from numba import njit
from pydantic import BaseModel, ConfigDict, ValidationError

from ..errors import ConfigError, UnknownNameError
from ..layouts import (
    MEAS,
    MEAS_LENGTHS,
    MEAS_MOTOR_ANGLES,
    MEAS_MOTOR_SPEEDS,
    MEAS_POSE,
    MEAS_POSE_RATE,
    MEAS_SPEEDS,
    MEAS_TENSIONS,
    MEAS_TWIST,
    REF,
    at,
)
from ..layouts import MEAS_FIELDS as MEAS_FIELDS
from ..layouts import ROB_CABLE_FIELDS as ROB_CABLE_FIELDS
from ..layouts import ROB_HEADER as ROB_HEADER
from ..layouts import CommandKind as CommandKind
from ..model.packing import pack_robot as pack_robot
from ..model.packing import rob_bounds as rob_bounds
from ..model.packing import rob_cable as rob_cable
from ..model.packing import rob_com as rob_com
from ..model.packing import rob_geom as rob_geom
from ..model.packing import rob_gravity as rob_gravity
from ..model.packing import rob_inertia as rob_inertia
from ..model.packing import rob_m as rob_m
from ..model.packing import rob_mass as rob_mass
from ..model.packing import rob_motion as rob_motion
from ..model.packing import rob_n as rob_n
from ..model.packing import rob_size as rob_size
from ..model.robot import Robot

# ----------------------------------------------------------------------------- layouts
# (declared once in :mod:`cdprkit.layouts`; the accessors below are views by field name)


def meas_size(n: int, m: int) -> int:
    """Length of the measurement vector, ``3 n + 5 m`` (layout :data:`~cdprkit.layouts.MEAS`)."""
    return MEAS.size(n, m)


def ref_size(n: int) -> int:
    """Length of the reference vector, ``3 n`` (layout :data:`~cdprkit.layouts.REF`)."""
    return REF.size(n, 0)


def meas_offsets(n: int, m: int) -> dict[str, slice]:
    """Slices of each field in ``meas`` (see the module docstring)."""
    return dict(MEAS.slices(n, m))


@njit(cache=True, inline="always")
def meas_pose(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured pose (n,) (m, rad)."""
    o = at(MEAS_POSE, n, m)
    return meas[o:o + n]


@njit(cache=True, inline="always")
def meas_pose_rate(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured pose rate (n,) (m/s, rad/s)."""
    o = at(MEAS_POSE_RATE, n, m)
    return meas[o:o + n]


@njit(cache=True, inline="always")
def meas_twist(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured twist ``(v, omega)`` (n,) of the platform origin, world frame."""
    o = at(MEAS_TWIST, n, m)
    return meas[o:o + n]


@njit(cache=True, inline="always")
def meas_lengths(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured cable lengths (m,) (m)."""
    o = at(MEAS_LENGTHS, n, m)
    return meas[o:o + m]


@njit(cache=True, inline="always")
def meas_speeds(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured cable speeds ``l_dot`` (m,) (m/s)."""
    o = at(MEAS_SPEEDS, n, m)
    return meas[o:o + m]


@njit(cache=True, inline="always")
def meas_tensions(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured cable tensions (m,) (N)."""
    o = at(MEAS_TENSIONS, n, m)
    return meas[o:o + m]


@njit(cache=True, inline="always")
def meas_motor_angles(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured motor angles (m,) (rad, zero at home, positive paying out)."""
    o = at(MEAS_MOTOR_ANGLES, n, m)
    return meas[o:o + m]


@njit(cache=True, inline="always")
def meas_motor_speeds(meas: np.ndarray, n: int, m: int) -> np.ndarray:
    """View of the measured motor speeds (m,) (rad/s)."""
    o = at(MEAS_MOTOR_SPEEDS, n, m)
    return meas[o:o + m]


# ----------------------------------------------------------------------------- configs


class ControllerConfig(BaseModel):
    """Base of every controller config: a ``type`` name and the controller's own fields.

    Subclasses set ``type: Literal["name"] = "name"`` and are registered with
    :func:`register_controller`.
    """

    model_config = ConfigDict(extra="forbid")
    type: str


def expand_gain(value: float | list[float], size: int, name: str, *,
                allow_negative: bool | None = None) -> np.ndarray:
    """The one validator of controller gains: a scalar or ``size`` values -> float (size,).

    Parameters
    ----------
    value : float or list of float
        One number (broadcast) or one per axis / cable.
    size : int
        Expected length.
    name : str
        The config key, named in errors.
    allow_negative : bool, optional
        Whether values below zero are allowed. Default: gains must be >= 0 (a negative
        gain turns the feedback into positive feedback); only limits, whose key ends in
        ``_min`` or ``_max`` (``angle_min``, ``u_max``...), may be negative.

    Returns
    -------
    ndarray (size,)
        A new, writable, contiguous float64 array (the compiled steps write into their
        parameter vectors; a read-only broadcast view would make them fail).

    Raises
    ------
    ConfigError
        Naming the key: wrong number of values, a non-finite value, or a negative gain.
    """
    if allow_negative is None:
        allow_negative = name.endswith(("_min", "_max"))
    if isinstance(value, numbers.Real) and not isinstance(value, bool | np.bool_):
        v = float(value)  # one number: the same checks without the array round trip
        if not math.isfinite(v):
            raise ConfigError(f"controller gain {name!r}: values must be finite")
        if not allow_negative and v < 0:
            raise ConfigError(f"controller gain {name!r}: values must be >= 0 (a negative "
                              f"gain is positive feedback), got {[v]}")
        return np.full(size, v)
    a = np.atleast_1d(np.asarray(value, dtype=float))
    if a.ndim != 1 or a.shape[0] not in (1, size):
        raise ConfigError(f"controller gain {name!r}: expected one number or a list of {size} "
                          f"values, got shape {list(np.shape(value))}")
    if not np.all(np.isfinite(a)):
        raise ConfigError(f"controller gain {name!r}: values must be finite")
    if not allow_negative and np.any(a < 0):
        raise ConfigError(f"controller gain {name!r}: values must be >= 0 (a negative gain "
                          f"is positive feedback), got {a.tolist()}")
    return np.array(np.broadcast_to(a, (size,)), dtype=np.float64, order="C", copy=True)


def param_names(robot: Robot, *blocks: tuple[str, str | int]) -> tuple[str, ...]:
    """Names of a parameter vector laid out as ``blocks`` of ``(name, size)``: ``"dof"`` (one
    per pose coordinate: ``kp_x``, ``kp_y``, ...), ``"cable"`` (``kp_c1``, ... after the
    robot's cable names) or an int (``name`` for 1, ``name_0``, ... otherwise)."""
    out: list[str] = []
    for name, size in blocks:
        if size == "dof":
            out += [f"{name}_{d}" for d in robot.dof_names]
        elif size == "cable":
            out += [f"{name}_{c}" for c in robot.cable_names]
        elif size == 1:
            out.append(name)
        else:
            out += [f"{name}_{i}" for i in range(int(size))]
    return tuple(out)


# ----------------------------------------------------------------------------- controllers


class Controller:
    """A controller compiled for one robot: params, state layout, step function, command kind.

    Subclasses define the class attributes ``config_cls``, ``kind`` and ``step`` (a
    ``staticmethod`` holding a numba ``@njit`` function, or a plain Python function), and
    implement :meth:`build_params` (and, when the state is not zero-initialised,
    :meth:`initial_state`).

    Attributes
    ----------
    kind : CommandKind
        What ``out[:m]`` means. Subclasses set it as a class attribute; one whose kind
        depends on its config assigns ``self.kind`` in ``__init__`` or :meth:`build_params`.
    config : ControllerConfig
        The validated config.
    robot : Robot
        The robot the controller was built for (its nominal model).
    params : ndarray (P,)
        Parameter vector read by ``step``.
    n_state : int
        Length ``S`` of the state vector.
    workspace_size : int
        Length of the scratch ``ws`` passed to ``step``.
    aux_names : tuple of str
        Names of the ``A`` diagnostic signals ``step`` writes after the command.
    param_names : tuple of str
        One name per entry of ``params`` (:func:`param_names`), e.g. ``kp_x``; tuning and the
        GUI change parameters through the config (:meth:`with_config`), never by position.
    needs : tuple of str
        Measurement fields the step reads (class attribute).
    """

    config_cls: ClassVar[type[ControllerConfig]] = ControllerConfig
    #: class default of the command kind; an instance may set its own (``joint_pid`` does,
    #: from its config), so this is an instance attribute, not a ClassVar
    kind: CommandKind = CommandKind.TENSION
    step: ClassVar[Callable[..., None]]
    #: measurement fields (:data:`~cdprkit.layouts.MEAS_FIELDS`) the step reads: a scenario
    #: whose sensors (and estimator) do not provide them is refused before the run
    needs: ClassVar[tuple[str, ...]] = ("pose", "pose_rate")
    #: config fields that :meth:`build_params` only checks with :func:`expand_gain` (one
    #: number or one per DOF / cable, finite, >= 0) and copies into the entries
    #: ``<field>_<dof or cable>`` (or ``<field>``) of ``params``, and that :meth:`for_plant`
    #: leaves alone: :meth:`with_gains` sets them in a copy of the parameter vector instead
    #: of a rebuild; entries computed from them are recomputed by :meth:`derive_params`
    plain_gains: ClassVar[tuple[str, ...]] = ()

    def __init__(self, config: ControllerConfig | dict[str, Any], robot: Robot) -> None:
        if isinstance(config, dict):
            config = validate_controller_config(config, source="controller")
        self.config = config
        self.robot = robot
        self.n_state = 0
        self.workspace_size = 1
        self.aux_names: tuple[str, ...] = ()
        self.param_names: tuple[str, ...] = ()
        self.params = np.ascontiguousarray(self.build_params(), dtype=np.float64)
        if self.param_names and len(self.param_names) != self.params.shape[0]:
            raise TypeError(f"{type(self).__name__}: {len(self.param_names)} parameter names "
                            f"for {self.params.shape[0]} parameters")

    def param(self, name: str) -> float:
        """The parameter named ``name`` (see :attr:`param_names`)."""
        try:
            return float(self.params[self.param_names.index(name)])
        except ValueError:
            raise UnknownNameError(f"{type(self).__name__} has no parameter {name!r}; "
                                   f"parameters: {', '.join(self.param_names)}") from None

    # --- to override -------------------------------------------------------------------------
    def build_params(self) -> np.ndarray:
        """Fill ``params``; may set ``n_state``, ``workspace_size`` and ``aux_names``."""
        return np.zeros(1)

    def for_plant(self, plant: str) -> None:
        """Told the scenario's plant model (``rigid``, ``rigid_winch``, ``elastic``) before a
        run; a controller whose parameters depend on it sets them here (default: nothing)."""

    def initial_state(self, meas: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """A fresh state (S,) for a run starting at measurement ``meas`` and reference ``ref``.

        Resetting a controller means calling this again; the default is zeros.
        """
        return np.zeros(max(self.n_state, 1))

    def derive_params(self, params: np.ndarray) -> None:
        """Recompute, in place, the entries of ``params`` that :meth:`build_params` derives
        from the :attr:`plain_gains` (default: none)."""

    # --- cheap variants ----------------------------------------------------------------------
    def with_gains(self, changes: dict[str, Any]) -> Controller | None:
        """This controller with the :attr:`plain_gains` ``changes`` (``{field: number or one
        per DOF / cable}``) set, or None when a field is not a plain gain (or a value not a
        plain number): then build the changed config instead.

        Only the parameter vector is copied, the changed values are checked by the same
        :func:`expand_gain` as :meth:`build_params` and written into their entries, and the
        derived entries recomputed (:meth:`derive_params`); the unchanged parts are neither
        validated nor rebuilt again. The result equals ``build_controller(config with the
        changes)`` (the tests check it for every controller declaring plain gains).

        Raises
        ------
        ConfigError
            A changed value of the wrong size, non-finite or negative, naming the field.
        """
        if not all(f in self.plain_gains and _plain_number(v) for f, v in changes.items()):
            return None
        params = self.params.copy()
        update: dict[str, Any] = {}
        for f, v in changes.items():
            idx = self._gain_entries(f)
            if idx.size == 0:
                return None
            params[idx] = expand_gain(v, len(idx), f)
            update[f] = ([float(x) for x in v] if isinstance(v, list | tuple | np.ndarray)
                         else float(v))
        new = copy.copy(self)
        new.config = self.config.model_copy(update=update)
        new.params = params
        new.derive_params(params)
        return new

    def _gain_entries(self, field: str) -> np.ndarray:
        """Indices into ``params`` of the entries of the plain gain ``field``."""
        cache = self.__dict__.setdefault("_entries", {})
        if field not in cache:
            axes = set(self.robot.dof_names) | set(self.robot.cable_names)
            cache[field] = np.array([i for i, nm in enumerate(self.param_names)
                                     if nm == field or (nm.startswith(f"{field}_")
                                                        and nm[len(field) + 1:] in axes)],
                                    dtype=np.int64)
        return cache[field]

    # --- derived -----------------------------------------------------------------------------
    @property
    def n_aux(self) -> int:
        return len(self.aux_names)

    @property
    def compiled(self) -> bool:
        """True when :attr:`step` is a numba dispatcher (runs inside the compiled loop)."""
        return hasattr(type(self).step, "py_func") or hasattr(self.step, "py_func")

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"


def _plain_number(v: Any) -> bool:
    """A real number or a flat sequence of them (booleans are not gains)."""
    if isinstance(v, list | tuple | np.ndarray):
        return all(_plain_number(x) and not isinstance(x, list | tuple | np.ndarray)
                   for x in v)
    if type(v) is float or type(v) is int:  # the common case, without the ABC check
        return True
    return isinstance(v, numbers.Real) and not isinstance(v, bool | np.bool_)


_REGISTRY: dict[str, type[Controller]] = {}


def register_controller(cls: type[Controller]) -> type[Controller]:
    """Class decorator: register a controller under its config's ``type`` default."""
    name = cls.config_cls.model_fields["type"].default
    if not isinstance(name, str) or not name:
        raise TypeError(f"{cls.__name__}.config_cls needs a default `type` name")
    _REGISTRY[name] = cls
    return cls


def known_controllers() -> list[str]:
    """Registered controller type names, sorted."""
    _load_builtin()
    return sorted(_REGISTRY)


def controller_class(name: str) -> type[Controller]:
    """The registered class of controller type ``name`` (lists the known ones if unknown)."""
    _load_builtin()
    if name not in _REGISTRY:
        raise UnknownNameError(f"unknown controller type {name!r}; known controller types: "
                               f"{', '.join(sorted(_REGISTRY))}")
    return _REGISTRY[name]


def validate_controller_config(data: Any, source: str = "controller") -> ControllerConfig:
    """Validate a controller section (dict with ``type``) against its registered config."""
    from ..model.loading import format_validation_error

    if isinstance(data, ControllerConfig):
        return data
    if not isinstance(data, dict) or "type" not in data:
        raise ConfigError(f"{source}: expected a mapping with a `type` field; known controller "
                          f"types: {', '.join(known_controllers())}")
    cls = controller_class(str(data["type"]))
    try:
        return cls.config_cls.model_validate(data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, source)) from None


def build_controller(config: ControllerConfig | dict[str, Any], robot: Robot) -> Controller:
    """Build the registered controller of ``config['type']`` for ``robot``."""
    cfg = validate_controller_config(config)
    return controller_class(cfg.type)(cfg, robot)


_LOADED: list[bool] = []  # the built-in modules are imported once


def _load_builtin() -> None:
    """Import the built-in controller modules (they register themselves)."""
    if _LOADED:
        return
    import importlib
    import pkgutil

    from .. import control

    for info in pkgutil.iter_modules(control.__path__):
        if not info.name.startswith("_") and info.name != "base":
            importlib.import_module(f"{control.__name__}.{info.name}")
    _LOADED.append(True)
