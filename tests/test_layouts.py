"""The packed layouts (cdprkit.layouts) are the single source of every offset."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit import layouts as LO
from cdprkit.control import base
from cdprkit.model import library_names, load_robot
from cdprkit.model.packing import pack_robot


@pytest.mark.parametrize("name", library_names())
def test_robot_vector_packs_and_unpacks_for_every_library_robot(name: str) -> None:
    robot = load_robot(name)
    n, m = robot.n_dof, robot.n_cables
    rob = pack_robot(robot)
    assert rob.shape == (LO.ROB.size(n, m),) == (base.rob_size(n, m),)
    f = LO.ROB.unpack(rob, n, m)
    assert int(f["motion"][0]) == robot.motion.code == base.rob_motion(rob)
    assert (int(f["n"][0]), int(f["m"][0])) == (n, m)
    np.testing.assert_array_equal(f["geom"].reshape(m, LO.GEOM_COLS), robot.geom)
    np.testing.assert_array_equal(base.rob_geom(rob), robot.geom)
    for k, field in enumerate(LO.ROB_CABLE_FIELDS):
        np.testing.assert_array_equal(f[field], getattr(robot, field))
        np.testing.assert_array_equal(base.rob_cable(rob, k), getattr(robot, field))
    for k, field in enumerate(("lower", "upper", "home_pose")):
        np.testing.assert_array_equal(base.rob_bounds(rob, k), getattr(robot, field))
    np.testing.assert_array_equal(base.rob_inertia(rob), robot.inertia)
    assert base.rob_mass(rob) == robot.mass
    g = LO.GEOM.unpack(robot.geom[0])
    np.testing.assert_array_equal(g["anchor"], robot.anchors[0])
    # the measurement accessors agree with the slices
    meas = np.arange(LO.MEAS.size(n, m), dtype=float)
    for field, s in base.meas_offsets(n, m).items():
        np.testing.assert_array_equal(getattr(base, f"meas_{field}")(meas, n, m), meas[s])


def test_offsets_sizes_and_compiled_offsets_agree() -> None:
    for lay in LO.LAYOUTS:
        for n, m in ((2, 4), (6, 8), (3, 3)):
            sl = lay.slices(n, m)
            assert sum(s.stop - s.start for s in sl.values()) == lay.size(n, m)
            for field in lay.names:
                assert LO.at(lay.coef(field), n, m) == sl[field].start == lay.offset(field, n, m)
    assert LO.STATUS_SIZE == 10 and LO.ROB_HEADER == 19


def test_pack_refuses_missing_unknown_and_missized_fields() -> None:
    with pytest.raises(ValueError, match="missing"):
        LO.REF.pack(2, 0, pose=[0, 0])
    with pytest.raises(ValueError, match="unknown"):
        LO.REF.pack(2, 0, pose=[0, 0], pose_rate=[0, 0], pose_acc=[0, 0], jerk=[0, 0])
    with pytest.raises(ValueError, match="expected 6"):
        LO.REF.pack(2, 0, pose=[0, 0, 0], pose_rate=[0, 0], pose_acc=[0, 0])


def test_tables_document_every_field() -> None:
    for lay in LO.LAYOUTS:
        table = lay.table()
        for field in lay.names:
            assert f"`{field}`" in table
    assert "16m" in LO.ROB.table()


def test_architecture_page_shows_the_current_layouts() -> None:
    from pathlib import Path

    page = (Path(__file__).parents[1] / "docs" / "architecture.md").read_text()
    assert LO.layouts_markdown() in page, "regenerate with `python -m cdprkit.layouts`"
