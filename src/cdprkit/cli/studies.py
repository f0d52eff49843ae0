"""``cdpr study NAME`` (paper studies) and ``cdpr demo`` (the quick inel-smc study)."""

from __future__ import annotations

from pathlib import Path
from typing import Annotated, Any

import typer

from ._common import FLAG, JsonOpt, compile_notice, console, err_console, print_json, table


def _summary(res: Any, paths: dict[str, Any]) -> dict[str, Any]:
    return {"study": res.study, "title": res.title, "seed": res.seed, "quick": res.quick,
            "out": str(paths["dir"]), "report": str(paths["report"]),
            "table": str(paths["table"]), "figures": [str(p) for p in paths["figures"]],
            "elapsed_s": res.elapsed, "rows": res.rows, "paper": res.paper}


def _print(res: Any, paths: dict[str, Any], label: str = "report") -> None:
    rows = [[r.get(c, "") for c in res.columns] for r in res.rows]
    console.print(table(f"{res.title} ({'quick' if res.quick else 'full'}, SI units)",
                        res.columns, rows, fmt="{:.4g}"))
    console.print(f"{label}: {paths['report']}", highlight=False, soft_wrap=True)


def _run(name: str, quick: bool, out: Path | None, json_out: bool,
         options: dict[str, Any] | None = None) -> tuple[Any, Any]:
    from .. import studies
    from ..studies.common import check_study_dir

    study = studies.get_study(name)  # unknown names fail before any work
    out = check_study_dir(out if out is not None else studies.default_out(study.name),
                          name="--out")  # a file, foreign files, no permission: before work
    options = options or {}
    run_study = studies.run_study
    if json_out:
        with compile_notice():
            res, paths = run_study(study.name, quick=quick, out=out, **options)
        return res, paths
    from rich.progress import Progress, SpinnerColumn, TextColumn, TimeElapsedColumn

    # a study does not report its progress: a spinner with the elapsed time
    with compile_notice(), Progress(SpinnerColumn(), TextColumn("{task.description}"),
                                    TimeElapsedColumn(), console=err_console,
                                    transient=True) as bar:
        where = f" on {options['port']}" if "port" in options else ""
        bar.add_task(f"running study {study.name} ({'quick' if quick else 'full'}){where}",
                     total=None)
        res, paths = run_study(study.name, quick=quick, out=out, **options)
    return res, paths


def study(
    name: Annotated[str, typer.Argument(help="Study name (one per seed paper; `cdpr study "
                                        "--help` and docs/studies.md list them).",
                                        show_default=False)],
    quick: Annotated[bool, typer.Option("--quick", metavar=FLAG,
                                        help="Reduced version (seconds, for CI).")] = False,
    out: Annotated[Path | None, typer.Option("--out", help="Output directory (default "
                                             "out/study-NAME): new, empty, or written by an "
                                             "earlier study (other files are refused).")] = None,
    port: Annotated[str | None, typer.Option(
        "--port", help="Run the study's cases on Dynamixel servos at this serial port "
        "(latifi-rehab; `cdpr hw emulate` gives an emulated one) instead of simulating.")
    ] = None,
    baud: Annotated[int | None, typer.Option(
        "--baud", help="With --port: baud rate (bps, default 57600).")] = None,
    calibration: Annotated[Path | None, typer.Option(
        "--calibration", help="With --port: calibration file (default: calibrate at the "
        "home pose, where the platform must be).")] = None,
    rate: Annotated[float | None, typer.Option(
        "--rate", help="With --port: control rate on the bus (Hz, default 50).")] = None,
    latency: Annotated[float | None, typer.Option(
        "--latency", help="With --port: the serial adapter's latency (ms, default 16).")
    ] = None,
    json_out: JsonOpt = False,
) -> None:
    """Reproduce a paper's experiment: figures, a table and a comparison with the paper."""
    from ..errors import InputError

    extra = {"baud": baud, "calibration": calibration, "rate": rate, "latency_ms": latency}
    options: dict[str, Any] = {k: v for k, v in extra.items() if v is not None}
    if options and port is None:
        flag = next(iter(options)).replace("latency_ms", "latency")
        raise InputError(f"--{flag} needs --port (it sets how the study talks to servos)")
    if port is not None:
        options["port"] = port
    from ..hardware.errors import RunStoppedError
    from ._common import Interrupted, print_error

    try:
        res, paths = _run(name, quick, out, json_out, options)
    except RunStoppedError as e:  # a case on the servos stopped early: no answer
        if e.reason == "interrupted":
            raise Interrupted(str(e)) from None
        print_error(str(e))
        raise typer.Exit(1) from None
    if json_out:
        print_json(_summary(res, paths))
    else:
        _print(res, paths)


def demo(
    out: Annotated[Path, typer.Option(
        "--out", help="Output directory: new, empty, or written by an earlier study (other "
        "files are refused).")] = Path("out/demo"),
    json_out: JsonOpt = False,
) -> None:
    """The quick inel-smc study (SMC vs PID, seed 000) on built-in defaults -> report.html."""
    res, paths = _run("inel-smc", True, out, json_out)
    if json_out:
        print_json(_summary(res, paths))
        return
    _print(res, paths, label="demo report written to")


def register(app: typer.Typer) -> None:
    """Add ``study`` and ``demo`` to ``app``."""
    app.command("study")(study)
    app.command("demo")(demo)
