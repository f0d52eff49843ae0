"""``cdpr tune SCENARIO... --param NAME=LO:HI ...`` and ``cdpr sweep SCENARIO --vary ...``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ..errors import InputError
from ._common import Interrupted, console, err_console, print_json, table

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object (SI units).")]
SchedOpt = Annotated[str | None, typer.Option(
    "--scheduler", help="Evaluate on a running Dask scheduler, tcp://HOST:PORT.")]
ClusterOpt = Annotated[str | None, typer.Option(
    "--cluster", help="Evaluate on a local Dask cluster of N process workers: local:N.")]


def _bar(label: str, total: int, quiet: bool) -> Any:
    """A rich progress bar on stderr (or nothing with --json)."""
    if quiet:
        return None
    from rich.progress import BarColumn, MofNCompleteColumn, Progress, TextColumn, TimeElapsedColumn

    prog = Progress(TextColumn("{task.description}"), BarColumn(), MofNCompleteColumn(),
                    TimeElapsedColumn(), TextColumn("{task.fields[best]}"),
                    console=err_console, transient=True)
    prog.start()
    prog.add_task(label, total=total, best="")
    return prog


def _or(value: Any, default: Any) -> Any:
    """``value``, or ``default`` when the option was not given."""
    return default if value is None else value


def tune_cmd(
    scenario: Annotated[list[Path] | None, typer.Argument(
        help="Scenario YAML file(s); the objective is summed over them.",
        show_default=False)] = None,
    param: Annotated[list[str] | None, typer.Option(
        "--param", help="NAME=LO:HI (or NAME=LO:HI:log), NAME a dotted scenario path such "
        "as controller.kp or controller.kp[0]; repeatable.")] = None,
    algorithm: Annotated[str | None, typer.Option(
        "--algorithm", help="pso, ga, de or cmaes (default pso).")] = None,
    population: Annotated[int | None, typer.Option(
        "--population", help="Individuals per generation (default 32).")] = None,
    generations: Annotated[int | None, typer.Option(
        "--generations", help="Generations (default 20); with --resume the new total "
        "(larger than the saved one: continue with more generations).")] = None,
    objective: Annotated[str | None, typer.Option(
        "--objective", help="Expression over metrics to minimise, summed over the "
        "scenarios and trajectories, e.g. 'rmse' or 'ITAE + 1e-6 * effort' "
        "(docs/tuning.md); default rmse.")] = None,
    constraint: Annotated[list[str] | None, typer.Option(
        "--constraint", help="e.g. 'min_tension >= t_min', no_slack; must hold in every "
        "scenario and trajectory; repeatable.")] = None,
    trajectories: Annotated[Path | None, typer.Option(
        "--trajectories", help="YAML file with a list of trajectory mappings: every "
        "scenario is evaluated once per trajectory (its own one replaced), each as its own "
        "batched rollout.", show_default=False)] = None,
    seed: Annotated[int | None, typer.Option(
        "--seed", help="Seed of the optimiser (default 0).")] = None,
    record_every: Annotated[int | None, typer.Option(
        "--record-every", help="Metrics on every k-th control period (default 1).")] = None,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Output directory (new or empty; default out/tune-<scenario>).")] = None,
    resume: Annotated[Path | None, typer.Option(
        "--resume", help="Continue the run saved in this directory from its last finished "
        "generation (no SCENARIO then; only --generations, --scheduler, --cluster, --json "
        "apply).")] = None,
    scheduler: SchedOpt = None,
    cluster: ClusterOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Tune scenario parameters (gains) with PSO, GA, DE or CMA-ES over batched rollouts."""
    from .. import tuning

    if resume is not None:
        given = {"SCENARIO": scenario, "--param": param, "--algorithm": algorithm,
                 "--population": population, "--objective": objective,
                 "--constraint": constraint, "--trajectories": trajectories, "--seed": seed,
                 "--record-every": record_every, "--out": out}
        extra = [k for k, v in given.items() if v is not None and v != []]
        if extra:
            raise InputError(f"--resume DIR continues a saved run with its own settings: "
                             f"give no {', '.join(extra)} (only --generations, --scheduler, "
                             f"--cluster, --json)")
        tuning.load_checkpoint(resume)  # a bad directory fails before connecting
    elif not scenario:
        raise InputError("give a SCENARIO file (or --resume DIR)")
    state: dict[str, Any] = {"bar": None}

    def progress(done: int, total: int, best: float | None) -> None:
        if state["bar"] is None:
            state["bar"] = _bar("tuning", total, json_out)
        bar = state["bar"]
        if bar is not None:
            bar.update(bar.task_ids[0], completed=done,
                       best="" if best is None else f"best {best:.4g}")

    try:
        if resume is not None:
            res = tuning.resume(resume, generations=generations, scheduler=scheduler,
                                cluster=cluster, progress=progress)
        else:
            trajs = (tuning.read_trajectories(trajectories) if trajectories is not None
                     else None)
            res = tuning.tune([str(s) for s in scenario or []], param or [],
                              _or(objective, "rmse"), constraints=constraint or [],
                              algorithm=_or(algorithm, "pso"),
                              population=_or(population, 32),
                              generations=_or(generations, 20), seed=_or(seed, 0),
                              record_every=_or(record_every, 1), trajectories=trajs,
                              out=out, scheduler=scheduler, cluster=cluster,
                              progress=progress)
    except tuning.TuneInterrupted as e:
        r = e.result
        raise Interrupted(f"{r.generations_done} finished generations "
                          f"({len(r.evaluations)} evaluations) are in {r.out}; continue "
                          f"with `cdpr tune --resume {r.out}`") from None
    finally:
        if state["bar"] is not None:
            state["bar"].stop()
    if json_out:
        print_json(res.summary())
    else:
        console.print(f"[bold]{res.algorithm}[/]: {res.generations_done} generations, "
                      f"{len(res.evaluations)} evaluations "
                      f"({int(res.evaluations['feasible'].sum())} feasible), {res.status}, "
                      f"{res.elapsed_s:.1f} s on {res.backend}")
        if res.best_params is not None:
            console.print(table(f"best: {res.objective} = {res.best_objective:.6g}",
                                ["parameter", "value"],
                                [[k, float(v)] for k, v in res.best_params.items()]))
        else:
            console.print("[yellow]no feasible evaluation[/]")
        console.print(f"written to {res.out}", highlight=False, soft_wrap=True)
    if res.best_params is None:
        raise typer.Exit(1)


def sweep_cmd(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file.", show_default=False)],
    vary: Annotated[list[str] | None, typer.Option(
        "--vary", help="NAME=U(a,b), NAME=N(mu,sigma) or NAME=[v1,v2,...]; repeatable.")
    ] = None,
    samples: Annotated[int, typer.Option("--samples", help="Monte Carlo samples.")] = 100,
    seed: Annotated[int, typer.Option("--seed", help="Seed of the draws.")] = 0,
    record_every: Annotated[int, typer.Option(
        "--record-every", help="Metrics on every k-th control period.")] = 1,
    out: Annotated[Path | None, typer.Option(
        "--out", help="Output directory (new or empty; default out/sweep-<scenario>).")
    ] = None,
    scheduler: SchedOpt = None,
    cluster: ClusterOpt = None,
    json_out: JsonOpt = False,
) -> None:
    """Monte Carlo robustness: statistics, quantiles and failure rate of every metric."""
    from .. import tuning

    state: dict[str, Any] = {"bar": None}

    def progress(done: int, total: int) -> None:
        if state["bar"] is None:
            state["bar"] = _bar("sweeping", total, json_out)
        if state["bar"] is not None:
            state["bar"].update(state["bar"].task_ids[0], completed=done)

    try:
        res = tuning.sweep(str(scenario), vary or [], samples, seed=seed,
                           record_every=record_every, out=out, scheduler=scheduler,
                           cluster=cluster, progress=progress)
    except tuning.SweepInterrupted as e:
        r = e.result
        if r is None:
            raise Interrupted("the sweep was stopped before its first chunk finished") \
                from None
        raise Interrupted(f"the {len(r.samples)} samples evaluated are in {r.out}") from None
    finally:
        if state["bar"] is not None:
            state["bar"].stop()
    if json_out:
        print_json(res.summary())
        return
    keys = ("rmse", "max_error", "min_tension", "effort")
    rows = [[r["metric"], r["mean"], r["std"], r["q05"], r["median"], r["q95"]]
            for r in res.stats.to_dict("records") if r["metric"] in keys]
    console.print(table(f"{res.scenario}: {len(res.samples)} samples, failure rate "
                        f"{100 * res.failure_rate:.1f} % (SI units)",
                        ["metric", "mean", "std", "q05", "median", "q95"], rows, "{:.4g}"))
    console.print(f"written to {res.out}", highlight=False, soft_wrap=True)


TUNE_HELP = (
    "Tune scenario parameters (gains) with PSO, GA, DE or CMA-ES over batched rollouts.\n\n"
    "Each generation is one batched rollout per scenario (and per trajectory of "
    "--trajectories); the objective is summed over them. A checkpoint is written after "
    "every generation: Ctrl-C keeps every finished generation (exit 130), `--resume DIR` "
    "continues, `--resume DIR --generations G` adds generations, with the result of an "
    "uninterrupted run of the same seed. Exit 1: no feasible evaluation.")


def register(app: typer.Typer) -> None:
    """Add ``tune`` and ``sweep`` to ``app``."""
    app.command("tune", help=TUNE_HELP)(tune_cmd)
    app.command("sweep")(sweep_cmd)
