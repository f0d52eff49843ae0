"""Reference paths: closure, analytic derivatives, placement, bounds and spec errors."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.errors import ConfigError, PoseError
from cdprkit.trajectory import build_trajectory, check_bounds

PERIODIC = [
    {"type": "circle", "radius": 0.1, "period": 8},
    {"type": "circle", "radius": 0.1, "period": 8, "clockwise": True, "cycles": 2},
    {"type": "oval", "width": 0.2, "height": 0.1, "omega": 1.0},
    {"type": "spiral", "amplitude": 0.1, "omega": 8},
    {"type": "sinusoidal", "amplitude": 0.1, "omega": 8},
    {"type": "lissajous", "amplitude_u": 0.1, "amplitude_v": 0.05, "freq_u": 3, "freq_v": 2},
    {"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2},
    {"type": "infinity", "axis": "y", "width": 0.2, "height": 0.1},
    {"type": "square", "side": 0.1, "period": 4},
    {"type": "rectangle", "width": 0.2, "height": 0.1, "cycles": 2, "profile": "constant"},
    {"type": "triangle", "side": 0.15},
]


@pytest.mark.parametrize("spec", PERIODIC, ids=lambda s: s["type"])
def test_periodic_shapes_close(robots, spec) -> None:
    r = robots["planar_point"]
    tr = build_trajectory(spec, r)
    q, _v, _ = tr.evaluate(np.array([0.0, tr.duration]))
    np.testing.assert_allclose(q[0], q[1], atol=1e-12)
    assert tr.dof_names == r.dof_names


SMOOTH = [s for s in PERIODIC if s.get("profile") != "constant"] + [
    {"type": "spiral", "amplitude": 0.1, "omega": 8, "z_rate": 0.22, "duration": 1.994},
    {"type": "circle", "radius": 0.2, "period": 10, "plane": "xz", "rotation": 0.3,
     "scale": 1.5},
    {"type": "point_to_point", "goal": [0.1, 0.1, 1.1, 0.1, 0.0, -0.1], "profile": "cubic"},
    {"type": "point_to_point", "goal": [0.1, 0.1, 1.1, 0.1, 0.0, -0.1]},
    {"type": "point_to_point", "goal": [0.1, 0.1, 1.1, 0.1, 0.0, -0.1],
     "profile": "trapezoidal"},
    {"type": "circle", "radius": 0.2, "orientation": {"amplitude": [0.1, 0.05, 0.0],
                                                      "period": 3.0, "drift": [0.1]}},
]


@pytest.mark.parametrize("spec", SMOOTH, ids=lambda s: s["type"])
def test_analytic_derivatives_match_finite_differences(robots, spec) -> None:
    r = robots["spatial_rigid"]
    tr = build_trajectory(spec, r)
    t = np.linspace(0.0, tr.duration, 997)[1:-1]
    h = 1e-6
    _q, v, a = tr.evaluate(t)
    qp, vp, _ = tr.evaluate(t + h)
    qm, vm, _ = tr.evaluate(t - h)
    # the trapezoid's acceleration jumps at its phase changes: skip those samples
    ok = np.all(np.abs(vp - vm) / (2 * h) - np.abs(a) < 1e3, axis=1)
    np.testing.assert_allclose((qp - qm) / (2 * h), v, atol=1e-6)
    fd_a = (vp - vm) / (2 * h)
    bad = np.abs(fd_a - a).max(axis=1) > 1e-4
    assert bad.sum() <= 4, f"{bad.sum()} samples with wrong acceleration"
    assert ok.all()


def test_spiral_follows_seed_000(robots) -> None:
    r = robots["spatial_point"]
    tr = build_trajectory({"type": "spiral", "amplitude": 0.1, "omega": 8, "z_rate": 0.22,
                           "duration": 1.994, "center": [0, 0, 0.5]}, r)
    t = np.arange(0, 1.994, 0.006)
    q, _, _ = tr.evaluate(t)
    np.testing.assert_allclose(q[:, 0], 0.1 * np.cos(8 * t), atol=1e-12)
    np.testing.assert_allclose(q[:, 1], 0.1 * np.sin(8 * t), atol=1e-12)
    np.testing.assert_allclose(q[:, 2], 0.5 + 0.22 * t, atol=1e-12)


def test_default_centre_is_home_and_circle_in_horizontal_plane(robots) -> None:
    r = robots["spatial_rigid"]
    tr = build_trajectory({"type": "circle", "radius": 0.3, "period": 10}, r)
    q, _, _ = tr.evaluate(np.linspace(0, 10, 101))
    np.testing.assert_allclose(q[:, 2], r.home_pose[2])  # constant height (seed 004)
    np.testing.assert_allclose(np.hypot(q[:, 0], q[:, 1]), 0.3)
    np.testing.assert_allclose(q[:, 3:], 0.0)


def test_sinusoidal_is_seed_000_lissajous(robots) -> None:
    r = robots["planar_point"]
    tr = build_trajectory({"type": "sinusoidal", "amplitude": 0.1, "omega": 8}, r)
    t = np.linspace(0, tr.duration, 50)
    q, _, _ = tr.evaluate(t)
    np.testing.assert_allclose(q[:, 0], 0.1 * np.cos(8 * t), atol=1e-12)
    np.testing.assert_allclose(q[:, 1], 0.1 * np.sin(16 * t), atol=1e-12)


def test_outside_duration_holds_end_pose(robots) -> None:
    tr = build_trajectory({"type": "circle", "radius": 0.1}, robots["planar_point"])
    q, v, a = tr.evaluate(np.array([-1.0, tr.duration + 5]))
    np.testing.assert_allclose(v, 0.0)
    np.testing.assert_allclose(a, 0.0)
    np.testing.assert_allclose(q[0], tr.evaluate(np.array([0.0]))[0][0])


def test_check_bounds_reports_where_and_by_how_much(robots) -> None:
    r = robots["planar_point"]  # bounds +-0.35
    ok = check_bounds(build_trajectory({"type": "circle", "radius": 0.3}, r), r, 200)
    assert ok["ok"] and ok["max"][0] == pytest.approx(0.3)
    tr = build_trajectory({"type": "circle", "radius": 0.4, "center": [0.0, 0.0]}, r)
    with pytest.raises(PoseError, match=r"x = 0.4 m exceeds the upper bound 0.35 m by 0.05"):
        check_bounds(tr, r, 200)


def test_spec_errors_are_clear(robots) -> None:
    r = robots["planar_point"]
    with pytest.raises(ConfigError, match="unknown type 'hexagon'"):
        build_trajectory({"type": "hexagon"}, r)
    with pytest.raises(ConfigError, match="radius"):
        build_trajectory({"type": "circle", "radius": -1}, r)
    with pytest.raises(ConfigError, match="side"):
        build_trajectory({"type": "circle", "side": 1}, r)  # extra="forbid"
    with pytest.raises(ConfigError, match="planar"):
        build_trajectory({"type": "circle", "plane": "xz"}, r)
    with pytest.raises(ConfigError, match="center needs 2"):
        build_trajectory({"type": "circle", "center": [0, 0, 1]}, r)
    with pytest.raises(ConfigError, match="orientation"):
        build_trajectory({"type": "circle", "orientation": {"amplitude": [0.1]}}, r)


def test_waypoints_csv_and_constant(robots, tmp_path) -> None:
    r = robots["planar_rigid"]
    f = tmp_path / "wp.csv"
    f.write_text("t,x,y\n0,0,0\n1,0.1,0\n2,0.1,0.1\n3,0,0\n")
    tr = build_trajectory({"type": "waypoints_csv", "path": str(f)}, r)
    q, v, _ = tr.evaluate(np.array([0.0, 1.0, 2.0, 3.0]))
    np.testing.assert_allclose(q[:, :2], [[0, 0], [0.1, 0], [0.1, 0.1], [0, 0]], atol=1e-12)
    np.testing.assert_allclose(v[[0, -1]], 0.0, atol=1e-12)  # clamped spline
    assert tr.duration == 3.0
    c = build_trajectory({"type": "constant", "duration": 2}, r)
    q, v, _ = c.evaluate(np.linspace(0, 2, 5))
    np.testing.assert_allclose(q, np.broadcast_to(r.home_pose, q.shape))
