"""Tuning (issue 16): adding generations on resume, several trajectories per scenario, and
interruptions in the middle of a generation."""

from __future__ import annotations

import functools
import inspect
import pickle
import threading

import numpy as np
import pandas as pd
import pytest
import yaml

from cdprkit.errors import CdprError, InputError
from cdprkit.tuning import Evaluator, TuneInterrupted, make_setup, resume, tune
from conftest import run_error, run_json

SC = {"name": "p4", "robot": "planar4", "duration": 0.3, "control_rate": 1000.0,
      "plant": {"model": "rigid_winch"},
      "controller": {"type": "cartesian_pid", "kp": 400.0, "ki": 1000.0, "kd": 40.0},
      "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0}}
PARAMS = ["controller.kp=100:3000", "controller.kd=5:100"]
TRAJS = [{"type": "circle", "radius": 0.03, "period": 1.0},
         {"type": "square", "side": 0.1, "period": 2.0}]


def _same(a, b) -> None:
    pd.testing.assert_frame_equal(a.evaluations, b.evaluations)
    assert a.best_params == b.best_params and a.best_objective == b.best_objective
    assert a.history == b.history


# ----------------------------------------------------------------------------- more generations


@pytest.mark.parametrize("algorithm", ["pso", "cmaes", "ga", "de"])
def test_resume_adds_generations(tmp_path, algorithm):
    kw = dict(algorithm=algorithm, population=4, seed=11, constraints=["min_tension >= t_min"])
    full = tune(SC, PARAMS, "rmse", generations=4, out=tmp_path / "a", **kw)
    short = tune(SC, PARAMS, "rmse", generations=2, out=tmp_path / "b", **kw)
    assert short.status == "completed" and short.generations_done == 2
    longer = resume(tmp_path / "b", generations=4)
    assert longer.generations_done == 4 and longer.generations == 4
    _same(longer, full)
    df = pd.read_parquet(tmp_path / "b" / "evaluations.parquet")
    assert sorted(set(df["generation"])) == [1, 2, 3, 4]
    with pytest.raises(InputError, match="already finished 4 generations"):
        resume(tmp_path / "b", generations=3)


def test_cli_resume_with_more_generations(capsys, tmp_path):
    sc = tmp_path / "sc.yaml"
    sc.write_text(yaml.safe_dump(SC))
    args = ["--param", PARAMS[0], "--algorithm", "pso", "--population", "3", "--seed", "2"]
    full = run_json(capsys, "tune", str(sc), *args, "--generations", "3",
                    "--out", str(tmp_path / "a"))
    run_json(capsys, "tune", str(sc), *args, "--generations", "1", "--out", str(tmp_path / "b"))
    more = run_json(capsys, "tune", "--resume", str(tmp_path / "b"), "--generations", "3")
    assert more["generations"] == 3 and more["evaluations"] == 9
    assert more["best_params"] == full["best_params"]
    assert more["best_objective"] == full["best_objective"]
    msg = run_error(capsys, "tune", "--resume", str(tmp_path / "b"), "--seed", "0")
    assert "give no --seed" in msg
    msg = run_error(capsys, "tune", "--resume", str(tmp_path / "b"), "--generations", "2")
    assert "already finished 3 generations" in msg


# ----------------------------------------------------------------------------- trajectories


def test_objective_sums_over_the_trajectories():
    X = np.array([[500.0, 30.0], [1500.0, 60.0]])
    paths = ["controller.kp", "controller.kd"]
    setup = make_setup([SC], paths, "ise", ["min_tension >= t_min"], trajectories=TRAJS)
    assert setup.names == ("p4/1:circle", "p4/2:square")
    assert [s["trajectory"] for s in setup.scenarios] == TRAJS
    both = Evaluator(setup).evaluate(X, keep_metrics=True)
    each = [Evaluator(make_setup([{**SC, "trajectory": t}], paths, "ise",
                                 ["min_tension >= t_min"])).evaluate(X) for t in TRAJS]
    np.testing.assert_allclose(both["objective"], each[0]["objective"] + each[1]["objective"],
                               rtol=1e-14)
    assert not np.allclose(each[0]["objective"], each[1]["objective"], rtol=0.1, atol=0)
    np.testing.assert_array_equal(both["constraints"], np.maximum(each[0]["constraints"],
                                                                  each[1]["constraints"]))
    # two scenario files x two trajectories: four batched rollouts
    two = make_setup([SC, {**SC, "name": "q"}], paths, "ise", [], trajectories=TRAJS)
    assert two.names == ("p4/1:circle", "p4/2:square", "q/1:circle", "q/2:square")


def test_trajectories_are_validated_before_any_simulation(monkeypatch, tmp_path, capsys):
    import cdprkit.sim as sim

    def boom(*a, **k):
        raise AssertionError("simulated")

    monkeypatch.setattr(sim, "simulate_batch", boom)
    with pytest.raises(InputError, match="the list is empty"):
        tune(SC, PARAMS, "rmse", trajectories=[], write=False)
    with pytest.raises(InputError, match=r"trajectories\[1\]: expected a trajectory mapping"):
        tune(SC, PARAMS, "rmse", trajectories=[TRAJS[0], "square"], write=False)
    with pytest.raises(InputError, match="expected a list"):
        tune(SC, PARAMS, "rmse", trajectories=TRAJS[0], write=False)
    with pytest.raises(CdprError, match=r"scenario .p4/2:circle.: trajectory.*radius"):
        tune(SC, PARAMS, "rmse", write=False,
             trajectories=[TRAJS[0], {"type": "circle", "radius": -1.0, "period": 1.0}])
    sc = tmp_path / "sc.yaml"
    sc.write_text(yaml.safe_dump(SC))
    bad = tmp_path / "t.yaml"
    bad.write_text(yaml.safe_dump({"circle": TRAJS[0]}))
    msg = run_error(capsys, "tune", str(sc), "--param", PARAMS[0], "--trajectories", str(bad))
    assert "expected a list of trajectory mappings" in msg


def test_cli_tunes_over_a_trajectory_file(capsys, tmp_path):
    sc = tmp_path / "sc.yaml"
    sc.write_text(yaml.safe_dump(SC))
    tf = tmp_path / "trajectories.yaml"
    tf.write_text(yaml.safe_dump({"trajectories": TRAJS}))
    out = run_json(capsys, "tune", str(sc), "--param", PARAMS[0], "--population", "3",
                   "--generations", "1", "--trajectories", str(tf), "--objective", "ise",
                   "--seed", "4", "--out", str(tmp_path / "o"))
    df = pd.read_parquet(tmp_path / "o" / "evaluations.parquet")
    kp = df.loc[df["objective"].idxmin(), "controller.kp"]
    X = np.array([[kp]])
    parts = [Evaluator(make_setup([{**SC, "trajectory": t}], ["controller.kp"], "ise", [])
                       ).evaluate(X)["objective"][0] for t in TRAJS]
    assert out["best_objective"] == pytest.approx(sum(parts), rel=1e-12)
    best = [yaml.safe_load((tmp_path / "o" / n).read_text()) for n in ("best.yaml",
                                                                        "best-2.yaml")]
    assert [b["trajectory"] for b in best] == TRAJS


# ----------------------------------------------------------------------------- interruptions


def _patched_batch(monkeypatch, when, action):
    """simulate_batch that calls ``action()`` on its ``when``-th call (1-based), first."""
    import cdprkit.sim as sim

    raw, calls = sim.simulate_batch, [0]

    @functools.wraps(raw)  # the same signature (the evaluator looks for `cancel`)
    def batch(*a, **k):
        calls[0] += 1
        if calls[0] == when:
            action()
        return raw(*a, **k)

    monkeypatch.setattr(sim, "simulate_batch", batch)
    return calls


def test_cancel_mid_generation_keeps_the_finished_ones(tmp_path, monkeypatch):
    kw = dict(algorithm="pso", population=3, generations=3, seed=5, trajectories=TRAJS)
    full = tune(SC, PARAMS, "ise", out=tmp_path / "a", **kw)
    token = threading.Event()
    # generation 2, after its first trajectory's batch: the second one is never run
    calls = _patched_batch(monkeypatch, 3, token.set)
    res = tune(SC, PARAMS, "ise", out=tmp_path / "b", cancel=token, **kw)
    assert calls[0] == 3
    assert res.status == "cancelled" and res.generations_done == 1
    assert set(res.evaluations["generation"]) == {1}
    pd.testing.assert_frame_equal(res.evaluations, full.evaluations[
        full.evaluations["generation"] == 1])
    saved = pickle.loads((tmp_path / "b" / "checkpoint.pkl").read_bytes())
    assert saved.generation == 1
    assert set(pd.read_parquet(tmp_path / "b" / "evaluations.parquet")["generation"]) == {1}
    monkeypatch.undo()
    _same(resume(tmp_path / "b"), full)  # the discarded generation is redone


def test_ctrl_c_mid_generation_keeps_the_finished_ones(tmp_path, monkeypatch):
    kw = dict(algorithm="cmaes", population=4, generations=3, seed=6)
    full = tune(SC, PARAMS, "rmse", out=tmp_path / "a", **kw)

    def ctrl_c():
        raise KeyboardInterrupt

    _patched_batch(monkeypatch, 3, ctrl_c)  # inside generation 3's rollout
    with pytest.raises(TuneInterrupted) as ei:
        tune(SC, PARAMS, "rmse", out=tmp_path / "b", **kw)
    assert ei.value.result.generations_done == 2
    df = pd.read_parquet(tmp_path / "b" / "evaluations.parquet")
    assert sorted(set(df["generation"])) == [1, 2]
    monkeypatch.undo()
    _same(resume(tmp_path / "b"), full)


def test_a_cancel_during_a_batch_never_records_cut_runs(monkeypatch):
    import cdprkit.sim as sim

    cancellable = "cancel" in inspect.signature(sim.simulate_batch).parameters
    token = threading.Event()
    _patched_batch(monkeypatch, 2, token.set)  # set as generation 2's batch starts
    res = tune(SC, PARAMS, "rmse", population=3, generations=3, seed=5, cancel=token,
               write=False)
    assert res.status == "cancelled"
    # a batch that stops on the token discards its generation; one that cannot stop
    # finishes it, and the token is seen before generation 3
    assert res.generations_done == (1 if cancellable else 2)
    assert res.evaluations["completed"].all()
    assert not res.evaluations["status"].str.contains("interrupted").any()
