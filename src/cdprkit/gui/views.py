"""What the live views draw, as plain data: ECharts options, the live strip chart's panels,
the 2-D robot view, colours, decimation and the live plots' row sampling.

Pure functions of a run's rows (and :class:`RowSampler`, explicit state); the page
(:mod:`cdprkit.gui.app`) hands the results to NiceGUI. No geometry is computed here: the
attachment points, pulley centres, tangent points and wrap arcs come from
:func:`cdprkit.kinematics.pulleys.pulley_wraps`.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from ..kinematics.pulleys import pulley_wraps

#: at most this many points per plotted series: below the plots' width in pixels (about
#: 450 per panel at 1280 x 800); fewer points are what makes a 30 frames/s update cheap
MAX_POINTS = 300

_EDGELESS = {"showMinLabel": False, "showMaxLabel": False}
_COLD = np.array([49, 130, 189])  # t_min
_HOT = np.array([222, 45, 38])  # t_max


def decimate(n: int, max_points: int = MAX_POINTS) -> np.ndarray:
    """Indices of at most ``max_points`` rows of ``n``, evenly spaced, the last one kept."""
    if n <= max_points:
        return np.arange(n)
    return np.unique(np.linspace(0, n - 1, max_points).round().astype(int))


def tension_colours(t: np.ndarray, t_min: np.ndarray, t_max: np.ndarray) -> list[str]:
    """Hex colours of cable tensions ``t`` (m,) between blue (t_min) and red (t_max);
    grey for a slack (negative or zero) cable."""
    span = np.maximum(np.asarray(t_max) - np.asarray(t_min), 1e-12)
    s = np.clip((np.asarray(t) - t_min) / span, 0.0, 1.0)
    out = []
    for ti, si in zip(np.asarray(t), s, strict=True):
        if not np.isfinite(ti) or ti <= 0:
            out.append("#9e9e9e")
            continue
        c = (_COLD + si * (_HOT - _COLD)).round().astype(int)
        out.append("#{:02x}{:02x}{:02x}".format(*c))
    return out


def rounded(a: np.ndarray, digits: int = 5) -> list[Any]:
    """``a`` rounded to ``digits`` decimals, as nested lists (what goes into a message)."""
    return np.round(np.asarray(a, float), digits).tolist()


def robot2d_geometry(robot: Any) -> dict[str, Any]:
    """The static part of the 2-D view of a planar robot (metres): the square shown
    ``(x0, y0, span)`` (equal scales, 10 % margin), the frame outline, the anchors, and one
    entry per cable in ``pulleys`` when the robot has pulleys."""
    A = np.asarray(robot.anchors)[:, :2]
    lo, hi = A.min(axis=0), A.max(axis=0)
    span = float(max(hi - lo)) * 1.1 or 1.0
    x0, y0 = 0.5 * (lo + hi) - span / 2
    frame = [[lo[0], lo[1]], [hi[0], lo[1]], [hi[0], hi[1]], [lo[0], hi[1]], [lo[0], lo[1]]]
    return {"x0": round(float(x0), 6), "y0": round(float(y0), 6), "span": round(span, 6),
            "frame": rounded(frame), "anchors": rounded(A), "names": list(robot.cable_names),
            "pulleys": list(robot.cable_names) if robot.has_pulleys else []}


def robot2d_state(robot: Any, pose: np.ndarray, tensions: np.ndarray | None,
                  title: str = "", arc_points: int = 12) -> dict[str, Any]:
    """What changes in the 2-D view from frame to frame (metres): each cable from where it
    leaves its pulley (the tangent point, the anchor for a point exit) to its attachment,
    coloured by tension; the wrap arcs and pulley circles ``(x, y, r)`` of a robot with
    pulleys (:func:`cdprkit.kinematics.pulleys.pulley_wraps`); the platform outline."""
    w = pulley_wraps(robot, pose)
    B = w.attachment[:, :2]
    colours = (tension_colours(tensions, robot.t_min, robot.t_max)
               if tensions is not None else ["#777"] * len(B))
    c = B.mean(axis=0)
    order = np.argsort(np.arctan2(B[:, 1] - c[1], B[:, 0] - c[0]))
    out: dict[str, Any] = {"title": title, "colours": colours,
                           "cables": rounded(np.hstack([w.tangent[:, :2], B])),
                           "platform": rounded(B[order]), "arcs": None, "centres": None}
    if robot.has_pulleys:
        out["arcs"] = rounded(w.arcs(arc_points)[..., :2])
        out["centres"] = rounded(np.column_stack([w.centre[:, :2], w.radius]))
    return out


class RowSampler:
    """Which recorded rows the live plots get, so that they never hold more than
    ``max_points`` points (about the plot's width in pixels) and every frame sends only the
    new ones.

    The rows shown are those with index ``k * stride``; when there would be more than
    ``max_points`` the stride doubles and the rows already shown are thinned to every other
    one (once per doubling), which keeps them on the new grid. Explicit state, no drawing.
    """

    def __init__(self, max_points: int = MAX_POINTS) -> None:
        self.max_points = max_points
        self.stride = 1
        self.next_row = 0
        self.count = 0

    def take(self, n_rows: int) -> tuple[np.ndarray, int]:
        """Indices of the new rows to show among the first ``n_rows``, and how many times
        the rows shown so far are to be thinned to every other one first (0, 1, ...)."""
        halvings = 0
        while self.count + max(0, -(-(n_rows - self.next_row) // self.stride)) > \
                self.max_points:
            halvings += 1
            self.count = (self.count + 1) // 2
            self.stride *= 2
            self.next_row = self.count * self.stride
        idx = np.arange(self.next_row, n_rows, self.stride)
        self.count += len(idx)
        if len(idx):
            self.next_row = int(idx[-1]) + self.stride
        return idx, halvings


#: the height (% of the chart) of the legend's row above the panels, so that the legend
#: never covers the first panel's title
LEGEND_BAND = 6.0


def time_panels_option(t: np.ndarray, stamp: str,
                       panels: list[tuple[str, str, np.ndarray, list[str]]]) -> dict[str, Any]:
    """ECharts option of stacked time plots sharing ``t`` (k,) (s): one chart, one grid per
    panel ``(title, unit, Y (k, s), names)``, and one dataset (rows ``[t, all columns]``),
    which keeps a 30 frames/s update to a single small message and a single canvas;
    ``stamp`` (the simulated time) ends the last panel's title."""
    cols = [t]
    grids, xs, ys, titles, series = [], [], [], [], []
    h = (100.0 - LEGEND_BAND) / len(panels)  # the legend's row on top, then the panels
    j = 1
    for i, (title, unit, Y, names) in enumerate(panels):
        top = LEGEND_BAND + i * h
        grids.append({"left": 60, "right": 14, "top": f"{top + 6:.1f}%",
                      "height": f"{h - 14:.1f}%"})
        last = i == len(panels) - 1
        titles.append({"text": f"{title}   [{stamp}]" if last and stamp else title,
                       "top": f"{top:.1f}%", "left": 60,
                       "textStyle": {"fontSize": 13}})
        xs.append({"type": "value", "gridIndex": i, "min": 0, "max": "dataMax",
                   "axisLabel": _EDGELESS,
                   "name": "t (s)" if i == len(panels) - 1 else "", "nameLocation": "middle",
                   "nameGap": 20})
        ys.append({"type": "value", "gridIndex": i, "name": unit, "scale": True,
                   "nameGap": 8})
        for k, n in enumerate(names):
            series.append({"name": n, "type": "line", "symbol": "none", "xAxisIndex": i,
                           "yAxisIndex": i, "encode": {"x": 0, "y": j + k},
                           "animation": False})
        cols += [Y[:, k] for k in range(Y.shape[1])]
        j += Y.shape[1]
    legend = list(dict.fromkeys(s["name"] for s in series))
    return {"animation": False, "title": titles, "grid": grids, "xAxis": xs, "yAxis": ys,
            "legend": {"data": legend, "left": 60, "right": 0, "top": 0, "type": "scroll"},
            "dataset": {"source": rounded(np.column_stack(cols))}, "series": series}


def strip_panels(panels: list[tuple[str, str, np.ndarray, list[str]]]) -> list[dict[str, Any]]:
    """The live strip chart's layout (``strip.js``) of the same panels
    ``(title, unit, Y (k, s), names)`` as :func:`time_panels_option`: per panel its title,
    unit, series names and ``first``, the index of its first column in a row
    ``[t, all columns]`` (column 0 is the time)."""
    out, j = [], 1
    for title, unit, Y, names in panels:
        if Y.shape[1] != len(names):
            raise ValueError(f"panel {title!r}: {Y.shape[1]} columns for {len(names)} names")
        out.append({"title": title, "unit": unit, "names": list(names), "first": j})
        j += Y.shape[1]
    return out


def workspace2d_option(result: Any, pose: np.ndarray | None) -> dict[str, Any]:
    """ECharts scatter of a planar workspace grid (feasible / not), with the current pose."""
    P = result.poses[:, :2]
    ok, bad = P[result.mask], P[~result.mask]
    series = [{"name": "feasible", "type": "scatter", "data": rounded(ok, 4), "symbolSize": 4,
               "itemStyle": {"color": "#31a354"}, "progressive": 0, "large": True},
              {"name": "infeasible", "type": "scatter", "data": rounded(bad, 4), "symbolSize": 3,
               "itemStyle": {"color": "#de2d26", "opacity": 0.35}, "progressive": 0,
               "large": True}]
    if pose is not None:
        series.append({"name": "current pose", "type": "scatter", "data": rounded([pose[:2]]),
                       "symbol": "diamond", "symbolSize": 16, "itemStyle": {"color": "#000"}})
    return {"animation": False, "tooltip": {},
            "legend": {"data": [s["name"] for s in series], "top": 0},
            "grid": {"left": 56, "right": 12, "top": 40, "bottom": 36},
            "xAxis": {"type": "value", "name": "x (m)", "scale": True,
                      "nameLocation": "middle", "nameGap": 22},
            "yAxis": {"type": "value", "name": "y (m)", "scale": True},
            "series": series}
