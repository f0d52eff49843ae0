"""Shared parts of the paper studies: result type, run helpers, metrics, atomic output.

A study is a function ``run(quick) -> StudyResult``: it builds scenarios, simulates them with
:func:`cdprkit.sim.simulate` / :func:`cdprkit.sim.simulate_batch`, reduces each run to a row
of numbers (SI units) and draws figures. :func:`write_study` then writes everything into one
directory atomically (a temporary sibling directory renamed into place):

``report.html`` (table, comparison text and figures embedded), ``table.csv``,
``table.json`` (``{"rows": [...]}``), ``study.json`` (rows, the paper's numbers, settings,
text), ``comparison.md`` (the text) and one PNG per figure.
"""

from __future__ import annotations

import base64
import csv
import html
import io
import json
import math
import os
import shutil
import tempfile
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from ..errors import InputError, SimulationError
from ..io.files import to_jsonable, write_atomic

# ----------------------------------------------------------------------------- result types


@dataclass
class Figure:
    """One PNG figure of a study: file stem, caption, encoded image."""

    name: str
    caption: str
    png: bytes


@dataclass
class StudyResult:
    """Everything a study produces (SI units in ``rows``).

    Attributes
    ----------
    study, title, seed : identifiers (registry name, page title, seed file number).
    quick : whether the reduced (CI) version ran.
    columns : row keys in table order.
    rows : one dict per (trajectory, controller) or per controller; finite floats.
    paper : the paper's reported numbers (list of dicts, units stated in each).
    text : paragraphs (Markdown-ish plain text) comparing our numbers with the paper's.
    settings : scenario settings, gains, tuning details (JSON-able).
    figures : the PNG figures.
    elapsed : wall time of the study (s).
    claims : the paper's claims, each ``{claim, verdict, evidence}`` with a verdict
        computed from the rows (:func:`claim`).
    """

    study: str
    title: str
    seed: str
    quick: bool
    columns: list[str]
    rows: list[dict[str, Any]]
    paper: list[dict[str, Any]] = field(default_factory=list)
    text: list[str] = field(default_factory=list)
    settings: dict[str, Any] = field(default_factory=dict)
    figures: list[Figure] = field(default_factory=list)
    elapsed: float = 0.0
    claims: list[dict[str, str]] = field(default_factory=list)

    def summary(self) -> dict[str, Any]:
        """JSON-able summary: study, quick, rows, paper, claims, text, settings, figures,
        elapsed."""
        return {"study": self.study, "title": self.title, "seed": self.seed,
                "quick": self.quick, "rows": self.rows, "paper": self.paper,
                "claims": self.claims, "text": self.text, "settings": self.settings,
                "figures": [f"{f.name}.png" for f in self.figures],
                "elapsed_s": self.elapsed}


#: the verdicts a study gives each claim of its paper
VERDICTS = ("reproduced", "partly", "not reproduced", "not testable")


def claim(text: str, verdict: str, evidence: str) -> dict[str, str]:
    """One claim of the paper with its verdict (one of :data:`VERDICTS`, computed by the
    study from its rows by a rule stated in ``evidence``) and the numbers behind it."""
    if verdict not in VERDICTS:
        raise ValueError(f"verdict must be one of {VERDICTS}, got {verdict!r}")
    return {"claim": text, "verdict": verdict, "evidence": evidence}


@dataclass(frozen=True)
class Study:
    """A registered study: ``run(quick)`` reproduces one paper's experiment."""

    name: str
    title: str
    seed: str
    description: str
    run: Callable[..., StudyResult]  # run(quick, **options)


# ----------------------------------------------------------------------------- simulation


def simulate_checked(scenario: dict[str, Any]) -> Any:
    """Simulate one scenario; a run that stopped early or produced non-finite values raises.

    Raises
    ------
    SimulationError
        Naming the scenario, the stop reason and the time, so that no NaN reaches a report.
    """
    from ..sim import simulate

    run = simulate(scenario)
    check_run(run, scenario.get("name", "scenario"))
    return run


def check_run(run: Any, name: str) -> None:
    """Raise :class:`SimulationError` if ``run`` did not complete or holds non-finite values."""
    term = run.termination
    if not term.get("completed", False):
        raise SimulationError(f"study run {name!r} stopped at t = {term.get('time', 0):.4g} s: "
                              f"{term.get('message', term.get('reason', 'unknown reason'))}")
    if not np.all(np.isfinite(run.data)):
        bad = int(np.argmax(~np.all(np.isfinite(run.data), axis=1)))
        raise SimulationError(f"study run {name!r} has non-finite values at t = "
                              f"{run.data[bad, 0]:.4g} s")


def position_axes(robot: Any) -> list[str]:
    """The position DOF names of a robot (``x, y`` or ``x, y, z``)."""
    return list(robot.dof_names[:robot.motion.n_position])


# ----------------------------------------------------------------------------- metrics


def grid_indices(t: np.ndarray, step: float, t_end: float | None = None) -> np.ndarray:
    """Indices of the samples of ``t`` nearest to ``0, step, 2 step, ... <= t_end``."""
    t_end = float(t[-1]) if t_end is None else min(float(t_end), float(t[-1]))
    grid = np.arange(0.0, t_end + 1e-9, step)
    return np.unique(np.clip(np.searchsorted(t, grid - 1e-9), 0, len(t) - 1))


def tracking_row(run: Any, axes: Sequence[str], idx: np.ndarray | None = None) -> dict[str, Any]:
    """Tracking error of ``run`` on ``axes`` (optionally on the samples ``idx``).

    Returns ``mse`` (m^2, time average of ``|e|^2``), ``rmse`` (m), ``max_error`` (m, max of
    ``|e|``) and per axis ``rms_<a>`` and ``max_<a>`` (m), with ``e = actual - reference``.
    """
    from ..analysis.metrics import tracking_metrics

    t = run.t
    ref = np.stack([run[f"{a}_ref"] for a in axes], axis=1)
    act = np.stack([run[a] for a in axes], axis=1)
    if idx is not None:
        t, ref, act = t[idx], ref[idx], act[idx]
    m = tracking_metrics(t, ref, act, list(axes))
    out: dict[str, Any] = {"mse": m["overall"]["MSE"], "rmse": m["overall"]["RMSE"],
                           "max_error": m["overall"]["max_abs"]}
    for a in axes:
        out[f"rms_{a}"] = m["RMSE"][a]
        out[f"max_{a}"] = m["max_abs"][a]
    return out


def tensions(run: Any, robot: Any) -> np.ndarray:
    """Measured (plant) cable tensions (K, m) in N."""
    return np.stack([run[f"tension_{c}"] for c in robot.cable_names], axis=1)


def slack_events(run: Any, robot: Any) -> dict[str, Any]:
    """Slack-cable events from the ``slack_<c>`` flags of a run.

    An event is a maximal interval during which one cable is slack (flag 1); its duration is
    the number of slack samples times the control period. Returns ``slack_events`` (count over
    all cables), ``slack_time`` (s, summed over cables), ``slack_max_duration`` (s) and
    ``slack_per_cable`` {cable: count}.
    """
    t = run.t
    dt = float(t[1] - t[0]) if len(t) > 1 else 0.0
    count = 0
    durations: list[float] = []
    per: dict[str, int] = {}
    for c in robot.cable_names:
        s = run[f"slack_{c}"] > 0.5
        edges = np.diff(np.concatenate([[0], s.astype(int), [0]]))
        starts, stops = np.flatnonzero(edges == 1), np.flatnonzero(edges == -1)
        per[c] = len(starts)
        count += len(starts)
        durations += [(b - a) * dt for a, b in zip(starts, stops, strict=True)]
    return {"slack_events": count, "slack_time": float(np.sum(durations)) if durations else 0.0,
            "slack_max_duration": float(max(durations)) if durations else 0.0,
            "slack_per_cable": per}


def jerk_rms(run: Any, axes: Sequence[str], rate: float = 100.0) -> float:
    """RMS jerk (m/s^3) of the platform's position.

    The recorded velocity ``v_<a>`` is sampled at ``rate`` Hz (the rate of a motion-capture
    system, which also keeps the numerical differentiation from amplifying integration
    round-off) and differentiated twice by central differences; the RMS is over time of the
    Euclidean norm of the jerk vector.
    """
    t = run.t
    step = max(1, round(float(1.0 / (rate * (t[1] - t[0])))))
    ts = t[::step]
    if len(ts) < 5:
        return 0.0
    v = np.stack([run[f"v_{a}"][::step] for a in axes], axis=1)
    h = float(ts[1] - ts[0])
    j = (v[2:] - 2 * v[1:-1] + v[:-2]) / h**2
    return float(np.sqrt(np.mean(np.sum(j**2, axis=1))))


def finite_rows(rows: list[dict[str, Any]], study: str) -> None:
    """Raise :class:`SimulationError` if any number in ``rows`` is not finite."""
    for r in rows:
        for k, v in r.items():
            if isinstance(v, float) and not math.isfinite(v):
                raise SimulationError(f"study {study}: {k} = {v} in row {r}")


# ----------------------------------------------------------------------------- figures


def png(fig: Any) -> bytes:
    """PNG bytes of a :class:`matplotlib.figure.Figure` (drawn off-screen by Agg)."""
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=100, bbox_inches="tight")
    return buf.getvalue()


class _Figures:
    """The two figure factories the studies use, as :class:`matplotlib.figure.Figure`
    objects: no pyplot figure manager, no global backend switch, nothing to close."""

    @staticmethod
    def figure(figsize: tuple[float, float] | None = None, **kwargs: Any) -> Any:
        from matplotlib.figure import Figure as MplFigure

        return MplFigure(figsize=figsize, **kwargs)

    @staticmethod
    def subplots(nrows: int = 1, ncols: int = 1, *, figsize: tuple[float, float] | None = None,
                 **kwargs: Any) -> tuple[Any, Any]:
        fig = _Figures.figure(figsize=figsize)
        return fig, fig.subplots(nrows, ncols, **kwargs)


def pyplot() -> Any:
    """Figure factories with the ``figure`` / ``subplots`` calls of ``matplotlib.pyplot``,
    returning :class:`matplotlib.figure.Figure` objects (no pyplot state; see
    :func:`png`). A 3-D axes needs ``import mpl_toolkits.mplot3d`` first."""
    import mpl_toolkits.mplot3d  # noqa: F401  (registers the "3d" projection)

    return _Figures()


# ----------------------------------------------------------------------------- output




def _fmt(v: Any) -> str:
    if isinstance(v, bool):
        return str(v).lower()
    if isinstance(v, float):
        return f"{v:.4g}"
    return html.escape(str(v))


def _html_table(columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> str:
    head = "".join(f"<th>{html.escape(c)}</th>" for c in columns)
    body = "".join("<tr>" + "".join(f"<td>{_fmt(r.get(c, ''))}</td>" for c in columns) + "</tr>"
                   for r in rows)
    return f"<table><tr>{head}</tr>{body}</table>"


def _paragraphs(text: Sequence[str]) -> str:
    out = []
    for p in text:
        if p.startswith("### "):
            out.append(f"<h3>{html.escape(p[4:])}</h3>")
        elif p.startswith("- "):
            items = "".join(f"<li>{html.escape(x[2:])}</li>" for x in p.split("\n"))
            out.append(f"<ul>{items}</ul>")
        else:
            out.append(f"<p>{html.escape(p)}</p>")
    return "\n".join(out)


def render_html(res: StudyResult) -> str:
    """The self-contained report page (figures embedded as base64 PNG)."""
    paper_cols: list[str] = []
    for r in res.paper:
        paper_cols += [k for k in r if k not in paper_cols]
    figs = "".join(
        f"<figure><img alt='{html.escape(f.name)}' src='data:image/png;base64,"
        f"{base64.b64encode(f.png).decode()}'><figcaption>{html.escape(f.caption)}"
        "</figcaption></figure>" for f in res.figures)
    settings = html.escape(json.dumps(to_jsonable(res.settings), indent=1))
    mode = "quick (reduced, for CI)" if res.quick else "full"
    return f"""<!DOCTYPE html>
<html><head><meta charset="utf-8"><title>{html.escape(res.title)}</title>
<style>body{{font-family:sans-serif;max-width:1100px;margin:auto;line-height:1.4}}
table{{border-collapse:collapse;margin:1em 0}}td,th{{border:1px solid #ccc;padding:3px 8px;
text-align:right}}img{{max-width:100%}}pre{{background:#f5f5f5;padding:8px;overflow:auto;
font-size:80%}}</style></head>
<body><h1>{html.escape(res.title)}</h1>
<p>cdprkit study <code>{html.escape(res.study)}</code> (seed {html.escape(res.seed)}),
{mode} version, {res.elapsed:.1f} s. All numbers in SI units (m, m&sup2;, N, s) unless a
column says otherwise.</p>
<h2>Our results</h2>{_html_table(res.columns, res.rows)}
<h2>The paper's numbers</h2>{_html_table(paper_cols, res.paper) if res.paper else ''}
<h2>The paper's claims</h2>{_html_table(["claim", "verdict", "evidence"], res.claims)
                            if res.claims else '<p>(none stated)</p>'}
<h2>Comparison</h2>{_paragraphs(res.text)}
<h2>Figures</h2>{figs}
<h2>Settings</h2><pre>{settings}</pre>
</body></html>
"""


def _csv(columns: Sequence[str], rows: Sequence[dict[str, Any]]) -> bytes:
    buf = io.StringIO()
    w = csv.writer(buf, lineterminator="\n")
    w.writerow(columns)
    for r in rows:
        w.writerow([repr(v) if isinstance(v, float) else v for v in (r.get(c, "")
                                                                       for c in columns)])
    return buf.getvalue().encode()


def _markdown(res: StudyResult) -> bytes:
    lines = [f"# {res.title}", ""]
    lines += ["| " + " | ".join(res.columns) + " |", "|" + "---|" * len(res.columns)]
    for r in res.rows:
        lines.append("| " + " | ".join(_fmt(r.get(c, "")) for c in res.columns) + " |")
    lines.append("")
    if res.claims:
        lines += ["| claim | verdict | evidence |", "|---|---|---|"]
        lines += [f"| {c['claim']} | **{c['verdict']}** | {c['evidence']} |" for c in res.claims]
        lines.append("")
    for p in res.text:
        lines += [p, ""]
    return "\n".join(lines).encode()


#: the files every study writes (plus one PNG per figure, listed in ``study.json``)
STUDY_FILES = ("report.html", "table.csv", "table.json", "study.json", "comparison.md")


def _own_files(folder: Path) -> set[str]:
    """The names of the files an earlier study wrote in ``folder`` (its ``study.json``
    lists the figures), including the temporary files of an interrupted write."""
    own = set(STUDY_FILES)
    try:
        figs = json.loads((folder / "study.json").read_text(encoding="utf-8")).get("figures")
    except (OSError, ValueError, AttributeError):
        figs = None
    if isinstance(figs, list):
        own |= {f for f in figs if isinstance(f, str) and f.endswith(".png") and "/" not in f}
    return own


def _is_tmp_of(entry: str, own: set[str]) -> bool:
    return entry.startswith(".") and entry.endswith(".tmp") and any(
        entry.startswith(f".{f}.") for f in own)


def check_study_dir(out_dir: str | Path, name: str = "out_dir") -> Path:
    """Check that a study may write into ``out_dir``, before any work; return it resolved.

    A study writes only its own files: ``out_dir`` must be new, empty, or a directory an
    earlier study wrote (nothing in it but :data:`STUDY_FILES` and the figures its
    ``study.json`` lists), and it must be writable.

    Parameters
    ----------
    out_dir : str or Path
        The output directory.
    name : str
        What to call it in messages (the CLI passes ``"--out"``).

    Raises
    ------
    InputError
        ``out_dir`` (or a parent) is a file, it holds files a study did not write (named),
        or it (or the nearest existing parent) cannot be written.
    """
    out = Path(out_dir).resolve()
    for folder in (out, *out.parents):
        if folder.exists():
            if not folder.is_dir():
                where = "" if folder == out else f"cannot create {str(out)!r}: "
                raise InputError(f"{name}: {where}{str(folder)!r} is a file, expected a "
                                 "directory")
            try:  # a probe file: permissions, read-only mounts, root squashing alike
                fd, probe = tempfile.mkstemp(dir=folder, prefix=".cdprkit-probe.")
                os.close(fd)
                os.unlink(probe)
            except OSError as e:
                raise InputError(f"{name}: cannot write into {str(folder)!r} "
                                 f"({e.strerror or e})") from None
            break
    if out.is_dir():
        own = _own_files(out)
        foreign = sorted(e.name for e in out.iterdir()
                         if e.name not in own and not _is_tmp_of(e.name, own))
        if foreign:
            shown = ", ".join(foreign[:5]) + (f" and {len(foreign) - 5} more"
                                              if len(foreign) > 5 else "")
            raise InputError(f"{name}: {str(out)!r} is not empty and was not written by a "
                             f"study (it holds {shown}); a study writes only its own files: "
                             "give a new or empty directory")
    return out


def write_study(res: StudyResult, out_dir: str | Path) -> dict[str, Any]:
    """Write the study's files into ``out_dir``; returns the paths written.

    ``out_dir`` is checked first (:func:`check_study_dir`): a file, or a directory holding
    files a study did not write, is refused and left untouched. A new directory is filled
    as a temporary sibling and renamed into place, so a reader never sees a half-written
    study; into an existing (empty, or earlier study's) directory each file is written
    atomically, then the earlier study's files that this one did not write are removed. An
    existing directory is never moved or deleted (``--out .`` stays the working directory).
    """
    out = check_study_dir(out_dir)
    try:
        return _write_study(res, out)
    except OSError as e:
        raise InputError(f"cannot write the study into {str(out)!r}: {e.strerror or e}"
                         ) from None


def _write_study(res: StudyResult, out: Path) -> dict[str, Any]:
    files = {"report.html": render_html(res).encode(),
             "table.csv": _csv(res.columns, res.rows),
             "table.json": json.dumps(to_jsonable({"rows": res.rows}), indent=1).encode(),
             "study.json": json.dumps(to_jsonable(res.summary()), indent=1).encode(),
             "comparison.md": _markdown(res)}
    for f in res.figures:
        files[f"{f.name}.png"] = f.png
    if out.is_dir():
        old = _own_files(out)
        for fname, data in files.items():
            write_atomic(out / fname, data)
        for fname in sorted(old - set(files)):
            (out / fname).unlink(missing_ok=True)
    else:
        out.parent.mkdir(parents=True, exist_ok=True)
        tmp = Path(tempfile.mkdtemp(dir=out.parent, prefix=f".{out.name}.", suffix=".tmp"))
        try:
            for fname, data in files.items():
                (tmp / fname).write_bytes(data)
            os.chmod(tmp, 0o755)
            os.rename(tmp, out)  # out did not exist: nothing of the user's is replaced
        except BaseException:
            shutil.rmtree(tmp, ignore_errors=True)
            raise
    return {"dir": out, "report": out / "report.html", "table": out / "table.json",
            "csv": out / "table.csv", "figures": [out / f"{f.name}.png" for f in res.figures]}
