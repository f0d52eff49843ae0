"""Reports of runs: PNG figures and one self-contained HTML page with metric tables.

A *run* is either a directory written by ``cdpr simulate`` (``timeseries.csv`` and/or a
``timeseries/`` folder of parquet parts, plus ``metrics.json`` and ``scenario.yaml``) or a
plain CSV of a measured experiment (``t, x_ref, y_ref[, z_ref], x, y[, z]``). Time-series
columns: ``t``, the pose components by DOF name, their references ``<name>_ref`` and per
cable ``tension_<c>``, ``length_<c>``, ``motor_angle_<c>``, ``motor_speed_<c>``,
``torque_<c>`` (and ``current_<c>`` for measured runs) — each drawn when present.

Figures follow seed 002 (Figs. 35-42: path against reference, per-axis error, motor
angles/speeds/currents, bar charts of ISE/IAE/ITAE per axis across trials). Files are
written atomically (temporary file, then rename). Needs matplotlib (Agg backend).
"""

from __future__ import annotations

import base64
import html
import json
from collections.abc import Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError
from ..io.files import figure_png, to_jsonable, write_atomic
from .metrics import cable_metrics, tracking_metrics

CABLE_SIGNALS = (("length", "cable length (m)"), ("tension", "tension (N)"),
                 ("motor_angle", "motor angle (rad)"), ("motor_speed", "motor speed (rad/s)"),
                 ("current", "motor current (A)"), ("torque", "motor torque (N m)"))


@dataclass
class RunData:
    """A loaded run: time (N,), columns by name, tracked axes and computed metrics."""

    name: str
    path: Path
    t: np.ndarray
    columns: dict[str, np.ndarray]
    axes: list[str]
    metrics: dict[str, Any] = field(default_factory=dict)
    cables: list[str] = field(default_factory=list)

    def reference(self) -> np.ndarray:
        return np.stack([self.columns[f"{a}_ref"] for a in self.axes], axis=1)

    def actual(self) -> np.ndarray:
        return np.stack([self.columns[a] for a in self.axes], axis=1)


def _t_min_from_scenario(run_dir: Path, cables: list[str]) -> Any:
    """Tension lower limits from the run's robot (0 N when unknown)."""
    try:
        import yaml

        from ..model import load_robot

        sc = yaml.safe_load((run_dir / "scenario.yaml").read_text())
        robot = sc.get("robot") if isinstance(sc, dict) else None
        if isinstance(robot, dict):
            robot = robot.get("name") or robot.get("path")
        r = load_robot(str(robot))
        if len(r.t_min) == len(cables):
            return np.asarray(r.t_min)
    except Exception:
        pass
    return 0.0


def load_run(path: str | Path) -> RunData:
    """Load a run directory or an experiment CSV and compute its metrics.

    Raises
    ------
    InputError
        Missing path, no time series, or a malformed CSV (row and column named).
    """
    p = Path(path)
    if p.is_dir():
        import pandas as pd

        if (p / "timeseries").is_dir():
            df = pd.read_parquet(p / "timeseries")
        elif (p / "timeseries.csv").is_file():
            from ..io.csvrun import read_numeric_csv

            cols = read_numeric_csv(p / "timeseries.csv", required=["t"])
            df = pd.DataFrame(cols)
        else:
            raise InputError(f"{p}: not a run directory (no timeseries.csv or timeseries/)")
        if "t" not in df.columns:
            raise InputError(f"{p}: the time series has no column 't'")
        df = df.sort_values("t")
        columns = {str(c): df[c].to_numpy(dtype=float) for c in df.columns
                   if np.issubdtype(df[c].dtype, np.number)}
        axes = [c[:-4] for c in columns if c.endswith("_ref") and c[:-4] in columns]
        t = columns["t"]
        name = p.name
    elif p.is_file():
        from ..io.csvrun import read_experiment_csv

        t, _, _, axes, columns = read_experiment_csv(p)
        name = p.stem
    else:
        raise InputError(f"{p}: no such run directory or CSV file")
    if not axes:
        raise InputError(f"{p}: no reference columns ('<axis>_ref' next to '<axis>')")
    run = RunData(name=name, path=p, t=t, columns=columns, axes=axes)
    run.metrics = tracking_metrics(t, run.reference(), run.actual(), axes)
    run.cables = [c[len("tension_"):] for c in columns if c.startswith("tension_")]
    if run.cables:
        T = np.stack([columns[f"tension_{c}"] for c in run.cables], axis=1)
        t_min = _t_min_from_scenario(p, run.cables) if p.is_dir() else 0.0
        run.metrics["cables"] = cable_metrics(t, T, t_min, run.cables)
    else:
        run.cables = sorted({c.split("_", 2)[-1] for c in columns
                             if c.startswith(("length_", "motor_angle_"))})
    return run


# ---------------------------------------------------------------------------- writing





def _fig_path(runs: list[RunData]) -> Any:
    import matplotlib.pyplot as plt

    three_d = all("z" in r.axes for r in runs) and all(
        np.ptp(r.columns["z_ref"]) > 0 for r in runs)
    fig = plt.figure(figsize=(6.5, 5.5))
    ax = fig.add_subplot(projection="3d") if three_d else fig.add_subplot()
    for k, r in enumerate(runs):
        c = f"C{k}"
        ref = r.reference()
        act = r.actual()
        if three_d:
            i = [r.axes.index(a) for a in "xyz"]
            ax.plot(*ref[:, i].T, "--", color="k", lw=1, label="reference" if k == 0 else None)
            ax.plot(*act[:, i].T, color=c, lw=1.2, label=r.name)
            ax.set_zlabel("z (m)")
        else:
            ix, iy = r.axes.index("x"), r.axes.index("y")
            ax.plot(ref[:, ix], ref[:, iy], "--", color="k", lw=1,
                    label="reference" if k == 0 else None)
            ax.plot(act[:, ix], act[:, iy], color=c, lw=1.2, label=r.name)
            ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x (m)")
    ax.set_ylabel("y (m)")
    ax.set_title("path against reference")
    ax.legend(fontsize=8)
    return fig


def _fig_error(runs: list[RunData]) -> Any:
    import matplotlib.pyplot as plt

    axes = sorted({a for r in runs for a in r.axes}, key=lambda a: "xyz".find(a) % 10)
    fig, axs = plt.subplots(len(axes), 1, figsize=(7, 2.2 * len(axes)), sharex=True,
                            squeeze=False)
    for j, a in enumerate(axes):
        ax = axs[j, 0]
        for k, r in enumerate(runs):
            if a in r.axes:
                ax.plot(r.t, r.columns[a] - r.columns[f"{a}_ref"], color=f"C{k}", lw=1,
                        label=r.name)
        ax.set_ylabel(f"e_{a}")
        ax.grid(alpha=0.3)
    axs[0, 0].set_title("tracking error (actual - reference)")
    axs[0, 0].legend(fontsize=8)
    axs[-1, 0].set_xlabel("t (s)")
    return fig


def _fig_cables(runs: list[RunData], signal: str, label: str) -> Any | None:
    import matplotlib.pyplot as plt

    have = [r for r in runs if any(c.startswith(f"{signal}_") for c in r.columns)]
    if not have:
        return None
    fig, axs = plt.subplots(len(have), 1, figsize=(7, 2.6 * len(have)), squeeze=False)
    for k, r in enumerate(have):
        ax = axs[k, 0]
        for c in sorted(c for c in r.columns if c.startswith(f"{signal}_")):
            ax.plot(r.t, r.columns[c], lw=1, label=c[len(signal) + 1:])
        ax.set_title(f"{r.name}: {label}", fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    return fig


def _fig_bars(runs: list[RunData]) -> Any:
    import matplotlib.pyplot as plt

    names = ("ISE", "IAE", "ITAE")
    axes = sorted({a for r in runs for a in r.axes}, key=lambda a: "xyz".find(a) % 10)
    fig, axs = plt.subplots(1, 3, figsize=(11, 3.6))
    width = 0.8 / len(runs)
    x = np.arange(len(axes))
    for j, m in enumerate(names):
        ax = axs[j]
        for k, r in enumerate(runs):
            vals = [r.metrics[m].get(a, np.nan) for a in axes]
            ax.bar(x + (k - (len(runs) - 1) / 2) * width, vals, width, label=r.name,
                   color=f"C{k}")
        ax.set_xticks(x, axes)
        ax.set_title(f"{m} per axis")
        ax.grid(axis="y", alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


def _metrics_table(runs: list[RunData]) -> str:
    names = ("ISE", "IAE", "ITAE", "MSE", "RMSE", "max_abs", "final")
    rows = []
    for r in runs:
        for a in r.axes:
            cells = "".join(f"<td>{r.metrics[m][a]:.6g}</td>" for m in names)
            rows.append(f"<tr><td>{html.escape(r.name)}</td><td>{a}</td>{cells}</tr>")
        cells = "".join(f"<td>{r.metrics['overall'][m]:.6g}</td>" for m in names)
        rows.append(f"<tr class='overall'><td>{html.escape(r.name)}</td><td>|e|</td>"
                    f"{cells}</tr>")
    head = "".join(f"<th>{m}</th>" for m in ("run", "axis", *names))
    return f"<table><tr>{head}</tr>{''.join(rows)}</table>"


def _cable_table(runs: list[RunData]) -> str:
    rows = []
    for r in runs:
        cm = r.metrics.get("cables")
        if not cm:
            continue
        rows.append(f"<tr><td>{html.escape(r.name)}</td><td>{cm['min_tension_overall']:.6g}"
                    f"</td><td>{cm['slack_time_any']:.6g}</td>"
                    f"<td>{100 * cm['slack_fraction']:.3g}</td></tr>")
    if not rows:
        return ""
    return ("<h2>Cables</h2><table><tr><th>run</th><th>min tension (N)</th>"
            "<th>time with a slack cable (s)</th><th>slack (%)</th></tr>"
            + "".join(rows) + "</table>")


def make_report(runs: Sequence[str | Path | RunData], out_dir: str | Path,
                title: str = "cdprkit report") -> dict[str, Any]:
    """Write PNG figures and ``index.html`` (figures embedded as base64) for runs.

    Parameters
    ----------
    runs : sequence of run directories, experiment CSV files or :class:`RunData`
    out_dir : directory to write (created if needed)
    title : page title

    Returns
    -------
    dict
        ``{"html": path, "figures": [paths], "metrics": {run: metrics}}``.
    """
    import matplotlib

    matplotlib.use("Agg")
    loaded = [r if isinstance(r, RunData) else load_run(r) for r in runs]
    if not loaded:
        raise InputError("make_report needs at least one run")
    seen: dict[str, int] = {}
    for r in loaded:  # unique names
        if r.name in seen:
            seen[r.name] += 1
            r.name = f"{r.name}-{seen[r.name]}"
        else:
            seen[r.name] = 0
    out = Path(out_dir)
    figs: list[tuple[str, str, Any]] = [("path", "Path against reference", _fig_path(loaded)),
                                        ("error", "Per-axis error", _fig_error(loaded))]
    for signal, label in CABLE_SIGNALS:
        f = _fig_cables(loaded, signal, label)
        if f is not None:
            figs.append((signal, label.capitalize(), f))
    figs.append(("metrics", "ISE, IAE, ITAE across runs (seed 002 Figs. 40-42)",
                 _fig_bars(loaded)))
    written = []
    sections = []
    for key, caption, fig in figs:
        data = figure_png(fig)
        path = out / f"{key}.png"
        write_atomic(path, data)
        written.append(path)
        sections.append(f"<figure><img alt='{key}' src='data:image/png;base64,"
                        f"{base64.b64encode(data).decode()}'><figcaption>{html.escape(caption)}"
                        "</figcaption></figure>")
    runs_list = "".join(f"<li>{html.escape(r.name)}: {html.escape(str(r.path))} "
                        f"({len(r.t)} samples, {r.t[-1] - r.t[0]:.4g} s)</li>" for r in loaded)
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;
text-align:right}}tr.overall{{background:#f3f3f3}}img{{max-width:100%}}</style></head>
<body><h1>{html.escape(title)}</h1><ul>{runs_list}</ul>
<h2>Tracking metrics</h2>
<p>e = actual - reference (SI units); integrals by the trapezoid rule on the samples;
ISE = &int;e&sup2;dt, IAE = &int;|e|dt, ITAE = &int;t|e|dt, MSE = ISE / duration.</p>
{_metrics_table(loaded)}{_cable_table(loaded)}
<h2>Figures</h2>{''.join(sections)}</body></html>
"""
    html_path = out / "index.html"
    write_atomic(html_path, page.encode())
    metrics = {r.name: r.metrics for r in loaded}
    write_atomic(out / "metrics.json", json.dumps(to_jsonable(metrics), indent=1).encode())
    return {"html": html_path, "figures": written, "metrics": metrics}


