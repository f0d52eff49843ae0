"""Shared CLI helpers: robot argument, number lists, JSON output, rich tables, errors."""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Iterator
from contextlib import contextmanager
from typing import Annotated, Any

import numpy as np
import typer
from rich.console import Console
from rich.markup import escape
from rich.table import Table

from ..errors import InputError
from ..io.files import to_jsonable
from ..model.loading import load_robot
from ..model.robot import Robot

# Wide enough for the tables when the output is piped (rich falls back to 80 columns).
console = Console(width=None if sys.stdout.isatty() else 132)
err_console = Console(stderr=True, width=None if sys.stderr.isatty() else 132)

#: the type column of an on/off option in ``--help`` (typer would print ``<bool>``, as if the
#: option took a value): ``typer.Option("--json", metavar=FLAG, help=...)``
FLAG = "flag"
#: the ``--json`` option of every command
JsonOpt = Annotated[bool, typer.Option("--json", metavar=FLAG,
                                       help="Print one JSON object (SI units), no tables.")]

ROBOT_HELP = "Library robot name (see `cdpr robots`) or path to a robot YAML file."


class Interrupted(Exception):
    """Ctrl-C, after the command saved what it had; the message says what and where.

    :func:`cdprkit.cli.main` prints it on one line and exits with code 130.
    """


def print_error(message: str) -> None:
    """Print a user-facing error without traceback."""
    err_console.print(f"[bold red]error:[/] {escape(message)}", highlight=False,
                      soft_wrap=True)


def print_interrupted(detail: str = "") -> None:
    """Print the one line of an interrupted command (Ctrl-C), with an optional detail."""
    err_console.print("[bold yellow]interrupted[/]" + (f": {escape(detail)}" if detail else ""),
                      highlight=False, soft_wrap=True)


def show_warning(message: Warning | str, category: type[Warning], filename: str, lineno: int,
                 file: Any = None, line: str | None = None) -> None:
    """:func:`warnings.showwarning` of the CLI: one line ``warning: <message>`` on stderr."""
    err_console.print(f"[yellow]warning:[/] {escape(str(message))}", highlight=False,
                      soft_wrap=True)


def wrench_names(robot: Robot) -> list[str]:
    """Names of the wrench (structure-matrix row) components: forces ``f_x, f_y[, f_z]``
    (N), then moments about the world axes ``m_z`` (planar) or ``m_x, m_y, m_z`` (N m)."""
    npos = robot.motion.n_position
    n_ang = robot.n_dof - npos
    moments = {0: [], 1: ["m_z"], 3: ["m_x", "m_y", "m_z"]}[n_ang]
    return [f"f_{d}" for d in robot.dof_names[:npos]] + moments


def user_pose(robot: Robot, text: str | None, name: str = "--pose") -> np.ndarray:
    """The pose typed as option ``name`` (positions in m, angles in degrees) in SI units,
    checked against the robot's bounds with a message in the user's units (degrees)."""
    from ..errors import PoseError
    from ..kinematics.poses import as_poses, pose_from_user

    q = pose_from_user(robot, parse_numbers(text, name) or [])
    if q.shape == (robot.n_dof,) and np.all(np.isfinite(q)):
        npos = robot.motion.n_position
        for j, (v, lo, hi) in enumerate(zip(q, robot.lower, robot.upper, strict=True)):
            slack = 1e-9 * (1.0 + abs(hi - lo))
            if not lo - slack <= v <= hi + slack:
                if j < npos:
                    shown = f"{v:.6g} m lies outside the workspace bounds [{lo:.6g}, {hi:.6g}] m"
                else:
                    shown = (f"{math.degrees(v):.6g} deg lies outside the workspace bounds "
                             f"[{math.degrees(lo):.6g}, {math.degrees(hi):.6g}] deg")
                raise PoseError(f"{name} component {robot.dof_names[j]} = {shown} of robot "
                                f"{robot.name!r} (`cdpr show {robot.name}`)")
    return as_poses(robot, q, name=name)


def pose_text(robot: Robot, q: Any) -> str:
    """A pose as the user types it: positions in m, angles in degrees."""
    npos = robot.motion.n_position
    vals = [f"{v:.6g} m" for v in q[:npos]] + [f"{math.degrees(v):.6g} deg" for v in q[npos:]]
    return ", ".join(f"{d} = {v}" for d, v in zip(robot.dof_names, vals, strict=True))


COMPILE_NOTICE = "compiling kernels (first run only; later runs reuse the cache)…"


def _notice_wanted() -> bool:
    """The notice is for people at a terminal; piped or captured stderr stays clean."""
    return bool(err_console.is_terminal)


@contextmanager
def compile_notice() -> Iterator[None]:
    """Print :data:`COMPILE_NOTICE` once on stderr when numba compiles a cdprkit kernel.

    numba raises its ``numba:compile`` event only on a cache miss (a cache hit loads the
    machine code from ``__pycache__``), so the line appears exactly when the cache is cold:
    on the first run, or after the source of a kernel changed. Only on a terminal.
    """
    if not _notice_wanted():
        yield
        return
    from numba.core import event

    shown = False

    class _Notice(event.Listener):
        def on_start(self, ev: Any) -> None:
            nonlocal shown
            data = ev.data if isinstance(ev.data, dict) else {}
            func = getattr(data.get("dispatcher"), "py_func", None)
            if not shown and str(getattr(func, "__module__", "")).startswith("cdprkit"):
                shown = True
                err_console.print(COMPILE_NOTICE, highlight=False, soft_wrap=True)

        def on_end(self, ev: Any) -> None:
            pass

    with event.install_listener("numba:compile", _Notice()):
        yield


def robot_arg(name: str) -> Robot:
    """Load the robot named on the command line."""
    return load_robot(name)


def parse_numbers(text: str | None, name: str) -> list[float] | None:
    """Parse ``"1, 2 3"`` (commas and/or spaces) into floats; clear error on bad input."""
    if text is None:
        return None
    parts = [p for p in text.replace(",", " ").split() if p]
    if not parts:
        raise InputError(f"{name}: expected numbers, got an empty value")
    out = []
    for p in parts:
        try:
            v = float(p)
        except ValueError:
            raise InputError(f"{name}: {p!r} is not a number") from None
        if not math.isfinite(v):
            raise InputError(f"{name}: {p!r} is not a finite number")
        out.append(v)
    return out


def print_json(obj: dict[str, Any]) -> None:
    """Print one JSON object on stdout and nothing else."""
    sys.stdout.write(json.dumps(to_jsonable(obj)) + "\n")
    sys.stdout.flush()


def table(title: str, columns: list[str], rows: list[list[Any]], fmt: str = "{:.6g}") -> Table:
    """A rich table; floats formatted with ``fmt``.

    A number is never cut short (``1.2e-0…``): numeric cells do not wrap and every column
    is at least as wide as its widest number or label; print the table with
    :func:`print_table` so that a terminal too narrow for it wraps lines instead of cropping
    them.
    """
    cells = [[fmt.format(v) if isinstance(v, float | np.floating) else str(v) for v in r]
             for r in rows]
    t = Table(title=title, title_justify="left")
    for j, c in enumerate(columns):
        col = [row[j] for row in cells if j < len(row)]
        numeric = any(isinstance(raw[j], int | float | np.number) for raw in rows
                      if j < len(raw))
        widest = max((len(x) for x in col), default=0)
        t.add_column(c, justify="right" if c not in ("", "cable", "name") else "left",
                     no_wrap=numeric, overflow="fold", min_width=widest or None)
    for r in cells:
        t.add_row(*r)
    return t


def print_table(t: Table) -> None:
    """Print a :func:`table` on stdout at its natural width: on a terminal too narrow for
    it the lines wrap, but no cell is shrunk, cropped or cut short."""
    from rich.measure import Measurement

    need = Measurement.get(console, console.options.update(width=10_000), t).maximum
    width = console.width
    console.width = max(need, width)  # Console.print clamps its width= to this
    try:
        console.print(t, crop=False)
    finally:
        console.width = width
