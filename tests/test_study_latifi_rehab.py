"""Study latifi-rehab (seed 002): the cases of Table 6 simulated, the findings computed."""

from __future__ import annotations

import math

import pytest

from cdprkit.studies import latifi_rehab as L


def test_case_scenarios_follow_table_6():
    sc3 = L.scenario(3)
    tr = sc3["trajectory"]
    assert tr["n"] == 400 and tr["mode"] == "trapezoidal"
    assert tr["v_max"] == pytest.approx(22.9 * 2 * math.pi / 60) and tr["a_max"] == 3.745
    assert L.scenario(4)["trajectory"]["mode"] == "step"
    assert L.scenario(8)["trajectory"]["n"] == 100
    # Table 5 read as 2.0 register values, converted in one place
    assert sc3["actuator"]["kp"] == pytest.approx(240 / 128 * 6 / 885 * 4096 / (2 * math.pi))


def test_verdicts_are_computed_from_rows():
    def row(c, ise, itae, n, mse=1.0, dur=10.0):
        return {"case": c, "ISE_x": ise, "ISE_y": 0.0, "ITAE_x": itae, "ITAE_y": 0.0,
                "MSE_x": mse, "MSE_y": 0.0, "via_points": n, "duration": dur}

    rows = [row(2, 2.0, 3.0, 400), row(3, 1.0, 5.0, 400), row(7, 3.0, 2.0, 200),
            row(8, 4.0, 1.0, 100)]
    f1, f2 = L.verdicts(rows)
    assert f1["holds"] and f1["best_case"] == 3 and f2["holds"]
    rows[1]["ISE_x"] = 9.0
    rows[3]["ITAE_x"] = 2.5
    f1, f2 = L.verdicts(rows)
    assert not f1["holds"] and f1["best_case"] == 2 and not f2["holds"]


def test_quick_study_runs():
    res = L.run(quick=True)
    assert [r["case"] for r in res.rows] == list(L.QUICK_CASES)
    for r in res.rows:
        assert all(math.isfinite(r[f"{m}_{a}"]) for m in L.METRICS for a in L.AXES)
        assert r["ISE_x"] > 0
    found = res.settings["findings"]
    assert len(found) == 2 and all(isinstance(f["holds"], bool) for f in found)
    assert any(("holds in simulation" in t) or ("does not hold" in t) for t in res.text)
    assert len(res.paper) == len(res.rows)
    assert [c["verdict"] for c in res.claims] == [
        "reproduced" if f["holds"] else "not reproduced" for f in found]
    from pathlib import Path

    from cdprkit.studies._docs import current_block, doc_block

    page = (Path(__file__).parents[1] / "docs" / "studies.md").read_text(encoding="utf-8")
    assert current_block(page, "latifi-rehab") == doc_block(res), (
        "docs/studies.md is stale: python -m cdprkit.studies._docs")


@pytest.mark.slow
def test_full_study_runs_all_11_cases():
    res = L.run(quick=False)
    assert [r["case"] for r in res.rows] == list(range(1, 12))


def test_hardware_options_are_refused_where_they_do_not_apply(tmp_path, capsys):
    from cdprkit.cli import main
    from cdprkit.errors import InputError
    from cdprkit.studies import run_study

    with pytest.raises(InputError, match="--port: study 'inel-smc' has no such option"):
        run_study("inel-smc", quick=True, out=tmp_path / "x", port="/dev/null")
    assert main(["study", "latifi-rehab", "--quick", "--baud", "1000000",
                 "--out", str(tmp_path / "y")]) == 2
    assert "--baud needs --port" in capsys.readouterr().err
    assert not (tmp_path / "x").exists() and not (tmp_path / "y").exists()

