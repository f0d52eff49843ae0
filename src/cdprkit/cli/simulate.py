"""``cdpr simulate SCENARIO.yaml`` and ``cdpr dynamics ROBOT``."""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Annotated

import typer

from ..errors import CdprError, InputError, KinematicsError
from ._common import (
    FLAG,
    ROBOT_HELP,
    Interrupted,
    JsonOpt,
    compile_notice,
    console,
    err_console,
    parse_numbers,
    print_json,
    table,
    user_pose,
)

if TYPE_CHECKING:
    import numpy as np

    from ..runs import RunWriter
    from ..sim import Prepared, Run, Scenario



def simulate_cmd(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file (see examples/).")],
    out: Annotated[Path | None, typer.Option(
        "--out", help="Run directory (default out/runs/<scenario name>); the files of an "
        "earlier run there are replaced, other files are kept.")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="Override a scenario key: dotted.key=value (YAML value); repeatable.")
    ] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", metavar=FLAG,
                                           help="Skip the PNG plots.")] = False,
    no_csv: Annotated[bool, typer.Option(
        "--no-csv", metavar=FLAG,
        help="Skip timeseries.csv (the Parquet parts hold the same rows).")
    ] = False,
    json_out: JsonOpt = False,
) -> None:
    """Run a closed-loop simulation and write the run directory."""
    from ..runs import RunWriter, finish_run_dir, open_run_dir, write_scenario
    from ..sim import load_scenario

    sc = load_scenario(scenario, set_ or [])
    with compile_notice():  # one line on stderr when numba compiles (cold cache)
        p = _prepare(scenario, sc)
        out_dir = open_run_dir(out if out is not None else Path("out") / "runs" / sc.name,
                               name="--out")
        write_scenario(out_dir, sc.model_dump(mode="json"))
        writer = RunWriter(out_dir, p.columns)
        run = _run(p, writer, progress=not json_out)
    term = run.termination
    if term["reason"] == "interrupted":
        run = _kept(run, writer.rows, p)
        term = run.termination
        finish_run_dir(out_dir, run, p.robot.dof_names, plots=False, csv=False)
        raise Interrupted(f"stopped at t = {term['time']:.4g} s; the {writer.rows} rows "
                          f"simulated are in {out_dir / 'timeseries'} (Parquet), with "
                          f"metadata.json and metrics.json in {out_dir}")
    metrics = finish_run_dir(out_dir, run, p.robot.dof_names, plots=not no_plots,
                             csv=not no_csv)
    stopped = not term.get("completed", False)  # diverged, left the bounds...: exit 1
    if json_out:
        print_json({"out_dir": str(out_dir), "metrics": metrics, "events": run.events,
                    "termination": term})
        if stopped:
            raise typer.Exit(1)
        return
    if stopped:
        why = term.get("message", f"{term['reason']} at t = {term['time']:.4g} s")
        console.print(f"[bold red]stopped early[/]: {why} of {sc.duration:.4g} s "
                      f"({term['steps']} steps); the rows up to the stop are written to "
                      f"{out_dir}", highlight=False)
    else:
        console.print(f"[bold]{sc.name}[/]: {term['reason']} at t = {term['time']:.4g} s "
                      f"({term['steps']} steps); written to {out_dir}")
    tr = metrics.get("tracking", {})
    if tr:
        npos = p.robot.motion.n_position
        rows = [[ax, float(tr["RMSE"][ax]), float(tr["max_abs"][ax]),
                 "m" if j < npos else "rad"] for j, ax in enumerate(tr["RMSE"])]
        for key, label, unit in (("position", "|e_position|", "m"),
                                 ("orientation", "|e_orientation|", "rad")):
            if key in tr:
                rows.append([label, float(tr[key]["RMSE"]), float(tr[key]["max_abs"]), unit])
        console.print(table("tracking error", ["axis", "RMSE", "max |e|", "unit"], rows))
    if "min_tension" in metrics:
        console.print(f"tensions: {metrics['min_tension']:.4g} N to "
                      f"{metrics['max_tension']:.4g} N")
    console.print(f"events: {run.events}")
    if run.events.get("slack_events", 0):
        if sc.plant.model == "elastic":
            console.print("[yellow]warning:[/] cables went slack during the run "
                          "(see slack_<cable> in the time series)")
        else:
            console.print("[yellow]warning:[/] a cable tension went negative: a real cable "
                          "would have gone slack, which the inextensible model cannot "
                          "represent; treat this run as invalid from there on or use "
                          "plant.model: elastic")
    if stopped:
        raise typer.Exit(1)


def _kept(run: Run, rows: int, p: Prepared) -> Run:
    """The run of the ``rows`` rows on disk after a Ctrl-C: the loop's event counters also
    counted periods whose rows were lost, so events and termination are recounted."""
    from ..analysis.metrics import events_from_rows, force_events_from_rows
    from ..dynamics.family import CABLE_EVENTS
    from ..sim.run import Run as RunCls

    kept = RunCls(run.columns, run.data[:rows], dict(run.metadata))
    r = p.robot
    if p.family.events == CABLE_EVENTS:
        need = [f"{s}_{c}" for s in ("tension", "slack") for c in r.cable_names]
        if all(c in kept.columns for c in need):
            kept.metadata["events"] = events_from_rows(kept.signals("tension_"),
                                                       kept.signals("slack_"), r.t_min, r.t_max)
        else:  # not recorded (the scenario's `record` list): the loop's counts, said so
            kept.metadata["events"] = {**run.events, "note": "counted by the loop up to the "
                                       "interrupt (tension and slack were not recorded)"}
    elif any(c.startswith("cmd_") for c in kept.columns):  # a linkage robot: force saturation
        kept.metadata["events"] = force_events_from_rows(kept.signals("cmd_"), r.f_min,
                                                         r.f_max)
    else:
        kept.metadata["events"] = {**run.events, "note": "counted by the loop up to the "
                                   "interrupt (the commands were not recorded)"}
    kept.metadata["termination"] = {**run.termination, "steps": rows,
                                    "time": float(kept.t[-1]) if rows else 0.0}
    return kept


def _prepare(path: Path, sc: Scenario) -> Prepared:
    """:func:`~cdprkit.sim.prepare` the scenario; its errors name the scenario file."""
    from ..control.python_object import python_object_name
    from ..sim import prepare

    code = python_object_name(sc.controller)
    if code is not None:  # the user's own scenario file: allowed, and said
        err_console.print(f"importing the controller from {code} (named by {path})",
                          highlight=False, soft_wrap=True)
    try:
        return prepare(sc, allow_python=True)
    except CdprError as e:
        msg = str(e)
        if msg.startswith(str(path)):
            raise
        raise type(e)(f"{path}: {msg}") from None


def _run(p: Prepared, writer: RunWriter, progress: bool) -> Run:
    """Run ``p``, streaming the rows to ``writer`` (with ``progress``, a progress bar).

    A Ctrl-C in the loop or while a part is written returns the rows stored so far
    (termination reason ``interrupted``); one in the progress bar's start-up raises
    :class:`Interrupted`.
    """
    from functools import partial

    from ..sim import run_prepared

    run = partial(run_prepared, p, chunk_steps=max(1000, p.K // 20),
                  on_chunk=writer.write_chunk, on_interrupt="return")
    try:
        if not progress:
            return run()
        from rich.progress import Progress

        with Progress(console=console, transient=True) as prog:
            task = prog.add_task(f"simulating {p.scenario.name}", total=p.K)
            return run(progress=lambda done, total: prog.update(task, completed=done))
    except KeyboardInterrupt:
        raise Interrupted(f"the {writer.rows} rows written so far are in {writer.ts} "
                          "(Parquet); the run stopped before it could return, so "
                          "metadata.json and metrics.json are missing") from None


def dynamics_cmd(
    robot: Annotated[str, typer.Argument(help=ROBOT_HELP, show_default=False)],
    pose: Annotated[str, typer.Option("--pose", help="Pose: m, then degrees.")],
    tensions: Annotated[str, typer.Option("--tensions", help="Cable tensions (N).")],
    twist: Annotated[str | None, typer.Option(
        "--twist", help="Twist: v_x, v_y[, v_z] in m/s, then the angular velocity about the "
        "world axes (w_z, or w_x, w_y, w_z) in deg/s; default zero.")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Platform acceleration for given cable tensions (rigid cables, no winch)."""
    import numpy as np

    from ..dynamics import forward_dynamics
    from ..model import load_robot

    r = load_robot(robot)
    q = user_pose(r, pose)
    nu = np.zeros(r.n_dof)
    if twist is not None:
        nu = _values(twist, "--twist", r.n_dof, list(r.dof_names))
        nu[r.motion.n_position:] = np.deg2rad(nu[r.motion.n_position:])
    t = _values(tensions, "--tensions", r.n_cables, list(r.cable_names))
    try:
        acc = forward_dynamics(r, q, nu, t)
    except KinematicsError as e:  # name the option the pose came from
        raise InputError(f"--pose: {e}") from None
    except InputError as e:
        raise InputError(f"--tensions / --twist: {e}") from None
    if json_out:
        print_json({"robot": r.name, "pose": q, "twist": nu, "accel": acc})
        return
    from ..sim.run import twist_names

    names = [f"d{v}/dt" for v in twist_names(r.dof_names)]  # d v_x/dt..., d w_x/dt...
    units = ["m/s^2"] * r.motion.n_position + ["rad/s^2"] * (r.n_dof - r.motion.n_position)
    console.print(table(f"platform acceleration of {r.name} (linear, then angular about the "
                        "world axes)", ["", "accel", "unit"],
                        [[d, float(a), u] for d, a, u in zip(names, acc, units, strict=True)]))


def _values(text: str, name: str, k: int, labels: list[str]) -> np.ndarray:
    """Parse ``k`` numbers of the option ``name`` (one per label)."""
    import numpy as np

    v = np.array(parse_numbers(text, name), float)
    if v.shape[0] != k:
        raise InputError(f"{name} needs {k} values ({', '.join(labels)}), got {v.shape[0]}")
    return v


def register(app: typer.Typer) -> None:
    """Add ``simulate`` and ``dynamics`` to ``app``."""
    app.command("simulate")(simulate_cmd)
    app.command("dynamics")(dynamics_cmd)
