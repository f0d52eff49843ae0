"""Tracking and cable metrics of a run (simulated or measured).

All integrals use the trapezoid rule on the given samples (non-uniform sampling allowed).
The rule is exact only for piecewise-linear integrands: it is exact for the IAE of a
piecewise-linear error that does not change sign between samples, and it is an
approximation otherwise (ISE integrates ``e²``, which is not piecewise linear; ``|e|`` has a
kink where ``e`` changes sign). Errors are ``e = actual - reference``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from ..errors import InputError

METRIC_NAMES = ("ISE", "IAE", "ITAE", "MSE", "RMSE", "max_abs", "final")
#: axis names that are positions (m); every other axis is an angle (rad)
POSITION_AXES = ("x", "y", "z")


def _trapz(y: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Trapezoid integral of ``y`` (N, k) over ``t`` (N,) -> (k,)."""
    if t.shape[0] < 2:
        return np.zeros(y.shape[1:])
    dt = np.diff(t)[:, None]
    return np.sum(0.5 * (y[1:] + y[:-1]) * dt, axis=0)


def _as_series(t: Any, reference: Any, actual: Any,
               axes: Sequence[str]) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    t = np.asarray(t, float)
    ref = np.asarray(reference, float)
    act = np.asarray(actual, float)
    if t.ndim != 1 or t.shape[0] < 1:
        raise InputError(f"t must have shape (N,) with N >= 1, got {t.shape}")
    if ref.ndim == 1:
        ref = ref[:, None]
    if act.ndim == 1:
        act = act[:, None]
    k = len(axes)
    for name, a in (("reference", ref), ("actual", act)):
        if a.shape != (t.shape[0], k):
            raise InputError(f"{name} must have shape (N, k) = ({t.shape[0]}, {k}) "
                             f"for axes {list(axes)}, got {a.shape}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name} contains non-finite values")
    if not np.all(np.isfinite(t)):
        raise InputError("t contains non-finite values")
    if t.shape[0] > 1 and np.any(np.diff(t) <= 0):
        i = int(np.argmax(np.diff(t) <= 0)) + 1
        raise InputError(f"t must be strictly increasing; sample {i} (t = {t[i]:g} s) "
                         f"does not exceed sample {i - 1} (t = {t[i - 1]:g} s)")
    return t, ref, act


def tracking_metrics(t: Any, reference: Any, actual: Any, axes: Sequence[str],
                     n_position: int | None = None) -> dict[str, dict[str, float]]:
    """Per-axis and overall tracking-error metrics.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), strictly increasing.
    reference, actual : array_like, shape (N, k)
        Reference and actual signals, one column per axis (SI units: m or rad).
    axes : sequence of str, length k
        Axis names, e.g. ``["x", "y", "z"]``.
    n_position : int, optional
        The first ``n_position`` axes are positions (m), the others angles (rad); default:
        the axes named ``x``, ``y``, ``z`` are positions.

    Returns
    -------
    dict
        ``{"ISE": {axis: v}, "IAE": ..., "ITAE": ..., "MSE": ..., "RMSE": ...,
        "max_abs": ..., "final": ..., "position": {...}, "orientation": {...},
        "overall": {...}}``. ``position`` holds the same metric names computed on the
        Euclidean norm of the position error ``|e_p(t)|`` (m; so ``position["ISE"]`` is
        the sum of the per-axis ISE of the positions); ``orientation`` the same on the
        norm of the angle errors (rad), present only when some axes are angles.
        ``overall`` (deprecated, kept for compatibility) is the norm over all axes, which
        mixes metres and radians when there are angles; use ``position`` and
        ``orientation``.

    Notes
    -----
    With ``e = actual - reference`` and ``T = t[-1] - t[0]`` (integrals by the trapezoid
    rule on the samples, time measured from ``t[0]``):

    - ISE  = ∫ e² dt
    - IAE  = ∫ |e| dt
    - ITAE = ∫ (t - t0) |e| dt
    - MSE  = (1/T) ∫ e² dt (the time average; for a single sample, e²)
    - RMSE = sqrt(MSE), max_abs = max |e|, final = e(t_N) (signed)

    Seed 002 (eq. 12) prints ISE as ∫ e dt, without the square; that is a typo in the
    thesis (the integral of a signed error is not a performance index), and cdprkit uses
    the standard ∫ e² dt. With non-uniform (or any) sampling the trapezoid rule is exact
    only for the IAE of a piecewise-linear error without sign changes between samples: it
    underestimates ∫|e| dt where ``e`` changes sign between samples, and ISE / ITAE
    integrate non-linear functions of the samples; sample finely enough.
    """
    t, ref, act = _as_series(t, reference, actual, axes)
    e = act - ref
    ae = np.abs(e)
    tau = t - t[0]
    span = float(t[-1] - t[0])

    def block(err: np.ndarray, abs_err: np.ndarray, final: np.ndarray) -> dict[str, np.ndarray]:
        ise = _trapz(err**2, t)
        mse = ise / span if span > 0 else err[-1] ** 2
        return {"ISE": ise, "IAE": _trapz(abs_err, t), "ITAE": _trapz(tau[:, None] * abs_err, t),
                "MSE": mse, "RMSE": np.sqrt(mse), "max_abs": abs_err.max(axis=0),
                "final": final}

    per = block(e, ae, e[-1])
    out: dict[str, dict[str, float]] = {
        name: {ax: float(per[name][j]) for j, ax in enumerate(axes)} for name in METRIC_NAMES}
    if n_position is None:
        is_pos = np.array([a in POSITION_AXES for a in axes], bool)
    else:
        is_pos = np.arange(len(axes)) < n_position

    def norm_block(cols: np.ndarray) -> dict[str, float]:
        norm = np.linalg.norm(e[:, cols], axis=1)[:, None]
        tot = block(norm, norm, norm[-1])
        return {name: float(tot[name][0]) for name in METRIC_NAMES}

    if is_pos.any():
        out["position"] = norm_block(is_pos)
    if (~is_pos).any():
        out["orientation"] = norm_block(~is_pos)
    out["overall"] = norm_block(np.ones(len(axes), bool))
    return out


def error_norm_metrics(t: Any, reference: Any, actual: Any) -> dict[str, float]:
    """The metrics of :func:`tracking_metrics` on the Euclidean norm of ``actual -
    reference`` (N, k), e.g. of the linear or the angular velocity error (m/s, rad/s)."""
    ref = np.asarray(reference, float)
    k = ref.shape[1] if ref.ndim == 2 else 1
    axes = [f"c{i}" for i in range(k)]
    return tracking_metrics(t, reference, actual, axes, n_position=k)["position"]


def cable_metrics(t: Any, tensions: Any, t_min: Any,
                  cable_names: Sequence[str] | None = None) -> dict[str, Any]:
    """Minimum tension and time spent with a slack cable.

    Parameters
    ----------
    t : array_like, shape (N,)
        Sample times (s), strictly increasing.
    tensions : array_like, shape (N, m)
        Cable tensions (N).
    t_min : float or array_like, shape (m,)
        Minimum admissible tension per cable (N); a cable is *slack* at a sample where its
        tension is below ``t_min``.
    cable_names : sequence of str, optional
        Names of the m cables (default ``c1..cm``).

    Returns
    -------
    dict
        ``min_tension`` {cable: N}, ``max_tension`` {cable: N}, ``min_tension_overall`` (N),
        ``slack_time`` {cable: s}, ``slack_time_any`` (s, time with at least one slack
        cable), ``slack_fraction`` (of the run duration).

    Notes
    -----
    Slack time is measured by the trapezoid rule on the 0/1 slack indicator, i.e. each
    interval counts half when the cable is slack at only one of its ends.
    """
    t = np.asarray(t, float)
    T = np.asarray(tensions, float)
    if T.ndim == 1:
        T = T[:, None]
    if t.ndim != 1 or T.ndim != 2 or T.shape[0] != t.shape[0]:
        raise InputError(f"tensions must have shape (N, m) with N = len(t) = {t.shape[0]}, "
                         f"got {T.shape}")
    m = T.shape[1]
    names = list(cable_names) if cable_names is not None else [f"c{i + 1}" for i in range(m)]
    if len(names) != m:
        raise InputError(f"cable_names has {len(names)} names for {m} cables")
    lo = np.broadcast_to(np.asarray(t_min, float), (m,))
    slack = (T < lo).astype(float)
    any_slack = slack.max(axis=1, initial=0.0)[:, None]
    span = float(t[-1] - t[0]) if t.shape[0] > 1 else 0.0
    slack_t = _trapz(slack, t)
    any_t = float(_trapz(any_slack, t)[0])
    return {
        "min_tension": {n: float(T[:, i].min()) for i, n in enumerate(names)},
        "max_tension": {n: float(T[:, i].max()) for i, n in enumerate(names)},
        "min_tension_overall": float(T.min()),
        "slack_time": {n: float(slack_t[i]) for i, n in enumerate(names)},
        "slack_time_any": any_t,
        "slack_fraction": any_t / span if span > 0 else float(any_slack[0, 0]),
    }


def events_from_rows(tensions: Any, slack: Any, t_min: Any, t_max: Any) -> dict[str, int]:
    """Cable events of recorded rows, counted as the simulation loop counts them.

    Parameters
    ----------
    tensions : array_like, shape (K, m)
        Cable tensions of the rows (N).
    slack : array_like, shape (K, m)
        Slack flags of the rows (0/1).
    t_min, t_max : float or array_like, shape (m,)
        Tension limits (N).

    Returns
    -------
    dict
        ``slack_events`` (slack onsets: a row slack after a taut one, or the first row
        slack), ``slack_cable_steps`` (slack cable-rows), ``above_t_max_steps``
        (cable-rows above ``t_max``) and ``below_t_min_steps`` (taut cable-rows below
        ``t_min``), as :mod:`cdprkit.sim._loop` counts them per control period. Used to
        recount a run cut short (Ctrl-C) from the rows it kept.
    """
    T = np.asarray(tensions, float).reshape(-1, np.shape(tensions)[-1])
    S = np.asarray(slack, float).reshape(T.shape) > 0.5
    lo = np.broadcast_to(np.asarray(t_min, float), T.shape[1:])
    hi = np.broadcast_to(np.asarray(t_max, float), T.shape[1:])
    prev = np.vstack([np.zeros((1, T.shape[1]), bool), S[:-1]]) if len(S) else S
    return {"slack_events": int(np.sum(S & ~prev)), "slack_cable_steps": int(S.sum()),
            "above_t_max_steps": int(np.sum(T > hi)),
            "below_t_min_steps": int(np.sum(~S & (T < lo)))}


def force_events_from_rows(commands: Any, f_min: Any, f_max: Any) -> dict[str, int]:
    """Saturation events of a linkage robot's recorded rows, as its plant family counts them.

    Parameters
    ----------
    commands : array_like, shape (K, m)
        Actuator force commands of the rows (N).
    f_min, f_max : float or array_like, shape (m,)
        Force limits (N).

    Returns
    -------
    dict
        ``force_max_steps`` / ``force_min_steps``: actuator-rows whose command is at or
        beyond ``f_max`` / ``f_min`` (saturated).
    """
    C = np.asarray(commands, float).reshape(-1, np.shape(commands)[-1])
    lo = np.broadcast_to(np.asarray(f_min, float), C.shape[1:])
    hi = np.broadcast_to(np.asarray(f_max, float), C.shape[1:])
    return {"force_max_steps": int(np.sum(C >= hi)), "force_min_steps": int(np.sum(C <= lo))}
