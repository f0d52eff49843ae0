"""The cheap parts of a tuning generation (issue 16): ``with_params`` through the plain gains
and the batched metric kernel, each equal to the full computation it replaces."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.control.base import build_controller
from cdprkit.errors import ConfigError
from cdprkit.sim import prepare

BASE = {"name": "p4", "robot": "planar4", "duration": 0.05, "control_rate": 1000.0,
        "plant": {"model": "rigid_winch"},
        "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0}}
CONTROLLERS = [
    {"type": "cartesian_pid", "kp": 400.0, "ki": 1000.0, "kd": 40.0},
    {"type": "cartesian_pid", "kp": 400.0, "ki": 0.0, "kd": 0.0, "tracking_time": 0.2,
     "anti_windup": "back_calculation"},
    {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
    {"type": "computed_torque", "kp": 400.0, "kd": 40.0},
    {"type": "smc"},
]


def _same(q, ref) -> None:
    np.testing.assert_array_equal(q.params, ref.params)
    np.testing.assert_array_equal(q.cstate0, ref.cstate0)
    assert q.controller.config == ref.controller.config
    assert q.scenario.controller == ref.controller.config.model_dump()
    assert q.controller.param_names == ref.controller.param_names
    assert (q.controller.n_state, q.controller.workspace_size, q.controller.aux_names) == (
        ref.controller.n_state, ref.controller.workspace_size, ref.controller.aux_names)


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=lambda c: c["type"])
def test_plain_gains_equal_the_rebuilt_controller(ctrl):
    p = prepare({**BASE, "controller": ctrl})
    gains = type(p.controller).plain_gains
    assert gains  # the fast path is declared for this controller
    rng = np.random.default_rng(len(gains))
    n = p.robot.n_dof
    for trial in range(6):
        f = gains[trial % len(gains)]
        axis = p.robot.dof_names[trial % n]
        value = float(rng.uniform(0.0, 900.0))
        cur = p.controller.config.model_dump()[f]
        vec = list(cur) if isinstance(cur, list) else [float(cur)] * n
        vec[trial % n] = value
        # a whole gain, one entry of it, and an integer all take the fast path
        for change, field_value in (({f"controller.{f}": value}, value),
                                    ({f"controller.{f}_{axis}": value}, vec),
                                    ({f"controller.{f}": int(value)}, float(int(value)))):
            fast = p.controller.with_gains({f: field_value})
            assert fast is not None and fast.params is not p.controller.params
            q = p.with_params(change)
            ref = prepare({**BASE, "controller": {**ctrl, f: field_value}})
            _same(q, ref)
            assert q.refs is p.refs  # the preparation is shared
        assert p.controller.config.model_dump()[f] == cur  # the original is untouched


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=lambda c: c["type"])
def test_with_params_many_equals_with_params_row_by_row(ctrl):
    from cdprkit.sim import simulate_batch

    p = prepare({**BASE, "controller": ctrl})
    gains = type(p.controller).plain_gains
    dof = p.robot.dof_names
    cur = p.controller.config.model_dump()
    # whole gains, one entry of another, a value equal to the current one (with_params
    # leaves that field as it is), refused values (negative, NaN) among valid rows
    names = [f"controller.{gains[0]}", f"controller.{gains[-1]}_{dof[1]}"]
    rng = np.random.default_rng(7)
    X = rng.uniform(1.0, 900.0, size=(7, 2))
    same0 = cur[gains[0]] if not isinstance(cur[gains[0]], list) else None
    if same0 is not None:
        X[1, 0] = same0
    X[2, 0], X[4, 1] = -3.0, np.nan
    X[5, 0] = 0.0
    assert p._gain_plan(names) is not None  # the whole-population path, not row by row
    many = _many_equals_rows(p, names, X)
    ok = [q for q in many if not isinstance(q, Exception)]
    assert len(ok) == 5
    # the runs are the runs of the row-by-row variants, bit for bit
    ref_runs = simulate_batch(
        [p.with_params({k: float(v) for k, v in zip(names, row, strict=True)})
         for row, q in zip(X, many, strict=True) if not isinstance(q, Exception)])
    for a, b in zip(simulate_batch(ok), ref_runs, strict=True):
        np.testing.assert_array_equal(a.data, b.data)
        assert a.metadata == b.metadata
    assert p.controller.config.model_dump() == cur  # the original is untouched
    # with a name that is not a plain gain (a limit) every row goes through with_params
    if "i_limit" in cur:
        _many_equals_rows(p, ["controller.i_limit", names[0]],
                          np.array([[3.0, 50.0], [4.0, 70.0], [-1.0, 70.0]]))


def _many_equals_rows(p, names, X):
    many = p.with_params_many(names, X)
    assert len(many) == len(X)
    for row, q in zip(X, many, strict=True):
        try:
            ref = p.with_params({k: float(v) for k, v in zip(names, row, strict=True)})
        except ConfigError as e:
            assert isinstance(q, ConfigError) and str(q) == str(e)
            continue
        _same(q, ref)
        assert q.scenario.model_dump() == ref.scenario.model_dump()
        assert q.refs is p.refs
    return many


def test_every_controller_with_plain_gains_is_checked():
    from cdprkit.control.base import controller_class, known_controllers

    declared = {c for c in known_controllers() if controller_class(c).plain_gains
                and controller_class(c).__module__.startswith("cdprkit.")}  # not tests' own
    assert declared == {c["type"] for c in CONTROLLERS}


def test_fast_path_refuses_what_the_config_refuses():
    p = prepare({**BASE, "controller": CONTROLLERS[0]})
    with pytest.raises(ConfigError, match=r"'kp'.*>= 0"):
        p.with_params(kp=-1.0)
    with pytest.raises(ConfigError, match=r"'kd'.*finite"):
        p.with_params(kd=float("nan"))
    with pytest.raises(ConfigError, match=r"'kp'.*list of 2"):
        p.with_params(kp=[1.0, 2.0, 3.0])
    with pytest.raises(ConfigError, match="kp"):
        p.with_params(kp="fast")  # not a number: the full validation names it
    # a field outside the plain gains (a limit, a flag) is rebuilt, derived entries included
    assert p.controller.with_gains({"i_limit": 3.0}) is None
    q = p.with_params({"controller.i_limit": 3.0, "controller.kp": 700.0})
    _same(q, prepare({**BASE, "controller": {**CONTROLLERS[0], "i_limit": 3.0, "kp": 700.0}}))
    # the derived tracking time follows the changed gains
    c = p.controller.with_gains({"ki": 90.0})  # Tt = sqrt(Ti Td) = sqrt(kd / ki)
    ref = build_controller({**CONTROLLERS[0], "ki": 90.0}, p.robot)
    np.testing.assert_array_equal(c.params, ref.params)
    assert c.param("tracking_time_x") != p.controller.param("tracking_time_x")


def test_batch_metrics_one_pass_equals_the_metric_functions():
    from cdprkit.analysis.metrics import tracking_metrics
    from cdprkit.sim import Run, simulate_batch
    from cdprkit.tuning.metrics import Layout, batch_metrics, record_stores

    sc = {**BASE, "duration": 0.3, "controller": CONTROLLERS[0],
          "disturbance": {"wrench": [0.0, 0.0], "start": 0.05}}
    p = prepare(sc)
    pushed = prepare({**sc, "disturbance": {"wrench": [3e4, 0.0], "start": 0.05}})
    runs = simulate_batch([p.with_params(kp=k) for k in (150.0, 900.0)] + [pushed],
                          record_every=3)
    assert not runs[2].termination["completed"]  # a shorter run in the same batch
    assert runs[2].data.shape[0] < runs[0].data.shape[0]
    bad = runs[0].data.copy()
    bad[5, runs[0].columns.index("tension_c2")] = np.nan
    runs += [Run(runs[0].columns, bad, runs[0].metadata),
             Run(runs[0].columns, runs[0].data[:1].copy(), runs[0].metadata)]
    layout = Layout(p.columns, p.robot)
    env = batch_metrics(runs, layout)
    # the batch's runs are read in place from its one record array, the others alone
    stores = record_stores(runs)
    assert [s[1].tolist() for s in stores] == [[0, 1, 2], [3]]  # (the single row: none)
    assert stores[0][0] is runs[0].data.base and stores[0][3].tolist() == [
        len(r) for r in runs[:3]]
    # ... with the numbers of runs given one by one as copies, bit for bit
    copies = [Run(r.columns, r.data.copy(), r.metadata) for r in reversed(runs)]
    alone = batch_metrics(copies, layout)
    assert len(record_stores(copies)) == 4
    for k, v in env.items():
        np.testing.assert_array_equal(alone[k][::-1], v, err_msg=k)
    dof, cables = p.robot.dof_names, p.robot.cable_names
    names = {"ise": "ISE", "iae": "IAE", "itae": "ITAE", "mse": "MSE", "rmse": "RMSE",
             "max_error": "max_abs"}
    for j, r in enumerate(runs[:3]):
        ref = np.stack([r[f"{d}_ref"] for d in dof], axis=1)
        act = np.stack([r[d] for d in dof], axis=1)
        m = tracking_metrics(r.t, ref, act, dof)
        for ours, theirs in names.items():
            assert env[ours][j] == pytest.approx(m["position"][theirs], rel=1e-12), ours
            for d in dof:
                assert env[f"{ours}.{d}"][j] == pytest.approx(m[theirs][d], rel=1e-12)
        for d in dof:
            assert env[f"final_error.{d}"][j] == pytest.approx(abs(m["final"][d]), rel=1e-12)
        cmd = np.stack([r[f"cmd_{c}"] for c in cables], axis=1)
        assert env["effort"][j] == pytest.approx(np.trapezoid((cmd**2).sum(axis=1), r.t),
                                                 rel=1e-12)
        for i, c in enumerate(cables):
            assert env[f"effort.{c}"][j] == pytest.approx(np.trapezoid(cmd[:, i]**2, r.t),
                                                          rel=1e-12)
            assert env[f"min_tension.{c}"][j] == r[f"tension_{c}"].min()
            assert env[f"max_tension.{c}"][j] == r[f"tension_{c}"].max()
        assert env["completed"][j] == float(r.termination["completed"])
    assert env["rmse"][1] < env["rmse"][0]  # the stiffer gain tracks better
    for j in (3, 4):  # a non-finite value, a single row: no numbers, never a silent zero
        assert np.isnan(env["rmse"][j]) and np.isnan(env["effort"][j])
        assert np.isnan(env["min_tension.c1"][j]) and np.isnan(env["itae.x"][j])


def test_tuning_runs_record_only_what_the_metrics_read():
    from cdprkit.sim import Scenario
    from cdprkit.tuning import Evaluator, make_setup
    from cdprkit.tuning.evaluate import metric_columns

    sc = {**BASE, "duration": 0.2, "controller": CONTROLLERS[0]}
    setup = make_setup([sc], ["controller.kp"], "rmse + 1e-9 * effort",
                       ["min_tension >= t_min"])
    ev = Evaluator(setup)
    X = np.array([[300.0], [800.0]])
    res = ev.evaluate(X, keep_metrics=True)
    full = Evaluator(setup)
    full.bases = [dict(b) for b in setup.scenarios]  # every column recorded
    for b in full.bases:
        b.pop("record", None)
    ref = full.evaluate(X, keep_metrics=True)
    if "record" in Scenario.model_fields:  # the simulator records a column list
        assert ev.bases[0]["record"] == metric_columns(ev.robots[0])
        assert set(ev.variants(0, X[:1])[0].columns) == set(metric_columns(ev.robots[0]))
        assert len(full.variants(0, X[:1])[0].columns) > len(metric_columns(ev.robots[0]))
    else:
        assert "record" not in ev.bases[0]
    assert "record" not in setup.scenarios[0]  # the user's scenario (best.yaml) is untouched
    np.testing.assert_array_equal(res["objective"], ref["objective"])
    np.testing.assert_array_equal(res["constraints"], ref["constraints"])
    for k, v in ref["metrics"][0].items():
        np.testing.assert_array_equal(res["metrics"][0][k], v, err_msg=k)
