"""Run directories: the resolved scenario, chunked Parquet time series, CSV, metrics, plots.

Its own layer, above ``analysis`` (a run directory holds the run's metrics and figures) and
below the programs that record runs (the CLI, the hardware runner, the GUI).

Layout of ``DIR`` (``cdpr simulate SCENARIO.yaml --out DIR``)::

    scenario.yaml              resolved scenario (every default filled in)
    timeseries/part-00000.parquet, part-00001.parquet, ...   (pandas.read_parquet(DIR/'timeseries'))
    timeseries.csv             the same rows as CSV (``cdpr simulate --no-csv``: none)
    metadata.json              seed, versions, events, termination
    metrics.json               tracking metrics per axis + events + termination
    *.png                      pose tracking, cable tensions, cable lengths

Each Parquet part is written to a temporary name and renamed, so an interrupted run keeps
every part written before the interruption. A new run in ``DIR`` (:func:`open_run_dir`)
first removes the files an earlier run wrote there (the names above), and nothing else.
"""

from __future__ import annotations

import json
import os
from pathlib import Path
from typing import Any

import numpy as np

from .analysis.metrics import tracking_metrics
from .analysis.plots import write_run_figures
from .errors import InputError
from .io.files import to_jsonable, write_atomic
from .sim.run import Run

#: The files a run writes in its directory, and in ``timeseries/`` (glob patterns).
RUN_FILES = ("scenario.yaml", "timeseries.csv", "metadata.json", "metrics.json",
             "tracking.png", "tensions.png", "lengths.png")
PART_FILES = ("part-*.parquet", ".part-*.parquet.tmp")


def _remove(folder: Path, patterns: tuple[str, ...]) -> None:
    """Delete the files (not folders) of ``folder`` matching ``patterns``."""
    for pattern in patterns:
        for f in folder.glob(pattern):
            if not f.is_dir():
                f.unlink()


def open_run_dir(out_dir: str | Path, name: str = "out_dir") -> Path:
    """Create the run directory ``out_dir`` and remove what an earlier run left in it.

    Only the files a run writes (:data:`RUN_FILES`, the Parquet parts :data:`PART_FILES`
    and the temporary files of interrupted writes) are removed; other files stay.

    Parameters
    ----------
    out_dir : str or Path
        The run directory; missing parent folders are created.
    name : str
        What to call ``out_dir`` in messages (the CLI passes ``"--out"``).

    Returns
    -------
    Path
        ``out_dir``, with a ``timeseries/`` folder free of earlier parts.

    Raises
    ------
    InputError
        ``out_dir`` (or a parent) is a file, or the folder cannot be created or cleared;
        the message names ``name`` and the path.
    """
    d = Path(out_dir)
    try:
        for folder in (d, *d.parents):
            if folder.exists():
                if not folder.is_dir():
                    where = "" if folder == d else f"cannot create {str(d)!r}: "
                    raise InputError(f"{name}: {where}{str(folder)!r} is a file, expected a "
                                     "directory")
                break
        (d / "timeseries").mkdir(parents=True, exist_ok=True)
        _remove(d, RUN_FILES + tuple(f".{f}.*.tmp" for f in RUN_FILES))
        _remove(d / "timeseries", PART_FILES)
    except OSError as e:
        where = f" ({e.filename})" if e.filename and str(e.filename) != str(d) else ""
        raise InputError(f"{name}: cannot use {str(d)!r} as the run directory: "
                         f"{e.strerror or e}{where}") from None
    return d


class RunWriter:
    """Streams record rows into ``DIR/timeseries/part-XXXXX.parquet``.

    Attributes
    ----------
    parts, rows : int
        Parts and rows written so far (complete parts only).
    """

    def __init__(self, out_dir: str | Path, columns: list[str]) -> None:
        self.dir = Path(out_dir)
        self.ts = self.dir / "timeseries"
        self.ts.mkdir(parents=True, exist_ok=True)
        _remove(self.ts, PART_FILES)
        self.columns = columns
        self.parts = 0
        self.rows = 0

    def write_chunk(self, rows: np.ndarray, first_row: int = 0) -> None:
        import pyarrow as pa
        import pyarrow.parquet as pq

        table = pa.table({c: rows[:, i] for i, c in enumerate(self.columns)})
        final = self.ts / f"part-{self.parts:05d}.parquet"
        tmp = self.ts / f".part-{self.parts:05d}.parquet.tmp"
        try:
            pq.write_table(table, tmp)
            os.replace(tmp, final)
        except BaseException:  # an interrupt or a full disk: no half-written part
            tmp.unlink(missing_ok=True)
            raise
        self.parts += 1
        self.rows += rows.shape[0]


def write_scenario(out_dir: str | Path, scenario: dict[str, Any]) -> None:
    import yaml

    Path(out_dir).mkdir(parents=True, exist_ok=True)
    write_atomic(Path(out_dir) / "scenario.yaml", yaml.safe_dump(scenario, sort_keys=False))


def run_metrics(run: Run, dof_names: tuple[str, ...]) -> dict[str, Any]:
    """Tracking metrics (``cdprkit.analysis.metrics.tracking_metrics``) + events."""
    out: dict[str, Any] = {"events": run.events, "termination": run.termination}
    if len(run) >= 2:
        need = [f"{d}_ref" for d in dof_names] + list(dof_names)
        missing = [c for c in need if c not in run.columns]
        if missing:  # a run recording fewer columns (the scenario's `record` list)
            out["not_computed"] = {"tracking": f"needs {', '.join(missing)} (not recorded)"}
        else:
            ref = np.stack([run[f"{d}_ref"] for d in dof_names], axis=1)
            act = np.stack([run[d] for d in dof_names], axis=1)
            if np.all(np.isfinite(act)):
                out["tracking"] = tracking_metrics(run.t, ref, act, list(dof_names))
        tens = run.signals("tension_")
        if tens.size:  # cable robots (a linkage robot records actuator forces instead)
            out["min_tension"] = float(np.min(tens))
            out["max_tension"] = float(np.max(tens))
    return out


def finish_run_dir(out_dir: str | Path, run: Run, dof_names: tuple[str, ...],
                   plots: bool = True, csv: bool = True) -> dict[str, Any]:
    """Write metadata, metrics, then the CSV and the plots (the slow parts).

    Parameters
    ----------
    out_dir : str or Path
        The run directory (:func:`open_run_dir`), already holding the Parquet parts.
    run : Run
        The finished (or stopped) run.
    dof_names : tuple of str
        The robot's DOF names (tracking metrics and plots per axis).
    plots, csv : bool
        Write the PNG plots and ``timeseries.csv``.

    Returns
    -------
    dict
        The metrics (as in ``metrics.json``).
    """
    d = Path(out_dir)
    meta = {k: v for k, v in run.metadata.items() if k != "scenario"}
    write_atomic(d / "metadata.json", json.dumps(to_jsonable(meta), indent=2))
    metrics = run_metrics(run, dof_names)
    write_atomic(d / "metrics.json", json.dumps(to_jsonable(metrics), indent=2))
    if csv:
        write_atomic(d / "timeseries.csv", run.to_pandas().to_csv(index=False))
    if plots and len(run) >= 2:
        write_run_figures(d, run, dof_names)
    return metrics


def read_run_dir(out_dir: str | Path) -> Run:
    """Read a run directory back into a :class:`Run` (rows of every complete part)."""
    import pandas as pd

    d = Path(out_dir)
    df = pd.read_parquet(d / "timeseries")
    meta: dict[str, Any] = {}
    if (d / "metadata.json").exists():
        meta = json.loads((d / "metadata.json").read_text())
    return Run(list(df.columns), df.to_numpy(), meta)
