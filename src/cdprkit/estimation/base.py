"""The estimator interface: typed config -> parameters + explicit state + compiled step.

An estimator sits between the sensors and the controller. It has the same four parts as a
controller (:mod:`cdprkit.control.base`):

1. a **config**: a pydantic model (``extra="forbid"``) with a ``kind`` field, registered under
   that name with :func:`register_estimator` (scenario ``estimator: {kind: alpha_beta, ...}``;
   ``kind: none``, the default, runs no estimator);
2. a **parameter vector** ``params`` (P,) float64, fixed during a run, with a name per entry
   (:attr:`Estimator.param_names`);
3. an explicit **state vector** ``state`` (S,) from :meth:`Estimator.initial_state`, which
   receives the first *measured* sample (never the noise-free truth);
4. a **step function** with the controller's numba signature::

       step(t, dt, meas, cmd, params, state, rob, ws, out) -> None

   ``meas`` the raw measurement (layout :data:`cdprkit.layouts.MEAS`; a field the sensors do
   not provide reads NaN), ``cmd`` the command held over the previous period (``cmd[:m]``, its
   meaning the controller's :class:`~cdprkit.layouts.CommandKind`), ``rob`` the controller's
   packed robot model, ``ws`` scratch of :attr:`Estimator.workspace_size`. The step writes
   ``out``, a measurement-layout vector the controller then reads: the raw fields it passes
   through and the fields it estimates (at least ``pose`` and ``pose_rate``). The loop
   records ``out``'s pose as ``<dof>_hat`` and its pose rate as ``v_<dof>_hat`` and stops the
   run when they are not finite, e.g. after a covariance lost positive-definiteness.

Status hook and aux columns: an estimator whose state ends with the
:data:`cdprkit.layouts.EST_AUX` block (status, NIS, innovation norm) sets
:attr:`Estimator.aux_names` to the names of the last entries of its state the loop records
(one column each, after the estimate: ``nis``, ``innovation_norm``), and implements
:meth:`Estimator.failure`, which the loop calls when the estimate stops being finite: it
gives the stop reason (e.g. :attr:`~cdprkit.layouts.StopReason.COVARIANCE_NOT_PD`) and the
text of the run's ``termination.message``.

An estimator declares the measurement fields it ``needs`` (refused, naming them, when the
scenario's sensors do not provide them) and those it ``provides`` to the controller.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, ClassVar

import numpy as np
from pydantic import BaseModel, ConfigDict, ValidationError

from ..errors import ConfigError, UnknownNameError
from ..layouts import MEAS_FIELDS, StopReason
from ..model.robot import Robot


class EstimatorConfig(BaseModel):
    """Base of every estimator config: a ``kind`` name and the estimator's own fields."""

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    kind: str


class Estimator:
    """An estimator built for one robot: params, state layout, step function.

    Subclasses set ``config_cls``, ``step`` (a ``staticmethod`` holding a numba ``@njit``
    function, or a plain Python function), ``needs`` and ``provides``, and implement
    :meth:`build_params` and :meth:`initial_state`.

    Attributes
    ----------
    config : EstimatorConfig
    robot : Robot
        The robot the estimator was built for (the controller's nominal model).
    params : ndarray (P,)
    param_names : tuple of str
        One name per entry of ``params``.
    n_state, workspace_size : int
    needs : tuple of str
        Measurement fields (:data:`~cdprkit.layouts.MEAS_FIELDS`) the step reads.
    provides : tuple of str
        Measurement fields the step writes into ``out`` from its estimate.
    """

    config_cls: ClassVar[type[EstimatorConfig]] = EstimatorConfig
    step: ClassVar[Callable[..., None]]
    needs: tuple[str, ...] = ("pose",)
    provides: tuple[str, ...] = ("pose", "pose_rate", "twist")
    #: recorded signals: the last ``len(aux_names)`` entries of the state, one column each
    aux_names: tuple[str, ...] = ()

    def __init__(self, config: EstimatorConfig | dict[str, Any], robot: Robot) -> None:
        if isinstance(config, dict):
            config = validate_estimator_config(config)
        self.config = config
        self.robot = robot
        self.n_state = 0
        self.workspace_size = 1
        self.param_names: tuple[str, ...] = ()
        self.params = np.ascontiguousarray(self.build_params(), dtype=np.float64)
        if self.param_names and len(self.param_names) != self.params.shape[0]:
            raise TypeError(f"{type(self).__name__}: {len(self.param_names)} parameter names "
                            f"for {self.params.shape[0]} parameters")
        for f in (*self.needs, *self.provides):
            if f not in MEAS_FIELDS:
                raise TypeError(f"{type(self).__name__}: unknown measurement field {f!r}")

    def build_params(self) -> np.ndarray:
        """Fill ``params``; may set ``n_state``, ``workspace_size`` and ``param_names``."""
        return np.zeros(1)

    def initial_state(self, meas: np.ndarray, ref: np.ndarray) -> np.ndarray:
        """A fresh state (S,) from the first measured sample ``meas`` and the reference."""
        return np.zeros(max(self.n_state, 1))

    def failure(self, state: np.ndarray) -> tuple[StopReason, str] | None:
        """Why the estimate in ``state`` stopped being finite: ``(stop reason, text)``, or
        None when the estimator cannot tell (the run then stops with ``BAD_ESTIMATE``)."""
        return None

    @property
    def compiled(self) -> bool:
        """True when :attr:`step` is a numba dispatcher (runs inside the compiled loop)."""
        return hasattr(self.step, "py_func")

    def __repr__(self) -> str:
        return f"{type(self).__name__}({self.config!r})"


_REGISTRY: dict[str, type[Estimator]] = {}


def register_estimator(cls: type[Estimator]) -> type[Estimator]:
    """Class decorator: register an estimator under its config's ``kind`` default."""
    name = cls.config_cls.model_fields["kind"].default
    if not isinstance(name, str) or not name:
        raise TypeError(f"{cls.__name__}.config_cls needs a default `kind` name")
    _REGISTRY[name] = cls
    return cls


def known_estimators() -> list[str]:
    """Registered estimator kinds, sorted (``none`` runs no estimator)."""
    _load_builtin()
    return sorted(["none", *_REGISTRY])


def estimator_class(name: str) -> type[Estimator]:
    """The registered class of estimator kind ``name`` (lists the known ones if unknown)."""
    _load_builtin()
    if name not in _REGISTRY:
        raise UnknownNameError(f"unknown estimator kind {name!r}; known estimator kinds: "
                               f"{', '.join(known_estimators())}")
    return _REGISTRY[name]


def validate_estimator_config(data: Any, source: str = "estimator") -> EstimatorConfig | None:
    """Validate an ``estimator`` section; ``None`` for ``kind: none``."""
    from ..model.loading import format_validation_error

    if isinstance(data, EstimatorConfig):
        return data
    if data is None:
        return None
    if not isinstance(data, dict) or "kind" not in data:
        raise ConfigError(f"{source}: expected a mapping with a `kind` field; known estimator "
                          f"kinds: {', '.join(known_estimators())}")
    if data["kind"] == "none":
        if len(data) > 1:
            raise ConfigError(f"{source}: kind none takes no other fields, got "
                              f"{', '.join(sorted(k for k in data if k != 'kind'))}")
        return None
    cls = estimator_class(str(data["kind"]))
    try:
        return cls.config_cls.model_validate(data)
    except ValidationError as e:
        raise ConfigError(format_validation_error(e, source)) from None


def build_estimator(config: EstimatorConfig | dict[str, Any] | None,
                    robot: Robot) -> Estimator | None:
    """Build the registered estimator of ``config['kind']`` for ``robot`` (None for none)."""
    cfg = validate_estimator_config(config)
    if cfg is None:
        return None
    return estimator_class(cfg.kind)(cfg, robot)


_LOADED: list[bool] = []  # the built-in modules are imported once


def _load_builtin() -> None:
    """Import the built-in estimator modules (they register themselves)."""
    if _LOADED:
        return
    import importlib
    import pkgutil

    from .. import estimation

    for info in pkgutil.iter_modules(estimation.__path__):
        if not info.name.startswith("_") and info.name != "base":
            importlib.import_module(f"{estimation.__name__}.{info.name}")
    _LOADED.append(True)
