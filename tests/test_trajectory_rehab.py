"""Head-neck rehabilitation mapping (seed 002 §3.4) and range-of-motion limits."""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from cdprkit.errors import InputError
from cdprkit.trajectory.rehab import (
    EXERCISES,
    RangeOfMotion,
    check_range_of_motion,
    head_angles_from_plane,
    plane_from_head_angles,
    rehab_exercise,
)

angle = st.floats(-1.4, 1.4)


@settings(max_examples=80, deadline=None)
@given(fe=angle, lat=angle, d=st.floats(0.05, 2.0))
def test_mapping_inverts_exactly(fe: float, lat: float, d: float) -> None:
    p = plane_from_head_angles(fe, lat, d)
    g_fe, g_lat, g = head_angles_from_plane(p, d)
    assert g_fe == pytest.approx(fe, abs=1e-12)
    assert g_lat == pytest.approx(lat, abs=1e-12)
    assert math.tan(g) == pytest.approx(math.hypot(math.tan(fe), math.tan(lat)), rel=1e-9)
    assert float(np.hypot(*p)) == pytest.approx(d * math.tan(g), rel=1e-9)  # eq. 9


def test_table_1_limits() -> None:
    rom = RangeOfMotion.table_1("active")
    assert math.degrees(rom.flexion) == pytest.approx(120.55 / 2)
    assert math.degrees(rom.lateral) == pytest.approx(40.42 / 2)
    assert math.degrees(RangeOfMotion.table_1("passive").lateral) == pytest.approx(39.54 / 2)


def test_out_of_range_motion_rejected_with_limit_and_excess() -> None:
    with pytest.raises(InputError, match=r"flexion limit of 60.28 deg .* by 4.72 deg"):
        check_range_of_motion(math.radians(65.0), 0.0)
    with pytest.raises(InputError, match=r"lateral bending \(left\) limit"):
        check_range_of_motion(0.0, math.radians(-30.0))
    check_range_of_motion(math.radians(60.0), math.radians(20.0))  # inside: no error


@pytest.mark.parametrize("exercise", EXERCISES)
def test_exercises_are_paths_within_limits(robots, exercise) -> None:
    r = robots["planar_point"]
    d_c = 0.3
    tr = rehab_exercise(r, exercise, math.radians(15), d_c, period=6.0, cycles=2)
    t = np.linspace(0, tr.duration, 1201)
    q, v, a = tr.evaluate(t)
    np.testing.assert_allclose(q[0], q[-1], atol=1e-12)
    _g_fe, _g_lat, g = head_angles_from_plane(q[:, :2] - r.home_pose[:2], d_c)
    assert np.degrees(g).max() == pytest.approx(15.0, abs=0.01)
    h = 1e-6
    qp, vp, _ = tr.evaluate(t[1:-1] + h)
    qm, vm, _ = tr.evaluate(t[1:-1] - h)
    np.testing.assert_allclose((qp - qm) / (2 * h), v[1:-1], atol=1e-6)
    np.testing.assert_allclose((vp - vm) / (2 * h), a[1:-1], atol=1e-5)
    with pytest.raises(InputError, match="limit"):
        rehab_exercise(r, exercise, math.radians(70), d_c)
