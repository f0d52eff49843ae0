"""Reports from synthetic run directories (the layout written by `cdpr simulate`)."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pandas as pd
import pytest

from cdprkit.analysis.report import load_run, make_report
from cdprkit.errors import InputError


def make_run(root: Path, name: str, noise: float, parquet: bool = False,
             spatial: bool = False) -> Path:
    """A run directory with a sine-tracking time series and 4 cables."""
    t = np.linspace(0, 5, 501)
    cols: dict[str, np.ndarray] = {"t": t}
    axes = ["x", "y", "z"] if spatial else ["x", "y"]
    for k, a in enumerate(axes):
        ref = 0.1 * np.cos(t + k) + (0.2 * t if a == "z" else 0.0)
        cols[f"{a}_ref"] = ref
        cols[a] = ref + noise * np.sin(3 * t + k)
    for c in ("c1", "c2", "c3", "c4"):
        cols[f"tension_{c}"] = 5 + np.sin(t)
        cols[f"length_{c}"] = 0.45 + 0.01 * np.cos(t)
        cols[f"motor_angle_{c}"] = np.sin(t)
        cols[f"motor_speed_{c}"] = np.cos(t)
        cols[f"torque_{c}"] = 0.1 * np.sin(t)
    d = root / name
    d.mkdir()
    df = pd.DataFrame(cols)
    if parquet:
        (d / "timeseries").mkdir()
        df.to_parquet(d / "timeseries" / "part-0000.parquet")
    else:
        df.to_csv(d / "timeseries.csv", index=False)
    (d / "metrics.json").write_text("{}")
    (d / "scenario.yaml").write_text("robot: planar4\n")
    return d


def test_load_run_csv_and_parquet_agree(tmp_path) -> None:
    a = load_run(make_run(tmp_path, "a", 0.01))
    b = load_run(make_run(tmp_path, "b", 0.01, parquet=True))
    assert a.axes == ["x", "y"]
    for m in ("ISE", "IAE", "ITAE"):
        assert a.metrics[m]["x"] == pytest.approx(b.metrics[m]["x"])
    assert a.metrics["cables"]["min_tension_overall"] == pytest.approx(4.0, abs=1e-3)
    assert a.cables == ["c1", "c2", "c3", "c4"]


def test_make_report_writes_figures_and_self_contained_html(tmp_path) -> None:
    runs = [make_run(tmp_path, f"trial{k}", 0.005 * (k + 1), spatial=True) for k in range(3)]
    res = make_report(runs, tmp_path / "out")
    names = {p.name for p in res["figures"]}
    assert {"path.png", "error.png", "length.png", "tension.png", "motor_angle.png",
            "motor_speed.png", "torque.png", "metrics.png"} <= names
    assert "current.png" not in names
    for p in res["figures"]:
        assert p.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    page = res["html"].read_text()
    assert page.count("data:image/png;base64,") == len(res["figures"])
    assert "src='http" not in page and "trial2" in page and "ITAE" in page
    m = json.loads((tmp_path / "out" / "metrics.json").read_text())
    assert m["trial2"]["ISE"]["z"] > m["trial0"]["ISE"]["z"]
    assert not list((tmp_path / "out").glob("*.tmp"))


def test_report_of_measured_csv_and_errors(tmp_path) -> None:
    f = tmp_path / "exp.csv"
    f.write_text("t,x_ref,y_ref,x,y\n0,0,0,0,0\n1,0.1,0,0.11,0\n2,0.2,0.1,0.2,0.1\n")
    res = make_report([f], tmp_path / "o")
    assert res["metrics"]["exp"]["IAE"]["x"] == pytest.approx(0.01)
    with pytest.raises(InputError, match="not a run directory"):
        load_run(tmp_path / "o")
