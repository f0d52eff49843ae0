"""Reports of runs: PNG figures and one self-contained HTML page with metric tables.

A *run* is either a directory written by ``cdpr simulate`` (``timeseries.csv`` and/or a
``timeseries/`` folder of parquet parts, plus ``metrics.json`` and ``scenario.yaml``) or a
plain CSV of a measured experiment (``t, x_ref, y_ref[, z_ref], x, y[, z]``). Time-series
columns: ``t``, the pose components by DOF name, their references ``<name>_ref`` and per
cable ``tension_<c>``, ``length_<c>``, ``motor_angle_<c>``, ``motor_speed_<c>``,
``torque_<c>`` (and ``current_<c>`` for measured runs) — each drawn when present.

Figures follow seed 002 (Figs. 35-42: path against reference, per-axis error, motor
angles/speeds/currents, bar charts of ISE/IAE/ITAE per axis across trials). Files are
written atomically (temporary file, then rename). Needs matplotlib; figures are
:class:`matplotlib.figure.Figure` objects drawn off-screen (no pyplot state, no backend
switch).

Units: positions in m, angles in rad, linear velocities in m/s, angular velocities
(``w_<axis>``, about the world axes) in rad/s; the page states the unit of every metric.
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

from ..errors import CdprError, InputError
from ..io.files import to_jsonable, write_atomic
from .metrics import POSITION_AXES, cable_metrics, error_norm_metrics, tracking_metrics

CABLE_SIGNALS = (("length", "Cable length (m)"), ("tension", "Tension (N)"),
                 ("motor_angle", "Motor angle (rad)"), ("motor_speed", "Motor speed (rad/s)"),
                 ("current", "Motor current (A)"), ("torque", "Motor torque (N m)"))

#: metric -> its unit in terms of the error's unit ``u`` (m, rad, m/s or rad/s)
METRIC_UNITS = {"ISE": "{u}² s", "IAE": "{u} s", "ITAE": "{u} s²", "MSE": "{u}²",
                "RMSE": "{u}", "max_abs": "{u}", "final": "{u}"}
_NAMES = ("ISE", "IAE", "ITAE", "MSE", "RMSE", "max_abs", "final")


def axis_unit(axis: str) -> str:
    """Unit of a pose axis: ``m`` for x, y, z; ``rad`` for the angles."""
    return "m" if axis in POSITION_AXES else "rad"


@dataclass
class RunData:
    """A loaded run: time (N,), columns by name, tracked axes and computed metrics.

    ``info`` holds what the run directory says about the run (``robot``, ``scenario``,
    ``controller`` with its gains, ``termination``, ``duration``), empty for a CSV.
    """

    name: str
    path: Path
    t: np.ndarray
    columns: dict[str, np.ndarray]
    axes: list[str]
    metrics: dict[str, Any] = field(default_factory=dict)
    cables: list[str] = field(default_factory=list)
    info: dict[str, Any] = field(default_factory=dict)

    def reference(self) -> np.ndarray:
        return np.stack([self.columns[f"{a}_ref"] for a in self.axes], axis=1)

    def actual(self) -> np.ndarray:
        return np.stack([self.columns[a] for a in self.axes], axis=1)

    @property
    def stopped_early(self) -> bool:
        """The run directory says the run did not complete (diverged, left the bounds...)."""
        term = self.info.get("termination") or {}
        return bool(term) and not term.get("completed", True)


def _run_info(run_dir: Path) -> dict[str, Any]:
    """What ``scenario.yaml`` and ``metadata.json`` (or ``metrics.json``) of a run say."""
    import yaml

    info: dict[str, Any] = {}
    try:
        sc = yaml.safe_load((run_dir / "scenario.yaml").read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, yaml.YAMLError):
        sc = None
    if isinstance(sc, dict):
        robot = sc.get("robot")
        info["robot"] = robot.get("name") if isinstance(robot, dict) else robot
        info["scenario"] = sc.get("name")
        info["duration"] = sc.get("duration")
        if isinstance(sc.get("controller"), dict):
            info["controller"] = sc["controller"]
    for fname in ("metadata.json", "metrics.json"):
        try:
            meta = json.loads((run_dir / fname).read_text(encoding="utf-8"))
        except (OSError, UnicodeDecodeError, ValueError):
            continue
        if isinstance(meta, dict) and isinstance(meta.get("termination"), dict):
            info["termination"] = meta["termination"]
            break
    return info


def _t_min(robot_name: Any, cables: list[str]) -> tuple[Any, str | None]:
    """Tension lower limits of the run's robot, or 0 N and why they are unknown."""
    from ..model import load_robot

    if not robot_name:
        return 0.0, "the run names no robot: slack below 0 N"
    try:
        r = load_robot(str(robot_name))
    except CdprError as e:
        return 0.0, f"robot {robot_name!r} not loadable ({e}): slack below 0 N"
    if len(r.t_min) != len(cables):
        return 0.0, f"robot {robot_name!r} has {len(r.t_min)} cables, the run {len(cables)}"
    return np.asarray(r.t_min), None


def _no_rows(p: Path) -> InputError:
    return InputError(f"{p}: the run has no rows (it was interrupted or stopped before its "
                      "first rows were written); nothing to analyse")


def _read_dir(p: Path) -> Any:
    import pandas as pd

    ts = p / "timeseries"
    if ts.is_dir() and any(ts.glob("*.parquet")):
        return pd.read_parquet(ts)
    if (p / "timeseries.csv").is_file():
        from ..io.csvrun import read_numeric_csv

        return pd.DataFrame(read_numeric_csv(p / "timeseries.csv", required=["t"]))
    if ts.is_dir():
        raise _no_rows(p)
    raise InputError(f"{p}: not a run directory (no timeseries.csv or timeseries/)")


def _velocity_metrics(t: np.ndarray, columns: dict[str, np.ndarray]) -> dict[str, Any]:
    """Norms of the linear (m/s) and angular (rad/s) velocity errors, when recorded."""
    out: dict[str, Any] = {}
    for key, names in (("linear", [f"v_{a}" for a in POSITION_AXES]),
                       ("angular", [f"w_{a}" for a in POSITION_AXES])):
        have = [c for c in names if c in columns and f"{c}_ref" in columns]
        if have and len(t) >= 1:
            out[key] = error_norm_metrics(t, np.stack([columns[f"{c}_ref"] for c in have], 1),
                                          np.stack([columns[c] for c in have], 1))
    return out


def load_run(path: str | Path) -> RunData:
    """Load a run directory or an experiment CSV and compute its metrics.

    Raises
    ------
    InputError
        Missing path, no time series, a run without rows, or a malformed CSV (row and
        column named).
    """
    p = Path(path)
    info: dict[str, Any] = {}
    if p.is_dir():
        df = _read_dir(p)
        if "t" not in df.columns:
            raise InputError(f"{p}: the time series has no column 't'")
        if len(df) == 0:
            raise _no_rows(p)
        df = df.sort_values("t")
        columns = {str(c): df[c].to_numpy(dtype=float) for c in df.columns
                   if np.issubdtype(df[c].dtype, np.number)}
        axes = [c[:-4] for c in columns if c.endswith("_ref") and c[:-4] in columns
                and not c.startswith(("v_", "w_"))]
        t = columns["t"]
        name = p.name
        info = _run_info(p)
    elif p.is_file():
        from ..io.csvrun import read_experiment_csv

        t, _, _, axes, columns = read_experiment_csv(p)
        name = p.stem
    else:
        raise InputError(f"{p}: no such run directory or CSV file")
    if not axes:
        lone = [c for c in columns if f"{c}_ref" not in columns and c != "t"
                and not c.startswith(("v_", "w_")) and "_" not in c]
        hint = (f"; {', '.join(f'{c}_ref' for c in lone)} missing (the run's scenario did "
                "not record them: add pose_ref to its `record` list)" if lone else "")
        raise InputError(f"{p}: no reference columns ('<axis>_ref' next to '<axis>'){hint}")
    run = RunData(name=name, path=p, t=t, columns=columns, axes=axes, info=info)
    run.metrics = tracking_metrics(t, run.reference(), run.actual(), axes)
    vel = _velocity_metrics(t, columns)
    if vel:
        run.metrics["velocity"] = vel
    run.cables = [c[len("tension_"):] for c in columns if c.startswith("tension_")]
    if run.cables:
        T = np.stack([columns[f"tension_{c}"] for c in run.cables], axis=1)
        t_min, why = _t_min(info.get("robot"), run.cables) if p.is_dir() else (0.0, None)
        if why:
            run.info["t_min_note"] = why
        run.metrics["cables"] = cable_metrics(t, T, t_min, run.cables)
    else:
        run.cables = sorted({c.split("_", 2)[-1] for c in columns
                             if c.startswith(("length_", "motor_angle_"))})
    return run


# ---------------------------------------------------------------------------- figures


def _figure(figsize: tuple[float, float]) -> Any:
    """A new off-screen figure (no pyplot state)."""
    from matplotlib.figure import Figure

    return Figure(figsize=figsize)


def figure_bytes(fig: Any, dpi: int = 110) -> bytes:
    """PNG bytes of a :class:`matplotlib.figure.Figure` (drawn by the Agg canvas)."""
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi, bbox_inches="tight")
    return buf.getvalue()


def _axes_order(runs: list[RunData]) -> list[str]:
    """The tracked axes of every run in DOF order (the order of the first run that has
    each), not alphabetical."""
    order: list[str] = []
    for r in runs:
        order += [a for a in r.axes if a not in order]
    return order


def _fig_path(runs: list[RunData]) -> Any:
    three_d = all("z" in r.axes for r in runs) and all(
        np.ptp(r.columns["z_ref"]) > 0 for r in runs)
    fig = _figure((6.5, 5.5))
    if three_d:
        import mpl_toolkits.mplot3d  # noqa: F401  (registers the 3d projection)

        ax = fig.add_subplot(projection="3d")
    else:
        ax = fig.add_subplot()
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
    axes = _axes_order(runs)
    fig = _figure((7, 2.2 * len(axes)))
    axs = fig.subplots(len(axes), 1, sharex=True, squeeze=False)
    for j, a in enumerate(axes):
        ax = axs[j, 0]
        for k, r in enumerate(runs):
            if a in r.axes:
                ax.plot(r.t, r.columns[a] - r.columns[f"{a}_ref"], color=f"C{k}", lw=1,
                        label=r.name)
        ax.set_ylabel(f"e_{a} ({axis_unit(a)})")
        ax.grid(alpha=0.3)
    axs[0, 0].set_title("tracking error (actual - reference)")
    axs[0, 0].legend(fontsize=8)
    axs[-1, 0].set_xlabel("t (s)")
    return fig


def _fig_cables(runs: list[RunData], signal: str, label: str) -> Any | None:
    have = [r for r in runs if any(c.startswith(f"{signal}_") for c in r.columns)]
    if not have:
        return None
    fig = _figure((7, 2.6 * len(have)))
    axs = fig.subplots(len(have), 1, squeeze=False)
    for k, r in enumerate(have):
        ax = axs[k, 0]
        cols = [c for c in r.columns if c.startswith(f"{signal}_")]  # cable order
        for c in cols:
            ax.plot(r.t, r.columns[c], lw=1, label=c[len(signal) + 1:])
        ax.set_title(f"{r.name}: {label}", fontsize=9)
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7, ncol=4)
    fig.tight_layout()
    return fig


def _fig_bars(runs: list[RunData]) -> Any:
    names = ("ISE", "IAE", "ITAE")
    axes = _axes_order(runs)
    fig = _figure((11, 3.6))
    axs = fig.subplots(1, 3)
    width = 0.8 / len(runs)
    x = np.arange(len(axes))
    units = sorted({axis_unit(a) for a in axes}, key=lambda u: u != "m")
    for j, m in enumerate(names):
        ax = axs[j]
        for k, r in enumerate(runs):
            vals = [r.metrics[m].get(a, np.nan) for a in axes]
            ax.bar(x + (k - (len(runs) - 1) / 2) * width, vals, width, label=r.name,
                   color=f"C{k}")
        ax.set_xticks(x, axes)
        ax.set_title(f"{m} per axis")
        ax.set_xlabel("axis")
        ax.set_ylabel(" or ".join(METRIC_UNITS[m].format(u=u) for u in units)
                      + (" (angles)" if len(units) > 1 else ""))
        ax.grid(axis="y", alpha=0.3)
    axs[0].legend(fontsize=8)
    fig.tight_layout()
    return fig


# ---------------------------------------------------------------------------- tables


def metric_rows(r: RunData) -> list[tuple[str, str, dict[str, float]]]:
    """(label, unit, metrics) of every row of a run: axes, error norms, velocity norms."""
    rows = [(a, axis_unit(a), {m: r.metrics[m][a] for m in _NAMES}) for a in r.axes]
    if "position" in r.metrics:
        rows.append(("|e_position|", "m", r.metrics["position"]))
    if "orientation" in r.metrics:
        rows.append(("|e_orientation|", "rad", r.metrics["orientation"]))
    vel = r.metrics.get("velocity", {})
    if "linear" in vel:
        rows.append(("|e_velocity|", "m/s", vel["linear"]))
    if "angular" in vel:
        rows.append(("|e_angular velocity|", "rad/s", vel["angular"]))
    return rows


def _metrics_table(runs: list[RunData]) -> str:
    rows = []
    for r in runs:
        for label, unit, vals in metric_rows(r):
            cells = "".join(f"<td>{vals[m]:.6g}</td>" for m in _NAMES)
            cls = " class='overall'" if label.startswith("|") else ""
            rows.append(f"<tr{cls}><td>{html.escape(r.name)}</td><td>{html.escape(label)}"
                        f"</td><td>{html.escape(unit)}</td>{cells}</tr>")
    head = "".join(f"<th>{html.escape(m)} ({html.escape(METRIC_UNITS[m].format(u='u'))})</th>"
                   for m in _NAMES)
    return (f"<table><tr><th>run</th><th>error</th><th>unit u</th>{head}</tr>"
            f"{''.join(rows)}</table>")


def _cable_table(runs: list[RunData]) -> str:
    rows = []
    for r in runs:
        cm = r.metrics.get("cables")
        if not cm:
            continue
        note = r.info.get("t_min_note")
        rows.append(f"<tr><td>{html.escape(r.name)}</td><td>{cm['min_tension_overall']:.6g}"
                    f"</td><td>{cm['slack_time_any']:.6g}</td>"
                    f"<td>{100 * cm['slack_fraction']:.3g}</td>"
                    f"<td>{html.escape(note or 'below the robot t_min')}</td></tr>")
    if not rows:
        return ""
    return ("<h2>Cables</h2><table><tr><th>run</th><th>min tension (N)</th>"
            "<th>time with a slack cable (s)</th><th>slack (% of the run)</th>"
            "<th>slack means</th></tr>" + "".join(rows) + "</table>")


def _gains(ctrl: Any) -> str:
    if not isinstance(ctrl, dict):
        return ""
    return ", ".join(f"{k} = {v}" for k, v in ctrl.items() if k != "type")


def _runs_section(runs: list[RunData]) -> str:
    """One row per run: source, samples, robot, scenario, controller and gains, how it
    ended."""
    rows = []
    for r in runs:
        term = r.info.get("termination") or {}
        ctrl = r.info.get("controller")
        ended = (f"{term.get('reason', '')} at t = {float(term.get('time', 0.0)):.4g} s"
                 if term else "(measured: no termination recorded)")
        cells = [r.name, str(r.path), f"{len(r.t)} samples, {r.t[-1] - r.t[0]:.4g} s",
                 str(r.info.get("robot") or "-"), str(r.info.get("scenario") or "-"),
                 (ctrl.get("type", "-") if isinstance(ctrl, dict) else "-"), _gains(ctrl),
                 ended]
        rows.append("<tr>" + "".join(f"<td>{html.escape(c)}</td>" for c in cells) + "</tr>")
    head = "".join(f"<th>{h}</th>" for h in ("run", "source", "samples", "robot", "scenario",
                                              "controller", "gains (SI)", "termination"))
    return f"<table class='runs'><tr>{head}</tr>{''.join(rows)}</table>"


def _warnings(runs: list[RunData]) -> str:
    """A banner at the top of the page for every run that stopped early."""
    out = []
    for r in runs:
        if r.stopped_early:
            term = r.info["termination"]
            dur = r.info.get("duration")
            of = f" of {float(dur):.4g} s" if isinstance(dur, int | float) else ""
            out.append(f"<p class='warn'><b>{html.escape(r.name)} stopped early</b>: "
                       f"{html.escape(str(term.get('reason', 'unknown reason')))} at t = "
                       f"{float(term.get('time', 0.0)):.4g} s{of}; its metrics cover only "
                       "the rows up to the stop.</p>")
    return "".join(out)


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
                                        ("error", "Per-axis error (DOF order)",
                                         _fig_error(loaded))]
    for signal, label in CABLE_SIGNALS:
        f = _fig_cables(loaded, signal, label)
        if f is not None:
            figs.append((signal, label, f))
    figs.append(("metrics", "ISE, IAE, ITAE across runs (seed 002 Figs. 40-42)",
                 _fig_bars(loaded)))
    written = []
    sections = []
    for key, caption, fig in figs:
        data = figure_bytes(fig)
        path = out / f"{key}.png"
        write_atomic(path, data)
        written.append(path)
        sections.append(f"<figure><img alt='{key}' src='data:image/png;base64,"
                        f"{base64.b64encode(data).decode()}'><figcaption>{html.escape(caption)}"
                        "</figcaption></figure>")
    page = f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(title)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto}}
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;
text-align:right}}tr.overall{{background:#f3f3f3}}table.runs td{{text-align:left}}
p.warn{{background:#fde2e1;border:1px solid #d33;padding:6px}}img{{max-width:100%}}</style>
</head>
<body><h1>{html.escape(title)}</h1>{_warnings(loaded)}
<h2>Runs</h2>{_runs_section(loaded)}
<h2>Tracking metrics</h2>
<p>e = actual - reference; positions in m, angles in rad, velocities in m/s and rad/s; each
row gives its error unit u. Integrals by the trapezoid rule on the samples:
ISE = &int;e&sup2;dt (u&sup2; s), IAE = &int;|e|dt (u s), ITAE = &int;t|e|dt (u s&sup2;),
MSE = ISE / duration (u&sup2;), RMSE, max |e| and the final error in u. The norm rows
(|e_position|, |e_orientation|, |e_velocity|) never mix units.</p>
{_metrics_table(loaded)}{_cable_table(loaded)}
<h2>Figures</h2>{''.join(sections)}</body></html>
"""
    html_path = out / "index.html"
    write_atomic(html_path, page.encode())
    metrics = {r.name: r.metrics for r in loaded}
    write_atomic(out / "metrics.json", json.dumps(to_jsonable(metrics), indent=1).encode())
    return {"html": html_path, "figures": written, "metrics": metrics}
