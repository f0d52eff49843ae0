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

import dataclasses
import functools
import math
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from ..control.base import build_controller, meas_size
from ..control.python_object import build_python_controller, python_object_name
from ..dynamics import _kernels as DK
from ..dynamics.family import robot_family
from ..dynamics.integrators import SOLVE_IVP, method_code, step_solve_ivp
from ..errors import CdprError, ConfigError, SimulationError
from ..estimation.base import build_estimator
from ..layouts import (
    MEAS_FIELDS,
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
from .run import Run, column_names, estimate_columns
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
            Equal to ``prepare(scenario with those fields changed)``; the controller's config
            is validated again (a bad value raises :class:`~cdprkit.errors.ConfigError` naming
            it), so derived parameters (tracking times, flags) stay consistent.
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
                           self.param_paths())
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
                            self.param_paths())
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
        return dataclasses.replace(self, scenario=sc, controller=ctrl, cstate0=cstate0,
                                   params=np.ascontiguousarray(ctrl.params, dtype=np.float64),
                                   estimator=est, eparams=eparams, estate0=estate0,
                                   meas0=meas0)

    @property
    def n_out(self) -> int:
        return self.robot.n_cables + len(self.controller.aux_names)

    @property
    def has_est(self) -> bool:
        return self.estimator is not None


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
             valid: list[str]) -> dict[str, Any]:
    """``obj.config`` as a dict with ``changes`` applied (a per-axis name sets one entry)."""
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
                              f"{', '.join(valid)}")
    return data



def _sensor_vector(sc_cfg: Any, robot: Robot) -> np.ndarray:
    """The sensor configuration ``sc`` (layout :data:`cdprkit.layouts.SENSOR`)."""
    nz = sc_cfg.noise
    provided = _provided(sc_cfg)
    return SENSOR.pack(
        robot.n_dof, robot.n_cables, std=[getattr(nz, f) for f in MEAS_FIELDS],
        quantize=float(sc_cfg.quantize_encoders), delay_steps=float(sc_cfg.delay_steps),
        lengths_from_encoders=float(sc_cfg.lengths_from_encoders),
        withheld=[0.0 if f in provided else 1.0 for f in MEAS_FIELDS],
        quantum=2 * np.pi / np.asarray(robot.encoder_ticks, float))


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
    from ..trajectory import build_trajectory

    traj = build_trajectory(sc.trajectory, robot)
    pose, vel, acc = traj.evaluate(reference_times(sc, traj, times))
    refs[:, :n], refs[:, n:2 * n], refs[:, 2 * n:] = pose, vel, acc
    return refs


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

    n = robot.n_dof
    npos = robot.motion.n_position
    lo, hi = robot.lower, robot.upper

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


def _robot(name: str) -> Robot:
    """``load_robot(name)``, remembered per file and modification time (robots are immutable;
    reading and validating the YAML file was 70 % of :func:`prepare`)."""
    from ..model.loading import library_path

    s = str(name)
    path = Path(s) if s.endswith((".yaml", ".yml")) or "/" in s or Path(s).is_file() else None
    try:
        path = path if path is not None else library_path(s)
        st = path.stat()
    except (OSError, CdprError):
        return load_robot(name)  # its own error
    key = (str(path.resolve()), st.st_mtime_ns, st.st_size)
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
    K = _periods(sc, n, m, len(ctrl.aux_names) + (0 if est is None else 2 * n))
    times = np.arange(K) * dt
    refs = np.ascontiguousarray(_reference(sc, robot, times))
    q0 = np.asarray(sc.initial.pose, float) if sc.initial.pose is not None else refs[0, :n]
    if q0.shape != (n,):
        raise SimulationError(f"initial.pose needs {n} values ({', '.join(robot.dof_names)})")
    _check_in_bounds(robot, refs, q0, dt, sc.initial.pose is not None)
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
    if kind not in tuple(CommandKind):
        raise SimulationError(f"controller kind {ctrl.kind!r} is not a command kind; use "
                              "cdprkit.control.CommandKind ("
                              f"{', '.join(k.name for k in CommandKind)})")
    fam = robot_family(robot)
    plant = fam.prepare(robot, sc, q0, nu0, kind, dt)
    scv = _sensor_vector(sc.sensors, robot)
    span = robot.upper - robot.lower
    marg = sc.stop.bounds_margin * span
    bounds = np.ascontiguousarray(np.stack([robot.lower - marg, robot.upper + marg]))
    wext = np.ascontiguousarray(_wrench(sc, n, times))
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
    cols = column_names(robot.dof_names, robot.cable_names, tuple(ctrl.aux_names),
                        fam.record_columns)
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
        cols += estimate_columns(robot.dof_names)
    cstate0 = np.ascontiguousarray(ctrl.initial_state(meas0, refs[0]), dtype=np.float64)
    return Prepared(sc, robot, ctrl, dt, K, plant.nsub, method_code(sc.plant.integrator), x0,
                    cstate0, np.ascontiguousarray(ctrl.params, dtype=np.float64), rob_p, rob_c,
                    pc, scv, refs, wext, bounds, sc.sensors.seed, cols, cmd0, est, eparams,
                    estate0, meas0, raw_meas0, fam, plant.ws_size, plant.iws_size)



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


def _metadata(p: Prepared, status: np.ndarray, periods: int,
              interrupted: bool) -> dict[str, Any]:
    """Run metadata; ``periods`` the control periods simulated (recorded or not)."""
    cdpr_version, numba_version = _versions()
    reason = L.INTERRUPTED if interrupted else int(status[ST_REASON])
    if reason in (L.OK, L.INTERRUPTED):  # the last period simulated
        t_end = (periods - 1) * p.dt if periods else 0.0
    else:  # the period whose state (or command) stopped the run
        t_end = float(status[ST_K_STOP] * p.dt)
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
        "termination": _termination(p, status, reason, t_end, periods),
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
        Control periods per chunk (rows streamed to ``on_chunk(rows, first_row)``).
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
    parts: list[np.ndarray] = []
    k0 = 0
    interrupted = False
    code = L.OK
    while k0 < p.K and code == L.OK:
        if cancel is not None and cancel.is_set():
            interrupted = True
            break
        k1 = min(p.K, k0 + chunk_steps)
        rec = np.empty((k1 - k0, ncol))  # rows past status[rows] are never kept
        status[ST_ROWS] = 0
        try:
            if use_c:
                code = loop_fn(step, est_step, p.has_est, k0, k1, p.dt, p.nsub, p.method, 1, x,
                               cst, p.params, p.rob_p, p.rob_c, p.pc, p.sc, p.refs, p.wext,
                               cmd_prev, out, mt, meas, mbuf, rng, cws, pws, iws, p.bounds,
                               rec, status, p.eparams, est_state, ews, emeas)
            else:
                code = _python_steps(loops, step, est_step, k0, k1, p, x, cst, cmd_prev, out,
                                     mt, meas, mbuf, rng, cws, pws, iws, rec, status,
                                     est_state, ews, emeas)
        except KeyboardInterrupt:
            interrupted = True
            code = L.INTERRUPTED
        rows = rec[:int(status[ST_ROWS])]
        try:  # Ctrl-C while the caller stores the rows: the run ends without them
            if rows.shape[0]:
                if on_chunk is not None:
                    on_chunk(rows, k0)
                parts.append(rows)
            if progress is not None:
                progress(k0 + rows.shape[0], p.K)
        except KeyboardInterrupt:
            interrupted = True
            code = L.INTERRUPTED
        k0 = k1
    if interrupted and on_interrupt == "raise" and (cancel is None or not cancel.is_set()):
        raise KeyboardInterrupt
    data = np.concatenate(parts) if parts else np.zeros((0, ncol))
    return Run(p.columns, data, _metadata(p, status, data.shape[0], interrupted))


def _python_steps(loops: Any, step: Callable[..., None], est_step: Callable[..., None],
                  k0: int, k1: int, p: Prepared, x: np.ndarray, cst: np.ndarray,
                  cmd_prev: np.ndarray, out: np.ndarray, mt: np.ndarray, meas: np.ndarray,
                  mbuf: np.ndarray, rng: np.ndarray, cws: np.ndarray, pws: np.ndarray,
                  iws: np.ndarray, rec: np.ndarray, status: np.ndarray,
                  est_state: np.ndarray, ews: np.ndarray, emeas: np.ndarray) -> int:
    """The Python twin of :func:`cdprkit.sim._loop.run_steps` (same kernels, Python steps)."""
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
        code = loops.post_step(k, k - k0, t, p.dt, p.nsub, p.method, x, out, cmd_prev,
                               p.refs[k], p.wext[k], p.rob_p, p.pc, pws, iws, mt, rec, status,
                               True, emeas, p.has_est)
        if code != L.OK:
            return code
        if ivp:  # post_step recorded but did not step; the period with scipy
            x[:] = step_solve_ivp(x, p.dt, out[:m].copy(), p.wext[k], p.rob_p, p.pc)
    return L.OK


def simulate_batch(variants: Sequence[Scenario | dict[str, Any] | Prepared], *,
                   robot: Robot | None = None, controllers: Sequence[Any] | None = None,
                   record_every: int = 1) -> list[Run]:
    """Run ``N`` variants of one scenario in parallel over cores; ``result[i]`` equals
    ``simulate(variants[i])`` (rows every ``record_every`` periods).

    Variants may differ in gains, plant parameters, noise seeds, initial states and
    disturbances; the robot sizes, controller class, estimator class, rate, duration, plant
    model and substeps must be equal. Runs that stop early keep their rows up to the stop.
    """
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
                and q.family is p0.family)
        if not same:
            raise SimulationError("batch variants must share the controller and estimator "
                                  "classes, sizes, rate, duration, plant model, reference and "
                                  "substeps")
    N = len(preps)
    m = p0.robot.n_cables
    stack = lambda name: np.ascontiguousarray(np.stack([getattr(q, name) for q in preps]))  # noqa: E731
    SC = stack("sc")
    D = SC[:, SC_DELAY]
    if np.any(D != D[0]):
        raise SimulationError("batch variants must share sensors.delay_steps")
    rows = math.ceil(p0.K / record_every)
    REC = np.full((N, rows, len(p0.columns)), np.nan)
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
    batch_fn(step, est_step, p0.has_est, p0.K, p0.dt, p0.nsub, p0.method, record_every, X,
             stack("cstate0"), stack("params"), stack("rob_p"), stack("rob_c"), p0.pc, SC,
             p0.refs, WEXT, stack("cmd0"), RNG, p0.bounds, meas_size(n, m), p0.n_out,
             max(int(p0.controller.workspace_size), 1), p0.pws_size, REC, STATUS,
             stack("eparams"), stack("estate0"), ews_size)
    out = []
    for j, q in enumerate(preps):
        nr = int(STATUS[j, ST_ROWS])
        periods = q.K if STATUS[j, ST_REASON] == L.OK else int(STATUS[j, ST_K_STOP])
        out.append(Run(q.columns, REC[j, :nr].copy(), _metadata(q, STATUS[j], periods, False)))
    return out
