"""The scenario's `record` list, batch memory (one array, views), cancellable batches and the
prepared arrays shared between preparations (issue 11)."""

from __future__ import annotations

import json
import threading
import tracemalloc
import warnings

import numpy as np
import pytest

from cdprkit.errors import CdprError, ConfigError, UnknownNameError
from cdprkit.sim import prepare, simulate, simulate_batch

BASE = {"robot": "planar4", "duration": 0.2, "control_rate": 1000.0,
        "plant": {"model": "rigid_winch"},
        "controller": {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
        "initial": {"pose": [0.02, -0.01]}, "trajectory": {"type": "circle", "radius": 0.03,
                                                           "period": 1.0}}
CABLES = ("c1", "c2", "c3", "c4")


def _sc(**kw):
    d = json.loads(json.dumps(BASE))
    d.update(kw)
    return d


def _subset(run, names):
    return run.data[:, [run.columns.index(c) for c in names]]


def test_record_list_keeps_the_asked_columns_bit_identical():
    full = simulate(_sc(sensors={"noise": {"pose": 1e-4}, "seed": 3}))
    sc = _sc(sensors={"noise": {"pose": 1e-4}, "seed": 3}, record=["x", "y", "tension"])
    small = simulate(sc)
    assert small.columns == ["t", "x", "y", *(f"tension_{c}" for c in CABLES)]
    np.testing.assert_array_equal(small.data, _subset(full, small.columns))
    np.testing.assert_array_equal(simulate(sc, compiled=False).data, small.data)
    # groups and single columns, kept in the record row's order, t always first
    full = simulate(BASE)
    run = simulate(_sc(record=["ctrl", "cmd_c2", "pose_ref"]))
    assert run.columns[:3] == ["t", "x_ref", "y_ref"] and "cmd_c2" in run.columns
    assert all(c in run.columns for c in full.columns if c.startswith("ctrl_"))
    assert "cmd_c1" not in run.columns
    np.testing.assert_array_equal(run.data, _subset(full, run.columns))
    # every column named: the default layout
    every = simulate(_sc(record=list(full.columns)))
    assert every.columns == full.columns and prepare(_sc(record=list(full.columns))
                                                     ).record_map.size == 0
    np.testing.assert_array_equal(every.data, full.data)


def test_record_names_are_checked():
    with pytest.raises(ConfigError, match=r"record.*'tensions'.*groups: .*tension.*"
                                          r"columns: .*tension_c1"):
        prepare(_sc(record=["x", "tensions"]))
    with pytest.raises(CdprError, match=r"record.*listed twice"):
        prepare(_sc(record=["x", "x"]))
    with pytest.raises(CdprError, match=r"record.*column or group name"):
        prepare(_sc(record=["x y"]))
    with pytest.raises(CdprError, match=r"record"):
        prepare(_sc(record=[]))


def test_a_missing_column_is_named(tmp_path):
    from cdprkit.analysis.report import load_run
    from cdprkit.errors import InputError
    from cdprkit.runs import run_metrics

    run = simulate(_sc(record=["x", "y", "tension"]))
    with pytest.raises(UnknownNameError, match=r"no signal 'x_ref'.*record"):
        run["x_ref"]
    with pytest.raises(UnknownNameError, match=r"tracking metrics need the columns x_ref, "
                                                r"y_ref.*record"):
        run.require(["x_ref", "y_ref", "x"], "tracking metrics")
    m = run_metrics(run, ("x", "y"))
    assert "tracking" not in m and "x_ref" in m["not_computed"]["tracking"]
    assert m["min_tension"] == pytest.approx(float(run.signals("tension_").min()))
    # the CLI writes the reduced run directory; `cdpr analyze` names what is missing
    from cdprkit.cli import main

    path = tmp_path / "s.json"
    path.write_text(json.dumps(_sc(record=["x", "y", "tension"])))
    out = tmp_path / "run"
    assert main(["simulate", str(path), "--out", str(out), "--no-plots", "--json"]) == 0
    with pytest.raises(InputError, match=r"x_ref, y_ref missing.*record"):
        load_run(out)
    assert main(["analyze", str(out)]) == 2


def test_batch_returns_views_of_one_array_without_nan_rows():
    variants = [_sc(controller={"type": "cartesian_pd", "kp": kp, "kd": 30.0})
                for kp in (200.0, 400.0)]
    variants.append(_sc(initial={"pose": [0.02, -0.01], "twist": [80.0, 0.0]}))  # diverges
    runs = simulate_batch(variants)
    whole = runs[0].data.base  # one (N, rows, columns) array; each run a view of it
    assert whole.ndim == 3 and all(r.data.base is whole for r in runs)
    assert all(np.shares_memory(whole, r.data) for r in runs)
    for v, r in zip(variants, runs, strict=True):
        single = simulate(v)
        np.testing.assert_array_equal(r.data, single.data)
        assert r.termination == single.termination
    stopped = runs[2]
    assert not stopped.termination["completed"] and 0 < len(stopped) < len(runs[0])
    assert np.all(np.isfinite(stopped.data))  # the view ends at the stop: no filler rows
    narrow = simulate_batch([_sc(record=["x", "tension"])] * 2, record_every=3)
    np.testing.assert_array_equal(narrow[1].data, simulate(_sc(record=["x", "tension"])
                                                           ).data[::3])


def test_batch_memory_is_the_recorded_output():
    """Peak memory (tracemalloc: every NumPy allocation) of a batch from scenario dicts: the
    record and little else (the reference and disturbance are shared by the variants)."""
    variants = [_sc(duration=1.0, controller={"type": "cartesian_pd", "kp": 300.0 + i,
                                              "kd": 40.0}) for i in range(16)]
    simulate_batch(variants[:2])
    tracemalloc.start()
    try:
        runs = simulate_batch(variants)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    out = runs[0].data.base.nbytes
    assert out == sum(r.data.nbytes for r in runs)
    assert peak <= 1.3 * out, (peak, out)


def test_batch_cancel_keeps_partial_runs():
    # 64 plant substeps per period: long enough (about 8M substeps) that the first progress
    # report, 10 ms in, comes well before the batch could finish on a quiet machine
    long = [_sc(duration=30.0, trajectory_end="hold",
                plant={"model": "rigid_winch", "substeps": 64},
                controller={"type": "cartesian_pd", "kp": 300.0 + i, "kd": 40.0})
            for i in range(4)]
    token = threading.Event()
    seen: list[tuple[int, int]] = []

    def progress(done, total):
        seen.append((done, total))
        token.set()  # cancel at the first report

    runs = simulate_batch(long, cancel=token, progress=progress, poll=0.01)
    K = 30001
    assert seen and all(t == 4 * K for _, t in seen)
    assert [d for d, _ in seen] == sorted(d for d, _ in seen)
    for v, r in zip(long, runs, strict=True):
        assert r.termination["reason"] == "interrupted" and not r.termination["completed"]
        assert len(r) < K and r.termination["steps"] == len(r)
        if len(r):
            full = simulate({**v, "duration": (len(r) - 1) / 1000.0})
            np.testing.assert_array_equal(r.data, full.data)
    pre = threading.Event()
    pre.set()
    assert [len(r) for r in simulate_batch(long[:2], cancel=pre)] == [0, 0]
    done: list[int] = []
    runs = simulate_batch(long[:2] and [_sc(), _sc()], progress=lambda d, t: done.append(d))
    assert done[-1] == 2 * 201 and all(r.termination["completed"] for r in runs)


def test_prepared_arrays_are_shared_and_warnings_repeat():
    a, b = prepare(BASE), prepare(_sc(controller={"type": "cartesian_pd", "kp": 1.0}))
    assert a.refs is b.refs and a.wext is b.wext
    np.testing.assert_array_equal(a.refs, prepare(_sc(record=["x"])).refs)
    long = _sc(duration=1.5)  # outlasts the 1 s circle: warned every time
    for _ in range(2):
        with pytest.warns(UserWarning, match="outlasts the trajectory"):
            prepare(long)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        prepare(_sc(duration=1.5, trajectory_end="hold"))
    with pytest.raises(CdprError, match="would step"):
        prepare(_sc(duration=1.5, trajectory_end="refuse"))
    # the reference is still checked against the robot's bounds (and the error repeats)
    for _ in range(2):
        with pytest.raises(CdprError, match="leaves the bounds"):
            prepare(_sc(trajectory={"type": "circle", "radius": 5.0, "period": 1.0}))


def test_record_groups_of_the_linkage_family_and_an_estimator():
    """The same column map serves the p2us3 family's loop and an estimator's columns."""
    traj = {"type": "spiral", "amplitude": 0.04, "period": 2.0, "z_rate": 0.02,
            "center": [0.0, 0.0, 0.2], "duration": 0.2}
    sc = {"robot": "p2us3", "duration": 0.2, "control_rate": 1000.0,
          "plant": {"model": "rigid", "integrator": "rk4", "substeps": 1},
          "controller": {"type": "feedback_linearization"}, "trajectory": traj}
    full = simulate(sc)
    small = simulate({**sc, "record": ["force", "pose"]})
    assert small.columns[0] == "t" and any(c.startswith("force_") for c in small.columns)
    assert not any(c.startswith(("q_", "qd_", "cmd_")) for c in small.columns)
    np.testing.assert_array_equal(small.data, _subset(full, small.columns))
    est = _sc(sensors={"noise": {"pose": 1e-3}}, estimator={"kind": "alpha_beta"})
    full = simulate(est)
    small = simulate({**est, "record": ["estimate", "x"]})
    assert small.columns == ["t", "x", "x_hat", "y_hat", "v_x_hat", "v_y_hat"]
    np.testing.assert_array_equal(small.data, _subset(full, small.columns))
    runs = simulate_batch([{**est, "record": ["estimate", "x"]}] * 2)
    np.testing.assert_array_equal(runs[1].data, small.data)


def test_batch_variants_differing_in_gains_share_one_preparation():
    variants = [_sc(controller={"type": "cartesian_pd", "kp": kp, "kd": kd},
                    sensors={"noise": {"pose": 1e-4}, "seed": 2})
                for kp, kd in ((300.0, 30.0), (500.0, 45.0), (400.0, [20.0, 50.0]))]
    variants.append(_sc(controller={"type": "cartesian_pd", "kp": 300.0, "kd": 30.0},
                        sensors={"noise": {"pose": 1e-4}, "seed": 7}))  # its own
    from cdprkit.sim import loop

    preps = loop._prepare_variants(variants)
    assert preps[1].x0 is preps[0].x0 and preps[2].rob_c is preps[0].rob_c
    assert preps[3].x0 is not preps[0].x0  # another seed: prepared on its own
    runs = simulate_batch(variants)
    for v, r, q in zip(variants, runs, preps, strict=True):
        single = simulate(v)
        np.testing.assert_array_equal(r.data, single.data)
        assert r.metadata == single.metadata
        np.testing.assert_array_equal(q.params, prepare(v).params)
        np.testing.assert_array_equal(q.cstate0, prepare(v).cstate0)


def test_benchmark_rows_of_a_measured_figure(capsys):
    """A case measuring a figure that is not a time (the batch memory ratio) is not timed:
    its JSON row has ``value`` and ``unit``, and both tables show them."""
    import importlib
    import sys
    from pathlib import Path

    bench = Path(__file__).resolve().parents[1] / "benchmarks"
    sys.path.insert(0, str(bench))
    run, harness = importlib.import_module("run"), importlib.import_module("_harness")
    report = importlib.import_module("report")
    row = run.run_case(harness.Case("m", lambda: None, value=lambda: 1.25, unit="x"), True)
    assert row["ours_us"] is None and row["value"] == 1.25 and row["unit"] == "x"
    assert "| `m` | public | 1.25 x |" in report.table([row])
    run.print_table([row])
    assert "1.25 x" in capsys.readouterr().out
