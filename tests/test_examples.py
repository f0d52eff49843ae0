"""Every scenario in examples/ is valid and runs (a short horizon) through the CLI."""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np
import pytest

from cdprkit.cli import main

EXAMPLES = sorted((Path(__file__).resolve().parents[1] / "examples").glob("*.yaml"))


def test_there_are_examples():
    assert len(EXAMPLES) >= 5


@pytest.mark.parametrize("path", EXAMPLES, ids=lambda p: p.stem)
def test_example_runs(path, tmp_path, capsys):
    code = main(["simulate", str(path), "--out", str(tmp_path / "run"), "--set", "duration=0.2",
                 "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    data = json.loads(out)
    assert data["metrics"]["termination"]["completed"]
    rmse = data["metrics"]["tracking"]["RMSE"]
    assert all(np.isfinite(v) and v < 0.05 for v in rmse.values()), rmse
    assert (tmp_path / "run" / "timeseries.csv").is_file()
