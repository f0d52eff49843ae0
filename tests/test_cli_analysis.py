"""`cdpr analyze`, `cdpr trajectory`, `cdpr report` through the CLI entry point."""

from __future__ import annotations

import json

import pytest

from cdprkit.cli import main
from test_report import make_run


def write(tmp_path, text: str, name: str = "exp.csv"):
    f = tmp_path / name
    f.write_text(text)
    return str(f)


def test_analyze_csv_json(tmp_path, capsys) -> None:
    f = write(tmp_path, "t,x_ref,y_ref,z_ref,x,y,z\n0,0,0,0,0,0,0.1\n2,0,0,0,0.2,0,0.1\n")
    assert main(["analyze", f, "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    for k in ("ISE", "IAE", "ITAE", "MSE", "RMSE", "max_abs"):
        assert set(out[k]) == {"x", "y", "z"}
    assert out["IAE"]["x"] == pytest.approx(0.2)
    assert out["ISE"]["z"] == pytest.approx(0.02)
    assert out["max_abs"]["x"] == pytest.approx(0.2)


@pytest.mark.parametrize("text, pattern", [
    ("t,x_ref,y_ref,x\n0,0,0,0\n", "missing column.*'y'"),
    ("t,x_ref,y_ref,x,y\n0,0,0,0,0\n1,0,0,zz,0\n", "line 3, column 'x'.*'zz' is not a number"),
    ("t,x_ref,y_ref,x,y\n0,0,0,0,0\n1,0,0,0,0\n0.5,0,0,0,0\n", "line 4, column 't'.*increase"),
    ("t,x_ref,y_ref,x,y\n0,0,0,0,0\n1,0,0,0\n", "line 3: 4 cells"),
])
def test_analyze_malformed_csv_names_row_and_column(tmp_path, capsys, text, pattern) -> None:
    import re

    assert main(["analyze", write(tmp_path, text)]) == 2
    err = " ".join(capsys.readouterr().err.split())
    assert re.search(pattern, err), err


def test_analyze_run_directory_table(tmp_path, capsys) -> None:
    d = make_run(tmp_path, "run1", 0.01)
    assert main(["analyze", str(d)]) == 0
    out = capsys.readouterr().out
    assert "ITAE" in out and "minimum tension" in out


def test_trajectory_command(tmp_path, capsys) -> None:
    png, csv = tmp_path / "c.png", tmp_path / "c.csv"
    assert main(["trajectory", "circle", "--radius", "0.1", "--period", "20", "--json",
                 "--plot", str(png), "--csv", str(csv)]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["within_bounds"] and out["duration"] == 20.0
    assert out["max"][0] == pytest.approx(0.1)
    assert png.read_bytes()[:4] == b"\x89PNG"
    assert csv.read_text().splitlines()[0] == "t,x,y,x_dot,y_dot"
    assert main(["trajectory", "circle", "--radius", "0.5"]) == 2
    assert "exceeds the upper bound" in capsys.readouterr().err
    assert main(["trajectory", "infinity", "--axis", "y", "--width", "0.2"]) == 0
    assert main(["trajectory", "square", "--radius", "0.1"]) == 2
    assert "radius" in capsys.readouterr().err


def test_report_command(tmp_path, capsys) -> None:
    runs = [str(make_run(tmp_path, f"r{k}", 0.01 * (k + 1))) for k in range(2)]
    assert main(["report", *runs, "--out", str(tmp_path / "rep"), "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["html"].endswith("index.html")
    assert (tmp_path / "rep" / "metrics.png").is_file()
    assert set(out["metrics"]) == {"r0", "r1"}
