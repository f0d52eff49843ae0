"""``tune``: search scenario parameters that minimise an objective over batched rollouts.

Each generation the optimiser (:mod:`.algorithms`) proposes a population in the unit cube,
the parameters are decoded into values, the backend (:mod:`.backends`) evaluates the whole
population (one :func:`cdprkit.sim.simulate_batch` per scenario, or chunks on a Dask
cluster) and the optimiser is told the objective and the constraint values. An individual is
feasible when every run completed (no early stop), the objective is finite and every
constraint holds in every scenario; the best result is the feasible individual with the
smallest objective (infeasible ones are never reported as best, whatever their objective).

After every generation a checkpoint (optimiser state with its random generator, every
evaluation so far) is written atomically into the output directory; :func:`resume`
continues from it and reaches the result of an uninterrupted run with the same seed.
"""

from __future__ import annotations

import threading
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from .algorithms import check_algorithm, make_optimizer
from .backends import DaskBackend, LocalBackend, make_backend
from .evaluate import Cancelled, Setup, make_setup
from .params import ParamSpec, parse_param, parse_path, with_values

CHECKPOINT_VERSION = 1

Progress = Callable[[int, int, float | None], None]


class TuneInterrupted(KeyboardInterrupt):
    """Ctrl-C during :func:`tune`: every finished generation is saved; ``result`` holds them."""

    def __init__(self, result: TuneResult) -> None:
        super().__init__("tuning interrupted")
        self.result = result


@dataclass
class TuneState:
    """Everything a checkpoint holds (the optimiser's state included)."""

    setup: Setup
    specs: list[ParamSpec]
    algorithm: str
    population: int
    generations: int
    seed: int
    optimizer: Any
    generation: int = 0
    X: list[np.ndarray] = field(default_factory=list)
    F: list[np.ndarray] = field(default_factory=list)
    G: list[np.ndarray] = field(default_factory=list)
    completed: list[np.ndarray] = field(default_factory=list)
    status: list[np.ndarray] = field(default_factory=list)
    elapsed: float = 0.0
    stop_reason: str = ""
    version: int = CHECKPOINT_VERSION


@dataclass
class TuneResult:
    """The outcome of :func:`tune` (SI units).

    Attributes
    ----------
    params : list of ParamSpec
    algorithm, population, generations, seed : the settings.
    generations_done : int
    status : str
        ``completed`` (all generations), ``converged`` (CMA-ES stopped), ``cancelled``,
        ``interrupted``.
    evaluations : pandas.DataFrame
        One row per evaluation: ``generation``, ``index``, one column per parameter,
        ``objective``, one column per constraint (``g: <expression>``, feasible when
        ``<= 0``), ``completed``, ``feasible``, ``status``.
    history : list of dict
        Per generation: ``generation``, ``evaluations`` (cumulative), ``best_objective``
        (best feasible so far, None before the first), ``generation_best``,
        ``feasible`` (count in the generation).
    best_params : dict or None
        The best feasible parameters (None when no evaluation was feasible).
    best_objective : float or None
    best_scenarios : list of dict
        The scenarios with the best parameters (ready to simulate).
    elapsed_s : float
        Wall time of the search (summed over resumed sessions).
    out : Path or None
    """

    params: list[ParamSpec]
    algorithm: str
    population: int
    generations: int
    seed: int
    generations_done: int
    status: str
    evaluations: Any
    history: list[dict[str, Any]]
    best_params: dict[str, float] | None
    best_objective: float | None
    best_scenarios: list[dict[str, Any]]
    elapsed_s: float
    objective: str
    constraints: list[str]
    scenario_names: list[str]
    backend: str = "local"
    out: Path | None = None

    @property
    def feasible(self) -> bool:
        return self.best_params is not None

    def summary(self) -> dict[str, Any]:
        """The JSON of ``--json``: best parameters and objective, counts, time, output."""
        return {"best_params": self.best_params, "best_objective": self.best_objective,
                "evaluations": len(self.evaluations),
                "feasible_evaluations": int(self.evaluations["feasible"].sum()),
                "generations": self.generations_done, "status": self.status,
                "algorithm": self.algorithm, "population": self.population,
                "seed": self.seed, "objective": self.objective,
                "constraints": self.constraints, "backend": self.backend,
                "elapsed_s": self.elapsed_s, "out": None if self.out is None else str(self.out)}

    def convergence_figure(self) -> Any:
        """Best feasible objective so far and each generation's best, per generation
        (:func:`cdprkit.analysis.tuning_figures.convergence`)."""
        from ..analysis.tuning_figures import convergence

        return convergence(self.history, f"{self.algorithm}: {self.objective}")

    def parameter_figure(self) -> Any:
        """Objective against each parameter, feasible and infeasible evaluations apart
        (:func:`cdprkit.analysis.tuning_figures.objective_vs_parameters`)."""
        from ..analysis.tuning_figures import objective_vs_parameters

        return objective_vs_parameters(
            self.evaluations, [p.path for p in self.params], [p.log for p in self.params],
            self.best_params)


# ----------------------------------------------------------------------------- results


def _result(state: TuneState, status: str, backend: str, out: Path | None) -> TuneResult:
    import pandas as pd

    specs, setup = state.specs, state.setup
    rows = sum(x.shape[0] for x in state.X)
    X = np.concatenate(state.X) if rows else np.zeros((0, len(specs)))
    F = np.concatenate(state.F) if rows else np.zeros(0)
    G = np.concatenate(state.G) if rows else np.zeros((0, len(setup.constraints)))
    done = np.concatenate(state.completed) if rows else np.zeros(0, bool)
    st = np.concatenate(state.status) if rows else np.zeros(0, object)
    feas = done & np.isfinite(F) & np.all(G <= 0, axis=1)
    gens = np.concatenate([np.full(x.shape[0], g + 1) for g, x in enumerate(state.X)]) \
        if rows else np.zeros(0, int)
    idx = np.concatenate([np.arange(x.shape[0]) for x in state.X]) if rows else np.zeros(0)
    data: dict[str, Any] = {"generation": gens.astype(int), "index": idx.astype(int)}
    for j, p in enumerate(specs):
        data[p.path] = X[:, j]
    data["objective"] = F
    for c, expr in enumerate(setup.constraints):
        data[f"g: {expr}"] = G[:, c]
    data["completed"] = done
    data["feasible"] = feas
    data["status"] = [s if s != "ok" or f else "constraint violated"
                      for s, f in zip(st, feas, strict=True)]
    df = pd.DataFrame(data)
    history, best, off = [], None, 0
    for g, x in enumerate(state.X):
        sl = slice(off, off + x.shape[0])
        off += x.shape[0]
        fg = np.where(feas[sl], F[sl], np.inf)
        gb = float(fg.min()) if np.any(feas[sl]) else None
        if gb is not None and (best is None or gb < best):
            best = gb
        history.append({"generation": g + 1, "evaluations": off, "best_objective": best,
                        "generation_best": gb, "feasible": int(feas[sl].sum())})
    best_params, best_obj, best_sc = None, None, []
    if np.any(feas):
        i = int(np.argmin(np.where(feas, F, np.inf)))
        best_params = {p.path: float(X[i, j]) for j, p in enumerate(specs)}
        best_obj = float(F[i])
        paths = [parse_path(p) for p in setup.params]
        best_sc = [with_values(b, paths, X[i], [None] * len(paths)) for b in setup.scenarios]
    return TuneResult(specs, state.algorithm, state.population, state.generations, state.seed,
                      len(state.X), status, df, history, best_params, best_obj, best_sc,
                      state.elapsed, setup.objective or "", list(setup.constraints),
                      list(setup.names), backend, out)


def write_results(res: TuneResult, out: Path, state: TuneState) -> dict[str, Path]:
    """Write the result files of a tuning run into ``out`` (each atomically)."""
    import yaml

    from ..io.files import write_atomic
    from .output import html_report, write_figure, write_json, write_table

    paths: dict[str, Path] = {}
    paths["evaluations"], paths["evaluations_csv"] = write_table(out, "evaluations",
                                                                 res.evaluations)
    for k, sc in enumerate(res.best_scenarios):
        name = "best.yaml" if k == 0 else f"best-{k + 1}.yaml"
        sc = dict(sc)
        sc["name"] = f"{sc.get('name', 'scenario')}-tuned"
        paths[name] = write_atomic(out / name, "# tuned by cdpr tune\n"
                                   + yaml.safe_dump(_plain(sc), sort_keys=False))
    figs = []
    if res.history:
        conv, par = res.convergence_figure(), res.parameter_figure()
        paths["convergence"] = write_figure(out / "convergence.png", conv)
        paths["parameters"] = write_figure(out / "parameters.png", par)
        figs = [("Convergence", conv), ("Objective against each parameter", par)]
    summary = res.summary()
    paths["result"] = write_json(out / "result.json", {**summary, "history": res.history})
    import pandas as pd

    best = (pd.DataFrame([{"parameter": k, "best": v} for k, v in res.best_params.items()])
            if res.best_params else pd.DataFrame({"parameter": [], "best": []}))
    intro = (f"{res.algorithm} with a population of {res.population}, "
             f"{res.generations_done} of {res.generations} generations ({res.status}), seed "
             f"{res.seed}, on {', '.join(res.scenario_names)}; objective {res.objective} "
             f"(summed over the scenarios), constraints: "
             f"{', '.join(res.constraints) or 'none'} (and every run completed). "
             f"{int(res.evaluations['feasible'].sum())} of {len(res.evaluations)} evaluations "
             f"feasible; best objective "
             f"{'none' if res.best_objective is None else f'{res.best_objective:.6g}'}; "
             f"{res.elapsed_s:.1f} s on {res.backend}.")
    hist = pd.DataFrame(res.history)
    paths["report"] = write_atomic(out / "report.html", html_report(
        "cdpr tune", intro, [("Best parameters", best), ("Generations", hist)], figs,
        _settings(state)))
    return paths


def _plain(obj: Any) -> Any:
    if isinstance(obj, dict):
        return {str(k): _plain(v) for k, v in obj.items()}
    if isinstance(obj, list | tuple):
        return [_plain(v) for v in obj]
    if isinstance(obj, np.generic):
        return obj.item()
    return obj


def _settings(state: TuneState) -> dict[str, Any]:
    return {"params": [p.text() for p in state.specs], "algorithm": state.algorithm,
            "population": state.population, "generations": state.generations,
            "seed": state.seed, "objective": state.setup.objective,
            "constraints": list(state.setup.constraints),
            "record_every": state.setup.record_every,
            "scenarios": list(state.setup.scenarios)}


def _checkpoint(out: Path, state: TuneState) -> None:
    import cloudpickle

    from ..io.files import write_atomic

    write_atomic(out / "checkpoint.pkl", cloudpickle.dumps(state))


def load_checkpoint(out: str | Path) -> TuneState:
    """The :class:`TuneState` saved in a tuning directory."""
    import pickle

    from .output import check_resumable

    p = check_resumable(out, "tune")
    try:
        state = pickle.loads((p / "checkpoint.pkl").read_bytes())
    except Exception as e:
        raise InputError(f"--resume {p}: checkpoint.pkl cannot be read ({e})") from None
    if not isinstance(state, TuneState) or state.version != CHECKPOINT_VERSION:
        raise InputError(f"--resume {p}: checkpoint.pkl is not a checkpoint of this cdprkit")
    return state


# ----------------------------------------------------------------------------- the loop


def tune(scenarios: Sequence[Any] | Any, params: Sequence[str | ParamSpec], objective: str,
         *, constraints: Sequence[str] = (), algorithm: str = "pso", population: int = 32,
         generations: int = 20, seed: int = 0, record_every: int = 1,
         trajectories: Sequence[dict[str, Any]] | None = None,
         out: str | Path | None = None, write: bool = True,
         backend: LocalBackend | DaskBackend | None = None, scheduler: str | None = None,
         cluster: str | None = None, progress: Progress | None = None,
         cancel: threading.Event | None = None) -> TuneResult:
    """Search the parameters ``params`` that minimise ``objective`` over ``scenarios``.

    Parameters
    ----------
    scenarios : path, dict or Scenario, or a sequence of them
        The objective is summed over them; each constraint must hold in each.
    params : sequence of str or ParamSpec
        ``NAME=LO:HI`` (or ``NAME=LO:HI:log``) with NAME a dotted scenario path.
    objective : str
        Expression over metrics (:mod:`cdprkit.tuning.expressions`), minimised.
    constraints : sequence of str
        ``min_tension >= t_min``, ``no_slack``, ``max_error <= 0.01``, ...; a run that stops
        early is always infeasible.
    algorithm : {"pso", "ga", "de", "cmaes"}
    population, generations : int
        Individuals per generation and generations (``generations * population``
        evaluations; GA may propose fewer when duplicates are removed).
    seed : int
        Seed of the optimiser's random generator.
    record_every : int
        Metrics on every ``record_every``-th control period.
    trajectories : sequence of dict, optional
        Trajectory mappings (``{"type": "circle", ...}``): every scenario is evaluated once
        per trajectory (its own trajectory replaced), each as its own batched rollout; the
        objective is summed over all of them and each constraint must hold in each.
    out : path, optional
        Output directory (created; an existing non-empty one is refused); default
        ``out/tune-<scenario name>``. ``write=False``: no files, no checkpoints.
    backend, scheduler, cluster :
        Where to evaluate: a backend object, a Dask scheduler address, or ``local:N``.
    progress : callable(done, total, best), optional
        Called after every generation.
    cancel : threading.Event, optional
        Set it to stop (status ``cancelled``): checked before every generation and before
        every scenario's (trajectory's) batch within one; an unfinished generation is
        discarded, every finished one is kept (and checkpointed: :func:`resume` redoes the
        discarded one).

    Returns
    -------
    TuneResult

    Raises
    ------
    CdprError
        Bad input, before any simulation (unknown path, LO >= HI, unknown metric,
        population too small, unreachable scheduler, existing output directory).
    TuneInterrupted
        Ctrl-C; the finished generations are written and in ``.result``.
    """
    specs = [parse_param(p) for p in params]
    if not specs:
        raise InputError("give at least one --param NAME=LO:HI")
    check_algorithm(algorithm, population)
    if generations < 1:
        raise InputError(f"--generations {generations}: needs at least 1")
    scs = list(scenarios) if isinstance(scenarios, list | tuple) else [scenarios]
    setup = make_setup(scs, [p.path for p in specs], objective, constraints,
                       record_every=record_every, trajectories=trajectories,
                       check_values=[np.array([p.lo for p in specs]),
                                     np.array([p.hi for p in specs])])
    opt = make_optimizer(algorithm, len(specs), len(setup.constraints) + 1, population, seed)
    state = TuneState(setup, specs, algorithm, population, generations, seed, opt)
    own = backend is None
    be = backend if backend is not None else make_backend(scheduler, cluster)
    try:
        where = None
        if write:
            from .output import claim_dir

            where = claim_dir(out, "tune", setup.names[0])
        return _loop(state, be, where, progress, cancel)
    finally:
        if own:
            be.close()


def resume(out: str | Path, *, generations: int | None = None,
           backend: LocalBackend | DaskBackend | None = None,
           scheduler: str | None = None, cluster: str | None = None,
           progress: Progress | None = None, cancel: threading.Event | None = None
           ) -> TuneResult:
    """Continue the tuning run saved in ``out`` from its last finished generation.

    Parameters
    ----------
    out : path
        The directory of the run (its ``checkpoint.pkl``).
    generations : int, optional
        The run's new total of generations: larger than the saved one adds generations (a
        finished run continues), and the result equals an uninterrupted run of
        ``generations`` with the same seed (the optimisers' steps do not depend on the
        total). Default: the saved total. It cannot be below the generations already done.
    backend, scheduler, cluster, progress, cancel :
        As in :func:`tune`.
    """
    state = load_checkpoint(out)
    if generations is not None:
        if generations < max(state.generation, 1):
            raise InputError(f"--generations {generations}: the run in {out} has already "
                             f"finished {state.generation} generations")
        state.generations = generations
    own = backend is None
    be = backend if backend is not None else make_backend(scheduler, cluster)
    try:
        return _loop(state, be, Path(out), progress, cancel)
    finally:
        if own:
            be.close()


def _loop(state: TuneState, backend: Any, out: Path | None, progress: Progress | None,
          cancel: threading.Event | None) -> TuneResult:
    specs = state.specs
    desc = backend.describe()
    status = "completed"
    try:
        while state.generation < state.generations:
            if cancel is not None and cancel.is_set():
                status = "cancelled"
                break
            if state.stop_reason:
                status = "converged"
                break
            t0 = time.perf_counter()
            U = state.optimizer.ask()
            X = np.stack([p.decode(U[:, j]) for j, p in enumerate(specs)], axis=1)
            try:
                res = backend.evaluate(state.setup, X, cancel=cancel)
            except Cancelled:  # the unfinished generation is discarded
                status = "cancelled"
                break
            F, G, done = res["objective"], res["constraints"], res["completed"]
            ok = done & np.isfinite(F)
            state.optimizer.tell(F, np.concatenate([(~ok).astype(float)[:, None], G], axis=1))
            state.X.append(X)
            state.F.append(F)
            state.G.append(G)
            state.completed.append(done)
            state.status.append(res["status"])
            state.generation += 1
            if getattr(state.optimizer, "stopped", False):
                state.stop_reason = "converged"
            state.elapsed += time.perf_counter() - t0
            if out is not None:
                _checkpoint(out, state)
            if progress is not None:
                best = _best(state)
                progress(state.generation, state.generations, best)
    except KeyboardInterrupt:
        res_i = _result(state, "interrupted", desc, out)
        if out is not None:
            write_results(res_i, out, state)
        raise TuneInterrupted(res_i) from None
    if state.stop_reason and status == "completed" and state.generation < state.generations:
        status = "converged"
    result = _result(state, status, desc, out)
    if out is not None:
        write_results(result, out, state)
    return result


def _best(state: TuneState) -> float | None:
    best = None
    for F, G, d in zip(state.F, state.G, state.completed, strict=True):
        feas = d & np.isfinite(F) & np.all(G <= 0, axis=1)
        if np.any(feas):
            v = float(F[feas].min())
            best = v if best is None else min(best, v)
    return best
