"""``simulate``: the closed loop plant <-> sensors <-> controller <-> reference -> :class:`Run`.

The loop body is compiled (:mod:`cdprkit.sim._loop`) once and cached on disk; it calls the
controller's numba step function through a function pointer, so a new process or a new
controller type costs no loop compilation (a step that does not compile to the standard
signature falls back to a loop specialised on it); a controller whose ``step`` is a plain
Python callable runs on a Python loop that calls the same compiled plant, sensor and
recording kernels, so it gives the same run. Runs advance in chunks so that a caller can
stream rows to disk (``on_chunk``) and show progress; an interrupt (Ctrl-C) lands between
chunks of the compiled loop, the finished chunks have reached ``on_chunk``, and then
KeyboardInterrupt propagates (or, with ``on_interrupt="return"``, the partial run comes back
with reason ``interrupted``).
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..control.base import build_controller, meas_size
from ..control.python_object import build_python_controller, python_object_name
from ..dynamics import _kernels as DK
from ..dynamics.family import PlantSetup, robot_family
from ..dynamics.integrators import SOLVE_IVP, method_code, step_solve_ivp
from ..dynamics.underactuated import noise_tones
from ..errors import CdprError, ConfigError, SimulationError
from ..estimation.base import build_estimator
from ..layouts import (
    MEAS_FIELDS,
    NOISE_TONES,
    SC_DELAY,
    SENSOR,
    ST_K_STOP,
    ST_REASON,
    ST_ROWS,
    ST_STOP_DETAIL,
    ST_STOP_VALUE,
    STATUS_SIZE,
    CommandKind,
)
from ..model import Robot, load_robot
from . import _loop as L
from .run import Run, column_names, estimate_columns, record_groups, select_record
from .scenario import Scenario, reference_times, scenario_from_dict


@dataclass
class Prepared:
    """Everything a run needs, as arrays (one variant)."""

    scenario: Scenario
    robot: Robot
    controller: Any
    dt: float
    K: int
    nsub: int
    method: int
    x0: np.ndarray
    cstate0: np.ndarray
    params: np.ndarray
    rob_p: np.ndarray
    rob_c: np.ndarray
    pc: np.ndarray
    sc: np.ndarray
    refs: np.ndarray
    wext: np.ndarray
    bounds: np.ndarray
    seed: int
    columns: list[str]
    cmd0: np.ndarray  # (m,) the command held before t = 0 (the plant family's prepare)
    estimator: Any = None  # None: the controller reads the sensors
    eparams: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(1))
    estate0: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(1))
    meas0: np.ndarray | None = None  # what the controller read at k = 0 (its initial state)
    raw_meas0: np.ndarray | None = None  # what the sensors delivered at k = 0
    family: Any = None  # the plant family (cdprkit.dynamics.family.PlantFamily)
    pws_size: int = 0
    iws_size: int = 0
    #: the recorded columns (``columns``) as indices into the full record row
    #: (``all_columns``); empty: every column (the default of ``record``)
    record_map: np.ndarray = dataclasses.field(
        default_factory=lambda: np.zeros(0, dtype=np.int64))
    all_columns: list[str] | None = None  # the full record row's names (None: ``columns``)
    #: (S,) state disturbance ``tau_d`` added as ``dt tau_d`` per period, or (0,) for none
    xdist: np.ndarray = dataclasses.field(default_factory=lambda: np.zeros(0))

    def param_paths(self) -> list[str]:
        """The names :meth:`with_params` accepts: ``controller.<field>`` for every numeric
        field of the controller's config, ``controller.<field>_<dof or cable>`` for one entry
        of a per-axis / per-cable gain, and the same under ``estimator.``."""
        out = _config_paths("controller", self.controller, self.robot)
        if self.estimator is not None:
            out += _config_paths("estimator", self.estimator, self.robot)
        return out

    def with_params(self, values: dict[str, Any] | None = None, /,
                    **controller_fields: Any) -> Prepared:
        """A variant of this run with other controller / estimator parameters, sharing the
        preparation (robot, reference, disturbance, bounds, initial state: nothing is
        recomputed but the controller and estimator), as for tuning and the GUI.

        Parameters
        ----------
        values : dict, optional
            ``{"controller.kp": 400.0, "controller.kd_y": 30.0, "estimator.alpha": 0.3}``:
            dotted names from :meth:`param_paths`; a whole gain takes a number or a list.
        **controller_fields
            Shorthand for ``controller.<name>`` (``p.with_params(kp=400.0, kd_x=30.0)``).

        Returns
        -------
        Prepared
            Equal to ``prepare(scenario with those fields changed)`` (a bad value raises
            :class:`~cdprkit.errors.ConfigError` naming it). When every changed controller
            field is one of its ``plain_gains``, only the parameter vector is copied and the
            changed values checked (:meth:`cdprkit.control.base.Controller.with_gains`);
            otherwise the changed config is validated and the controller built again, so
            derived parameters (tracking times, flags) stay consistent.
        """
        updates = dict(values or {})
        updates.update({f"controller.{k}": v for k, v in controller_fields.items()})
        if self.meas0 is None:
            raise SimulationError("with_params needs a Prepared from prepare()")
        groups: dict[str, dict[str, Any]] = {"controller": {}, "estimator": {}}
        for key, value in updates.items():
            section, _, name = key.partition(".")
            if section not in groups or not name or (section == "estimator"
                                                     and self.estimator is None):
                raise ConfigError(f"unknown parameter {key!r}; parameters: "
                                  f"{', '.join(self.param_paths())}")
            groups[section][name] = value
        sc = self.scenario
        ctrl, est = self.controller, self.estimator
        if groups["controller"]:
            cfg = _updated(ctrl, groups["controller"], self.robot, "controller",
                           self.param_paths)
            old = ctrl.config.model_dump()
            fast = getattr(ctrl, "with_gains", None)
            fast = fast({k: v for k, v in cfg.items() if v != old.get(k)}) if fast else None
            if fast is not None:
                ctrl = fast
            else:
                ctrl = build_controller(cfg, self.robot)
                hook = getattr(ctrl, "for_plant", None)
                if callable(hook):
                    hook(sc.plant.model)
            if (ctrl.params.shape != self.params.shape or ctrl.n_state != self.controller.n_state
                    or tuple(ctrl.aux_names) != tuple(self.controller.aux_names)
                    or int(ctrl.kind) != int(self.controller.kind)):
                raise ConfigError("these controller parameters change the controller's "
                                  "structure (command kind, state or outputs): prepare the "
                                  "changed scenario instead")
            sc = sc.model_copy(update={"controller": cfg})
        eparams, estate0 = self.eparams, self.estate0
        if groups["estimator"]:
            ecfg = _updated(est, groups["estimator"], self.robot, "estimator",
                            self.param_paths)
            est = build_estimator(ecfg, self.robot)
            eparams = np.ascontiguousarray(est.params, dtype=np.float64)
            sc = sc.model_copy(update={"estimator": ecfg})
        meas0 = self.meas0
        if est is not None and groups["estimator"]:
            raw = self.raw_meas0
            estate0 = np.ascontiguousarray(est.initial_state(raw, self.refs[0]), dtype=float)
            seen = np.zeros_like(raw)
            est.step(0.0, self.dt, raw, np.concatenate([self.cmd0, np.zeros(
                len(ctrl.aux_names))]), eparams, estate0.copy(), self.rob_c,
                np.zeros(max(int(est.workspace_size), 1)), seen)
            meas0 = seen
        cstate0 = np.ascontiguousarray(ctrl.initial_state(meas0, self.refs[0]), dtype=float)
        new = copy.copy(self)  # dataclasses.replace without re-running __init__
        new.scenario, new.controller, new.cstate0 = sc, ctrl, cstate0
        new.params = np.ascontiguousarray(ctrl.params, dtype=np.float64)
        new.estimator, new.eparams, new.estate0, new.meas0 = est, eparams, estate0, meas0
        return new

    def with_params_many(self, names: Sequence[str], values: np.ndarray
                         ) -> list[Prepared | CdprError]:
        """``[self.with_params({k: float(v) for k, v in zip(names, row)}) for row in
        values]``, with the error a row raises in its place, built for a whole population at
        once (tuning).

        Parameters
        ----------
        names : sequence of str
            Dotted names from :meth:`param_paths`.
        values : ndarray (N, len(names))
            One row of values per variant.

        Returns
        -------
        list of Prepared or CdprError
            Equal to the :meth:`with_params` calls (the tests compare them). When every name
            is a controller plain gain (``controller.kp``, ``controller.kp_x``; see
            :meth:`cdprkit.control.base.Controller.with_gains`), the names are resolved and
            the values checked once for all rows (finite, and >= 0 but for limits), the
            parameter vectors written as one matrix and the derived entries recomputed per
            row; only the controller, its config and the scenario are copied per row. Any
            other name, or a row with a refused value, goes through :meth:`with_params`.
        """
        values = np.atleast_2d(np.asarray(values, dtype=float))
        plan = self._gain_plan(list(names))
        rows = range(values.shape[0])
        if plan is None:
            return [self._with_params_or_error(names, values[j]) for j in rows]
        ctrl = self.controller
        dump = ctrl.config.model_dump()
        P = np.repeat(np.ascontiguousarray(ctrl.params, dtype=np.float64)[None],
                      values.shape[0], axis=0)
        ok = np.ones(values.shape[0], dtype=bool)
        for c, (field, entry, idx) in enumerate(plan):
            v = values[:, c]
            ok &= np.isfinite(v)
            if not field.endswith(("_min", "_max")):
                ok &= v >= 0
            P[:, idx if entry is None else idx[entry:entry + 1]] = v[:, None]
        fields = list(dict.fromkeys(f for f, _, _ in plan))
        out: list[Prepared | CdprError] = []
        for j in rows:
            if not ok[j]:
                out.append(self._with_params_or_error(names, values[j]))
                continue
            cfg = {k: (list(v) if isinstance(v, list) else v) for k, v in dump.items()}
            for c, (field, entry, idx) in enumerate(plan):
                x = float(values[j, c])
                if entry is None:
                    cfg[field] = x
                else:
                    cur = cfg[field]
                    vec = list(cur) if isinstance(cur, list) else [cur] * len(idx)
                    vec[entry] = x
                    cfg[field] = vec
            update = {f: (float(cfg[f]) if not isinstance(cfg[f], list)
                          else [float(x) for x in cfg[f]])
                      for f in fields if cfg[f] != dump.get(f)}
            params = P[j]
            if len(update) < len(fields):  # with_gains leaves an unchanged field's entries
                for field, _, idx in plan:
                    if field not in update:
                        params[idx] = ctrl.params[idx]
            new_ctrl = _shallow_copy(ctrl)
            new_ctrl.config = ctrl.config.model_copy(update=update)
            new_ctrl.params = params
            new_ctrl.derive_params(params)
            new = _shallow_copy(self)
            new.scenario = self.scenario.model_copy(update={"controller": cfg})
            new.controller, new.params = new_ctrl, params
            new.cstate0 = np.ascontiguousarray(new_ctrl.initial_state(self.meas0, self.refs[0]),
                                               dtype=float)
            out.append(new)
        return out

    def _with_params_or_error(self, names: Sequence[str], row: np.ndarray
                              ) -> Prepared | CdprError:
        try:
            return self.with_params({k: float(v) for k, v in zip(names, row, strict=True)})
        except CdprError as e:
            return e

    def _gain_plan(self, names: list[str]) -> list[tuple[str, int | None, np.ndarray]] | None:
        """Per name ``(field, entry, indices)``: the controller plain gain it sets, which of
        the field's entries (None: all; a per-axis name) and the field's entries in
        ``params``; None when a name is not a plain gain set the way :meth:`with_params`
        sets it through :meth:`~cdprkit.control.base.Controller.with_gains`."""
        ctrl = self.controller
        gains = getattr(ctrl, "plain_gains", ())
        entries = getattr(ctrl, "_gain_entries", None)
        if self.meas0 is None or not gains or entries is None or not hasattr(ctrl, "config"):
            return None
        fields = set(ctrl.config.model_dump())
        plan: list[tuple[str, int | None, np.ndarray]] = []
        for name in names:
            section, _, key = name.partition(".")
            if section != "controller":
                return None
            if key in fields:
                field, entry = key, None
            else:  # the per-axis name _updated resolves: DOF names first, then cables
                hit = None
                for axes in (self.robot.dof_names, self.robot.cable_names):
                    hit = next(((key[:-len(a) - 1], i, len(axes)) for i, a in enumerate(axes)
                                if key.endswith(f"_{a}") and key[:-len(a) - 1] in fields),
                               None)
                    if hit is not None:
                        cur = ctrl.config.model_dump()[hit[0]]
                        if isinstance(cur, list) and len(cur) != len(axes):
                            hit = None
                            continue
                        break
                if hit is None:
                    return None
                field, entry, size = hit
            if field not in gains:
                return None
            idx = entries(field)
            if idx.size == 0 or (entry is not None and idx.size != size):
                return None
            plan.append((field, entry, idx))
        if len({(f, e) for f, e, _ in plan}) != len(plan):
            return None  # a name given twice: leave it to with_params
        return plan

    @property
    def n_out(self) -> int:
        return self.robot.n_cables + len(self.controller.aux_names)

    @property
    def has_est(self) -> bool:
        return self.estimator is not None


def _shallow_copy(obj: Any) -> Any:
    """``copy.copy(obj)`` of a plain object (a new instance sharing its attribute values),
    without the pickle protocol ``copy.copy`` goes through (a few times faster); objects
    that customise copying or have no ``__dict__`` go through ``copy.copy``."""
    cls = type(obj)
    if (hasattr(cls, "__copy__") or hasattr(cls, "__slots__") or not hasattr(obj, "__dict__")
            or cls.__reduce_ex__ is not object.__reduce_ex__
            or cls.__reduce__ is not object.__reduce__
            or cls.__getstate__ is not object.__getstate__):
        return copy.copy(obj)
    new = object.__new__(cls)
    new.__dict__.update(obj.__dict__)
    return new


def _config_paths(section: str, obj: Any, robot: Robot) -> list[str]:
    """Dotted names of the numeric fields of ``obj.config`` (see :meth:`Prepared.param_paths`)."""
    out: list[str] = []
    cfg = getattr(obj, "config", None)
    if cfg is None or not hasattr(cfg, "model_dump"):  # a Python controller without a config
        return out
    for name, value in cfg.model_dump().items():
        if isinstance(value, bool) or name in ("type", "kind"):
            continue
        if isinstance(value, int | float):
            out.append(f"{section}.{name}")
            axes = (robot.dof_names if f"{name}_{robot.dof_names[0]}" in
                    getattr(obj, "param_names", ()) else robot.cable_names
                    if f"{name}_{robot.cable_names[0]}" in getattr(obj, "param_names", ())
                    else ())
            out += [f"{section}.{name}_{a}" for a in axes]
        elif isinstance(value, list) and value and all(
                isinstance(v, int | float) and not isinstance(v, bool) for v in value):
            out.append(f"{section}.{name}")
            axes = robot.dof_names if len(value) == robot.n_dof else robot.cable_names
            out += [f"{section}.{name}_{a}" for a in axes[:len(value)]]
    return out


def _updated(obj: Any, changes: dict[str, Any], robot: Robot, section: str,
             valid: Callable[[], list[str]]) -> dict[str, Any]:
    """``obj.config`` as a dict with ``changes`` applied (a per-axis name sets one entry;
    ``valid()`` lists the names for an error)."""
    data = obj.config.model_dump()
    fields = set(data)
    for key, value in changes.items():
        if key in fields:
            data[key] = value
            continue
        for axes in (robot.dof_names, robot.cable_names):
            hit = next(((key[:-len(a) - 1], i) for i, a in enumerate(axes)
                        if key.endswith(f"_{a}") and key[:-len(a) - 1] in fields), None)
            if hit is not None:
                base, i = hit
                cur = data[base]
                vec = (list(cur) if isinstance(cur, list)
                       else [cur] * len(axes))
                if len(vec) != len(axes):
                    hit = None
                    continue
                vec[i] = value
                data[base] = vec
                break
        else:
            raise ConfigError(f"unknown parameter {section}.{key!r}; parameters: "
                              f"{', '.join(valid())}")
    return data



def _sensor_vector(sc_cfg: Any, robot: Robot, dt: float) -> np.ndarray:
    """:func:`_make_sensor_vector`, remembered per robot, control period and ``sensors``
    section (a pure function of them; packing it was a tenth of :func:`prepare`); a copy,
    so that every preparation owns its vector."""
    key = ("sensors", id(robot), dt, sc_cfg.model_dump_json())
    return _shared(key, robot, lambda: _make_sensor_vector(sc_cfg, robot, dt)).copy()


def _make_sensor_vector(sc_cfg: Any, robot: Robot, dt: float) -> np.ndarray:
    """The sensor configuration ``sc`` (layout :data:`cdprkit.layouts.SENSOR`).

    Sinusoidal noise (``noise.kind: sinusoids``): the tones of
    :func:`~cdprkit.dynamics.underactuated.noise_tones` for the ``3n + 5m`` channels of the
    measurement vector from ``sensors.seed``, so that channel ``c`` at period ``k`` reads
    ``y (1 + a s[k, c])`` with ``s = sinusoid_noise(K, 3n + 5m, dt, band, NOISE_TONES,
    seed)``.
    """
    nz = sc_cfg.noise
    provided = _provided(sc_cfg)
    n, m = robot.n_dof, robot.n_cables
    nm = meas_size(n, m)
    freq, phase = np.zeros((nm, NOISE_TONES)), np.zeros((nm, NOISE_TONES))
    amp = np.zeros(len(MEAS_FIELDS))
    if nz.kind == "sinusoids":
        freq, phase = noise_tones(nm, tuple(nz.band), NOISE_TONES, sc_cfg.seed)
        on = MEAS_FIELDS if nz.fields is None else tuple(nz.fields)
        amp = np.array([nz.amplitude if f in on else 0.0 for f in MEAS_FIELDS])
    return SENSOR.pack(
        n, m, std=[getattr(nz, f) for f in MEAS_FIELDS],
        quantize=float(sc_cfg.quantize_encoders), delay_steps=float(sc_cfg.delay_steps),
        lengths_from_encoders=float(sc_cfg.lengths_from_encoders),
        withheld=[0.0 if f in provided else 1.0 for f in MEAS_FIELDS], tone_amplitude=amp,
        quantum=2 * np.pi / np.asarray(robot.encoder_ticks, float),
        tone_relative=float(nz.relative), tone_dt=dt, tone_freq=freq, tone_phase=phase)


def _state_disturbance(sc: Scenario, n: int, S: int) -> np.ndarray:
    """``tau_d`` (S,) of ``disturbance: {kind: state, lambda: ...}`` on the plant state
    ``[pose (n), twist (n), ...]`` (zero on the plant's other states), or (0,) for none;
    ``lambda`` one number (seed 001's ``tau_d = lambda 1``) or ``2n`` values."""
    d = sc.disturbance
    if d.kind != "state":
        return np.zeros(0)
    lam = np.atleast_1d(np.asarray(d.lambda_, float))
    if lam.shape[0] not in (1, 2 * n):
        raise ConfigError(f"disturbance.lambda: expected one number or {2 * n} values (pose, "
                          f"then twist), got {lam.shape[0]}")
    out = np.zeros(S)
    out[:2 * n] = lam
    return out


def _provided(sc_cfg: Any) -> tuple[str, ...]:
    """The measurement fields the sensors provide (all by default)."""
    return MEAS_FIELDS if sc_cfg.provide is None else tuple(sc_cfg.provide)


def _check_needs(ctrl: Any, est: Any, provided: tuple[str, ...]) -> None:
    """Refuse a controller or estimator that needs a field nobody provides (naming it)."""
    if est is not None:
        missing = [f for f in est.needs if f not in provided]
        if missing:
            raise ConfigError(
                f"estimator {est.config.kind} needs {', '.join(missing)}, which the sensors "
                f"do not provide (sensors.provide: {', '.join(provided) or 'nothing'})")
        provided = tuple(dict.fromkeys((*provided, *est.provides)))
    needs = getattr(ctrl, "needs", ())
    missing = [f for f in needs if f not in provided]
    if missing:
        who = f"controller {getattr(getattr(ctrl, 'config', None), 'type', type(ctrl).__name__)}"
        raise ConfigError(
            f"{who} needs {', '.join(missing)}, which the scenario does not provide "
            f"(sensors.provide: {', '.join(provided)}"
            f"{'' if est is None else ' with the estimator'}); add them to sensors.provide "
            "or use an estimator that estimates them")


def _reference(sc: Scenario, robot: Robot, times: np.ndarray) -> np.ndarray:
    n = robot.n_dof
    refs = np.zeros((times.shape[0], 3 * n))
    if sc.trajectory is None:
        q = np.asarray(sc.initial.pose if sc.initial.pose is not None else robot.home_pose)
        refs[:, :n] = q
        return refs
    traj = _trajectory(sc, robot)
    pose, vel, acc = traj.evaluate(reference_times(sc, traj, times))
    refs[:, :n], refs[:, n:2 * n], refs[:, 2 * n:] = pose, vel, acc
    return refs


def _trajectory(sc: Scenario, robot: Robot) -> Any:
    from ..trajectory import build_trajectory

    return build_trajectory(sc.trajectory, robot)


#: the arrays :func:`prepare` derives from the scenario alone, shared by every preparation
#: with the same inputs (variants of a batch, repeated runs): the reference (with its bounds
#: check passed), the disturbance, the control times. Entries hold the robot object they
#: were made for (a key holds its ``id``). The arrays are shared: never write to them.
_SHARED: dict[tuple[Any, ...], tuple[Any, ...]] = {}


def _shared(key: tuple[Any, ...], robot: Robot | None, make: Callable[[], Any]) -> Any:
    hit = _SHARED.get(key)
    if hit is not None and hit[0] is robot:
        return hit[1]
    value = make()
    if len(_SHARED) > 128:
        _SHARED.clear()
    _SHARED[key] = (robot, value)
    return value


#: the command kinds' values (``tuple(CommandKind)`` built on every preparation cost microseconds)
_COMMAND_KINDS = frozenset(int(k) for k in CommandKind)


def _plant_setup(fam: Any, robot: Robot, sc: Scenario, q0: np.ndarray, nu0: np.ndarray,
                 kind: int, dt: float) -> Any:
    """``fam.prepare(robot, sc, q0, nu0, kind, dt)``, remembered for cable robots per robot,
    initial state, command kind, control period and the sections it reads (``plant``,
    ``actuator``, ``model_errors``); its arrays copied out, so that every preparation owns
    them. Not remembered when the step check may warn (``plant.stable_step: warn``: the
    warning is given on every preparation) or for other plant families."""
    if fam.name != "cable" or sc.plant.stable_step == "warn":
        return fam.prepare(robot, sc, q0, nu0, kind, dt)
    key = ("plant", id(robot), kind, dt, q0.tobytes(), nu0.tobytes(),
           sc.plant.model_dump_json(), sc.actuator.model_dump_json(),
           sc.model_errors.model_dump_json())
    s = _shared(key, robot, lambda: fam.prepare(robot, sc, q0, nu0, kind, dt))
    return PlantSetup(s.x0.copy(), s.pc.copy(), s.rob_p.copy(), s.rob_c.copy(), s.cmd0.copy(),
                      s.nsub, s.ws_size, s.iws_size)


def _stop_bounds(robot: Robot, margin: float) -> np.ndarray:
    """The divergence limits (2, n): the pose bounds widened by ``margin`` times their span."""
    marg = margin * (robot.upper - robot.lower)
    return np.ascontiguousarray(np.stack([robot.lower - marg, robot.upper + marg]))


def _times(K: int, dt: float) -> np.ndarray:
    return _shared(("times", K, dt), None, lambda: np.arange(K) * dt)


def _checked_reference(sc: Scenario, robot: Robot, times: np.ndarray, dt: float
                       ) -> np.ndarray:
    """The reference (K, 3n) of ``sc`` at ``times``, its poses checked against the robot's
    bounds (:func:`_check_in_bounds`), remembered per (robot, trajectory spec,
    ``trajectory_end``, ``dt``, K); a remembered one repeats :func:`reference_times`'s
    warning, so every call warns alike."""
    if sc.trajectory is None:
        key = ("hold", id(robot), None if sc.initial.pose is None else tuple(sc.initial.pose),
               times.shape[0], dt)
    else:
        import json

        key = ("traj", id(robot), json.dumps(sc.trajectory, sort_keys=True, default=str),
               sc.trajectory_end, times.shape[0], dt)
        hit = _SHARED.get(key)
        if hit is not None and hit[0] is robot:
            traj, refs = hit[1]
            # the same key gave no refusal; a warning (trajectory_end: warn, a duration
            # outlasting the trajectory) is given again, every time
            if (sc.trajectory_end == "warn"
                    and sc.duration > float(traj.duration) + 0.5 / sc.control_rate):
                reference_times(sc, traj, times)
            return refs

    def make() -> Any:
        refs = np.ascontiguousarray(_reference(sc, robot, times))
        n = robot.n_dof
        _check_in_bounds(robot, refs, refs[0, :n], dt, False)
        return refs if sc.trajectory is None else (_trajectory(sc, robot), refs)

    out = _shared(key, robot, make)
    return out if sc.trajectory is None else out[1]


def _shared_wrench(sc: Scenario, n: int, times: np.ndarray) -> np.ndarray:
    """:func:`_wrench`, remembered per disturbance section (except a ``file`` table, read
    every time: the file may change)."""
    d = sc.disturbance
    if d.file is not None:
        return np.ascontiguousarray(_wrench(sc, n, times))
    none = d.wrench is None and d.amplitude is None  # the default: no disturbance
    key = ("wrench", "none" if none else d.model_dump_json(), n, times.shape[0],
           float(times[1] - times[0]) if times.shape[0] > 1 else 0.0)
    return _shared(key, None, lambda: np.ascontiguousarray(_wrench(sc, n, times)))


def _wrench(sc: Scenario, n: int, times: np.ndarray) -> np.ndarray:
    d = sc.disturbance
    w = np.zeros((times.shape[0], n))
    if d.wrench is not None:
        if len(d.wrench) != n:
            raise SimulationError(f"disturbance.wrench needs {n} values, got {len(d.wrench)}")
        on = (times >= d.start) & (times < d.stop)
        w[on] += np.asarray(d.wrench, float)
    if d.amplitude is not None:
        if len(d.amplitude) != n:
            raise SimulationError(f"disturbance.amplitude needs {n} values")
        w += np.sin(2 * np.pi * d.frequency * times)[:, None] * np.asarray(d.amplitude)
    if d.file is not None:
        w += _wrench_table(d.file, n, times)
    return w


def _wrench_table(path: str, n: int, times: np.ndarray) -> np.ndarray:
    """The wrench (K, n) of the CSV ``disturbance.file`` at ``times``: header row, then
    ``t`` (s, strictly increasing) and ``n`` wrench columns per row; linear between rows,
    zero before the first and after the last row."""
    import csv

    where = f"disturbance.file {path}"
    try:
        with open(path, newline="") as fh:
            rows = list(csv.reader(fh))
    except (OSError, UnicodeDecodeError) as e:
        raise SimulationError(f"{where}: cannot read it ({e})") from None
    rows = [r for r in rows if any(c.strip() for c in r)]
    if len(rows) < 2:
        raise SimulationError(f"{where}: needs a header row and at least one row of values")
    try:
        [float(c) for c in rows[0]]
    except ValueError:
        pass  # names: the header
    else:
        raise SimulationError(f"{where}: the first row is numbers, expected a header row "
                              "(t, then one name per wrench component)")
    if len(rows[0]) != n + 1:
        raise SimulationError(f"{where}: needs {n + 1} columns (t and {n} wrench components "
                              f"in the robot's DOF order), the header has {len(rows[0])}")
    table = np.empty((len(rows) - 1, n + 1))
    for i, r in enumerate(rows[1:]):
        if len(r) != n + 1:
            raise SimulationError(f"{where}: row {i + 2} has {len(r)} values, expected {n + 1}")
        try:
            table[i] = [float(c) for c in r]
        except ValueError:
            raise SimulationError(f"{where}: row {i + 2} is not all numbers: {r}") from None
    if not np.all(np.isfinite(table)):
        raise SimulationError(f"{where}: contains non-finite values")
    t = table[:, 0]
    if np.any(np.diff(t) <= 0):
        raise SimulationError(f"{where}: the times (first column) must strictly increase")
    return np.stack([np.interp(times, t, table[:, 1 + a], left=0.0, right=0.0)
                     for a in range(n)], axis=1)


def _check_in_bounds(robot: Robot, refs: np.ndarray, q0: np.ndarray, dt: float,
                     initial_given: bool) -> None:
    """Refuse a reference or an initial pose outside ``[robot.lower, robot.upper]``
    (:class:`~cdprkit.errors.PoseError` naming the component, the time and the bound)."""
    from ..errors import PoseError

    lo, hi = robot.lower, robot.upper
    if refs.shape[0] == 0 and all(  # the initial pose alone, inside: in plain floats
            math.isfinite(v) and v - h <= 1e-12 and low - v <= 1e-12
            for v, low, h in zip(q0.tolist(), lo.tolist(), hi.tolist(), strict=True)):
        return  # (the checks below on the same numbers: e0 <= 1e-12, no reference rows)
    n = robot.n_dof
    npos = robot.motion.n_position

    def excess(q: np.ndarray) -> np.ndarray:
        return np.maximum(q - hi, lo - q)

    def what(j: int, v: float) -> str:
        unit = "m" if j < npos else "rad"
        side = (f"above the upper bound {hi[j]:.6g}" if v > hi[j]
                else f"below the lower bound {lo[j]:.6g}")
        return f"{robot.dof_names[j]} = {v:.6g} {unit} is {side} {unit}"

    if not np.all(np.isfinite(q0)):
        raise PoseError(f"initial.pose must be finite, got {q0.tolist()}")
    e0 = excess(q0)
    if initial_given and np.any(e0 > 1e-12):
        j = int(np.argmax(e0))
        raise PoseError(f"initial.pose lies outside the bounds of robot {robot.name!r}: "
                        f"{what(j, float(q0[j]))}; check them with `cdpr show {robot.name}`")
    q = refs[:, :n]
    if not np.all(np.isfinite(q)):
        raise PoseError("the reference trajectory has non-finite poses")
    e = excess(q)
    if np.any(e > 1e-12):
        k, j = np.unravel_index(int(np.argmax(e)), e.shape)
        nbad = int(np.any(e > 1e-12, axis=1).sum())
        raise PoseError(f"the reference leaves the bounds of robot {robot.name!r}: at "
                        f"t = {k * dt:.4g} s, {what(int(j), float(q[k, j]))} ({nbad} of "
                        f"{q.shape[0]} control periods outside); move the centre, shrink the "
                        f"path or check the bounds with `cdpr show {robot.name}`")


_ROBOTS: dict[tuple[str, int, int], Robot] = {}
_LIBRARY: dict[str, str] = {}  # library robot name -> its file (absolute path)


@functools.lru_cache(maxsize=64)
def _columns(dof: tuple[str, ...], cables: tuple[str, ...], aux: tuple[str, ...],
             family_columns: Callable[..., list[str]]) -> tuple[str, ...]:
    """:func:`~cdprkit.sim.run.column_names`, remembered (a pure function of its arguments;
    building the names cost more than a tenth of :func:`prepare`)."""
    return tuple(column_names(dof, cables, aux, family_columns))


def _robot(name: str) -> Robot:
    """``load_robot(name)``, remembered per file and modification time (robots are immutable;
    reading and validating the YAML file was 70 % of :func:`prepare`). Strings and
    ``os.stat`` throughout (``pathlib`` objects cost more than the rest of the lookup)."""
    from ..model.loading import library_path

    s = str(name)
    is_path = s.endswith((".yaml", ".yml")) or "/" in s or os.path.isfile(s)
    try:
        if is_path:
            path = os.path.abspath(s)
        else:  # a library name: its file stays where it is
            path = _LIBRARY.get(s)
            if path is None:
                path = _LIBRARY.setdefault(s, os.path.abspath(library_path(s)))
        st = os.stat(path)
    except (OSError, CdprError):
        return load_robot(name)  # its own error
    key = (path, st.st_mtime_ns, st.st_size)
    robot = _ROBOTS.get(key)
    if robot is None:
        if len(_ROBOTS) > 64:
            _ROBOTS.clear()
        robot = _ROBOTS[key] = load_robot(name)
    return robot


def prepare(scenario: Scenario | dict[str, Any], robot: Robot | None = None,
            controller: Any = None, *, allow_python: bool = False) -> Prepared:
    """Resolve a scenario into arrays (robot, controller, reference, initial state, ...).

    ``allow_python``: a scenario whose controller is ``type: python`` (code named in the file,
    :mod:`cdprkit.control.python_object`) is refused unless this is true: importing code named
    in a file is an explicit act.
    """
    sc = scenario if isinstance(scenario, Scenario) else scenario_from_dict(scenario)
    robot = robot if robot is not None else _robot(sc.robot)
    if controller is not None:
        ctrl = controller
    elif python_object_name(sc.controller) is not None:
        ctrl = build_python_controller(sc.controller, robot, allow=allow_python)
    else:
        ctrl = build_controller(sc.controller, robot)
    hook = getattr(ctrl, "for_plant", None)  # Python controllers need not have it
    if callable(hook):
        hook(sc.plant.model)
    n, m = robot.n_dof, robot.n_cables
    est = build_estimator(sc.estimator, robot)
    _check_needs(ctrl, est, _provided(sc.sensors))
    dt = 1.0 / sc.control_rate
    K = _periods(sc, n, m, len(ctrl.aux_names) + (
        0 if est is None else 2 * n + len(getattr(est, "aux_names", ()))))
    times = _times(K, dt)
    if sc.initial.pose is not None:  # checked before the reference, as it always was
        q0 = np.asarray(sc.initial.pose, float)
        if q0.shape != (n,):
            raise SimulationError(f"initial.pose needs {n} values "
                                  f"({', '.join(robot.dof_names)})")
        _check_in_bounds(robot, np.zeros((0, 3 * n)), q0, dt, True)
    refs = _checked_reference(sc, robot, times, dt)  # (the reference's bounds checked)
    if sc.initial.pose is None:
        q0 = refs[0, :n]
    if sc.initial.twist is not None:
        nu0 = np.asarray(sc.initial.twist, float)
        if nu0.shape != (n,):
            raise SimulationError(f"initial.twist needs {n} values")
    else:
        nu0, _ = np.zeros(n), None
        nud = np.zeros(n)
        DK.twist_acc_from_pose_into(robot.motion.code, q0, refs[0, n:2 * n].copy(),
                                    np.zeros(n), nu0, nud)
    kind = int(ctrl.kind)
    if kind not in _COMMAND_KINDS:
        raise SimulationError(f"controller kind {ctrl.kind!r} is not a command kind; use "
                              "cdprkit.control.CommandKind ("
                              f"{', '.join(k.name for k in CommandKind)})")
    fam = robot_family(robot)
    plant = _plant_setup(fam, robot, sc, q0, nu0, kind, dt)
    scv = _sensor_vector(sc.sensors, robot, dt)
    bounds = _shared(("bounds", id(robot), sc.stop.bounds_margin), robot,
                     lambda: _stop_bounds(robot, sc.stop.bounds_margin)).copy()
    wext = _shared_wrench(sc, n, times)
    x0, pc, rob_p, rob_c, cmd0 = plant.x0, plant.pc, plant.rob_p, plant.rob_c, plant.cmd0
    # initial states from the first *measured* sample (what the sensors deliver at k = 0:
    # the loop's first measurement draws the same noise from the same seed)
    mt = np.zeros(meas_size(n, m))
    pws = np.zeros(plant.ws_size)
    fam.setup(rob_p, pc, pws)
    fam.measure(x0, cmd0, wext[0], rob_p, pc, pws, np.zeros(plant.iws_size), mt,
                np.zeros(STATUS_SIZE + m))
    meas0 = np.zeros_like(mt)
    L.sense(0, mt, scv, rob_c, np.array([_seed_word(sc.sensors.seed)], dtype=np.uint64),
            np.zeros((int(scv[SC_DELAY]) + 1, mt.shape[0])), meas0)
    cols = list(_columns(robot.dof_names, robot.cable_names, tuple(ctrl.aux_names),
                         fam.record_columns))
    raw_meas0 = meas0
    eparams, estate0 = np.zeros(1), np.zeros(1)
    if est is not None:
        eparams = np.ascontiguousarray(est.params, dtype=np.float64)
        estate0 = np.ascontiguousarray(est.initial_state(meas0, refs[0]), dtype=np.float64)
        seen = np.zeros_like(meas0)  # the estimate the controller sees at k = 0
        est.step(0.0, dt, meas0, np.concatenate([cmd0, np.zeros(len(ctrl.aux_names))]),
                 eparams, estate0.copy(), rob_c, np.zeros(max(int(est.workspace_size), 1)),
                 seen)
        meas0 = seen
        cols += estimate_columns(robot.dof_names) + list(getattr(est, "aux_names", ()))
    kept, idx = ((cols, []) if sc.record is None else  # the default: every column
                 select_record(sc.record, cols, record_groups(robot.dof_names,
                                                              robot.cable_names, cols)))
    cstate0 = np.ascontiguousarray(ctrl.initial_state(meas0, refs[0]), dtype=np.float64)
    return Prepared(sc, robot, ctrl, dt, K, plant.nsub, method_code(sc.plant.integrator), x0,
                    cstate0, np.ascontiguousarray(ctrl.params, dtype=np.float64), rob_p, rob_c,
                    pc, scv, refs, wext, bounds, sc.sensors.seed, kept, cmd0, est, eparams,
                    estate0, meas0, raw_meas0, fam, plant.ws_size, plant.iws_size,
                    np.asarray(idx, dtype=np.int64), cols,
                    _state_disturbance(sc, n, x0.shape[0]))



#: the most memory a run's arrays may take (reference, disturbance, delay buffer and the
#: recorded rows ``run.data``, which stay in memory even when streamed to disk)
MAX_PREPARED_BYTES = 8 << 30


def _periods(sc: Scenario, n: int, m: int, n_aux: int) -> int:
    """Control periods ``K = round(duration * rate) + 1`` of a scenario, refused (naming the
    fields) when the reference, disturbance and delay arrays and the recorded rows (``1 + 4n +
    8m + n_aux`` columns) would not fit in :data:`MAX_PREPARED_BYTES`."""
    periods = sc.duration * sc.control_rate
    if not math.isfinite(periods):
        raise SimulationError(f"duration = {sc.duration:g} s at control_rate = "
                              f"{sc.control_rate:g} Hz is not a finite number of periods")
    K = round(periods) + 1
    D = sc.sensors.delay_steps
    need = 8 * (K * (4 * n + 1 + 4 * n + 8 * m + n_aux) + (D + 1) * meas_size(n, m))
    if need > MAX_PREPARED_BYTES:
        raise SimulationError(
            f"duration = {sc.duration:g} s at control_rate = {sc.control_rate:g} Hz is "
            f"{K:,} control periods: the run's reference, disturbance and record would take "
            f"{need / 2**30:.1f} GiB with sensors.delay_steps = {D} (limit "
            f"{MAX_PREPARED_BYTES / 2**30:.0f} GiB); split it into shorter runs, lower the "
            "rate or the delay")
    return K


def _seed_word(seed: int) -> int:
    """Initial SplitMix64 state of a noise seed."""
    return (int(seed) * 0x9E3779B97F4A7C15 + 1) % (1 << 64)


def _is_compiled(step: Any) -> bool:
    return hasattr(step, "py_func")


@functools.cache
def _versions() -> tuple[str, str]:
    """(cdprkit, numba) versions, looked up once (``importlib.metadata`` takes ~0.2 ms)."""
    from importlib.metadata import PackageNotFoundError, version

    import numba

    try:
        cdpr_version = version("cdprkit")
    except PackageNotFoundError:  # pragma: no cover
        cdpr_version = "unknown"
    return cdpr_version, numba.__version__


def _estimator_stop(p: Prepared, status: np.ndarray, est_state: np.ndarray) -> str | None:
    """The estimator status hook: after a stop for a non-finite estimate, ask the estimator
    why (``Estimator.failure(state)``); a covariance that lost positive definiteness turns
    the reason into :attr:`~cdprkit.layouts.StopReason.COVARIANCE_NOT_PD` (in ``status``).
    Returns the message naming the estimator, what failed and when (None otherwise)."""
    if int(status[ST_REASON]) != L.BAD_ESTIMATE or p.estimator is None:
        return None
    hook = getattr(p.estimator, "failure", None)
    found = hook(est_state) if callable(hook) else None
    t = float(status[ST_K_STOP] * p.dt)
    kind = getattr(p.estimator.config, "kind", type(p.estimator).__name__)
    if found is None:
        return f"estimator {kind}: non-finite estimate at t = {t:.6g} s"
    reason, text = found
    status[ST_REASON] = int(reason)
    return f"estimator {kind}: {text} at t = {t:.6g} s"


def _metadata(p: Prepared, status: np.ndarray, periods: int,
              interrupted: bool, message: str | None = None) -> dict[str, Any]:
    """Run metadata; ``periods`` the control periods simulated (recorded or not); ``message``
    says more about the stop (the estimator's, :func:`_estimator_stop`)."""
    cdpr_version, numba_version = _versions()
    reason = L.INTERRUPTED if interrupted else int(status[ST_REASON])
    if reason in (L.OK, L.INTERRUPTED):  # the last period simulated
        t_end = (periods - 1) * p.dt if periods else 0.0
    else:  # the period whose state (or command) stopped the run
        t_end = float(status[ST_K_STOP] * p.dt)
    term = _termination(p, status, reason, t_end, periods)
    if message is not None and not interrupted:
        term["message"] = message
    return {
        "scenario": p.scenario.model_dump(mode="json"),
        "robot": p.robot.name,
        "seed": p.seed,
        "versions": {"cdprkit": cdpr_version, "numpy": np.__version__,
                     "numba": numba_version},
        "dt": p.dt, "substeps": p.nsub, "controller": type(p.controller).__name__,
        "estimator": None if p.estimator is None else type(p.estimator).__name__,
        "command_kind": int(p.controller.kind),
        "events": p.family.event_counts(status),
        "termination": term,
    }


def _termination(p: Prepared, status: np.ndarray, reason: int, t_end: float,
                 periods: int) -> dict[str, Any]:
    """``run.termination``: the reason's name (the loop's or the plant family's reason
    table), a message naming the actuator or condition and the time, time and steps."""
    fam = p.family
    out = {"reason": fam.stop_reason(reason), "completed": reason == L.OK, "time": t_end,
           "steps": periods}
    if reason in fam.stops:
        msg = fam.stop_message(p.robot, reason, int(status[ST_STOP_DETAIL]),
                               float(status[ST_STOP_VALUE]))
        out["message"] = f"{msg} at t = {t_end:.6g} s"
    return out


def simulate(scenario: Scenario | dict[str, Any], *, robot: Robot | None = None,
             controller: Any = None, compiled: bool | None = None,
             chunk_steps: int = 20000,
             on_chunk: Callable[[np.ndarray, int], None] | None = None,
             progress: Callable[[int, int], None] | None = None,
             on_interrupt: str = "raise", cancel: Any = None,
             allow_python: bool = False) -> Run:
    """Run one closed-loop simulation.

    Parameters
    ----------
    scenario : Scenario or dict
        The validated scenario (or a dict to validate).
    robot, controller : optional
        Override the scenario's robot / controller object (any object with the controller
        interface of ``docs/controllers.md``).
    compiled : bool, optional
        Force the compiled loop (needs a numba step) or the Python loop; default: compiled
        when the controller's (and the estimator's) step is a numba function.
    chunk_steps : int
        Control periods per chunk (rows streamed to ``on_chunk(rows, first_row)``; ``rows``
        is a view of the run's record, copy what you keep and do not write into it).
    progress : callable(done, total), optional
        Called after every chunk with the periods simulated so far and the total.
    on_interrupt : {"raise", "return"}
        What Ctrl-C (KeyboardInterrupt) does: the rows of every finished chunk have been
        passed to ``on_chunk`` either way; ``"raise"`` (default) then re-raises it, so a
        script can be stopped; ``"return"`` returns the partial run with termination reason
        ``interrupted`` (what ``cdpr simulate`` does, to finish its run directory).
    cancel : object with ``is_set() -> bool``, optional
        A cancellation token (e.g. :class:`threading.Event`) another thread may set: it is
        checked before every chunk, and a cancelled run returns what it computed, with
        termination reason ``interrupted`` (the compiled loops release the GIL, so the other
        thread keeps running while a chunk computes).
    allow_python : bool
        Allow a ``controller: {type: python, object: ...}`` section to import its code
        (:func:`prepare`).

    Returns
    -------
    Run
        ``K = round(duration * rate) + 1`` rows at ``t_k = k / rate`` unless the run stopped
        early (``run.termination``), in which case the rows up to the stop are kept.
    """
    p = prepare(scenario, robot, controller, allow_python=allow_python)
    return run_prepared(p, compiled=compiled, chunk_steps=chunk_steps, on_chunk=on_chunk,
                        progress=progress, on_interrupt=on_interrupt, cancel=cancel)


def run_prepared(p: Prepared, *, compiled: bool | None = None, chunk_steps: int = 20000,
                 on_chunk: Callable[[np.ndarray, int], None] | None = None,
                 progress: Callable[[int, int], None] | None = None,
                 on_interrupt: str = "raise", cancel: Any = None) -> Run:
    """:func:`simulate` of a scenario already resolved by :func:`prepare` (same keywords)."""
    if on_interrupt not in ("raise", "return"):
        raise ValueError(f"on_interrupt must be 'raise' or 'return', got {on_interrupt!r}")
    if chunk_steps < 1:
        raise ValueError(f"chunk_steps must be >= 1, got {chunk_steps}")
    ctrl = p.controller
    step = ctrl.step
    est_step = p.estimator.step if p.has_est else L.no_estimator
    ivp = p.method == SOLVE_IVP
    steps_compiled = _is_compiled(step) and _is_compiled(est_step)
    use_c = (steps_compiled and not ivp) if compiled is None else compiled
    if use_c and not steps_compiled:
        raise SimulationError("compiled=True needs numba @njit controller and estimator steps")
    if use_c and ivp:
        raise SimulationError("plant.integrator solve_ivp runs on the Python loop; drop "
                              "compiled=True")
    n, m = p.robot.n_dof, p.robot.n_cables
    nm = meas_size(n, m)
    x = p.x0.copy()
    cst = p.cstate0.copy()
    est_state = p.estate0.copy()
    cmd_prev = np.zeros(p.n_out)
    cmd_prev[:m] = p.cmd0
    out = np.zeros(p.n_out)
    mt = np.zeros(nm)
    meas = np.zeros(nm)
    emeas = np.zeros(nm)
    mbuf = np.zeros((int(p.sc[SC_DELAY]) + 1, nm))
    rng = np.array([_seed_word(p.seed)], dtype=np.uint64)
    cws = np.zeros(max(int(ctrl.workspace_size), 1))
    ews = np.zeros(max(int(getattr(p.estimator, "workspace_size", 1)), 1))
    pws = np.zeros(p.pws_size)
    iws = np.zeros(p.iws_size)
    status = np.zeros(STATUS_SIZE + m)
    loops = L.family_loops(p.family)
    if use_c:
        pointers = (loops.step_pointer_ok(step) and loops.step_pointer_ok(est_step))
        loop_fn = loops.run_steps if pointers else loops.run_steps_specialised()
    ncol = len(p.columns)
    sel = p.record_map
    rsc = np.zeros((1, len(p.all_columns) if sel.shape[0] else 1))  # a full record row
    flag = np.zeros(1)  # the compiled loop's cancel flag (a single run checks between chunks)
    # one record for the whole run, each chunk writing its rows in place: no concatenation
    # at the end, which copied the whole record (twice the memory traffic and peak size)
    data = np.empty((p.K, ncol))
    filled = 0  # rows written
    k0 = 0
    interrupted = False
    code = L.OK
    while k0 < p.K and code == L.OK:
        if cancel is not None and cancel.is_set():
            interrupted = True
            break
        k1 = min(p.K, k0 + chunk_steps)
        rec = data[k0:k1]  # rows past status[rows] are never kept
        status[ST_ROWS] = 0
        try:
            if use_c:
                code = loop_fn(step, est_step, p.has_est, k0, k1, p.dt, p.nsub, p.method, 1, x,
                               cst, p.params, p.rob_p, p.rob_c, p.pc, p.sc, p.refs, p.wext,
                               cmd_prev, out, mt, meas, mbuf, rng, cws, pws, iws, p.bounds,
                               rec, status, p.eparams, est_state, ews, emeas, sel, rsc, flag,
                               p.xdist)
            else:
                code = _python_steps(loops, step, est_step, k0, k1, p, x, cst, cmd_prev, out,
                                     mt, meas, mbuf, rng, cws, pws, iws, rec, status,
                                     est_state, ews, emeas, rsc)
        except KeyboardInterrupt:
            interrupted = True
            code = L.INTERRUPTED
        rows = rec[:int(status[ST_ROWS])]
        try:  # Ctrl-C while the caller stores the rows: the run ends without them
            if rows.shape[0] and on_chunk is not None:
                on_chunk(rows, k0)
            filled = k0 + rows.shape[0]  # kept once on_chunk has them
            if progress is not None:
                progress(k0 + rows.shape[0], p.K)
        except KeyboardInterrupt:
            interrupted = True
            code = L.INTERRUPTED
        k0 = k1
    if interrupted and on_interrupt == "raise" and (cancel is None or not cancel.is_set()):
        raise KeyboardInterrupt
    if filled < p.K:  # stopped early: keep the rows, not the whole buffer
        data = data[:filled].copy()
    message = _estimator_stop(p, status, est_state)
    return Run(p.columns, data, _metadata(p, status, data.shape[0], interrupted, message))


def _python_steps(loops: Any, step: Callable[..., None], est_step: Callable[..., None],
                  k0: int, k1: int, p: Prepared, x: np.ndarray, cst: np.ndarray,
                  cmd_prev: np.ndarray, out: np.ndarray, mt: np.ndarray, meas: np.ndarray,
                  mbuf: np.ndarray, rng: np.ndarray, cws: np.ndarray, pws: np.ndarray,
                  iws: np.ndarray, rec: np.ndarray, status: np.ndarray,
                  est_state: np.ndarray, ews: np.ndarray, emeas: np.ndarray,
                  rsc: np.ndarray) -> int:
    """The Python twin of :func:`cdprkit.sim._loop.run_steps` (same kernels, Python steps;
    ``rsc`` the full record row when ``p.record_map`` selects columns)."""
    sel = p.record_map
    narrow = sel.shape[0] > 0
    p.family.setup(p.rob_p, p.pc, pws)
    ivp = p.method == SOLVE_IVP
    m = p.robot.n_cables
    n2 = 2 * p.robot.n_dof
    for k in range(k0, k1):
        code = loops.pre_step(k, x, cmd_prev, p.wext[k], p.rob_p, p.rob_c, p.pc, p.sc, pws,
                              iws, mt, rng, mbuf, meas, p.bounds, status)
        if code != L.OK:
            return code
        t = k * p.dt
        seen = meas
        if p.has_est:
            est_step(t, p.dt, meas, cmd_prev, p.eparams, est_state, p.rob_c, ews, emeas)
            if not np.all(np.isfinite(emeas[:n2])):
                status[ST_REASON] = L.BAD_ESTIMATE
                status[ST_K_STOP] = k
                return L.BAD_ESTIMATE
            seen = emeas
        step(t, p.dt, seen, p.refs[k], p.params, cst, p.rob_c, cws, out)
        code = loops.post_step(k, 0 if narrow else k - k0, t, p.dt, p.nsub, p.method, x, out,
                               cmd_prev, p.refs[k], p.wext[k], p.rob_p, p.pc, pws, iws, mt,
                               rsc if narrow else rec, status, True, emeas, p.has_est,
                               est_state, p.xdist)
        if code != L.OK:
            return code
        if narrow:
            rec[k - k0] = rsc[0, sel]
            status[ST_ROWS] = k - k0 + 1
        if ivp:  # post_step recorded but did not step; the period with scipy
            nd = p.xdist.shape[0]  # post_step added dt tau_d: add it after the period
            x[:nd] -= p.dt * p.xdist
            x[:] = step_solve_ivp(x, p.dt, out[:m].copy(), p.wext[k], p.rob_p, p.pc)
            x[:nd] += p.dt * p.xdist
    return L.OK


def simulate_batch(variants: Sequence[Scenario | dict[str, Any] | Prepared], *,
                   robot: Robot | None = None, controllers: Sequence[Any] | None = None,
                   record_every: int = 1, cancel: Any = None,
                   progress: Callable[[int, int], None] | None = None,
                   poll: float = 0.05) -> list[Run]:
    """Run ``N`` variants of one scenario in parallel over cores; ``result[i]`` equals
    ``simulate(variants[i])`` (rows every ``record_every`` periods).

    Variants may differ in gains, plant parameters, noise seeds, initial states and
    disturbances; the robot sizes, controller class, estimator class, rate, duration, plant
    model, substeps and recorded columns (``record``) must be equal. Runs that stop early
    keep their rows up to the stop.

    Parameters
    ----------
    variants : sequence of Scenario, dict or Prepared
    robot, controllers : optional
        Override the robot / the controller objects (one per variant).
    record_every : int
        Record every ``record_every``-th control period.
    cancel : object with ``is_set() -> bool``, optional
        A cancellation token (e.g. :class:`threading.Event`): the batch runs in a worker
        thread (the compiled loop releases the GIL) and this thread checks the token every
        ``poll`` seconds; once set, every variant stops before its next period (the loop
        polls a flag) and keeps its rows so far, with termination reason ``interrupted``
        (``completed`` false: a CLI caller exits with code 1). Ctrl-C while waiting stops the
        batch the same way, then KeyboardInterrupt propagates.
    progress : callable(done, total), optional
        Called every ``poll`` seconds and at the end with the control periods simulated so
        far over all variants and their total ``N K`` (also runs the batch in a worker
        thread).
    poll : float
        Seconds between checks of ``cancel`` and calls of ``progress``.

    Returns
    -------
    list of Run
        ``result[i].data`` is a view of one batch array (N, rows, columns): nothing is
        copied per run; the rows after a run's stop are not part of its view.
    """
    if record_every < 1:
        raise ValueError(f"record_every must be >= 1, got {record_every}")
    if robot is None and controllers is None:
        preps = _prepare_variants(variants)
    else:
        preps = [v if isinstance(v, Prepared) else
                 prepare(v, robot, None if controllers is None else controllers[i])
                 for i, v in enumerate(variants)]
    if not preps:
        return []
    p0 = preps[0]
    step = p0.controller.step
    est_step = p0.estimator.step if p0.has_est else L.no_estimator
    if not (_is_compiled(step) and _is_compiled(est_step)):
        raise SimulationError("simulate_batch needs controllers (and estimators) with a numba "
                              "@njit step")
    if p0.method == SOLVE_IVP:
        raise SimulationError("plant.integrator solve_ivp runs one variant at a time "
                              "(simulate); batches use rk4 or semi_implicit_euler")
    for q in preps[1:]:
        q_est = q.estimator.step if q.has_est else L.no_estimator
        same = (q.controller.step is step and q_est is est_step and q.K == p0.K
                and q.dt == p0.dt and q.nsub == p0.nsub and q.method == p0.method
                and q.x0.shape == p0.x0.shape and q.params.shape == p0.params.shape
                and q.rob_p.shape == p0.rob_p.shape and q.cstate0.shape == p0.cstate0.shape
                and q.eparams.shape == p0.eparams.shape
                and q.estate0.shape == p0.estate0.shape and np.array_equal(q.pc, p0.pc)
                and (q.refs is p0.refs or np.array_equal(q.refs, p0.refs))
                and np.array_equal(q.bounds, p0.bounds)
                and q.sc.shape == p0.sc.shape and q.n_out == p0.n_out
                and q.family is p0.family and q.columns == p0.columns)
        if not same:
            raise SimulationError("batch variants must share the controller and estimator "
                                  "classes, sizes, rate, duration, plant model, reference, "
                                  "substeps and recorded columns")
    N = len(preps)
    m = p0.robot.n_cables
    stack = lambda name: np.ascontiguousarray(np.stack([getattr(q, name) for q in preps]))  # noqa: E731
    SC = stack("sc")
    D = SC[:, SC_DELAY]
    if np.any(D != D[0]):
        raise SimulationError("batch variants must share sensors.delay_steps")
    rows = math.ceil(p0.K / record_every)
    # every recorded row is written by the loop; rows after a stop are never exposed
    REC = np.empty((N, rows, len(p0.columns)))
    STATUS = np.zeros((N, STATUS_SIZE + m))
    RNG = np.array([_seed_word(q.seed) for q in preps], dtype=np.uint64)
    X = stack("x0")
    # variants of one preparation (Prepared.with_params) share one disturbance array
    WEXT = (p0.wext[None] if all(q.wext is p0.wext for q in preps) else stack("wext"))
    loops = L.family_loops(p0.family)
    pointers = (loops.step_pointer_ok(step, batch=True)
                and loops.step_pointer_ok(est_step, batch=True))
    batch_fn = loops.run_batch if pointers else loops.run_batch_specialised()
    n = p0.robot.n_dof
    ews_size = max(int(getattr(p0.estimator, "workspace_size", 1)), 1)
    flag = np.zeros(1)
    ES = stack("estate0")
    # state disturbances: (N, S) when any variant has one (zero rows for the others)
    XD = np.zeros((N, X.shape[1] if any(q.xdist.shape[0] for q in preps) else 0))
    for j, q in enumerate(preps):
        XD[j, :q.xdist.shape[0]] = q.xdist
    args = (step, est_step, p0.has_est, p0.K, p0.dt, p0.nsub, p0.method, record_every, X,
            stack("cstate0"), stack("params"), stack("rob_p"), stack("rob_c"), p0.pc, SC,
            p0.refs, WEXT, stack("cmd0"), RNG, p0.bounds, meas_size(n, m), p0.n_out,
            max(int(p0.controller.workspace_size), 1), p0.pws_size, REC, STATUS,
            stack("eparams"), ES, ews_size, p0.record_map,
            len(p0.all_columns or p0.columns), flag, XD)
    if cancel is None and progress is None:
        batch_fn(*args)
    else:
        _watched(batch_fn, args, flag, STATUS, p0.K, record_every, cancel, progress, poll)
    out = []
    for j, q in enumerate(preps):
        nr = int(STATUS[j, ST_ROWS])
        reason = int(STATUS[j, ST_REASON])
        periods = q.K if reason == L.OK else int(STATUS[j, ST_K_STOP])
        message = _estimator_stop(q, STATUS[j], ES[j])
        out.append(Run(q.columns, REC[j, :nr], _metadata(q, STATUS[j], periods,
                                                         reason == L.INTERRUPTED, message)))
    return out


def _prepare_variants(variants: Sequence[Scenario | dict[str, Any] | Prepared]
                      ) -> list[Prepared]:
    """``[prepare(v) for v in variants]``, where variants that differ from an earlier one only
    in the ``controller`` section (its gains) share that one's preparation: only the
    controller is built again (:func:`_with_controller`)."""
    import json

    out: list[Prepared] = []
    bases: dict[str, Prepared] = {}
    for v in variants:
        if isinstance(v, Prepared):
            out.append(v)
            continue
        sc = v if isinstance(v, Scenario) else scenario_from_dict(v)
        if python_object_name(sc.controller) is not None:
            out.append(prepare(sc))  # (refused: a batch does not import code)
            continue
        key = (sc.model_dump_json(exclude={"controller"}) if not isinstance(v, dict) else
               json.dumps({k: x for k, x in v.items() if k != "controller"}, sort_keys=True,
                          default=repr))
        base = bases.get(key)
        p = None if base is None else _with_controller(base, sc)
        if p is None:
            p = prepare(sc)
            bases.setdefault(key, p)
        out.append(p)
    return out


def _with_controller(base: Prepared, sc: Scenario) -> Prepared | None:
    """``prepare(sc)`` for a scenario equal to ``base.scenario`` but for its controller
    section: the controller is built from ``sc.controller`` (as :func:`prepare` builds it),
    everything else is ``base``'s (it does not depend on the controller beyond its command
    kind, state size, outputs and needs, which must match; None when they do not)."""
    robot = base.robot
    ctrl = build_controller(sc.controller, robot)
    hook = getattr(ctrl, "for_plant", None)
    if callable(hook):
        hook(sc.plant.model)
    old = base.controller
    if (int(ctrl.kind) != int(old.kind) or ctrl.n_state != old.n_state
            or tuple(ctrl.aux_names) != tuple(old.aux_names)
            or np.shape(ctrl.params) != base.params.shape
            or tuple(getattr(ctrl, "needs", ())) != tuple(getattr(old, "needs", ()))
            or type(ctrl) is not type(old)):
        return None
    cstate0 = np.ascontiguousarray(ctrl.initial_state(base.meas0, base.refs[0]),
                                   dtype=np.float64)
    return dataclasses.replace(base, scenario=sc, controller=ctrl, cstate0=cstate0,
                               params=np.ascontiguousarray(ctrl.params, dtype=np.float64))


def _periods_done(STATUS: np.ndarray, K: int, record_every: int) -> int:
    """Control periods a running batch has simulated (from its recorded rows; a stopped
    variant counts as done)."""
    rows = STATUS[:, ST_ROWS]
    done = np.where(STATUS[:, ST_REASON] != L.OK, K, np.minimum(rows * record_every, K))
    return int(done.sum())


def _watched(batch_fn: Callable[..., None], args: tuple[Any, ...], flag: np.ndarray,
             STATUS: np.ndarray, K: int, record_every: int, cancel: Any,
             progress: Callable[[int, int], None] | None, poll: float) -> None:
    """Run ``batch_fn(*args)`` in a worker thread (it releases the GIL) while this thread
    checks ``cancel`` and reports ``progress``; a set token or Ctrl-C sets ``flag``, which
    the compiled loop polls every period, and the worker finishes what it computed."""
    import threading

    failure: list[BaseException] = []

    def work() -> None:
        try:
            batch_fn(*args)
        except BaseException as e:  # re-raised in the caller's thread
            failure.append(e)

    total = STATUS.shape[0] * K
    if cancel is not None and cancel.is_set():  # cancelled before it starts: no period runs
        flag[0] = 1.0
    worker = threading.Thread(target=work, name="cdprkit-batch", daemon=True)
    worker.start()
    interrupted = False
    try:
        while worker.is_alive():
            worker.join(poll)
            if cancel is not None and cancel.is_set():
                flag[0] = 1.0
            if progress is not None and worker.is_alive():
                progress(_periods_done(STATUS, K, record_every), total)
    except KeyboardInterrupt:
        interrupted = True
        flag[0] = 1.0
        worker.join()
    if failure:
        raise failure[0]
    if interrupted:
        raise KeyboardInterrupt
    if progress is not None:
        progress(_periods_done(STATUS, K, record_every), total)
