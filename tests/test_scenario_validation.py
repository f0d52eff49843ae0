"""Scenario validation: YAML booleans, non-finite numbers, seeds, disturbance files, and the
elastic plant's step check with the servo gains."""

from __future__ import annotations

import json
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest

from cdprkit.errors import ConfigError, SimulationError
from cdprkit.model import RobotSpec, compile_robot, load_robot
from cdprkit.sim import load_scenario, prepare, scenario_from_dict, simulate
from conftest import run_error, run_json

ROOT = Path(__file__).resolve().parents[1]
REHAB = ROOT / "examples" / "rehab1r2t_joint_pid_infinity.yaml"
BASE = {"robot": "planar4", "duration": 0.2, "control_rate": 1000.0,
        "plant": {"model": "rigid_winch"},
        "controller": {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
        "initial": {"pose": [0.02, -0.01]}, "trajectory": {"type": "circle", "radius": 0.03,
                                                           "period": 1.0}}
# planar4 on elastic cables at 100 Hz with one substep: above the largest stable step
UNSTABLE_ELASTIC = ("robot: planar4\nduration: 0.05\ncontrol_rate: 100.0\n"
                    "plant: {{model: elastic, substeps: 1, stable_step: {}}}\n")


def _sc(**kw):
    d = json.loads(json.dumps(BASE))
    d.update(kw)
    return d


def _write(tmp_path: Path, text: str, name: str = "sc.yaml") -> Path:
    p = tmp_path / name
    p.parent.mkdir(parents=True, exist_ok=True)
    p.write_text(text)
    return p


# ------------------------------------------------------------------ 1. stable_step: off


@pytest.mark.parametrize(("word", "expected"), [("off", "off"), ("no", "off"), ("false", "off"),
                                                ("on", "error"), ("yes", "error"),
                                                ("true", "error"), ("warn", "warn"),
                                                ("'off'", "off")])
def test_stable_step_yaml_booleans(tmp_path, word, expected):
    sc = load_scenario(_write(tmp_path, UNSTABLE_ELASTIC.format(word)))
    assert sc.plant.stable_step == expected


def test_stable_step_off_turns_the_check_off(tmp_path):
    path = _write(tmp_path, UNSTABLE_ELASTIC.format("error"))
    with pytest.raises(SimulationError, match="largest stable"):
        prepare(load_scenario(path))
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # neither refused nor warned about
        p = prepare(load_scenario(path, ["plant.stable_step=off"]))
    assert p.nsub == 1
    p = prepare(load_scenario(_write(tmp_path, UNSTABLE_ELASTIC.format("off"), "b.yaml")))
    assert p.nsub == 1


def test_stable_step_off_through_the_cli(tmp_path, capsys):
    path = _write(tmp_path, UNSTABLE_ELASTIC.format("error"))
    msg = run_error(capsys, "simulate", str(path), "--out", str(tmp_path / "r0"), "--no-plots")
    assert "largest stable" in msg
    out = run_json(capsys, "simulate", str(path), "--set", "plant.stable_step=off", "--out",
                   str(tmp_path / "r1"), "--no-plots")
    assert out["termination"]["steps"] >= 1
    written = (tmp_path / "r1" / "scenario.yaml").read_text()
    assert "stable_step: 'off'" in written


def test_stable_step_other_values_still_refused():
    with pytest.raises(ConfigError, match=r"plant\.stable_step: Input should be 'error', "
                                          r"'warn' or 'off' \(got 'maybe'\)"):
        scenario_from_dict(_sc(plant={"stable_step": "maybe"}))
    with pytest.raises(ConfigError, match=r"plant\.stable_step"):
        scenario_from_dict(_sc(plant={"stable_step": 0}))


# ------------------------------------------------------------------ 2. non-finite numbers

NAN, INF = float("nan"), float("inf")
NON_FINITE = [
    ({"disturbance": {"wrench": [NAN, 0.0]}}, "disturbance.wrench[0]", "nan"),
    ({"disturbance": {"amplitude": [0.0, INF]}}, "disturbance.amplitude[1]", "inf"),
    ({"disturbance": {"frequency": INF}}, "disturbance.frequency", "inf"),
    ({"disturbance": {"start": -INF}}, "disturbance.start", "-inf"),
    ({"disturbance": {"stop": NAN}}, "disturbance.stop", "nan"),
    ({"disturbance": {"stop": -INF}}, "disturbance.stop", "-inf"),
    ({"initial": {"twist": [NAN, 0.0]}}, "initial.twist[0]", "nan"),
    ({"initial": {"pose": [0.0, INF]}}, "initial.pose[1]", "inf"),
    ({"controller": {"type": "cartesian_pd", "kp": NAN}}, "controller.kp", "nan"),
    ({"controller": {"type": "cartesian_pd", "kp": [400.0, INF]}}, "controller.kp[1]", "inf"),
    ({"controller": {"type": "cartesian_pd", "kp": np.array([400.0, np.nan])}},
     "controller.kp[1]", "nan"),
    ({"controller": {"type": "x", "inner": {"gains": [{"k": -INF}]}}},
     "controller.inner.gains[0].k", "-inf"),
    ({"trajectory": {"type": "circle", "radius": NAN, "period": 1.0}}, "trajectory.radius",
     "nan"),
    ({"duration": INF}, "duration", "inf"),
    ({"control_rate": NAN}, "control_rate", "nan"),
    ({"actuator": {"kd": INF}}, "actuator.kd", "inf"),
    ({"sensors": {"noise": {"pose": INF}}}, "sensors.noise.pose", "inf"),
    ({"model_errors": {"anchor_std": NAN}}, "model_errors.anchor_std", "nan"),
    ({"stop": {"bounds_margin": INF}}, "stop.bounds_margin", "inf"),
]


@pytest.mark.parametrize(("fields", "loc", "got"), NON_FINITE, ids=lambda v: str(v)[:30])
def test_non_finite_numbers_are_refused_by_field(fields, loc, got):
    with pytest.raises(ConfigError) as e:
        scenario_from_dict(_sc(**fields))
    msg = str(e.value)
    assert msg.count("\n") == 0, msg  # one message
    assert f"scenario: {loc}: " in msg and "finite" in msg and f"(got {got})" in msg, msg
    with pytest.raises(ConfigError, match="finite"):  # not a traceback out of prepare
        simulate(_sc(**fields))


@pytest.mark.parametrize(("override", "loc"), [
    ("disturbance.wrench=[.nan, 0]", "disturbance.wrench[0]"),
    ("disturbance.frequency=.inf", "disturbance.frequency"),
    ("initial.twist=[.nan, 0]", "initial.twist[0]"),
    ("initial.pose=[.inf, 0]", "initial.pose[0]"),
    ("controller.kp=.nan", "controller.kp"),
    ("duration=.inf", "duration"),
    ("control_rate=.nan", "control_rate"),
])
def test_non_finite_overrides_through_load_scenario_and_cli(tmp_path, capsys, override, loc):
    path = ROOT / "examples" / "planar4_pd_circle.yaml"
    with pytest.raises(ConfigError, match=re.escape(f"{path}: {loc}: ") + ".*finite"):
        load_scenario(path, [override])
    msg = run_error(capsys, "simulate", str(path), "--set", override, "--out",
                    str(tmp_path / "run"), "--no-plots")
    assert f"{loc}: " in msg and "finite" in msg, msg
    assert not (tmp_path / "run" / "timeseries.csv").exists()


def test_disturbance_stop_infinite_by_default_and_after_start(tmp_path):
    sc = scenario_from_dict(_sc())
    assert sc.disturbance.stop == math.inf
    path = _write(tmp_path, "robot: planar4\nduration: 0.2\n"
                            "disturbance: {wrench: [1.0, 0.0], start: 0.05, stop: .inf}\n")
    p = prepare(load_scenario(path))
    t = np.arange(p.K) * p.dt
    np.testing.assert_array_equal(p.wext[:, 0], np.where(t >= 0.05, 1.0, 0.0))
    p = prepare(load_scenario(path, ["disturbance.stop=0.1"]))
    np.testing.assert_array_equal(p.wext[:, 0], np.where((t >= 0.05) & (t < 0.1), 1.0, 0.0))
    # the run directory's scenario.yaml (stop: .inf) loads again
    dumped = sc.model_dump(mode="json")
    assert scenario_from_dict(dumped).disturbance.stop == math.inf


@pytest.mark.parametrize("stop", [0.5, 0.2, -1.0])
def test_disturbance_stop_not_after_start_is_refused(stop):
    with pytest.raises(ConfigError, match=r"disturbance\.stop: must be greater than "
                                          r"disturbance\.start = 0\.5 s"):
        scenario_from_dict(_sc(disturbance={"wrench": [1.0, 0.0], "start": 0.5,
                                            "stop": stop}))


def test_free_mappings_keep_finite_values_and_strings():
    sc = scenario_from_dict(_sc(controller={"type": "joint_pid", "output": "servo",
                                            "kp": [1.0, 2.0], "flag": True, "n": 3}))
    assert sc.controller["output"] == "servo" and sc.controller["kp"] == [1.0, 2.0]


# ------------------------------------------------------------------ 3. the top-level seed


def _noisy(**kw):
    return _sc(sensors={"noise": {"pose": 1e-4}, **kw.pop("sensors", {})}, **kw)


def test_top_level_seed_changes_the_noise():
    a, a2 = simulate(_noisy(seed=1)), simulate(_noisy(seed=1))
    b = simulate(_noisy(seed=2))
    np.testing.assert_array_equal(a.data, a2.data)
    assert not np.array_equal(a.data, b.data)
    assert a.metadata["seed"] == 1 and b.metadata["seed"] == 2
    # without noise the seed changes nothing
    np.testing.assert_array_equal(simulate(_sc(seed=1)).data, simulate(_sc(seed=2)).data)


def test_explicit_section_seed_wins():
    a = simulate(_noisy(seed=1, sensors={"seed": 7}))
    b = simulate(_noisy(seed=2, sensors={"seed": 7}))
    np.testing.assert_array_equal(a.data, b.data)
    assert a.metadata["seed"] == 7
    np.testing.assert_array_equal(a.data, simulate(_noisy(sensors={"seed": 7})).data)
    sc = scenario_from_dict(_sc(seed=4, model_errors={"seed": 9}))
    assert (sc.sensors.seed, sc.model_errors.seed) == (4, 9)


def test_top_level_seed_is_the_anchor_error_seed():
    me = {"anchor_std": 1e-3}
    r1 = prepare(_sc(seed=1, model_errors=me)).rob_c
    r2 = prepare(_sc(seed=2, model_errors=me)).rob_c
    assert not np.array_equal(r1, r2)
    np.testing.assert_array_equal(r1, prepare(_sc(seed=1, model_errors=me)).rob_c)
    np.testing.assert_array_equal(prepare(_sc(seed=1, model_errors={**me, "seed": 3})).rob_c,
                                  prepare(_sc(seed=2, model_errors={**me, "seed": 3})).rob_c)


def test_seed_override_and_negative_seed(tmp_path, capsys):
    data = {"robot": "planar4", "duration": 0.1}
    sc = scenario_from_dict({**data, "seed": 5})
    assert (sc.sensors.seed, sc.model_errors.seed) == (5, 5)
    own = _write(tmp_path, "robot: planar4\nduration: 0.1\nsensors: {seed: 1}\n", "own.yaml")
    assert load_scenario(own, ["seed=5"]).sensors.seed == 1  # the file's own seed wins
    bare = _write(tmp_path, "robot: planar4\nduration: 0.02\n", "bare.yaml")
    assert load_scenario(bare, ["seed=5"]).sensors.seed == 5
    run_json(capsys, "simulate", str(bare), "--set", "seed=5", "--out", str(tmp_path / "run"),
             "--no-plots")
    assert json.loads((tmp_path / "run" / "metadata.json").read_text())["seed"] == 5
    with pytest.raises(ConfigError, match=r"scenario: seed: .*greater than or equal to 0"):
        scenario_from_dict({**data, "seed": -1})
    with pytest.raises(ConfigError, match=r"sensors\.seed: .*greater than or equal to 0"):
        scenario_from_dict({**data, "sensors": {"seed": -3}})


# ------------------------------------------------------------------ 4. disturbance.file


def test_disturbance_file_resolved_relative_to_the_scenario(tmp_path, monkeypatch):
    sub = tmp_path / "cases"
    _write(sub, "t,fx,fy\n0,0,0\n1,1,0\n", "wrench.csv")
    path = _write(sub, "robot: planar4\nduration: 0.1\ndisturbance: {file: wrench.csv}\n")
    monkeypatch.chdir(tmp_path)  # not relative to the working directory
    sc = load_scenario(path)
    assert sc.disturbance.file == str((sub / "wrench.csv").resolve())
    assert Path(sc.disturbance.file).is_file()
    # the same through an override, and an absolute path is kept
    other = _write(tmp_path, "t,fx,fy\n0,0,0\n", "abs.csv")
    bare = _write(sub, "robot: planar4\nduration: 0.1\n", "bare.yaml")
    assert load_scenario(bare, ["disturbance.file=wrench.csv"]).disturbance.file == \
        str((sub / "wrench.csv").resolve())
    assert load_scenario(bare, [f"disturbance.file={other}"]).disturbance.file == str(other)
    assert scenario_from_dict({"robot": "planar4", "duration": 0.1}).disturbance.file is None


def test_disturbance_file_missing_is_refused(tmp_path, capsys):
    path = _write(tmp_path, "robot: planar4\nduration: 0.1\ndisturbance: {file: nope.csv}\n")
    missing = str((tmp_path / "nope.csv").resolve())
    with pytest.raises(ConfigError, match=r"disturbance\.file: file not found: .*nope\.csv"):
        load_scenario(path)
    msg = run_error(capsys, "simulate", str(path), "--out", str(tmp_path / "run"))
    assert "disturbance.file" in msg and missing in msg
    with pytest.raises(ConfigError, match=r"disturbance\.file: String should have at least"):
        scenario_from_dict({"robot": "planar4", "duration": 0.1, "disturbance": {"file": ""}})


# ------------------------------------------------------------------ 5. servo gains, step check


def _rehab(*overrides: str):
    return load_scenario(REHAB, ["actuator.kd=5", "duration=0.5", *overrides])


def _cols(run, prefix: str) -> list[int]:
    return [i for i, c in enumerate(run.columns) if c.startswith(prefix)]


def test_elastic_servo_damping_limits_the_step():
    from cdprkit.dynamics.plants import ActuatorConfig, largest_stable_step

    r = load_robot("rehab1r2t")
    q = r.home_pose
    free = largest_stable_step(r, q)
    servo = largest_stable_step(r, q, "rk4", ActuatorConfig(kd=5.0), True)
    assert servo < 0.2 * free
    # the fastest mode is the drum damping g^2 kd + C over the drum inertia J (real axis,
    # RK4 limit 2.785 with the 10 % margin)
    J, C, g = r.winch_inertia[0], r.winch_damping[0], r.gear_ratio[0]
    assert servo == pytest.approx(0.9 * 2.785 * J / (g * g * 5.0 + C), rel=0.02)
    sie = largest_stable_step(r, q, "semi_implicit_euler", ActuatorConfig(kd=5.0), True)
    assert sie == pytest.approx(2.0 * J / (g * g * 5.0 + C), rel=0.02)


def test_elastic_servo_step_too_large_is_refused_naming_the_gains(tmp_path, capsys):
    with pytest.raises(SimulationError) as e:
        prepare(_rehab("plant.substeps=1"))
    msg = str(e.value)
    assert "largest stable rk4 step is 0.0015 s" in msg, msg
    assert "actuator.kd = 5" in msg and "servo gains" in msg and "substeps >= 2" in msg, msg
    assert "cable stiffness" not in msg
    msg = run_error(capsys, "simulate", str(REHAB), "--set", "actuator.kd=5", "--set",
                    "plant.substeps=1", "--out", str(tmp_path / "run"), "--no-plots")
    assert "largest stable rk4 step is 0.0015 s" in msg and "actuator.kd = 5" in msg, msg
    # the example's own gains stay within one substep
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        p = prepare(load_scenario(REHAB, ["duration=0.1", "plant.substeps=1"]))
    assert p.nsub == 1


def test_elastic_servo_auto_substeps_agree_with_fine_steps():
    auto = simulate(_rehab("plant.substeps=auto"))
    fine = simulate(_rehab("plant.substeps=50"))
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", RuntimeWarning)
        coarse = simulate(_rehab("plant.substeps=1", "plant.stable_step=warn"))
    assert auto.metadata["substeps"] >= 2
    assert auto.termination["completed"] and fine.termination["completed"]
    tq, pose = _cols(fine, "torque_"), [fine.columns.index(d) for d in ("x", "y", "phi")]

    def err(run, cols):
        return float(np.abs(run.data[:, cols] - fine.data[:, cols]).max())

    assert err(auto, tq) < 0.2 and err(auto, pose) < 1e-4  # N m, m / rad
    # the single step the old check accepted is measurably wrong (the comparison can fail)
    assert err(coarse, tq) > 1.0 and err(coarse, pose) > 1e-3


def _planar4_no_winch_inertia():
    spec = load_robot("planar4").spec.model_dump()
    for c in spec["cables"]:
        c["winch_inertia"] = 0.0
    return compile_robot(RobotSpec.model_validate(spec))


def test_rigid_winch_refusal_names_the_cause():
    servo = {"type": "joint_pid", "output": "servo"}
    with pytest.raises(SimulationError) as e:
        prepare(_sc(controller=servo, actuator={"kp": 1e4}, duration=0.05))
    msg = str(e.value)
    assert "servo gains (actuator.kp = 10000 N m/rad" in msg and "rigid_winch" in msg, msg
    assert "winch damping" not in msg and "lower actuator.kd / actuator.kp" in msg
    # a light platform on winches without inertia: the winch damping alone is the cause
    with pytest.raises(SimulationError) as e:
        prepare(_sc(controller=servo, duration=0.05), robot=_planar4_no_winch_inertia())
    assert "winch damping" in str(e.value) and "servo gains" not in str(e.value)


def test_elastic_step_includes_the_cable_damping():
    """arascam's cable damping (500 N s) lowers the semi-implicit Euler limit from 10.5 ms
    (undamped) to 6.6 ms, and sharply: 10 % below it a kick decays, 20 % above it (still well
    below the undamped estimate) it grows."""
    from cdprkit.dynamics.plants import largest_stable_step

    r = load_robot("arascam")
    spec = r.spec.model_dump()
    for c in spec["cables"]:
        c["damping"] = 0.0
        c["winch_damping"] = 0.0
    undamped = largest_stable_step(compile_robot(RobotSpec.model_validate(spec)), r.home_pose,
                                   "semi_implicit_euler")
    h = largest_stable_step(r, r.home_pose, "semi_implicit_euler")
    assert h < 0.7 * undamped

    def speeds(step: float) -> tuple[float, float]:
        sc = {"robot": "arascam", "duration": 3.0, "control_rate": 1.0 / step,
              "plant": {"model": "elastic", "integrator": "semi_implicit_euler",
                        "substeps": 1, "stable_step": "off"},
              "initial": {"twist": [0.01] + [0.0] * (r.n_dof - 1)}}
        run = simulate(sc)
        v = np.abs(run.data[:, [run.columns.index(f"v_{d}") for d in r.dof_names]]).max(axis=1)
        k = len(v) // 4
        return float(v[:k].max()), float(v[-k:].max())

    first, last = speeds(0.9 * h)
    assert last < 0.5 * first  # decays
    assert 1.2 * h < 0.8 * undamped
    first, last = speeds(1.2 * h)
    assert last > 5.0 * first  # the undamped estimate would have accepted this step
