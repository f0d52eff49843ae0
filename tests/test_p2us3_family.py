"""The p2us3 plant family's own stop reasons, the FORCE command kind and its events, parameter
changes and model friction errors from scenario files, and the family loop's cache key."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.errors import CdprError
from cdprkit.layouts import CommandKind, StopReason
from cdprkit.model import load_robot
from cdprkit.sim import simulate

R = load_robot("p2us3")
TRAJ = {"type": "spiral", "amplitude": 0.04, "period": 2.0, "z_rate": 0.02,
        "center": [0.0, 0.0, 0.2], "duration": 0.5}
WEAK_FL = {"type": "feedback_linearization", "kp": 1.0, "kd": 2.0}  # barely resists a push


def pushed(wrench, duration=2.0):
    """A run in which a constant force drives the platform against a weak controller."""
    return {"name": "push", "robot": "p2us3", "duration": duration, "control_rate": 1000.0,
            "plant": {"model": "rigid"}, "controller": WEAK_FL,
            "disturbance": {"wrench": list(wrench)}, "stop": {"bounds_margin": 2.0}}


def tracking(ctrl, **extra):
    sc = {"name": "t", "robot": "p2us3", "duration": 0.5, "control_rate": 1000.0,
          "plant": {"model": "rigid", "integrator": "rk4", "substeps": 1},
          "controller": ctrl, "trajectory": TRAJ}
    for k, v in extra.items():
        sc[k] = {**sc.get(k, {}), **v} if isinstance(v, dict) else v
    return sc


# ----------------------------------------------------------------------------- stop reasons
def test_a_run_driven_past_a_stroke_stops_with_end_of_stroke_naming_the_actuator():
    # up and towards rail a2 (at 210 degrees): carriage a2 rises fastest
    d = np.array([np.cos(np.radians(210)), np.sin(np.radians(210))])
    run = simulate(pushed([8 * d[0], 8 * d[1], 30.0]))
    term = run.termination
    assert not term["completed"] and term["reason"] == "end of stroke"
    q_last = {a: run[f"q_{a}"][-1] for a in R.actuator_names}
    first = max(q_last, key=q_last.get)  # the carriage nearest its upper end at the last row
    assert first == "a2"
    assert f"actuator {first} reached the upper end 0.8 m" in term["message"]
    assert f"at t = {term['time']:.6g} s" in term["message"]
    # the stop is the period after the last recorded one, whose carriage is beyond q_max
    assert term["time"] == pytest.approx(run.t[-1] + 1e-3)
    q_stop = float(term["message"].split("(q = ")[1].split(" m)")[0])
    assert q_stop > R.q_max[1] >= q_last[first]


def test_a_run_driven_to_a_singularity_stops_with_the_singularity_reason():
    # away from rail a1 (at +y): its link turns perpendicular to the rail at y = -0.15 m
    run = simulate(pushed([0.0, -20.0, 0.0]))
    term = run.termination
    assert term["reason"] == "type-1 singularity" and not term["completed"]
    assert "type-1 (serial) singularity at actuator a1" in term["message"]
    assert np.all(np.isfinite(run.data))  # stopped before the state went non-finite
    # the platform got to the edge of leg a1's reach: horizontal distance ~ link length
    a = R.rail_origin[0, :2] - R.attachment[0, :2]
    dist = np.hypot(run["x"][-1] - a[0], run["y"][-1] - a[1])
    assert dist == pytest.approx(R.length[0], abs=2e-3) and dist < R.length[0]


def test_family_stop_codes_and_messages_are_in_its_reason_table():
    from cdprkit.dynamics.family import plant_family

    fam = plant_family("p2us3")
    assert set(fam.stops) == {StopReason.END_OF_STROKE, StopReason.SINGULAR_TYPE1,
                              StopReason.SINGULAR_TYPE2}
    assert fam.stop_reason(StopReason.OUT_OF_BOUNDS) == "platform left the bounds"
    msg = fam.stop_message(R, StopReason.END_OF_STROKE, 2, 0.1)
    assert "actuator a3 reached the lower end 0.15 m" in msg
    assert "coplanar" in fam.stop_message(R, StopReason.SINGULAR_TYPE2, -1, 1e-8)
    assert plant_family("cable").stops == {}


def test_type2_reason_for_a_state_of_the_other_working_mode():
    """``det A`` of the working mode's sign below the tolerance (here: the packed robot's
    working mode flipped, so the home pose has the other sign) stops with the type-2 reason;
    the robot's own home pose does not stop."""
    from cdprkit.dynamics import linkage_family as LF
    from cdprkit.kinematics.linkage import linkage_ik
    from cdprkit.layouts import ST_STOP_VALUE, STATUS_SIZE
    from cdprkit.model.linkage import ROB_MODE

    rob = R.rob.copy()
    pws = np.zeros(LF.PWS_SIZE)
    pc = np.zeros(1)
    LF.linkage_setup(rob, pc, pws)
    mt, status = np.zeros(24), np.zeros(STATUS_SIZE + 3)
    ok = np.array([0.0, 0.0, 0.2, 0, 0, 0])
    assert LF.linkage_measure(ok, np.zeros(3), np.zeros(3), rob, pc, pws, np.zeros(8), mt,
                              status) == 0
    rob[ROB_MODE] = -rob[ROB_MODE]
    LF.linkage_setup(rob, pc, pws)
    code = LF.linkage_measure(ok, np.zeros(3), np.zeros(3), rob, pc, pws, np.zeros(8), mt,
                              status)
    assert code == StopReason.SINGULAR_TYPE2
    assert status[ST_STOP_VALUE] == pytest.approx(-linkage_ik(R, ok[:3]).type2)


# ----------------------------------------------------------------------------- FORCE commands
def test_linkage_controllers_command_forces_and_torque_controllers_are_refused():
    from cdprkit.control.base import build_controller

    for ctrl in ("feedback_linearization", "asmc"):
        assert build_controller({"type": ctrl}, R).kind == CommandKind.FORCE
    with pytest.raises(CdprError, match="command kind is FORCE"):
        simulate(tracking({"type": "computed_torque"}))


def test_force_command_kind_is_refused_for_cable_robots():
    from cdprkit.dynamics.cable_family import prepare_plant
    from cdprkit.sim.scenario import scenario_from_dict

    cable = load_robot("planar4")
    sc = scenario_from_dict({"robot": "planar4", "duration": 0.1})
    with pytest.raises(CdprError,
                       match=r"FORCE \(prismatic actuator forces\) is for linkage robots"):
        prepare_plant(cable, sc, cable.home_pose, np.zeros(cable.n_dof),
                      int(CommandKind.FORCE), 1e-3)


def test_force_saturation_is_counted_under_force_names():
    # stiff gains and a large step: the forces hit their limits
    run = simulate(tracking({"type": "feedback_linearization", "kp": 4e4, "kd": 400},
                            initial={"pose": [0.03, 0.0, 0.2]}))
    ev = run.events
    assert set(ev) == {"force_max_steps", "force_min_steps"}
    C = np.column_stack([run[f"cmd_{a}"] for a in R.actuator_names])
    assert ev["force_max_steps"] == int(np.sum(C >= R.f_max))
    assert ev["force_min_steps"] == int(np.sum(C <= R.f_min))
    assert ev["force_max_steps"] + ev["force_min_steps"] > 0
    F = np.column_stack([run[f"force_{a}"] for a in R.actuator_names])
    assert np.all(F <= R.f_max) and np.all(F >= R.f_min)


# ----------------------------------------------------------------------------- variation
def test_scenario_variation_equals_the_python_variation():
    fl = {"type": "feedback_linearization", "kp": 900, "kd": 60}
    py = simulate(tracking(fl), robot=R.with_variation(0.25, 0.5, 2.0))
    sc = simulate(tracking(fl, plant={"variation": [
        {"at": 0.25, "payload": 0.5, "friction_scale": 2.0}]}))
    np.testing.assert_array_equal(sc.data, py.data)
    nominal = simulate(tracking(fl))
    assert not np.array_equal(sc.data, nominal.data)


def test_several_changes_keep_the_fields_left_out():
    fl = {"type": "feedback_linearization", "kp": 900, "kd": 60}
    two = simulate(tracking(fl, plant={"variation": [
        {"at": 0.1, "payload": 0.5}, {"at": 0.3, "friction_scale": 2.0}]}))
    # the same as: payload 0.5 from 0.1 s, then payload 0.5 and friction x2 from 0.3 s
    same = simulate(tracking(fl, plant={"variation": [
        {"at": 0.1, "payload": 0.5, "friction_scale": 1.0},
        {"at": 0.3, "payload": 0.5, "friction_scale": 2.0}]}))
    np.testing.assert_array_equal(two.data, same.data)
    first = simulate(tracking(fl, plant={"variation": [{"at": 0.1, "payload": 0.5}]}))
    k = round(0.3 * 1000)
    np.testing.assert_array_equal(two.data[:k + 1], first.data[:k + 1])
    assert not np.array_equal(two.data[k + 2:], first.data[k + 2:])


@pytest.mark.parametrize(("plant", "pattern"), [
    ({"variation": [{"at": 0.3, "payload": 0.1}, {"at": 0.2, "payload": 0.2}]},
     r"plant\.variation\[1\]\.at: the changes must be in increasing time"),
    ({"variation": [{"at": 0.3}]},
     r"plant\.variation\[0\]: the change at 0\.3 s needs payload or friction_scale"),
    ({"variation": [{"at": -1, "payload": 0.1}]},
     r"plant\.variation\[0\]\.at: .*greater than or equal to 0"),
    ({"variation": [{"at": 0.1, "friction_scale": -1}]},
     r"plant\.variation\[0\]\.friction_scale: .*greater"),
    ({"variation": [{"at": 0.1, "payload": 0.1, "mass": 2}]},
     r"plant\.variation\[0\]\.mass: unknown field"),
])
def test_variation_schema_errors_name_the_field(plant, pattern):
    from cdprkit.sim.scenario import scenario_from_dict

    with pytest.raises(CdprError, match=pattern):
        scenario_from_dict(tracking({"type": "asmc"}, plant=plant))


def test_variation_refusals_at_preparation():
    with pytest.raises(CdprError, match=r"plant\.variation\[0\].*without mass"):
        simulate(tracking({"type": "asmc"}, plant={"variation": [{"at": 0.1, "payload": -1}]}))
    with pytest.raises(CdprError, match="give the changes in one place"):
        simulate(tracking({"type": "asmc"}, plant={"variation": [{"at": 0.1, "payload": 1}]}),
                 robot=R.with_variation(0.2, 0.5))
    cable = {"robot": "planar4", "duration": 0.1, "controller": {"type": "feedforward"}}
    with pytest.raises(CdprError, match="p2us3 linkage robots only"):
        simulate({**cable, "plant": {"variation": [{"at": 0.05, "payload": 0.1}]}})
    with pytest.raises(CdprError, match="cable robots have no such term"):
        simulate({**cable, "model_errors": {"friction_scale": 2.0}})


def test_model_friction_error_reaches_the_controller_only():
    from cdprkit.model.linkage import ROB_COULOMB, ROB_VISCOUS
    from cdprkit.sim import prepare

    fl = {"type": "feedback_linearization", "kp": 900, "kd": 60}
    p = prepare(tracking(fl, model_errors={"friction_scale": 1.5}))
    np.testing.assert_array_equal(p.rob_p, R.rob)  # the plant keeps the file's friction
    np.testing.assert_allclose(p.rob_c[ROB_VISCOUS:ROB_VISCOUS + 3], 1.5 * R.viscous)
    np.testing.assert_allclose(p.rob_c[ROB_COULOMB:ROB_COULOMB + 3], 1.5 * R.coulomb)
    base = simulate(tracking(fl))
    off = simulate(tracking(fl, model_errors={"friction_scale": 0.0}))
    c0 = np.array([base[f"cmd_{a}"][0] for a in R.actuator_names])
    c1 = np.array([off[f"cmd_{a}"][0] for a in R.actuator_names])
    # the same first state and measurement (the helix starts moving): the commands differ by
    # the model's friction compensation -tau_f(q_dot), tau = M (...) + h - tau_f
    qd = np.array([base[f"qd_{a}"][0] for a in R.actuator_names])
    tau_f = -R.viscous * qd - R.coulomb * np.tanh(qd / R.coulomb_velocity)
    assert np.abs(tau_f).max() > 0.5
    np.testing.assert_allclose(c0 - c1, -tau_f, atol=1e-9)


# ----------------------------------------------------------------------------- cache key
def test_family_loop_key_covers_the_inlined_callees(monkeypatch):
    import inspect

    from cdprkit.dynamics.family import plant_family
    from cdprkit.sim import _loop as L

    fam = plant_family("p2us3")
    names = {m.__name__ for m in L._kernel_modules(fam)}
    assert {"cdprkit.dynamics.linkage_family", "cdprkit.dynamics._linkage",
            "cdprkit.kinematics._linkage", "cdprkit.model.linkage", "cdprkit.layouts",
            "cdprkit.sim._loop"} <= names
    before = L._family_tag(fam)
    assert L._family_tag(fam) == before
    real = inspect.getsource

    def edited(obj):  # kinematics/_linkage.py (ik_into etc., inlined) with one more line
        src = real(obj)
        return src + "\n# edited\n" if getattr(obj, "__name__", "") == \
            "cdprkit.kinematics._linkage" else src

    monkeypatch.setattr(inspect, "getsource", edited)
    assert L._family_tag(fam) != before


def test_variation_example_through_the_cli(tmp_path, capsys):
    import json
    from pathlib import Path

    from cdprkit.cli import main
    from cdprkit.sim import load_scenario
    from cdprkit.sim.run import Run

    ex = Path(__file__).resolve().parents[1] / "examples" / "p2us3_fl_variation.yaml"
    sc = load_scenario(ex)
    assert [v.at for v in sc.plant.variation] == [1.0, 1.5]
    code = main(["simulate", str(ex), "--out", str(tmp_path / "run"), "--json", "--no-plots"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["termination"]["completed"]
    assert set(out["events"]) == {"force_max_steps", "force_min_steps"}
    from cdprkit.runs import read_run_dir

    run: Run = read_run_dir(tmp_path / "run")
    e = np.linalg.norm(np.column_stack([run[a] - run[f"{a}_ref"] for a in "xyz"]), axis=1)
    t = run.t
    # the payload (1.0-1.5 s) pulls feedback linearisation off more than the friction alone
    assert e[(t > 1.1) & (t < 1.5)].max() > 3 * e[(t > 0.5) & (t < 1.0)].max()
