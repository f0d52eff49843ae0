"""``cdpr warmup`` compiles (or loads) every kernel family once; ``make`` runs it at install."""

from __future__ import annotations

import json

from cdprkit.cli import main
from cdprkit.cli import warmup as W
from cdprkit.sim._loop import family_loops


def test_warmup_runs_every_kernel_family(capsys) -> None:
    assert main(["warmup", "--no-batch", "--jobs", "1", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    done = out["compiled"]
    assert any("elastic" in d for d in done) and any("joint_pid" in d for d in done)
    assert "simulate_batch" not in done and out["elapsed_s"] > 0 and out["jobs"] == 1
    assert any("Python loop" in d for d in done)
    loops = family_loops()  # the Python loop's kernels are compiled (or loaded) now
    assert loops.pre_step.signatures and loops.post_step.signatures


def test_the_groups_hold_every_task_once_and_the_batch_beside_its_loop() -> None:
    groups = W._groups(True)
    tasks = [t for g in groups for t in g]
    runs = [sc for kind, sc in tasks if kind == "simulate"]
    assert len(runs) == len(W._CABLE_RUNS) + len(W._LINKAGE_RUNS)
    assert all(sc in runs for sc in (*W._CABLE_RUNS, *W._LINKAGE_RUNS))
    assert sorted(n for kind, n in tasks if kind == "kinematics") == sorted(W._KINEMATICS)
    assert ("open_loop", "p2us3") in tasks  # dynamics.linkage.simulate's kernel
    assert ("python_loop", W._CABLE_RUNS[0]) in tasks  # a controller written in Python
    # the batch kernel calls the cable robots' single-run loop: same process
    cable = next(g for g in groups if ("simulate", W._CABLE_RUNS[0]) in g)
    assert ("batch", W._CABLE_RUNS[1]) in cable
    assert not any(kind == "batch" for g in W._groups(False) for kind, _ in g)
    assert 1 <= W.default_jobs() <= len(groups)


def test_two_processes_do_the_same_work_as_one(capsys) -> None:
    """The parallel path (what ``make install`` runs on a 2-core machine): the workers and
    the last pass in this process report every task, in the order of the serial warm-up."""
    assert W.warm(False, jobs=2) == W.warm(False, jobs=1)
    assert main(["warmup", "--no-batch", "--jobs", "0"]) == 2  # a user mistake
    assert "--jobs" in capsys.readouterr().err
