"""``cdpr warmup``: compile the kernels once into numba's disk cache (``make`` runs it after the
install), so that the first ``cdpr simulate`` of a fresh set-up loads them instead of compiling.
"""

from __future__ import annotations

import time
from typing import Annotated

import typer

from ._common import err_console, print_json

#: one short run per plant path and command kind the library's examples use: the rigid and
#: rigid-winch point-mass paths, the elastic and servo paths, the general rigid-body path, the
#: linkage family
_RUNS = (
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
    # the linkage family (3-[P-2(US)]): its own plant kernels and loop, both of its controllers
    {"robot": "p2us3", "plant": {"model": "rigid"}, "controller": {"type": "asmc"}},
    {"robot": "p2us3", "plant": {"model": "rigid"},
     "controller": {"type": "feedback_linearization"}},
)


def warm(batch: bool = True) -> list[str]:
    """Run every kernel family once (short runs, a 2-variant batch, IK, FK, tensions); returns
    what ran. The compiled code lands in numba's cache next to the sources."""
    import numpy as np

    from .. import fk, ik
    from ..model import load_robot
    from ..sim import simulate, simulate_batch
    from ..statics import distribute

    done = []
    for sc in _RUNS:
        simulate({"duration": 0.01, "control_rate": 500.0, **sc})
        done.append(f"simulate {sc['robot']} {sc['plant']['model']} {sc['controller']['type']}")
    if batch:
        simulate_batch([{"duration": 0.01, **_RUNS[1]}] * 2)
        done.append("simulate_batch")
    for name in ("planar4", "cogiro"):
        robot = load_robot(name)
        res = ik(robot, robot.home_pose)
        fk(robot, res.lengths, guess=robot.home_pose)
        distribute(robot, robot.home_pose)
        ik(robot, np.repeat(robot.home_pose[None], 128, axis=0))
        done.append(f"ik/fk/tensions {name}")
    return done


def register(app: typer.Typer) -> None:
    @app.command("warmup")
    def warmup(
        no_batch: Annotated[bool, typer.Option("--no-batch",
                                               help="Skip the parallel batch kernel.")] = False,
        json_out: Annotated[bool, typer.Option("--json", help="Print one JSON object.")] = False,
    ) -> None:
        """Compile the kernels into numba's disk cache (first run only; later runs load it)."""
        t0 = time.perf_counter()
        if json_out:
            done = warm(not no_batch)
        else:
            with err_console.status("compiling kernels (first run only)..."):
                done = warm(not no_batch)
        elapsed = time.perf_counter() - t0
        if json_out:
            print_json({"compiled": done, "elapsed_s": elapsed})
        else:
            err_console.print(f"kernels ready ({len(done)} groups, {elapsed:.1f} s)")
