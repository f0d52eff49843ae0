"""p2us3 in the simulator (plant-family seam), the example scenario and the mazare-asmc study."""

from __future__ import annotations

import json

import numpy as np
import pytest

from cdprkit.control.base import build_controller
from cdprkit.dynamics import _linkage as DK
from cdprkit.errors import CdprError
from cdprkit.model import load_robot
from cdprkit.sim import simulate

R = load_robot("p2us3")
TRAJ = {"type": "spiral", "amplitude": 0.04, "period": 2.0, "z_rate": 0.02,
        "center": [0.0, 0.0, 0.2], "duration": 0.5}


def scen(ctrl, **extra):
    return {"name": "t", "robot": "p2us3", "duration": 0.5, "control_rate": 1000.0,
            "plant": {"model": "rigid", "integrator": "rk4", "substeps": 1},
            "controller": ctrl, "trajectory": TRAJ, **extra}


@pytest.mark.parametrize("ctrl", [{"type": "feedback_linearization"}, {"type": "asmc"}])
def test_loop_equals_the_kernels_coupled_by_hand(ctrl):
    run = simulate(scen(ctrl))
    assert run.termination["completed"]
    # the same periods by hand: measure, controller step, record, one RK4 step
    c = build_controller(ctrl, R)
    x = np.concatenate([run["x_ref"][:1], run["y_ref"][:1], run["z_ref"][:1], np.zeros(3)])
    x[3:] = [run["v_x_ref"][0], run["v_y_ref"][0], run["v_z_ref"][0]]
    ws, meas, out = np.zeros(DK.WS_SIZE), np.zeros(DK.MEAS_SIZE), np.zeros(3 + c.n_aux)
    refs = np.column_stack([run[f"{a}_ref"] for a in "xyz"])
    cmd = np.zeros(3)
    from cdprkit.dynamics.linkage import holding_command

    cmd = holding_command(R, x[:3])
    DK.measure(x, cmd, R.rob, ws, meas)
    state = c.initial_state(meas, None)
    cws = np.zeros(c.workspace_size)
    # reference derivatives of the spiral from the trajectory module (as the loop uses them)
    from cdprkit.trajectory import build_trajectory

    tr = build_trajectory(TRAJ, R)
    for k in range(len(run.t)):
        t = k * 1e-3
        p, v, a = tr.evaluate(np.array([t]))
        ref = np.concatenate([p[0], v[0], a[0]])
        np.testing.assert_allclose(ref[:3], refs[k], atol=1e-15)
        DK.measure(x, cmd, R.rob, ws, meas)
        np.testing.assert_allclose(x[:3], [run["x"][k], run["y"][k], run["z"][k]], atol=1e-13)
        c.step(t, 1e-3, meas, ref, c.params, state, R.rob, cws, out)
        np.testing.assert_allclose(out[:3], [run[f"cmd_{n}"][k] for n in R.actuator_names],
                                   atol=1e-9)
        cmd = out[:3].copy()
        # one RK4 step of the library's open-loop kernel (x advanced in place)
        assert DK.simulate_open_loop(x, 1e-3, 1, cmd[None, :], np.zeros(3), R.rob, ws,
                                     np.empty((2, 6)))[1] == 0


def test_parameter_change_during_the_run():
    fl = {"type": "feedback_linearization", "kp": 900, "kd": 60}
    nominal = simulate(scen(fl))
    varied = simulate(scen(fl), robot=R.with_variation(0.25, 0.5, 2.0))
    e = lambda r: np.linalg.norm(np.column_stack([r[a] - r[f"{a}_ref"] for a in "xyz"]),  # noqa: E731
                                 axis=1)
    en, ev = e(nominal), e(varied)
    k = 250
    np.testing.assert_allclose(ev[:k], en[:k], atol=1e-12)  # identical before the change
    assert ev[k + 50:].max() > 20 * en[k + 50:].max()  # the unknown payload pulls it off


@pytest.mark.parametrize(("ctrl", "extra", "pattern"), [
    ({"type": "computed_torque"}, {}, "use a controller whose command kind is FORCE"),
    ({"type": "asmc"}, {"plant": {"model": "elastic"}}, "elastic is a cable model"),
    ({"type": "asmc"}, {"model_errors": {"anchor_std": 0.01}},
     "only mass_scale and friction_scale apply"),
    ({"type": "asmc"}, {"sensors": {"quantize_encoders": True}}, "cable-winch encoder"),
    ({"type": "joint_pid"}, {}, "does not apply to it"),
])
def test_refusals(ctrl, extra, pattern):
    sc = scen(ctrl)
    sc.update(extra)
    with pytest.raises(CdprError, match=pattern):
        simulate(sc)


def test_model_mass_scale_reaches_the_controller():
    a = simulate(scen({"type": "feedback_linearization"}, model_errors={"mass_scale": 2.0}))
    b = simulate(scen({"type": "feedback_linearization"}))
    # a heavier platform in the model: larger feed-forward forces
    assert a["cmd_a1"][0] > b["cmd_a1"][0] + 0.5  # + 0.3 kg g / 3 legs, about 1 N


def test_example_runs_through_the_cli(tmp_path, capsys):
    from pathlib import Path

    from cdprkit.cli import main

    ex = Path(__file__).resolve().parents[1] / "examples" / "p2us3_asmc_helix.yaml"
    code = main(["simulate", str(ex), "--out", str(tmp_path / "run"), "--json", "--no-plots"])
    out = json.loads(capsys.readouterr().out)
    assert code == 0 and out["termination"]["completed"]
    assert out["metrics"]["tracking"]["overall"]["RMSE"] < 1e-3


@pytest.fixture(scope="module")
def quick_study():
    from cdprkit.studies import get_study

    return get_study("mazare-asmc").run(True)


def test_study_quick_rows_and_verdicts(quick_study):
    res = quick_study
    rows = res.rows
    assert {(r["controller"], r["condition"]) for r in rows} == {
        (c, k) for c in ("ASMC", "FL") for k in ("nominal", "noise", "parameters", "disturbance")}
    for r in rows:
        assert r["rmse"] > 0 and r["max_error"] >= r["rmse"] and r["effort"] > 0
        assert (r["perturbation_fit"] is None) == (r["controller"] == "FL" or r["condition"] in (
            "nominal", "noise"))
    get = {(r["controller"], r["condition"]): r for r in rows}
    assert len(res.claims) == 4
    par = get[("ASMC", "parameters")]["rmse"] < get[("FL", "parameters")]["rmse"]
    assert "parameter variations" in res.claims[2]["claim"]
    assert res.claims[2]["verdict"] == ("reproduced" if par else "not reproduced")
    noise = get[("ASMC", "noise")]["rmse"] < get[("FL", "noise")]["rmse"]
    assert res.claims[1]["verdict"] == ("reproduced" if noise else "not reproduced")
    assert res.settings["omega"]["ASMC"] in res.settings["omega_grid"]
    assert {f.name for f in res.figures} >= {"fig5_paths", "fig10_perturbations"}


def test_study_docs_block_is_current(quick_study):
    from pathlib import Path

    from cdprkit.studies._docs import current_block, doc_block

    page = (Path(__file__).resolve().parents[1] / "docs" / "studies.md").read_text()
    assert current_block(page, "mazare-asmc") == doc_block(quick_study), (
        "docs/studies.md is stale: python -m cdprkit.studies._docs")


@pytest.mark.slow
def test_study_full_runs():
    from cdprkit.studies import get_study

    res = get_study("mazare-asmc").run(False)
    assert {r["trajectory"] for r in res.rows} == {"helix", "point_to_point"}
    assert len(res.rows) == 16 and len(res.claims) == 4
