"""Every benchmark case runs (once, untimed), so the benchmark code cannot rot."""

from __future__ import annotations

import importlib
import json
import sys
from pathlib import Path

import numpy as np
import pytest

BENCH = Path(__file__).resolve().parents[1] / "benchmarks"
sys.path.insert(0, str(BENCH))
MODULES = sorted(p.stem for p in BENCH.glob("bench_*.py"))


@pytest.mark.parametrize("module", MODULES)
def test_cases_run_once(module):
    mod = importlib.import_module(module)
    cases = mod.cases(True)
    assert cases, f"{module}.cases() returned no case"
    names = [c.name for c in cases]
    assert len(set(names)) == len(names)
    for case in cases:
        assert isinstance(case.items, int) and case.items >= 1
        assert case.api in ("public", "kernel") and case.threads >= 1
        case.ours()
        if case.peer_fn is not None:
            assert case.peer
            case.peer_fn()
        if case.check is not None:  # the peer computes what cdprkit computes
            case.check()


def test_every_peer_of_kinematics_and_statics_is_checked():
    """No peer of these modules is timed without an agreement check."""
    for module in ("bench_kinematics", "bench_statics"):
        for c in importlib.import_module(module).cases(True):
            assert c.peer_fn is None or c.check is not None, c.name


def test_numpy_peer_agrees_with_cdprkit():
    bk = importlib.import_module("bench_kinematics")
    from cdprkit.kinematics import ik, length_jacobian

    robot = bk.robot_8x6()
    Q = np.asarray(robot.home_pose) + np.array([[0.1, -0.2, 0.1, 0.1, -0.1, 0.2]])
    L, _, W = bk.numpy_ik(np.asarray(robot.anchors), np.asarray(robot.attachments), Q)
    res = ik(robot, Q)
    np.testing.assert_allclose(L, res.lengths, atol=1e-12)
    np.testing.assert_allclose(W, res.structure_matrix, atol=1e-12)
    J = bk.numpy_length_jacobian(np.asarray(robot.anchors), np.asarray(robot.attachments), Q[0])
    np.testing.assert_allclose(J, length_jacobian(robot, Q[0]), atol=1e-12)


def test_runner_json_and_timing(capsys):
    run = importlib.import_module("run")
    harness = importlib.import_module("_harness")
    assert run.main(["--json", "-k", "no-such-case"]) == 0
    assert json.loads(capsys.readouterr().out) == []
    row = run.run_case(harness.Case("t", lambda: None, "p", lambda: None, 3, ">= 1"), True)
    assert set(row) >= {"name", "ours_us", "peer", "peer_us", "ratio", "items", "target",
                        "threads", "api"}
    assert row["ours_us"] > 0 and row["ratio"] > 0
    assert row["threads"] == {"ours": 1, "peer": 1} and row["api"] == "public"
    # interleaved: after the warm-up and loop counts, the samples alternate ours / peer
    calls: list[str] = []
    harness.time_pair(lambda: calls.append("o"), lambda: calls.append("p"), quick=True)
    runs = "".join(calls).replace("oo", "o").replace("pp", "p")
    while "oo" in runs or "pp" in runs:
        runs = runs.replace("oo", "o").replace("pp", "p")
    assert runs.count("op") >= 5  # at least 5 rounds, each ours then peer
    bad = harness.Case("t3", lambda: None, "p", lambda: None, 1, check=lambda: 1 / 0)
    with pytest.raises(ZeroDivisionError):
        run.run_case(bad, True)
    run.print_table([row])
    assert "t" in capsys.readouterr().out


def test_numpy_sim_peers_agree_with_cdprkit():
    """The NumPy RK4 and solve_ivp peers of bench_sim are independent implementations of the
    same winch-coupled planar4 model and Cartesian PD: they must follow our run."""
    bs = importlib.import_module("bench_sim")
    from cdprkit.sim import prepare, run_prepared

    sc = {**bs.PLANAR, "duration": 0.049,
          "trajectory": {"type": "circle", "radius": 0.05, "period": 0.5},
          "initial": {"pose": [0.03, -0.02], "twist": [0.1, -0.05]}}
    p = prepare(sc)
    run = run_prepared(p)
    ours = np.column_stack([run["x"], run["y"], run["v_x"], run["v_y"]])
    assert np.abs(ours[-1] - ours[0]).max() > 1e-2  # it moves
    peer = bs.NumpyPlanar(p)
    xs = peer.rk4(p, len(run))
    np.testing.assert_allclose(xs, ours, rtol=0, atol=1e-12)
    cmd = np.array([peer.control(x, r) for x, r in zip(xs, p.refs, strict=False)])
    np.testing.assert_allclose(cmd, run.signals("cmd_"), rtol=1e-12, atol=1e-9)
    np.testing.assert_allclose(peer.solve_ivp(p, len(run)), ours, rtol=0, atol=1e-8)


def test_report_verdicts_are_computed_from_the_row():
    """RESULTS.md's "meets target" column reads each target's clauses against the row."""
    from report import verdict

    def row(target, ours_us=2.0, ratio=None, items=1, value=None):
        return {"target": target, "ours_us": ours_us, "ratio": ratio, "items": items,
                "value": value}

    assert verdict(row("<= 3 us, >= 4x", 2.9, 4.1)) == "yes"
    assert verdict(row("<= 3 us, >= 4x", 3.1, 9.0)) == "no"  # the time clause fails
    assert verdict(row("<= 3 us, >= 4x", 2.0, 3.9)) == "no"  # the ratio clause fails
    assert verdict(row("ours <= 1.5x the peer's time (ratio >= 0.67)", 9.0, 0.7)) == "yes"
    assert verdict(row("ours <= 1.5x the peer's time (ratio >= 0.67)", 9.0, 0.6)) == "no"
    assert verdict(row(">= 5e6 robot-steps/s on 2 cores", 200.0, items=1000)) == "yes"
    assert verdict(row(">= 5e6 robot-steps/s on 2 cores", 300.0, items=1000)) == "no"
    assert verdict(row("< 30 s (30e6 us)", 29e6)) == "yes"
    assert verdict(row("< 30 s (30e6 us)", 31e6)) == "no"
    assert verdict(row("> 1 (batched generation faster)", ratio=1.2)) == "yes"
    assert verdict(row("<= 1.3x (record_every=1)", None, value=1.04)) == "yes"
    assert verdict(row("<= 1.3x (record_every=1)", None, value=1.4)) == "no"
    assert verdict(row("cost per step only; not the same system", ratio=2.0)) == ""


def test_results_page_tables_are_generated_from_their_json():
    """Every table of RESULTS.md is report.py's rendering of the JSON it names."""
    from report import HERE, blocks, render

    found = blocks((HERE / "RESULTS.md").read_text())
    assert len(found) >= 4
    for kind, name, body in found:
        assert body == render(kind, HERE / name) + "\n", (
            f"RESULTS.md block {name} is stale: run `python benchmarks/report.py --update`")
