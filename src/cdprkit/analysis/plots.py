"""Figures of the library's results: workspaces, trajectories and simulated runs.

Every function builds a :class:`matplotlib.figure.Figure` directly (no ``pyplot``, no global
backend switch: a figure made here renders to PNG with the Agg canvas whatever backend the
caller's program uses) and either returns it or writes it as a PNG atomically
(:func:`cdprkit.io.files.write_atomic`). The library's lower layers (``statics``, ``sim``)
compute; this module draws what they computed.
"""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import TYPE_CHECKING

import numpy as np

from ..errors import InputError
from ..io.files import figure_png, write_atomic

if TYPE_CHECKING:  # pragma: no cover
    from matplotlib.figure import Figure

    from ..model.robot import Robot
    from ..sim.run import Run
    from ..statics.workspace import WorkspaceResult


def _figure(**kwargs: object) -> Figure:
    from matplotlib.figure import Figure

    return Figure(**kwargs)


# --------------------------------------------------------------------------- workspaces


def workspace_figure(result: WorkspaceResult, title: str | None = None) -> Figure:
    """The figure of a workspace (:func:`cdprkit.statics.workspace`).

    Planar grids: heat map of the margin with the feasible boundary (margin = 0) outlined.
    Spatial grids and batches: 3D scatter of the feasible points coloured by margin (at most
    20 000 points, evenly subsampled).
    """
    fig = _figure(figsize=(6.4, 5.2), dpi=110)
    unit = {"exact": "N", "closed-form": "N", "improved-closed-form": "N"}.get(result.method, "-")
    label = "closure margin" if result.criterion == "wrench-closure" else f"margin ({unit})"
    ttl = title or (f"{result.robot}: {result.criterion} ({result.method}), "
                    f"{100 * result.fraction:.1f}% feasible")
    if result.planar and result.shape is not None and len(result.shape) == 2:
        ax = fig.add_subplot(111)
        Mg = result.margin.reshape(result.shape).T
        x, y = result.axes
        ext = [x[0] - 0.5 * result.spacing[0], x[-1] + 0.5 * result.spacing[0],
               y[0] - 0.5 * result.spacing[1], y[-1] + 0.5 * result.spacing[1]]
        fin = Mg[np.isfinite(Mg)]
        vmax = float(np.max(np.abs(fin))) if fin.size else 1.0
        im = ax.imshow(np.ma.masked_invalid(Mg), origin="lower", extent=ext, cmap="RdYlGn",
                       vmin=-vmax, vmax=vmax, aspect="equal", interpolation="nearest")
        if fin.size and fin.min() < 0 < fin.max() and min(Mg.shape) > 1:
            ax.contour(x, y, np.nan_to_num(Mg, nan=-vmax), levels=[0.0], colors="k",
                       linewidths=1.0)
        fig.colorbar(im, ax=ax, label=label)
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
    else:
        ax = fig.add_subplot(111, projection="3d")
        P = result.poses
        sel = np.nonzero(result.mask)[0]
        if sel.size > 20000:
            sel = sel[:: math.ceil(sel.size / 20000)]
        if P.shape[0] == 0 and result.axes is not None and sel.size:  # large grid: rebuild
            idx = np.unravel_index(sel, result.shape)
            P = np.zeros((result.mask.size, len(result.axes)))
            for k, a in enumerate(result.axes):
                P[sel, k] = a[idx[k]]
        if P.shape[0] and sel.size:
            z = P[sel, 2] if P.shape[1] > 2 and not result.planar else np.zeros(sel.size)
            sc = ax.scatter(P[sel, 0], P[sel, 1], z, c=result.margin[sel], s=3,
                            cmap="viridis")
            fig.colorbar(sc, ax=ax, label=label, shrink=0.7)
        lo, hi = result.bounds
        ax.set_xlim(lo[0], hi[0])
        ax.set_ylim(lo[1], hi[1])
        if lo.size > 2:
            ax.set_zlim(lo[2], hi[2])
        ax.set_xlabel("x (m)")
        ax.set_ylabel("y (m)")
        ax.set_zlabel("z (m)")
    ax.set_title(ttl, fontsize=9)
    fig.tight_layout()
    return fig


def plot_workspace(result: WorkspaceResult, path: str | os.PathLike[str],
                   title: str | None = None) -> Path:
    """Save :func:`workspace_figure` as a PNG (written atomically); returns the path.

    Raises
    ------
    InputError
        ``path`` does not end in ``.png``, or its folder cannot be written.
    """
    if not str(path).lower().endswith(".png"):
        raise InputError(f"plot file must end in .png, got {str(path)!r}")
    fig = workspace_figure(result, title)
    return write_atomic(path, lambda fh: fig.savefig(fh, format="png"))


# --------------------------------------------------------------------------- trajectories


def trajectory_figure(t: np.ndarray, q: np.ndarray, robot: Robot) -> Figure:
    """A sampled trajectory: its path in the x-y plane inside the robot's position bounds
    (left) and each DOF against time (right). ``t`` (N,) s, ``q`` (N, n) in the robot's DOF
    order (m, rad)."""
    fig = _figure(figsize=(10, 4.2))
    ax1, ax2 = fig.subplots(1, 2)
    ax1.plot(q[:, 0], q[:, 1])
    lo, hi = robot.lower, robot.upper
    ax1.plot([lo[0], hi[0], hi[0], lo[0], lo[0]], [lo[1], lo[1], hi[1], hi[1], lo[1]], "k:",
             lw=1, label="bounds")
    ax1.set_aspect("equal", adjustable="datalim")
    ax1.set_xlabel("x (m)")
    ax1.set_ylabel("y (m)")
    ax1.legend(fontsize=8)
    for j, n in enumerate(robot.dof_names):
        ax2.plot(t, q[:, j], label=n)
    ax2.set_xlabel("t (s)")
    ax2.legend(fontsize=8)
    return fig


def plot_trajectory(path: str | os.PathLike[str], t: np.ndarray, q: np.ndarray,
                    robot: Robot) -> Path:
    """Save :func:`trajectory_figure` as a PNG (written atomically); returns the path."""
    return write_atomic(path, figure_png(trajectory_figure(t, q, robot)))


# --------------------------------------------------------------------------- runs


def run_figures(run: Run, dof_names: tuple[str, ...]) -> dict[str, Figure]:
    """The figures of a run directory, by file name.

    ``tracking.png``: each DOF against its reference; ``tensions.png`` and ``lengths.png``:
    the cable signals (``tension_*``, N; ``length_*``, m) against time.
    """
    out: dict[str, Figure] = {}
    # a run recording fewer columns (its scenario's `record` list) has fewer figures
    reduced = (run.metadata.get("scenario") or {}).get("record") is not None
    plotted = [d for d in dof_names if d in run.columns or f"{d}_ref" in run.columns]
    if plotted:
        fig = _figure(figsize=(7, 1.8 * len(plotted) + 1))
        axes = fig.subplots(len(plotted), 1, sharex=True, squeeze=False)
        for ax, dname in zip(axes[:, 0], plotted, strict=True):
            if f"{dname}_ref" in run.columns:
                ax.plot(run.t, run[f"{dname}_ref"], "--", label="reference")
            if dname in run.columns:
                ax.plot(run.t, run[dname], label="actual")
            ax.set_ylabel(dname)
        axes[0, 0].legend(loc="best")
        axes[-1, 0].set_xlabel("t (s)")
        fig.tight_layout()
        out["tracking.png"] = fig
    for prefix, label, fname in (("tension_", "tension (N)", "tensions.png"),
                                 ("length_", "length (m)", "lengths.png")):
        cols = [c for c in run.columns if c.startswith(prefix)]
        if not cols and reduced:
            continue
        fig = _figure(figsize=(7, 3))
        ax = fig.subplots()
        for c in cols:
            ax.plot(run.t, run[c], label=c.removeprefix(prefix))
        ax.set_xlabel("t (s)")
        ax.set_ylabel(label)
        ax.legend(loc="best", fontsize=7)
        fig.tight_layout()
        out[fname] = fig
    return out


def write_run_figures(out_dir: str | os.PathLike[str], run: Run,
                      dof_names: tuple[str, ...], dpi: int = 90) -> list[Path]:
    """Write :func:`run_figures` into ``out_dir`` as PNGs (atomically); returns the paths."""
    d = Path(out_dir)
    return [write_atomic(d / name, figure_png(fig, dpi=dpi))
            for name, fig in run_figures(run, dof_names).items()]
