"""``cdpr simulate SCENARIO.yaml`` and ``cdpr dynamics ROBOT``."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated

import typer

from ..kinematics.poses import as_poses, pose_from_user
from ._common import ROBOT_HELP, console, parse_numbers, print_json, table

JsonOpt = Annotated[bool, typer.Option("--json", help="Print one JSON object (SI units).")]


def simulate_cmd(
    scenario: Annotated[Path, typer.Argument(help="Scenario YAML file (see examples/).")],
    out: Annotated[Path | None, typer.Option("--out", help="Output directory.")] = None,
    set_: Annotated[list[str] | None, typer.Option(
        "--set", help="Override a scenario key: dotted.key=value (YAML value); repeatable.")
    ] = None,
    no_plots: Annotated[bool, typer.Option("--no-plots", help="Skip the PNG plots.")] = False,
    json_out: JsonOpt = False,
) -> None:
    """Run a closed-loop simulation and write the run directory."""
    from ..io.runs import RunWriter, finish_run_dir, write_scenario
    from ..sim import load_scenario, prepare, run_prepared

    sc = load_scenario(scenario, set_ or [])
    p = prepare(sc)
    out_dir = out if out is not None else Path("out") / "runs" / sc.name
    write_scenario(out_dir, sc.model_dump(mode="json"))
    writer = RunWriter(out_dir, p.columns)
    chunk = max(1000, p.K // 20)
    if json_out:
        run = run_prepared(p, chunk_steps=chunk, on_chunk=writer.write_chunk)
    else:
        from rich.progress import Progress

        with Progress(console=console, transient=True) as prog:
            task = prog.add_task(f"simulating {sc.name}", total=p.K)
            run = run_prepared(p, chunk_steps=chunk, on_chunk=writer.write_chunk,
                               progress=lambda done, total: prog.update(task, completed=done))
    metrics = finish_run_dir(out_dir, run, p.robot.dof_names, plots=not no_plots)
    if json_out:
        print_json({"out_dir": str(out_dir), "metrics": metrics, "events": run.events,
                    "termination": run.termination})
        return
    term = run.termination
    console.print(f"[bold]{sc.name}[/]: {term['reason']} at t = {term['time']:.4g} s "
                  f"({term['steps']} steps); written to {out_dir}")
    tr = metrics.get("tracking", {})
    if tr:
        rows = [[ax, float(tr["RMSE"][ax]), float(tr["max_abs"][ax])] for ax in tr["RMSE"]]
        console.print(table("tracking error (SI)", ["axis", "RMSE", "max |e|"], rows))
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


def dynamics_cmd(
    robot: Annotated[str, typer.Argument(help=ROBOT_HELP, show_default=False)],
    pose: Annotated[str, typer.Option("--pose", help="Pose: m, then degrees.")],
    tensions: Annotated[str, typer.Option("--tensions", help="Cable tensions (N).")],
    twist: Annotated[str | None, typer.Option(
        "--twist", help="Twist (v in m/s, omega in deg/s); default zero.")] = None,
    json_out: JsonOpt = False,
) -> None:
    """Platform acceleration for given cable tensions (rigid cables, no winch)."""
    import numpy as np

    from ..dynamics import forward_dynamics
    from ..model import load_robot

    r = load_robot(robot)
    q = as_poses(r, pose_from_user(r, parse_numbers(pose, "--pose")), name="--pose",
                 check_bounds=False)
    nu = np.zeros(r.n_dof)
    if twist is not None:
        tw = np.array(parse_numbers(twist, "--twist"), float)
        npos = r.motion.n_position
        if tw.shape[0] == r.n_dof:
            tw[npos:] = np.deg2rad(tw[npos:])
        nu = tw
    acc = forward_dynamics(r, q, nu, parse_numbers(tensions, "--tensions"))
    if json_out:
        print_json({"robot": r.name, "pose": q, "twist": nu, "accel": acc})
        return
    console.print(table(f"platform acceleration of {r.name} (m/s^2, rad/s^2)",
                        ["", "accel"], [[d, float(a)] for d, a in zip(r.dof_names, acc,
                                                                         strict=True)]))


def register(app: typer.Typer) -> None:
    """Add ``simulate`` and ``dynamics`` to ``app``."""
    app.command("simulate")(simulate_cmd)
    app.command("dynamics")(dynamics_cmd)
