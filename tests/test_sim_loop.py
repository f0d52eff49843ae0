"""Closed loop: compiled == Python loop, batch == loop, failures, CLI."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from cdprkit.errors import ConfigError, SimulationError, UnknownNameError
from cdprkit.sim import load_scenario, simulate, simulate_batch

ROOT = Path(__file__).resolve().parents[1]
BASE = {"robot": "planar4", "duration": 0.2, "control_rate": 1000.0,
        "plant": {"model": "rigid_winch"},
        "controller": {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
        "initial": {"pose": [0.02, -0.01]}, "trajectory": {"type": "circle", "radius": 0.03,
                                                           "period": 1.0}}


def _sc(**kw):
    d = json.loads(json.dumps(BASE))
    d.update(kw)
    return d


def test_compiled_equals_python_loop():
    sc = _sc(sensors={"noise": {"pose": 1e-4}, "seed": 5, "delay_steps": 2})
    a = simulate(sc)
    b = simulate(sc, compiled=False)
    assert a.termination["completed"] and len(a) == 201
    np.testing.assert_array_equal(a.data, b.data)


def test_python_twin_of_step_matches():
    from cdprkit.control.base import build_controller
    from cdprkit.model import load_robot

    r = load_robot("planar4")
    ctrl = build_controller(BASE["controller"], r)

    class PyCtrl:
        kind = ctrl.kind
        params = ctrl.params
        workspace_size = ctrl.workspace_size
        aux_names = ctrl.aux_names
        initial_state = ctrl.initial_state
        step = staticmethod(type(ctrl).step.py_func)

    a = simulate(BASE)
    b = simulate(BASE, controller=PyCtrl())
    np.testing.assert_allclose(a.data, b.data, rtol=1e-9, atol=1e-12)


def test_batch_equals_loop():
    variants = [_sc(controller={"type": "cartesian_pd", "kp": kp, "kd": 30.0},
                    sensors={"noise": {"pose": 1e-4}, "seed": s})
                for kp, s in [(200.0, 1), (400.0, 2), (800.0, 3)]]
    batch = simulate_batch(variants)
    for v, r in zip(variants, batch, strict=True):
        np.testing.assert_array_equal(simulate(v).data, r.data)


def test_divergence_stops_with_reason_and_keeps_rows():
    sc = _sc(disturbance={"wrench": [50.0, 0.0]}, plant={"model": "rigid"},
             controller={"type": "feedforward"}, duration=2.0)
    run = simulate(sc)
    term = run.termination
    assert not term["completed"]
    assert term["reason"] in ("platform left the bounds", "cable length <= 0")
    assert 0 < len(run) < 2001 and np.all(np.isfinite(run.data[:, :5]))



def test_zero_cable_length_stops_cleanly_on_every_plant_path():
    """A cable of zero length reached during a run gives the stop reason "cable length <= 0"
    (NaN in the kernels, then the loop's check), not a ZeroDivisionError out of compiled code:
    the point-mass path (planar4) and the general rigid-body path (ipanema1)."""
    from cdprkit.control.base import pack_robot
    from cdprkit.dynamics import _kernels as K
    from cdprkit.dynamics.plants import plant_vector
    from cdprkit.layouts import SENSOR
    from cdprkit.model import load_robot
    from cdprkit.sim import _loop as L

    for name in ("planar4", "ipanema1"):
        r = load_robot(name)
        n, m = r.n_dof, r.n_cables
        rob = pack_robot(r)
        q = np.zeros(n)
        q[:min(n, 3)] = (r.anchors[0] - r.attachments[0])[:min(n, 3)]  # cable 0 has length 0
        x = np.concatenate([q, np.full(n, 0.1)])
        pc = plant_vector("rigid_winch", 0)
        pws = np.zeros(K.plant_ws_size(n, m))
        xd = np.zeros(2 * n)
        K.rhs_into(x, np.full(m, 10.0), np.zeros(n), rob, pc, xd, pws)  # must not raise
        assert pws[0] == 0.0, name  # the length, then the loop's check
        K.plant_setup(rob, pc, pws)
        M = 3 * n + 5 * m
        status = np.zeros(L.STATUS_SIZE + m)
        bounds = np.array([np.full(n, -1e9), np.full(n, 1e9)])
        code = L.pre_step(0, x, np.full(m, 10.0), np.zeros(n), rob, rob, pc,
                          np.zeros(SENSOR.size(n, m)), pws, np.zeros(5 * 2 * n), np.zeros(M),
                          np.array([1], np.uint64), np.zeros((1, M)), np.zeros(M), bounds, status)
        assert code == L.ZERO_LENGTH and status[0] == L.ZERO_LENGTH, name


def test_elastic_step_too_large_is_refused():
    sc = _sc(plant={"model": "elastic", "substeps": 1}, control_rate=100.0)
    with pytest.raises(SimulationError, match="largest stable"):
        simulate(sc)


def test_unknown_controller_lists_known():
    with pytest.raises(UnknownNameError, match="cartesian_pd"):
        simulate(_sc(controller={"type": "nope"}))


def test_bad_gain_shape_names_key():
    with pytest.raises(ConfigError, match="kp"):
        simulate(_sc(controller={"type": "cartesian_pd", "kp": [1.0, 2.0, 3.0]}))


def test_invalid_scenario_file(tmp_path):
    p = tmp_path / "bad.yaml"
    p.write_text("robot: planar4\nduration: -1\nplnt: {}\n")
    with pytest.raises(ConfigError) as e:
        load_scenario(p)
    assert "duration" in str(e.value) and "plnt" in str(e.value)


def test_cli_simulate_and_dynamics(tmp_path):
    import pandas as pd

    out = tmp_path / "run"
    cmd = [sys.executable, "-m", "cdprkit.cli", "simulate",
           str(ROOT / "examples" / "planar4_pd_circle.yaml"), "--out", str(out), "--json",
           "--set", "duration=0.3", "--no-plots"]
    res = subprocess.run(cmd, capture_output=True, text=True, check=True)
    info = json.loads(res.stdout)
    assert info["out_dir"] == str(out) and "events" in info and "metrics" in info
    df = pd.read_parquet(out / "timeseries")
    assert len(df) == 301 and "tension_c1" in df.columns
    assert (out / "scenario.yaml").exists() and (out / "timeseries.csv").exists()
    res = subprocess.run([sys.executable, "-m", "cdprkit.cli", "dynamics", "planar4",
                          "--pose", "0.05,0", "--tensions", "1,2,3,4", "--json"],
                         capture_output=True, text=True, check=True)
    assert len(json.loads(res.stdout)["accel"]) == 2


def test_one_cached_loop_serves_every_controller():
    """The compiled loop takes the step as a function pointer: one signature for all
    controller types (cached on disk, no per-controller compile)."""
    from cdprkit.sim import _loop as L

    a = simulate(BASE)
    b = simulate(_sc(controller={"type": "feedforward"}))
    assert a.termination["completed"] and b.termination["completed"]
    assert len(L.run_steps.signatures) == 1 and L.run_steps.stats.cache_hits is not None
    assert not np.array_equal(a["cmd_c1"], b["cmd_c1"])  # two controllers, one loop


@pytest.mark.slow  # the specialised loop cannot be cached: minutes of compile per process
def test_the_loop_specialised_on_the_step_gives_the_same_numbers():
    """The loop specialised on the step (for steps that do not compile to the pointer
    signature) gives the numbers of the function-pointer loop."""
    from cdprkit.sim import _loop as L
    from cdprkit.sim import prepare, run_prepared

    a = simulate(BASE)
    p = prepare(BASE)
    loops = L.family_loops()
    orig = loops.run_steps
    try:
        loops.run_steps = loops.run_steps_specialised()  # force the specialised twin
        c = run_prepared(p)
    finally:
        loops.run_steps = orig
    assert loops.run_steps_specialised() is L.run_steps_specialised
    np.testing.assert_array_equal(a.data, c.data)


def test_view2d_equals_reshape():
    from numba import njit

    from cdprkit.dynamics._kernels import view2d

    @njit
    def f(a):
        return view2d(a[2:8], 2, 3).copy()

    a = np.arange(10.0)
    np.testing.assert_array_equal(f(a), a[2:8].reshape(2, 3))


def test_borrow_keeps_stores_and_python_twin():
    """``borrow`` (arrays without refcounting) must not let numba's dead-code elimination
    drop trailing stores after inlined calls (it took the borrowed array for a fresh local:
    the Cartesian PD lost its aux outputs), and is the identity in pure Python."""
    from cdprkit._views import borrow
    from cdprkit.control import build_controller, meas_size, pack_robot
    from cdprkit.model import load_robot

    robot = load_robot("planar4")
    ctrl = build_controller({"type": "cartesian_pd"}, robot)
    rob = pack_robot(robot)
    meas = np.zeros(meas_size(2, 4))
    meas[:2] = [0.03, -0.02]
    ref = np.array([0.031, -0.019, 0.0, 0.0, 0.0, 0.0])
    outs = []
    for fn in (ctrl.step, ctrl.step.py_func):
        out = np.full(6, np.nan)
        fn(0.0, 1e-3, meas, ref, ctrl.params, np.zeros(1), rob,
           np.zeros(ctrl.workspace_size), out)
        outs.append(out)
    assert np.all(np.isfinite(outs[0]))
    np.testing.assert_allclose(outs[0], outs[1], rtol=1e-12)
    a = np.ones(3)
    assert borrow(a) is a


def _py_twin(stop_at: int | None = None, kind: int | None = None):
    """The planar4 PD controller as a plain Python object; its step raises Ctrl-C at call
    ``stop_at``."""
    from cdprkit.control.base import build_controller
    from cdprkit.model import load_robot

    ctrl = build_controller(BASE["controller"], load_robot("planar4"))
    calls = [0]
    py = type(ctrl).step.py_func

    def step(*args):
        calls[0] += 1
        if stop_at is not None and calls[0] == stop_at:
            raise KeyboardInterrupt
        py(*args)

    class PyCtrl:
        params = ctrl.params
        workspace_size = ctrl.workspace_size
        aux_names = ctrl.aux_names
        initial_state = ctrl.initial_state

    PyCtrl.kind = ctrl.kind if kind is None else kind
    PyCtrl.step = staticmethod(step)
    return PyCtrl()


def test_ctrl_c_reraises_by_default_and_returns_on_request():
    """Ctrl-C: the finished chunks reach ``on_chunk``; by default KeyboardInterrupt then
    propagates (a script can be stopped), with ``on_interrupt="return"`` the partial run comes
    back, its termination time the last row's time and its steps the periods run."""
    got = []
    with pytest.raises(KeyboardInterrupt):
        simulate(BASE, controller=_py_twin(stop_at=120), chunk_steps=50,
                 on_chunk=lambda rows, k0: got.append((k0, len(rows))))
    assert got == [(0, 50), (50, 50), (100, 19)]
    run = simulate(BASE, controller=_py_twin(stop_at=120), chunk_steps=50,
                   on_interrupt="return")
    term = run.termination
    assert term["reason"] == "interrupted" and not term["completed"]
    assert len(run) == 119 and term["steps"] == 119
    assert term["time"] == pytest.approx(run.t[-1]) and run.t[-1] == pytest.approx(0.118)


def test_chunks_write_one_record_in_place():
    """Every chunk writes its rows into the run's one record: a run in chunks of 7 periods
    gives the one-chunk run bit for bit, ``on_chunk`` sees the rows where they end up, and
    the run's data is that record itself (no copy at the end)."""
    whole = simulate(BASE)
    seen = []
    run = simulate(BASE, chunk_steps=7, on_chunk=lambda rows, k0: seen.append((k0, rows)))
    np.testing.assert_array_equal(run.data, whole.data)
    assert [k0 for k0, _ in seen] == list(range(0, len(whole), 7))
    for k0, rows in seen:
        assert np.shares_memory(rows, run.data)
        np.testing.assert_array_equal(rows, whole.data[k0:k0 + len(rows)])


def test_an_interrupted_run_keeps_only_its_rows():
    """A run interrupted before its end returns its rows in an array of their own (not a
    view of the whole run's record)."""
    run = simulate(BASE, controller=_py_twin(stop_at=120), chunk_steps=50,
                   on_interrupt="return")
    assert run.data.shape[0] == 119 and run.data.base is None
    np.testing.assert_array_equal(run.data, simulate(BASE, controller=_py_twin()).data[:119])


def test_a_chunk_whose_on_chunk_is_interrupted_is_dropped():
    """Ctrl-C inside ``on_chunk`` (a run directory writing its part): the run keeps the
    chunks ``on_chunk`` finished, not the one it was handed when interrupted."""

    def on_chunk(rows, k0):
        if k0 == 100:
            raise KeyboardInterrupt

    run = simulate(BASE, chunk_steps=50, on_chunk=on_chunk, on_interrupt="return")
    assert run.termination["reason"] == "interrupted" and len(run) == 100
    np.testing.assert_array_equal(run.data, simulate(BASE).data[:100])


def test_batch_termination_counts_periods_not_rows():
    runs = simulate_batch([BASE, BASE], record_every=7)
    for r in runs:
        assert len(r) == 29  # ceil(201 / 7) rows
        assert r.termination["steps"] == 201 and r.termination["time"] == pytest.approx(0.2)
        np.testing.assert_array_equal(r.data, simulate(BASE).data[::7])


def test_reference_twist_is_recorded():
    from cdprkit.dynamics import _kernels as K
    from cdprkit.model import load_robot
    from cdprkit.trajectory import build_trajectory

    run = simulate(BASE)
    tr = build_trajectory(BASE["trajectory"], load_robot("planar4"))
    _, vel, _ = tr.evaluate(run.t)
    np.testing.assert_allclose(np.c_[run["v_x_ref"], run["v_y_ref"]], vel, rtol=0, atol=1e-12)
    assert np.ptp(run["v_x_ref"]) > 0.1  # a moving reference
    # a 6-DOF robot turning: v_ref = G(q_ref) q_dot_ref (angular part from Euler rates)
    r = load_robot("ipanema1")
    sc = {"robot": "ipanema1", "duration": 0.05, "plant": {"model": "rigid"},
          "controller": {"type": "feedforward"},
          "trajectory": {"type": "point_to_point", "goal": [0.05, 0.0, 1.0, 0.02, 0.03, 0.05],
                         "start": [0.0, 0.0, 1.0, 0.0, 0.0, 0.0], "duration": 0.05}}
    run = simulate(sc)
    q = np.c_[[run[f"{d}_ref"] for d in r.dof_names]].T
    vr = np.c_[[run[f"{v}_ref"] for v in ("v_x", "v_y", "v_z", "w_x", "w_y", "w_z")]].T
    tr = build_trajectory(sc["trajectory"], r)
    _, qd, _ = tr.evaluate(run.t)
    k = len(run) // 2
    nu, nud = np.zeros(6), np.zeros(6)
    K.twist_acc_from_pose_into(r.motion.code, q[k], qd[k], np.zeros(6), nu, nud)
    np.testing.assert_allclose(vr[k], nu, rtol=0, atol=1e-12)
    assert not np.allclose(nu[3:], qd[k, 3:])  # Euler rates are not the angular velocity


def test_solve_ivp_integrator_checks_rk4():
    a = simulate(_sc(duration=0.05))
    b = simulate(_sc(duration=0.05, plant={"model": "rigid_winch", "integrator": "solve_ivp"}))
    assert b.termination["completed"] and len(a) == len(b)
    err = np.abs(a["x"] - b["x"]).max()
    assert 0 < err < 1e-9  # fixed-step RK4 at 1 ms against DOP853 at 1e-10
    with pytest.raises(SimulationError, match="one variant at a time"):
        simulate_batch([_sc(duration=0.05, plant={"model": "rigid_winch",
                                                  "integrator": "solve_ivp"})])


def test_oversized_run_and_unknown_command_kind_are_refused():
    with pytest.raises(SimulationError, match=r"duration = 1e\+09 s.*GiB"):
        simulate(_sc(duration=1e9))
    with pytest.raises(SimulationError, match="not a finite number of periods"):
        simulate(_sc(duration=1e306))
    with pytest.raises(SimulationError, match="delay_steps"):
        simulate(_sc(sensors={"delay_steps": 10**9}))
    with pytest.raises(SimulationError, match="not a command kind"):
        simulate(BASE, controller=_py_twin(kind=7))


def test_disturbance_table_from_csv(tmp_path):
    from cdprkit.sim.loop import prepare

    f = tmp_path / "w.csv"
    f.write_text("t,fx,fy\n0,0,0\n0.1,1,-2\n")
    p = prepare(_sc(disturbance={"file": str(f)}))
    t = np.arange(p.K) * p.dt
    on = t <= 0.1
    np.testing.assert_allclose(p.wext[on, 0], 10 * t[on], atol=1e-12)
    np.testing.assert_allclose(p.wext[on, 1], -20 * t[on], atol=1e-12)
    assert np.all(p.wext[~on] == 0.0)
    # added to the constant wrench; a run feels it
    p2 = prepare(_sc(disturbance={"file": str(f), "wrench": [0.5, 0.0]}))
    np.testing.assert_allclose(p2.wext[:, 0], p.wext[:, 0] + 0.5)
    assert np.abs(simulate(_sc(disturbance={"file": str(f)}))["x"]
                  - simulate(BASE)["x"]).max() > 1e-6
    for text, msg in [("t,fx\n0,1\n", "needs 3 columns"), ("t,fx,fy\n0,1,2\n0,1,2\n", "increase"),
                      ("t,fx,fy\n0,1,nan\n", "non-finite"), ("t,fx,fy\n0,a,1\n", "not all numbers"),
                      ("t,fx,fy\n", "at least one row"),
                      ("0,0,0\n1,1,1\n", "expected a header row")]:
        f.write_text(text)
        with pytest.raises(SimulationError, match=msg):
            prepare(_sc(disturbance={"file": str(f)}))


def test_first_measurement_sees_the_holding_command():
    """At k = 0 the measurement is taken under the command held "before" t = 0: the static
    tensions of the initial pose (not a zero command), so a robot held at rest shows no
    start-up jump in its measured tensions; servo setpoints hold the current motor angles."""
    sc = _sc(controller={"type": "feedforward"}, trajectory=None, duration=0.05)
    run = simulate(sc)
    T = run.signals("tension_")
    assert T[0].min() > 1.0  # not the zero-command tensions of the winch alone
    np.testing.assert_allclose(T[0], T[-1], rtol=1e-9)
    torque = simulate(_sc(controller={"type": "computed_torque"}, trajectory=None,
                          duration=0.05)).signals("tension_")
    np.testing.assert_allclose(torque[0], T[0], rtol=1e-6)
