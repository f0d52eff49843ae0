"""Plant families: what the closed loop needs from a kind of robot, as a descriptor.

The simulator's loop (:mod:`cdprkit.sim._loop`) reaches the plant only through five compiled
functions, so a robot that is not driven by cables brings its own packed layout and plant
kernels, and :func:`cdprkit.sim._loop.family_loops` compiles the *same* loop source with them
(inlined, disk-cached, one loop per family; the controller and estimator stay function
pointers). The kernels' signatures (all arrays float64, C-contiguous)::

    setup(rob, pc, pws) -> None
        once per run (chunk): run constants into the plant scratch ``pws``.
    measure(x, cmd, wext, rob, pc, pws, iws, mt, status) -> int
        the true signals of state ``x`` under the held command into ``mt`` (layout
        :data:`cdprkit.layouts.MEAS`, ``m`` = number of actuators); returns 0 or a stop reason
        (a shared one, e.g. a cable of zero length, or one of the family's own codes from
        :data:`~cdprkit.layouts.FAMILY_STOPS` on, listed in :attr:`PlantFamily.stops`), and on
        a stop may write ``status[stop_detail]`` / ``status[stop_value]`` for its message.
    react(x, out, wext, rob, pc, pws, iws, status) -> None
        the plant at ``x_k`` under the new command ``out`` (forces, flags into ``pws``) and
        the family's event counts into ``status``.
    record(r, b, out, mt, rob, pws) -> int
        the family's columns of record row ``r`` from column ``b``; returns the next column.
    advance(x, h, nsub, method, out, wext, rob, pc, pws, iws) -> None
        integrate ``nsub`` steps of ``h`` seconds under the held command.

The Python side of a family (:attr:`PlantFamily.prepare`) turns a scenario into the arrays of
those kernels: the initial state, the plant configuration, the packed robot of the plant and
of the controller's model, the command held before ``t = 0``, the sub-steps per period.

A robot of another family gives :func:`cdprkit.sim.prepare` the attributes it reads of every
robot: ``name``, ``family`` (the registered name), ``n_dof``, ``n_cables`` (its number of
actuators ``m``), ``dof_names``, ``cable_names`` (actuator names), ``motion`` (a
:class:`~cdprkit.model.spec.Motion`: pose layout and DOF names), ``lower``, ``upper``,
``home_pose`` (n,) and ``encoder_ticks`` (m,); the measurement layout is
:data:`cdprkit.layouts.MEAS` with ``m`` actuators (``lengths``/``speeds`` the actuator
positions and rates, ``tensions`` the actuator forces, for a linkage). Register the family with
:func:`register_family` (its descriptor is imported on first use).
"""

from __future__ import annotations

import importlib
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import UnknownNameError
from ..layouts import (
    ST_SLACK_ONSETS,
    ST_SLACK_STEPS,
    ST_TMAX_STEPS,
    ST_TMIN_STEPS,
    STOP_REASONS,
)

#: the cable robots' event counts: name -> status slot
CABLE_EVENTS: tuple[tuple[str, int], ...] = (
    ("slack_events", ST_SLACK_ONSETS), ("slack_cable_steps", ST_SLACK_STEPS),
    ("above_t_max_steps", ST_TMAX_STEPS), ("below_t_min_steps", ST_TMIN_STEPS))


@dataclass(frozen=True)
class FamilyStop:
    """One row of a family's reason table: a stop code its ``measure`` kernel reports.

    Attributes
    ----------
    name : str
        The reason (``run.termination["reason"]``), e.g. ``"end of stroke"``.
    describe : callable(robot, detail, value) -> str
        The message (without the time) from ``status[stop_detail]`` (int) and
        ``status[stop_value]`` (float), naming the actuator or the condition.
    """

    name: str
    describe: Callable[[Any, int, float], str]


@dataclass(frozen=True)
class PlantSetup:
    """The arrays :attr:`PlantFamily.prepare` produces for one run.

    Attributes
    ----------
    x0 : (S,) initial plant state.
    pc : (C,) plant configuration.
    rob_p, rob_c : packed robot of the plant and of the controller's model.
    cmd0 : (m,) the command held before ``t = 0`` (what the first measurement sees).
    nsub : sub-steps per control period.
    ws_size : length of the plant scratch ``pws``.
    iws_size : length of the integrator scratch ``iws``.
    """

    x0: np.ndarray
    pc: np.ndarray
    rob_p: np.ndarray
    rob_c: np.ndarray
    cmd0: np.ndarray
    nsub: int
    ws_size: int
    iws_size: int


@dataclass(frozen=True)
class PlantFamily:
    """The descriptor of a plant family (see the module docstring for the kernels).

    Attributes
    ----------
    name : str
        Family name (``robot.family``; ``"cable"`` for cable robots).
    setup, measure, react, record, advance : numba dispatchers (``inline="always"``).
    record_columns : callable(dof_names, actuator_names) -> list of str
        Names of the columns :attr:`record` writes, in order.
    prepare : callable(robot, scenario, q0, nu0, kind, dt) -> PlantSetup
        The Python side of a run (validation of the plant sections included).
    stops : mapping code -> FamilyStop
        The family's reason table: the codes (from :data:`~cdprkit.layouts.FAMILY_STOPS`
        on) its ``measure`` reports, with their names and messages.
    events : tuple of (name, status slot)
        The event counts of ``run.events`` (what ``react`` counts), by name.
    """

    name: str
    setup: Any
    measure: Any
    react: Any
    record: Any
    advance: Any
    record_columns: Callable[[tuple[str, ...], tuple[str, ...]], list[str]]
    prepare: Callable[..., PlantSetup]
    stops: Mapping[int, FamilyStop] = field(default_factory=dict)
    events: tuple[tuple[str, int], ...] = CABLE_EVENTS

    def stop_reason(self, code: int) -> str:
        """The name of stop ``code`` (the loop's shared reasons or the family's table)."""
        row = self.stops.get(int(code))
        if row is not None:
            return row.name
        if 0 <= code < len(STOP_REASONS):
            return STOP_REASONS[code]
        return f"stop code {int(code)} (not in the {self.name} family's reason table)"

    def stop_message(self, robot: Any, code: int, detail: int, value: float) -> str:
        """The stop's message: the family's (naming the actuator or condition) or the
        reason's name."""
        row = self.stops.get(int(code))
        return self.stop_reason(code) if row is None else row.describe(robot, int(detail),
                                                                        float(value))

    def event_counts(self, status: np.ndarray) -> dict[str, int]:
        """``run.events`` from a run's status vector."""
        return {name: int(status[slot]) for name, slot in self.events}


#: families by name -> "module:attribute" of their descriptor (imported on first use)
_FAMILIES: dict[str, str] = {"cable": "cdprkit.dynamics.cable_family:CABLE",
                             "p2us3": "cdprkit.dynamics.linkage_family:LINKAGE"}


def register_family(name: str, where: str) -> None:
    """Register the descriptor of family ``name`` at ``"package.module:ATTRIBUTE"``."""
    _FAMILIES[name] = where


def plant_family(name: str) -> PlantFamily:
    """The descriptor of family ``name`` (a robot's ``family``; cable robots: ``"cable"``)."""
    where = _FAMILIES.get(name)
    if where is None:
        raise UnknownNameError(f"unknown plant family {name!r}; known families: "
                               f"{', '.join(sorted(_FAMILIES))}")
    module, _, attr = where.partition(":")
    fam = getattr(importlib.import_module(module), attr)
    if not isinstance(fam, PlantFamily):
        raise TypeError(f"{where} is not a PlantFamily")
    return fam


def robot_family(robot: Any) -> PlantFamily:
    """The plant family of ``robot`` (its ``family`` attribute; cable robots have none)."""
    return plant_family(getattr(robot, "family", "cable"))
