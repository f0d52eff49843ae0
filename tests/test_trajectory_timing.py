"""Via points, trapezoidal timing in motor space, step moves and unit conversions."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdprkit.trajectory import build_trajectory
from cdprkit.trajectory import units as U
from cdprkit.trajectory.timing import (
    ViaPointTrajectory,
    sample_via_points,
    trapezoid_duration,
    trapezoid_eval,
)


def test_units_seed_002_settings() -> None:
    assert U.rad_s_to_dxl_velocity(U.rpm_to_rad_s(229.0)) == 1000
    assert U.rad_s_to_dxl_velocity(U.rpm_to_rad_s(22.9)) == 100
    assert U.rad_s2_to_dxl_acceleration(37.45) == 100
    assert U.rad_s2_to_dxl_acceleration(3.745) == 10
    assert float(U.rev_min2_to_rad_s2(21457)) == pytest.approx(37.45, abs=1e-3)
    assert float(U.rad_s_to_rpm(U.rpm_to_rad_s(60.0))) == pytest.approx(60.0)
    assert float(U.dxl_velocity_to_rad_s(1)) == pytest.approx(0.229 * 2 * np.pi / 60)


@settings(max_examples=60, deadline=None)
@given(d=st.floats(-20, 20), v=st.floats(0.1, 30), a=st.floats(0.5, 50))
def test_single_trapezoid_respects_limits_and_arrives(d: float, v: float, a: float) -> None:
    T = float(trapezoid_duration(d, v, a))
    vp = min(v, np.sqrt(abs(d) * a))
    tau = np.linspace(0, T, 501)
    s, ds, dds = trapezoid_eval(tau, np.array(d), np.array(vp), a, np.array(T))
    assert np.all(np.abs(ds) <= v * (1 + 1e-9))
    assert np.all(np.abs(dds) <= a * (1 + 1e-9))
    assert s[-1] == pytest.approx(d, abs=1e-9)
    assert ds[-1] == 0.0


@pytest.mark.parametrize("n", [400, 100, 50])
@pytest.mark.parametrize("sync", [False, True])
def test_via_point_planner_never_exceeds_limits_and_reaches_every_point(robots, n,
                                                                        sync) -> None:
    r = robots["planar_point"]
    tr = build_trajectory({"type": "infinity", "axis": "x", "width": 0.2, "height": 0.2}, r)
    _, via = sample_via_points(tr, n)
    v_max, a_max = float(U.rpm_to_rad_s(22.9)), 3.745
    vt = ViaPointTrajectory(r, via, "trapezoidal", v_max=v_max, a_max=a_max, sync=sync)
    th_at, thd_at, _ = vt.motor_reference(vt.via_times)
    np.testing.assert_allclose(th_at, vt.motor_via, atol=1e-9)
    np.testing.assert_allclose(thd_at, 0.0, atol=1e-9)
    t = np.linspace(0, vt.duration, 20001)
    th, thd, thdd = vt.motor_reference(t)
    assert np.abs(thd).max() <= v_max * (1 + 1e-9)
    assert np.abs(thdd).max() <= a_max * (1 + 1e-9)
    # finite differences of the motor angles agree with the analytic speed
    fd = np.gradient(th, t, axis=0)
    assert np.abs(fd - thd)[1:-1].max() < 0.05 * v_max
    assert np.all(np.diff(vt.via_times) > 0)


def test_via_point_poses_recovered_by_fk(robots) -> None:
    r = robots["planar_point"]
    tr = build_trajectory({"type": "circle", "radius": 0.1}, r)
    _, via = sample_via_points(tr, 20)
    vt = ViaPointTrajectory(r, via, "trapezoidal", v_max=5.0, a_max=37.45)
    q, _v, _ = vt.evaluate(vt.via_times)
    np.testing.assert_allclose(q, via, atol=1e-8)


def test_step_and_cartesian_modes(robots) -> None:
    r = robots["planar_point"]
    tr = build_trajectory({"type": "square", "side": 0.1}, r)
    _, via = sample_via_points(tr, 9)
    st_ = ViaPointTrajectory(r, via, "step", step_time=0.5)
    assert st_.duration == pytest.approx(4.0)
    th, thd, _ = st_.motor_reference(np.array([0.25, 0.75, 4.0]))
    np.testing.assert_allclose(th, st_.motor_via[[0, 1, 8]])
    np.testing.assert_allclose(thd, 0.0)
    ca = ViaPointTrajectory(r, via, "cartesian", v_max=0.05, a_max=0.5)
    t = np.linspace(0, ca.duration, 4001)
    _q, v, a = ca.evaluate(t)
    assert np.linalg.norm(v, axis=1).max() <= 0.05 * (1 + 1e-9)
    assert np.linalg.norm(a, axis=1).max() <= 0.5 * (1 + 1e-9)
    np.testing.assert_allclose(ca.evaluate(ca.via_times)[0], via, atol=1e-12)


def test_via_points_and_rehab_specs(robots) -> None:
    r = robots["planar_point"]
    vt = build_trajectory({"type": "via_points", "n": 50, "v_max": 2.0,
                           "shape": {"type": "circle", "radius": 0.1}}, r)
    assert isinstance(vt, ViaPointTrajectory) and vt.motor_via.shape == (50, 4)
    rh = build_trajectory({"type": "rehab", "exercise": "circumduction", "amplitude": 0.2,
                           "d_c": 0.3}, r)
    q, _, _ = rh.evaluate(np.array([0.0]))
    assert q[0, 0] == pytest.approx(0.3 * np.tan(0.2))
