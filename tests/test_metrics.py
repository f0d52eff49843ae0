"""Tracking and cable metrics against closed-form integrals."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.analysis import cable_metrics, tracking_metrics
from cdprkit.errors import InputError


def test_constant_and_linear_errors_are_exact() -> None:
    T, c = 4.0, 0.3
    t = np.linspace(0.0, T, 41)
    ref = np.zeros((41, 2))
    act = np.column_stack([np.full(41, c), -t])  # e_x = c, e_y = -t
    m = tracking_metrics(t, ref, act, ["x", "y"])
    assert m["ISE"]["x"] == pytest.approx(c**2 * T)
    assert m["IAE"]["x"] == pytest.approx(c * T)
    assert m["ITAE"]["x"] == pytest.approx(c * T**2 / 2)
    assert m["MSE"]["x"] == pytest.approx(c**2)
    assert m["RMSE"]["x"] == pytest.approx(c)
    assert m["IAE"]["y"] == pytest.approx(T**2 / 2)  # linear |e|: trapezoid is exact
    assert m["max_abs"]["y"] == pytest.approx(T)
    assert m["final"]["y"] == pytest.approx(-T)  # signed


def test_smooth_errors_match_closed_form() -> None:
    t = np.linspace(0.0, 2 * np.pi, 20001)
    e = np.sin(t)
    m = tracking_metrics(t, np.zeros_like(t)[:, None], e[:, None], ["x"])
    assert m["ISE"]["x"] == pytest.approx(np.pi, rel=1e-6)  # int sin^2 = pi
    assert m["IAE"]["x"] == pytest.approx(4.0, rel=1e-6)  # int |sin| = 4
    assert m["ITAE"]["x"] == pytest.approx(4 * np.pi, rel=1e-5)  # int t|sin t| = pi + 3 pi
    assert m["MSE"]["x"] == pytest.approx(0.5, rel=1e-6)
    t2 = np.linspace(0, 3, 30001)
    m2 = tracking_metrics(t2, np.zeros((30001, 1)), t2[:, None] ** 1, ["z"])
    assert m2["ISE"]["z"] == pytest.approx(9.0, rel=1e-6)  # int t^2 = T^3/3
    assert m2["ITAE"]["z"] == pytest.approx(9.0, rel=1e-6)


def test_overall_uses_error_norm_and_sums_ise() -> None:
    t = np.linspace(0, 1, 11)
    act = np.column_stack([np.full(11, 3.0), np.full(11, 4.0)])
    m = tracking_metrics(t, np.zeros((11, 2)), act, ["x", "y"])
    assert m["overall"]["ISE"] == pytest.approx(m["ISE"]["x"] + m["ISE"]["y"])
    assert m["overall"]["max_abs"] == pytest.approx(5.0)


def test_non_uniform_sampling_and_time_offset() -> None:
    t = np.array([10.0, 10.5, 12.0, 14.0])
    m = tracking_metrics(t, np.zeros(4), np.ones(4), ["x"])
    assert m["IAE"]["x"] == pytest.approx(4.0)
    assert m["ITAE"]["x"] == pytest.approx(8.0)  # time counted from t[0]


def test_bad_inputs_raise() -> None:
    with pytest.raises(InputError, match="shape"):
        tracking_metrics([0, 1], np.zeros((2, 2)), np.zeros((2, 3)), ["x", "y"])
    with pytest.raises(InputError, match="increasing"):
        tracking_metrics([0, 1, 1], np.zeros(3), np.zeros(3), ["x"])


def test_cable_metrics_slack_time() -> None:
    t = np.linspace(0, 2, 2001)
    T = np.column_stack([5.0 + 0 * t, 2.0 - 2.0 * t])  # c2 below 1 N for t > 0.5
    m = cable_metrics(t, T, 1.0, ["a", "b"])
    assert m["min_tension"] == {"a": 5.0, "b": pytest.approx(-2.0)}
    assert m["slack_time"]["a"] == 0.0
    assert m["slack_time"]["b"] == pytest.approx(1.5, abs=2e-3)
    assert m["slack_time_any"] == pytest.approx(1.5, abs=2e-3)
    assert m["slack_fraction"] == pytest.approx(0.75, abs=1e-3)
