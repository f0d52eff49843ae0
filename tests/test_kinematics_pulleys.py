"""The pulley geometry for drawing (:mod:`cdprkit.kinematics.pulleys`) agrees with the
cable-length model of the IK: length = r beta + |B - C|, the free cable along the IK's unit
vector, C on the pulley circle with the cable tangent to it."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.kinematics import ik
from cdprkit.kinematics.pulleys import pulley_wraps
from cdprkit.model import load_robot


@pytest.mark.parametrize("name", ["rehab1r2t", "cogiro", "planar4"])
def test_wraps_match_the_ik_lengths_and_directions(name: str) -> None:
    r = load_robot(name)
    rng = np.random.default_rng(3)
    lo, hi = np.asarray(r.lower), np.asarray(r.upper)
    for q in [np.asarray(r.home_pose, float), *(lo + (hi - lo) * (0.2 + 0.6 * rng.random(
            len(lo))) for _ in range(5))]:
        w = pulley_wraps(r, q)
        res = ik(r, q)
        free = w.attachment - w.tangent
        lf = np.linalg.norm(free, axis=1)
        np.testing.assert_allclose(w.radius * w.wrap + lf, res.lengths, rtol=0, atol=1e-12)
        # the IK's unit vector points from B to the tangent point C
        np.testing.assert_allclose(-free / lf[:, None], res.unit_vectors, atol=1e-12)
        has = w.radius > 0
        rad = np.linalg.norm(w.tangent - w.centre, axis=1)
        np.testing.assert_allclose(rad[has], w.radius[has], atol=1e-12)
        # tangent: the free cable is perpendicular to the radius at C
        dots = np.einsum("ij,ij->i", w.tangent - w.centre, free)
        np.testing.assert_allclose(dots[has], 0.0, atol=1e-12)
        arcs = w.arcs(9)
        np.testing.assert_allclose(arcs[:, 0], r.anchors, atol=1e-12)  # starts at the exit
        np.testing.assert_allclose(arcs[:, -1], w.tangent, atol=1e-12)  # ends at C
        assert np.all((w.wrap >= 0) & (w.wrap < 2 * np.pi))
    if name == "planar4":
        assert not np.any(w.radius) and np.all(w.wrap == 0)
    else:
        assert np.all(w.radius > 0) and np.all(w.wrap > 0)


def test_rehab_wraps_lie_in_the_plane_of_motion() -> None:
    r = load_robot("rehab1r2t")
    w = pulley_wraps(r, np.array([0.1, -0.05, 0.0]))
    assert np.all(np.abs(w.arcs(12)[..., 2]) < 1e-12)
    # the bounds' notes: the wrap angle stays within 0..90 deg
    assert np.all(w.wrap <= np.pi / 2 + 1e-9)
