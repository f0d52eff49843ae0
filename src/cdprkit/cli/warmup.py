"""``cdpr warmup``: compile the kernels once into numba's disk cache (``make`` runs it after the
install), so that the first ``cdpr simulate`` of a fresh set-up loads them instead of compiling.

The work comes in two groups that share no large kernel: the cable robots' single-run loop
with its plant paths, controllers and the parallel batch kernel, and the rest (the linkage
family's own loop and its open-loop simulation, the cable robots' Python loop for controllers
written in Python, IK, FK and tensions). With ``--jobs 2`` (the default on a machine with two
or more cores) each group compiles in its own process. numba updates a function's cache
index by reading it, adding its entry and writing it back, so two processes that save
overloads of the same function at once can lose an entry; a last pass in this process
therefore runs every task again, which loads what the workers saved and compiles whatever an
entry lost.
"""

from __future__ import annotations

import os
import time
from typing import Annotated, Any

import typer

from ._common import err_console, print_json

#: one short run per plant path and command kind the library's examples use: the rigid and
#: rigid-winch point-mass paths, the elastic and servo paths, the general rigid-body path
_CABLE_RUNS = (
    {"robot": "planar4", "plant": {"model": "rigid"},
     "controller": {"type": "cartesian_pd", "kp": 900.0, "kd": 60.0}},
    {"robot": "planar4", "plant": {"model": "rigid_winch"},
     "controller": {"type": "smc", "phi": 0.01}},
    {"robot": "planar4", "plant": {"model": "elastic", "substeps": "auto"},
     "controller": {"type": "cartesian_pid"}},
    {"robot": "rehab1r2t", "plant": {"model": "rigid_winch"},
     "controller": {"type": "joint_pid", "output": "servo"}},
    {"robot": "arascam", "plant": {"model": "elastic", "substeps": "auto"},
     "controller": {"type": "wave"}},
    {"robot": "cogiro", "plant": {"model": "rigid"}, "controller": {"type": "computed_torque"}},
)
#: the linkage family (3-[P-2(US)]): its own plant kernels and loop, both of its controllers
_LINKAGE_RUNS = (
    {"robot": "p2us3", "plant": {"model": "rigid"}, "controller": {"type": "asmc"}},
    {"robot": "p2us3", "plant": {"model": "rigid"},
     "controller": {"type": "feedback_linearization"}},
)
#: the robots whose IK (one pose and a batch), FK and tension distribution are compiled
_KINEMATICS = ("planar4", "cogiro")


def _groups(batch: bool) -> list[list[tuple[str, Any]]]:
    """The two task groups, ``(kind, argument)`` pairs run by :func:`_run_task`. The batch
    kernel calls the single-run loop, so it joins the cable group (another process would
    compile that loop again)."""
    cable: list[tuple[str, Any]] = [("simulate", sc) for sc in _CABLE_RUNS]
    if batch:
        cable.append(("batch", _CABLE_RUNS[1]))
    rest = [("simulate", sc) for sc in _LINKAGE_RUNS]
    rest.append(("open_loop", _LINKAGE_RUNS[0]["robot"]))  # dynamics.linkage.simulate
    # the Python loop of the cable robots (a controller written in Python, compiled=False):
    # its pre_step / post_step compile apart from the compiled loop (minutes on a fresh
    # cache); it shares no large kernel with the cable group's loop, so it joins this group
    rest.append(("python_loop", _CABLE_RUNS[0]))
    return [cable, rest + [("kinematics", name) for name in _KINEMATICS]]


def _run_task(kind: str, arg: Any) -> str:
    """Run one task (short runs, a short run on the Python loop, a 2-variant batch, the
    linkage robot's open-loop simulation, IK/FK/tensions); returns its name."""
    if kind in ("simulate", "python_loop"):
        from ..sim import simulate

        python = kind == "python_loop"
        simulate({"duration": 0.01, "control_rate": 500.0, **arg},
                 compiled=False if python else None)
        what = "(the Python loop)" if python else arg["controller"]["type"]
        return f"simulate {arg['robot']} {arg['plant']['model']} {what}"
    if kind == "batch":
        from ..sim import simulate_batch

        simulate_batch([{"duration": 0.01, **arg}] * 2)
        return "simulate_batch"
    import numpy as np

    from ..model import load_robot

    robot = load_robot(arg)
    if kind == "open_loop":
        from ..dynamics.linkage import initial_state
        from ..dynamics.linkage import simulate as open_loop

        open_loop(robot, initial_state(robot, robot.home_pose), np.zeros((2, 3)), 1e-3)
        return f"open-loop {arg}"
    from .. import fk, ik
    from ..statics import distribute

    res = ik(robot, robot.home_pose)
    fk(robot, res.lengths, guess=robot.home_pose)
    distribute(robot, robot.home_pose)
    ik(robot, np.repeat(robot.home_pose[None], 128, axis=0))
    return f"ik/fk/tensions {arg}"


def _run_group(index: int, batch: bool) -> list[str]:
    """Every task of group ``index`` of :func:`_groups`, in order (a worker's job)."""
    return [_run_task(kind, arg) for kind, arg in _groups(batch)[index]]


def default_jobs() -> int:
    """Processes for the groups: one per core, at most one per group."""
    return max(1, min(len(_groups(True)), os.cpu_count() or 1))


def warm(batch: bool = True, jobs: int = 1) -> list[str]:
    """Run every kernel family once; returns what ran. The compiled code lands in numba's
    cache next to the sources. ``jobs > 1`` compiles the groups in that many processes
    first, then runs every task once more here (see the module docstring)."""
    groups = _groups(batch)
    if jobs > 1:
        import multiprocessing
        from concurrent.futures import ProcessPoolExecutor

        ctx = multiprocessing.get_context("spawn")  # fresh interpreters: no forked numba state
        with ProcessPoolExecutor(max_workers=min(jobs, len(groups)), mp_context=ctx) as pool:
            list(pool.map(_run_group, range(len(groups)), [batch] * len(groups)))
    return [name for g in range(len(groups)) for name in _run_group(g, batch)]


def register(app: typer.Typer) -> None:
    @app.command("warmup")
    def warmup(
        no_batch: Annotated[bool, typer.Option("--no-batch",
                                               help="Skip the parallel batch kernel.")] = False,
        jobs: Annotated[int | None, typer.Option(
            "--jobs", "-j", min=1,
            help="Processes compiling the kernel groups (default: one per core, at most 2)."
        )] = None,
        json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    ) -> None:
        """Compile the kernels into numba's disk cache (first run only; later runs load it)."""
        t0 = time.perf_counter()
        n_jobs = default_jobs() if jobs is None else jobs
        if json_out:
            done = warm(not no_batch, n_jobs)
        else:
            with err_console.status("compiling kernels (first run only)..."):
                done = warm(not no_batch, n_jobs)
        elapsed = time.perf_counter() - t0
        if json_out:
            print_json({"compiled": done, "elapsed_s": elapsed, "jobs": n_jobs})
        else:
            err_console.print(f"kernels ready ({len(done)} tasks, {elapsed:.1f} s, "
                              f"{n_jobs} process{'es' if n_jobs > 1 else ''})")
