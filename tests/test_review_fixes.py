"""Regression tests of the review findings: saturated tension commands, plant.substeps,
out-of-bounds references and initial poses, the rigid_winch step-size check, joint_pid's
model feed-forward on an under-actuated robot, and negative tensions in ``forward_dynamics``."""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
import pytest

from cdprkit.cli import main
from cdprkit.errors import ConfigError, InputError, PoseError, SimulationError
from cdprkit.model import RobotSpec, compile_robot, load_robot
from cdprkit.sim import load_scenario, simulate

ROOT = Path(__file__).resolve().parents[1]
EXAMPLE = ROOT / "examples" / "planar4_pd_circle.yaml"
CIRCLE = {"type": "circle", "radius": 0.05, "period": 1.0}


def _sc(**kw):
    base = {"robot": "planar4", "duration": 0.2, "control_rate": 1000.0,
            "plant": {"model": "rigid"}, "controller": {"type": "cartesian_pd"},
            "trajectory": dict(CIRCLE)}
    base.update(kw)
    return base


# ----------------------------------------------------------------------------- 1. saturation


def test_icf_kernel_keeps_raw_attempt_and_controller_helper_saturates() -> None:
    from cdprkit.control._kernels import saturated_icf
    from cdprkit.kinematics import structure_matrix
    from cdprkit.statics import _kernels as SK

    r = load_robot("planar4")
    W = np.ascontiguousarray(structure_matrix(r, [0.1, 0.1]))
    f = np.array([100.0, 0.0])
    lo, hi = np.ascontiguousarray(r.t_min), np.ascontiguousarray(r.t_max)
    ws = np.empty(SK.icf_workspace_size(2, 4))
    raw = np.empty(4)
    assert SK.icf_into(W, f, lo, hi, raw, ws) == SK.INFEASIBLE
    assert raw.min() < 0.0 and raw.max() > hi.max()  # the statics report these violations
    t = np.empty(4)
    assert saturated_icf(W, f, lo, hi, t, ws) == SK.INFEASIBLE
    assert np.all(t >= lo) and np.all(t <= hi)
    np.testing.assert_allclose(t, np.clip(raw, lo, hi))
    ok = np.empty(4)  # feasible: identical to the kernel
    assert saturated_icf(W, np.array([1.0, 0.0]), lo, hi, ok, ws) == SK.FEASIBLE
    SK.icf_into(W, np.array([1.0, 0.0]), lo, hi, raw, ws)
    np.testing.assert_array_equal(ok, raw)
    # m < n (nothing written by the kernel): deterministic mid-range
    t2 = np.full(1, np.nan)
    assert saturated_icf(np.ones((2, 1)), f, lo[:1], hi[:1], t2, ws) == SK.RANK_DEFICIENT
    np.testing.assert_allclose(t2, 0.5 * (lo[:1] + hi[:1]))


def test_statics_still_report_infeasible_attempt() -> None:
    from cdprkit.statics import distribute

    r = load_robot("planar4")
    res = distribute(r, [0.1, 0.1], [-100.0, 0.0])
    assert not res.feasible and res.violations
    assert res.tensions.min() < 0.0


@pytest.mark.parametrize("ctrl", [
    {"type": "cartesian_pd", "kp": 1e9},
    {"type": "cartesian_pid", "kp": 1e9, "winch": False},
    {"type": "smc", "c1": 1e9, "winch": False},
    {"type": "computed_torque", "kp": 1e9, "winch": False},
])
def test_tension_commands_stay_within_limits(ctrl) -> None:
    r = load_robot("planar4")
    run = simulate(_sc(controller=ctrl, duration=0.1))
    cmd = run.signals("cmd_")
    assert len(run) > 2
    assert np.all(cmd >= r.t_min) and np.all(cmd <= r.t_max), (cmd.min(), cmd.max())
    assert np.any(run["ctrl_icf_status"] == 1)  # the infeasible flag is still recorded
    T = run.signals("tension_")
    assert T.max() <= r.t_max.max() and T.min() >= 0.0


def test_example_with_huge_gain_sends_saturated_commands() -> None:
    r = load_robot("planar4")
    run = simulate(load_scenario(EXAMPLE, ["controller.kp=1e9", "duration=0.1"]))
    assert run.signals("tension_").max() <= r.t_max.max()
    assert run.signals("cmd_").min() >= r.t_min.min()


@pytest.mark.parametrize("ctrl,robot,lo_t", [
    ({"type": "cascade", "kp": 1e9, "kp_force": 1e3}, "arascam", False),
    ({"type": "wave", "kp": 1e9, "kp_length": 1e9}, "arascam", False),
    ({"type": "joint_pid", "kp": 1e6}, "planar4", True),
])
def test_torque_commands_stay_within_limits(ctrl, robot, lo_t) -> None:
    r = load_robot(robot)
    traj = ({"type": "circle", "radius": 0.05, "period": 1.0} if robot == "planar4" else
            {"type": "circle", "radius": 0.05, "period": 2.0})
    run = simulate({"robot": robot, "duration": 0.1, "plant": {"model": "rigid_winch"},
                    "controller": ctrl, "trajectory": traj})
    c = r.drum_radius / r.gear_ratio
    lo = c * r.t_min if lo_t else np.zeros(r.n_cables)
    hi = c * r.t_max
    cmd = run.signals("cmd_")
    assert len(run) > 1
    assert np.all(cmd >= lo - 1e-12) and np.all(cmd <= hi + 1e-12)


# ----------------------------------------------------------------------------- 2. substeps


@pytest.mark.parametrize("value", ["-3", "0"])
def test_substeps_below_one_are_refused(value: str) -> None:
    with pytest.raises(ConfigError, match="substeps"):
        load_scenario(EXAMPLE, [f"plant.substeps={value}"])
    with pytest.raises(ConfigError, match="substeps"):
        simulate(_sc(plant={"model": "rigid_winch", "substeps": int(value)}))
    assert main(["simulate", str(EXAMPLE), "--set", f"plant.substeps={value}", "--no-plots",
                 "--out", "/nonexistent/never-written"]) == 2


def test_substeps_auto_and_positive_still_accepted() -> None:
    assert load_scenario(EXAMPLE, ["plant.substeps=auto"]).plant.substeps == "auto"
    assert load_scenario(EXAMPLE, ["plant.substeps=3"]).plant.substeps == 3


# ----------------------------------------------------------------------------- 3. bounds


def test_reference_outside_bounds_is_refused(tmp_path) -> None:
    with pytest.raises(PoseError, match="reference leaves the bounds"):
        simulate(load_scenario(EXAMPLE, ["trajectory.radius=5"]))
    assert main(["simulate", str(EXAMPLE), "--set", "trajectory.radius=5", "--no-plots",
                 "--out", str(tmp_path / "x")]) == 2
    assert not (tmp_path / "x" / "timeseries.csv").exists()


def test_initial_pose_outside_bounds_is_refused(tmp_path) -> None:
    with pytest.raises(PoseError, match=r"initial\.pose"):
        simulate(load_scenario(EXAMPLE, ["initial.pose=[9, 9]"]))
    with pytest.raises(PoseError, match=r"initial\.pose"):  # no trajectory: the pose is the ref
        simulate(_sc(trajectory=None, initial={"pose": [0.5, 0.0]}))
    assert main(["simulate", str(EXAMPLE), "--set", "initial.pose=[9,9]", "--no-plots",
                 "--out", str(tmp_path / "y")]) == 2
    run = simulate(_sc(initial={"pose": [0.02, -0.01]}))  # inside: runs as before
    assert run.termination["completed"]


# ----------------------------------------------------------------------------- 4. rigid_winch dt


def _planar4_no_winch_inertia():
    spec = load_robot("planar4").spec.model_dump()
    for c in spec["cables"]:
        c["winch_inertia"] = 0.0
    return compile_robot(RobotSpec.model_validate(spec))


def test_rigid_winch_step_check_light_platform() -> None:
    from cdprkit.dynamics.plants import largest_stable_step_winch

    r0 = _planar4_no_winch_inertia()
    # C / r^2 = 44.4 kg/s per cable on a 0.01 kg platform: lambda = 2 * 44.4 / 0.01
    lam = 2 * 0.01 / 0.015 ** 2 / 0.01
    h = largest_stable_step_winch(r0, r0.home_pose, "rk4")
    assert h == pytest.approx(0.9 * 2.785 / lam, rel=2e-3)
    h_sie = largest_stable_step_winch(r0, r0.home_pose, "semi_implicit_euler")
    assert h_sie == pytest.approx(2.0 / lam, rel=1e-3)
    sc = _sc(plant={"model": "rigid_winch"}, duration=0.05)
    with pytest.raises(SimulationError, match="largest stable rk4 step"):
        simulate(sc, robot=r0)
    with pytest.warns(RuntimeWarning, match="largest stable"):
        run = simulate(_sc(plant={"model": "rigid_winch", "stable_step": "warn"},
                           duration=0.05), robot=r0)
    assert not run.termination["completed"]  # the documented divergence
    run = simulate(_sc(plant={"model": "rigid_winch", "substeps": "auto"}, duration=0.2),
                   robot=r0)
    assert run.metadata["substeps"] >= 4 and run.termination["completed"]
    run = simulate(_sc(plant={"model": "rigid_winch", "substeps": 4}, duration=0.2), robot=r0)
    assert run.termination["completed"]


def test_rigid_winch_step_check_leaves_library_robots_alone() -> None:
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        run = simulate(_sc(plant={"model": "rigid_winch"}, duration=0.05))
    assert run.termination["completed"] and run.metadata["substeps"] == 1


def test_rigid_winch_step_check_includes_servo_gains() -> None:
    from cdprkit.dynamics.plants import ActuatorConfig, largest_stable_step_winch

    r = load_robot("planar4")
    free = largest_stable_step_winch(r, r.home_pose, "rk4")
    stiff = largest_stable_step_winch(r, r.home_pose, "rk4", ActuatorConfig(kp=1e4), True)
    assert stiff < free
    sc = _sc(plant={"model": "rigid_winch"}, controller={"type": "joint_pid", "output": "servo"},
             actuator={"kp": 1e4}, duration=0.05)
    with pytest.raises(SimulationError, match="largest stable"):
        simulate(sc)


# ----------------------------------------------------------------------------- 5. joint_pid ff


def test_joint_pid_model_feedforward_rank_deficient_is_deterministic() -> None:
    from cdprkit.control.base import meas_size
    from cdprkit.dynamics import _kernels as DK
    from cdprkit.sim import _loop as L
    from cdprkit.sim import prepare

    r = load_robot("underactuated4")
    assert r.n_cables < r.n_dof
    p = prepare({"robot": "underactuated4", "duration": 0.01, "plant": {"model": "rigid_winch"},
                 "controller": {"type": "joint_pid", "feedforward": "model"}})
    n, m = r.n_dof, r.n_cables
    mt = np.zeros(meas_size(n, m))
    L.true_signals(p.x0, np.zeros(m), p.wext[0], p.rob_p, p.pc,
                   np.zeros(DK.plant_ws_size(n, m)), np.zeros_like(p.x0), mt)
    outs = []
    for fill in (0.0, 1e3, -7.0):
        ws = np.full(p.controller.workspace_size, fill)
        out = np.zeros(p.n_out)
        p.controller.step(0.0, p.dt, mt, p.refs[0], p.params, p.cstate0.copy(), p.rob_c, ws,
                          out)
        outs.append(out)
    assert out[m + 2] == 2  # icf_status: rank deficient
    for o in outs[1:]:
        np.testing.assert_array_equal(o, outs[0])
    # at the reference (zero error) the command is the pretension torque
    c = r.drum_radius / r.gear_ratio
    pre = r.t_min + 0.05 * (r.t_max - r.t_min)
    np.testing.assert_allclose(outs[0][:m], c * pre, rtol=1e-9, atol=1e-9)


# ----------------------------------------------------------------------------- 6. tensions >= 0


def test_forward_dynamics_refuses_negative_and_nonfinite_tensions() -> None:
    from cdprkit.dynamics import forward_dynamics

    r = load_robot("planar4")
    with pytest.raises(InputError, match="cables only pull"):
        forward_dynamics(r, [0.1, 0.1], [0.0, 0.0], [-1.0, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="finite"):
        forward_dynamics(r, [0.1, 0.1], [0.0, 0.0], [np.nan, 0.0, 0.0, 0.0])
    with pytest.raises(InputError, match="finite"):
        forward_dynamics(r, [0.1, 0.1], [0.0, 0.0], [np.inf, 0.0, 0.0, 0.0])
    acc = forward_dynamics(r, [0.1, 0.1], [0.0, 0.0], [0.0, 0.0, 0.0, 0.0])
    np.testing.assert_array_equal(acc, 0.0)
    assert main(["dynamics", "planar4", "--pose", "0.1,0.1", "--tensions", "-1,0,0,0"]) == 2
