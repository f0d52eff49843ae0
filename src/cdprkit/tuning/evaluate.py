"""Evaluating a population: variants of the scenarios, one batched rollout each, metrics.

:class:`Setup` is everything an evaluation needs as plain data (the scenario mappings, the
robot specs, the contents of disturbance files, the parameter paths and the expressions),
so that it can travel to a Dask worker with no shared file system. :class:`Evaluator` turns
a matrix of parameter values (N, d) into objective, constraint and feasibility arrays:
for every scenario, :meth:`Evaluator.variants` builds the N variants (the one place where
parameter values become scenarios) and :func:`cdprkit.sim.simulate_batch` runs them in
parallel over cores; :func:`~.metrics.batch_metrics` reduces the runs. Each individual's
result depends only on its own parameters, so splitting a population into chunks (across
workers) gives the same numbers.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import os
import pickle
import tempfile
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path as FilePath
from typing import Any

import numpy as np

from ..errors import CdprError, InputError
from .expressions import metric_names, parse_constraint, parse_expression
from .metrics import Layout, batch_metrics
from .params import (
    GAIN_SECTIONS,
    SEED_PATHS,
    ScenarioPath,
    entry_values,
    parse_path,
    resolve_path,
    with_values,
)

#: the largest record array one batch may allocate (bytes); bigger populations run in parts
BATCH_BYTES = 256 << 20


@dataclass(frozen=True)
class Setup:
    """The data of an evaluation (picklable; no file paths needed on the evaluating side).

    Attributes
    ----------
    scenarios : tuple of dict
        Scenario mappings (robot and disturbance paths absolute), indexed controller
        entries already expanded to lists.
    names : tuple of str
        Scenario names (for messages and tables).
    robots : tuple of dict
        The robot specs (:class:`cdprkit.model.RobotSpec` fields), one per scenario.
    files : tuple of (str, bytes)
        Contents of the disturbance files the scenarios name.
    params : tuple of str
        The varied paths, in column order of the parameter matrices (canonical: one entry
        of a per-axis gain as ``controller.kp[0]``).
    integer : tuple of bool
        Paths whose values are rounded to integers (seeds).
    objective : str or None
        The objective expression (summed over scenarios); None in sweeps.
    constraints : tuple of str
        Constraint expressions (each must hold in every scenario).
    record_every : int
        Metrics on every ``record_every``-th control period.
    gain_names : tuple of str or None
        Per path, its :meth:`cdprkit.sim.Prepared.with_params` name (``controller.kp_x``),
        or None for a path set in the scenario mapping (model errors, noise, disturbance).
    """

    scenarios: tuple[dict[str, Any], ...]
    names: tuple[str, ...]
    robots: tuple[dict[str, Any], ...]
    files: tuple[tuple[str, bytes], ...]
    params: tuple[str, ...]
    integer: tuple[bool, ...]
    objective: str | None
    constraints: tuple[str, ...]
    record_every: int = 1
    gain_names: tuple[str | None, ...] = ()
    token: str = field(default="", compare=False)

    def with_token(self) -> Setup:
        """A copy carrying a content hash (workers cache their :class:`Evaluator` by it)."""
        body = pickle.dumps((self.scenarios, self.robots, self.files, self.params,
                             self.integer, self.objective, self.constraints,
                             self.record_every, self.gain_names))
        return dataclasses.replace(self, token=hashlib.sha256(body).hexdigest()[:16])


def _load(item: Any) -> tuple[dict[str, Any], Any]:
    """(raw mapping with resolved paths, validated Scenario) of a path, mapping or Scenario."""
    from ..model.loading import read_yaml
    from ..sim import Scenario, load_scenario, scenario_from_dict

    if isinstance(item, Scenario):
        return item.model_dump(mode="python"), item
    if isinstance(item, dict):
        return copy.deepcopy(item), scenario_from_dict(item)
    sc = load_scenario(item)
    data = read_yaml(FilePath(item))
    data["robot"] = sc.robot
    if sc.disturbance.file is not None:
        data["disturbance"]["file"] = sc.disturbance.file
    return data, sc


def read_trajectories(path: str | FilePath) -> list[dict[str, Any]]:
    """The trajectory list of a YAML file: a list of trajectory mappings, or a mapping with
    a ``trajectories:`` list (as ``cdpr tune --trajectories FILE`` reads it)."""
    from ..model.loading import read_yaml

    data = read_yaml(FilePath(path))
    if isinstance(data, dict) and set(data) == {"trajectories"}:
        data = data["trajectories"]
    if not isinstance(data, list):
        raise InputError(f"--trajectories {path}: expected a list of trajectory mappings "
                         "(or a mapping with a `trajectories:` list)")
    return data


def with_trajectories(loaded: list[tuple[dict[str, Any], Any]],
                      trajectories: Sequence[Any]) -> list[tuple[dict[str, Any], Any]]:
    """Each scenario once per trajectory of ``trajectories`` (its own one replaced).

    The copies are named ``<scenario>/<i>:<type>`` (``i`` from 1) and validated here, so
    that a bad trajectory is refused before any simulation, named ``trajectories[i]``.
    """
    from ..errors import ConfigError
    from ..sim import scenario_from_dict

    if isinstance(trajectories, dict) or not isinstance(trajectories, Sequence) or \
            isinstance(trajectories, str):
        raise InputError("trajectories: expected a list of trajectory mappings "
                         "(e.g. [{type: circle, radius: 0.05, period: 2.0}, ...])")
    if not trajectories:
        raise InputError("trajectories: the list is empty (omit it to use the scenario's "
                         "own trajectory)")
    out = []
    for data, sc in loaded:
        for i, traj in enumerate(trajectories):
            if not isinstance(traj, dict) or "type" not in traj:
                raise InputError(f"trajectories[{i}]: expected a trajectory mapping with a "
                                 f"`type`, got {traj!r}")
            d = copy.deepcopy(data)
            d["trajectory"] = copy.deepcopy(traj)
            d["name"] = f"{sc.name}/{i + 1}:{traj['type']}"
            try:
                out.append((d, scenario_from_dict(d, f"trajectories[{i}]")))
            except CdprError as e:
                raise ConfigError(f"scenario {sc.name!r}, trajectories[{i}]: {e}") from None
    return out


def make_setup(scenarios: Sequence[Any], params: Sequence[str], objective: str | None,
               constraints: Sequence[str], *, record_every: int = 1, seeds: bool = False,
               check_values: Sequence[np.ndarray] = (),
               trajectories: Sequence[Any] | None = None) -> Setup:
    """Validate everything an evaluation needs, before any simulation.

    Parameters
    ----------
    scenarios : sequence of path, dict or Scenario
    params : sequence of str
        Dotted paths; each must be tunable in every scenario (the error lists the valid ones).
    objective : str or None
    constraints : sequence of str
    record_every : int
    seeds : bool
        Allow the integer seed paths (sweeps).
    check_values : sequence of ndarray (d,)
        Parameter vectors (e.g. the bounds) every scenario must accept: each is prepared
        once, so that an invalid value fails here, naming the field.
    trajectories : sequence of dict, optional
        Trajectory mappings: every scenario is evaluated once per trajectory (its own
        trajectory replaced), each as its own batched rollout
        (:func:`with_trajectories`); the objective is summed over all of them.

    Raises
    ------
    InputError, ConfigError
        Unknown path, unknown metric, invalid value at a bound.
    """
    from ..model import load_robot
    from ..model.loading import load_spec
    from ..sim import prepare

    if not scenarios:
        raise InputError("give at least one scenario")
    if record_every < 1:
        raise InputError(f"record_every must be >= 1, got {record_every}")
    loaded = [_load(s) for s in scenarios]
    if trajectories is not None:
        loaded = with_trajectories(loaded, trajectories)
    paths = [parse_path(p, "--param" if not seeds else "--vary") for p in params]
    if len({p.text for p in paths}) != len(paths):
        raise InputError("a parameter path is given twice")
    exprs = ([parse_expression(objective)] if objective is not None else [])
    cons = [parse_constraint(c) for c in constraints]
    integer = [p.text in SEED_PATHS for p in paths]
    what = "--vary" if seeds else "--param"
    bases, robots, files, names = [], [], [], []
    canon: list[ScenarioPath] | None = None
    gain_names: list[str | None] = []
    for data, sc in loaded:
        robot = load_robot(sc.robot)
        try:
            base = prepare(sc, robot=robot)
        except CdprError as e:
            raise type(e)(f"scenario {sc.name!r}: {e}") from None
        resolved = [resolve_path(p.text, sc, base, seeds=seeds, what=what) for p in paths]
        here = [c for c, _ in resolved]
        if canon is None:
            canon, gain_names = here, [g for _, g in resolved]
        elif [c.text for c in here] != [c.text for c in canon] or \
                [c.index for c in here] != [c.index for c in canon]:
            raise InputError(f"scenario {sc.name!r}: the parameters do not address the same "
                             "entries as in the first scenario (different robots?)")
        for c in here:
            if c.index is not None and c.keys[0] in GAIN_SECTIONS:
                sec = data.setdefault(c.keys[0], {})
                if not isinstance(sec.get(c.keys[1]), list):
                    n_entries = len([g for g in base.param_paths()
                                     if g.startswith(f"{c.keys[0]}.{c.keys[1]}_")])
                    sec[c.keys[1]] = entry_values(base, c.keys[0], c.keys[1], n_entries)
        avail = metric_names(robot.dof_names, robot.cable_names)
        for e in exprs:
            e.check(avail, "--objective")
        for c in cons:
            c.check(avail, "--constraint")
        robots.append(load_spec(sc.robot).model_dump(mode="python"))
        if sc.disturbance.file is not None:
            files.append((sc.disturbance.file, FilePath(sc.disturbance.file).read_bytes()))
        bases.append(data)
        names.append(sc.name)
        for x in check_values:
            try:
                prepare(with_values(data, here, np.asarray(x, float), [None] * len(paths),
                                    integer), robot=robot)
            except CdprError as e:
                vals = ", ".join(f"{p.text}={v:g}" for p, v in zip(paths, x, strict=True))
                raise type(e)(f"scenario {sc.name!r} refuses the parameter values {vals}: "
                              f"{e}") from None
    return Setup(tuple(bases), tuple(names), tuple(robots), tuple(files),
                 tuple(c.text if c.index is None else f"{c.field}[{c.index}]"
                       for c in canon or []), tuple(integer), objective, tuple(constraints),
                 record_every, tuple(gain_names)).with_token()


def metric_columns(robot: Any) -> list[str]:
    """The recorded columns :func:`~.metrics.batch_metrics` reads (the time, the pose and its
    reference, the commands, the plant tensions)."""
    return (["t"] + list(robot.dof_names) + [f"{d}_ref" for d in robot.dof_names]
            + [f"cmd_{c}" for c in robot.cable_names]
            + [f"tension_{c}" for c in robot.cable_names])


def recording_columns() -> bool:
    """Whether scenarios take a ``record`` list of columns (the simulator then writes only
    those: a narrower record array, less memory to write and to read for the metrics)."""
    from ..sim import Scenario

    return "record" in Scenario.model_fields


def _batch_cancels() -> bool:
    """Whether :func:`cdprkit.sim.simulate_batch` takes a ``cancel`` token."""
    import inspect

    from ..sim import simulate_batch

    return "cancel" in inspect.signature(simulate_batch).parameters


class Cancelled(Exception):
    """An evaluation stopped by its cancellation token (its generation is not finished)."""


def check_cancel(cancel: Any) -> None:
    """Raise :class:`Cancelled` when the token ``cancel`` (``is_set()``) is set."""
    if cancel is not None and cancel.is_set():
        raise Cancelled


class Evaluator:
    """Evaluates parameter matrices for one :class:`Setup` (robots compiled once).

    Parameters
    ----------
    setup : Setup
    materialise : bool
        Write the disturbance files of ``setup`` into a private temporary folder and point
        the scenarios at it (on a machine that does not share the client's files).
    """

    def __init__(self, setup: Setup, materialise: bool = False) -> None:
        from ..model import RobotSpec, compile_robot

        self.setup = setup
        self.robots = [compile_robot(RobotSpec.model_validate(r)) for r in setup.robots]
        self.bases = [copy.deepcopy(s) for s in setup.scenarios]
        if recording_columns():  # the runs are private: record only what the metrics read
            for b, robot in zip(self.bases, self.robots, strict=True):
                b["record"] = metric_columns(robot)
        if materialise and setup.files:
            self._tmp = tempfile.TemporaryDirectory(prefix="cdpr-tune-")
            where = {}
            for i, (path, data) in enumerate(setup.files):
                target = os.path.join(self._tmp.name, f"{i}-{os.path.basename(path)}")
                FilePath(target).write_bytes(data)
                where[path] = target
            for b in self.bases:
                d = b.get("disturbance") or {}
                if d.get("file") in where:
                    d["file"] = where[d["file"]]
        self.paths: list[ScenarioPath] = [parse_path(p) for p in setup.params]
        self.objective = (parse_expression(setup.objective)
                          if setup.objective is not None else None)
        self.constraints = [parse_constraint(c) for c in setup.constraints]
        self._layouts: dict[int, Layout] = {}
        self._prepared: dict[int, Any] = {}
        #: controller / estimator parameters through ``Prepared.with_params`` (False: every
        #: parameter written into the scenario mapping and prepared, for comparison)
        self.with_params = True

    def variants(self, s: int, X: np.ndarray) -> list[Any]:
        """The prepared variants of scenario ``s`` for the parameter rows ``X`` (N, d).

        The one place where parameter values become runs. Controller and estimator
        parameters go through :meth:`cdprkit.sim.Prepared.with_params` of the scenario
        prepared once (the reference, disturbance, initial state and step checks are
        shared; when they are the only paths, all rows at once through
        :meth:`~cdprkit.sim.Prepared.with_params_many`); any other path (model errors,
        noise, disturbance, seeds) is written into a copy of the scenario mapping, which is
        prepared per row. A row the scenario refuses gives the error instead of a variant
        (the individual is infeasible).
        """
        from ..sim import prepare

        names = self.setup.gain_names or (None,) * len(self.paths)
        gi = [j for j, g in enumerate(names) if g is not None and self.with_params]
        di = [j for j in range(len(self.paths)) if j not in gi]
        dpaths = [self.paths[j] for j in di]
        dint = [self.setup.integer[j] for j in di]
        if gi and not di:  # one preparation, every row's gains at once
            try:
                if s not in self._prepared:
                    self._prepared[s] = prepare(with_values(self.bases[s], [], np.zeros(0),
                                                            [], []), robot=self.robots[s])
            except CdprError as e:
                return [e] * X.shape[0]
            return self._prepared[s].with_params_many([names[j] for j in gi],
                                                      np.asarray(X, float)[:, gi])
        out: list[Any] = []
        for x in X:
            try:
                if di or s not in self._prepared:
                    p = prepare(with_values(self.bases[s], dpaths, x[di], [None] * len(di),
                                            dint), robot=self.robots[s])
                    if not di:
                        self._prepared[s] = p
                else:
                    p = self._prepared[s]
                if gi:
                    p = p.with_params({names[j]: float(x[j]) for j in gi})
                out.append(p)
            except CdprError as e:
                out.append(e)
        return out

    def rollouts(self, s: int, preps: Sequence[Any], cancel: Any = None) -> list[Any]:
        """The runs of scenario ``s``'s prepared variants ``preps`` (from :meth:`variants`;
        an exception in place of a refused variant gives None in its place).

        The rollouts of an evaluation, and nothing else: :func:`cdprkit.sim.simulate_batch`
        of the valid variants, every ``record_every``-th period, in as few parts as fit in
        :data:`BATCH_BYTES` of record array (``cancel`` checked before every part:
        :class:`Cancelled`). The benchmarks time this against a whole evaluation, so the
        difference is the tuning's own overhead.
        """
        from ..sim import simulate_batch

        runs: list[Any] = [None] * len(preps)
        ok = [j for j, p in enumerate(preps) if not isinstance(p, Exception)]
        if not ok:
            return runs
        p0 = preps[ok[0]]
        rows = -(-p0.K // self.setup.record_every)
        per = max(1, BATCH_BYTES // (8 * rows * len(p0.columns)))
        # a simulate_batch that takes the token stops mid-batch: its runs are then cut
        # short, so the evaluation is cancelled (never told as infeasible runs)
        stop = {"cancel": cancel} if cancel is not None and _batch_cancels() else {}
        for a in range(0, len(ok), per):
            check_cancel(cancel)
            part = ok[a:a + per]
            res = simulate_batch([preps[j] for j in part],
                                 record_every=self.setup.record_every, **stop)
            check_cancel(cancel if stop else None)
            for j, r in zip(part, res, strict=True):
                runs[j] = r
        if s not in self._layouts:  # the columns the batch result names
            self._layouts[s] = Layout(runs[ok[0]].columns, self.robots[s])
        return runs

    def run_scenario(self, s: int, X: np.ndarray, cancel: Any = None
                     ) -> tuple[dict[str, np.ndarray], list[str]]:
        """Metric arrays (N,) of scenario ``s`` and one status string per row (``cancel``
        checked before every batch: :class:`Cancelled`)."""
        preps = self.variants(s, X)
        status = ["ok" if not isinstance(p, Exception) else f"invalid: {p}" for p in preps]
        runs = self.rollouts(s, preps, cancel)
        layout = self._layouts.get(s) or Layout(_columns(self.robots[s], self.bases[s]),
                                                self.robots[s])
        env = batch_metrics([r if r is not None else _NoRun() for r in runs], layout)
        for j, r in enumerate(runs):
            if r is not None and not r.termination.get("completed", False):
                t = r.termination
                status[j] = f"stopped: {t.get('reason')} at t = {t.get('time', 0):.4g} s"
        return env, status

    def evaluate(self, X: np.ndarray, keep_metrics: bool = False, cancel: Any = None
                 ) -> dict[str, Any]:
        """Evaluate the parameter matrix ``X`` (N, d) on every scenario.

        ``cancel`` (an object with ``is_set()``, e.g. :class:`threading.Event`) is checked
        before every batched rollout (one per scenario, or per part of a population too
        large for one record array): when set, :class:`Cancelled` is raised and nothing of
        this evaluation is returned.

        Returns
        -------
        dict
            ``objective`` (N,) the objective summed over scenarios (NaN in sweeps),
            ``constraints`` (N, c) each constraint's ``g`` (the largest over scenarios;
            feasible when ``<= 0``), ``completed`` (N,) every run reached its duration,
            ``status`` (N,) the first problem of each individual (``ok`` when none), and
            with ``keep_metrics`` ``metrics``: one dict of metric arrays per scenario.
        """
        X = np.atleast_2d(np.asarray(X, float))
        N = X.shape[0]
        F = np.zeros(N)
        G = np.full((N, len(self.constraints)), -np.inf)
        done = np.ones(N, bool)
        status = ["ok"] * N
        envs = []
        for s in range(len(self.bases)):
            env, st = self.run_scenario(s, X, cancel)
            envs.append(env)
            done &= env["completed"] > 0.5
            for j in range(N):
                if status[j] == "ok" and st[j] != "ok":
                    status[j] = f"{self.setup.names[s]}: {st[j]}"
            if self.objective is not None:
                F += self.objective(env)
            for c, con in enumerate(self.constraints):
                G[:, c] = np.fmax(G[:, c], np.where(np.isnan(g := con(env)), np.inf, g))
        if self.objective is None:
            F[:] = np.nan
        for j in range(N):
            if status[j] == "ok" and self.objective is not None and not np.isfinite(F[j]):
                status[j] = "non-finite objective"
        out = {"objective": F, "constraints": G, "completed": done,
               "status": np.array(status, dtype=object)}
        if keep_metrics:
            out["metrics"] = envs
        return out


class _NoRun:
    """Stands in for a variant the scenario refused (no rows, not completed)."""

    def __init__(self) -> None:
        self.data = np.zeros((0, 1))
        self.events: dict[str, Any] = {}
        self.termination: dict[str, Any] = {"completed": False}


def _columns(robot: Any, base: dict[str, Any]) -> list[str]:
    from ..control.base import build_controller
    from ..sim import column_names

    ctrl = build_controller(base["controller"], robot)
    return column_names(robot.dof_names, robot.cable_names, tuple(ctrl.aux_names))


_CACHE: dict[str, Evaluator] = {}


def evaluate_chunk(setup: Setup, X: np.ndarray, keep_metrics: bool = False) -> dict[str, Any]:
    """Evaluate a chunk of a population on this process (a Dask task; module-level so it
    pickles by reference). The :class:`Evaluator` of ``setup`` is built once per process."""
    ev = _CACHE.get(setup.token)
    if ev is None:
        ev = Evaluator(setup, materialise=True)
        if len(_CACHE) >= 4:
            _CACHE.pop(next(iter(_CACHE)))
        _CACHE[setup.token] = ev
    return ev.evaluate(X, keep_metrics)


__all__ = ["Cancelled", "Evaluator", "Setup", "evaluate_chunk", "make_setup", "read_trajectories",
           "with_trajectories"]
