"""Bad robot files are refused with a ConfigError naming the file and the field path."""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import numpy as np
import pytest
import yaml

from cdprkit.errors import ConfigError, UnknownNameError
from cdprkit.model import RobotSpec
from cdprkit.model.loading import load_robot, load_spec


def _cable(anchor: list[float], attachment: list[float]) -> dict[str, Any]:
    return {"anchor": anchor, "attachment": attachment, "drum_radius": 0.02,
            "t_min": 1.0, "t_max": 100.0}


BASE: dict[str, Any] = {
    "schema_version": 1,
    "name": "square",
    "motion": "planar_point",
    "metadata": {"source": "unit test", "assumptions": ["made up"]},
    "gravity": [0.0, 0.0, -9.81],
    "platform": {"mass": 1.0},
    "cables": [_cable([-1.0, -1.0], [0.0, 0.0]), _cable([1.0, -1.0], [0.0, 0.0]),
               _cable([1.0, 1.0], [0.0, 0.0]), _cable([-1.0, 1.0], [0.0, 0.0])],
    "workspace": {"lower": [-0.5, -0.5], "upper": [0.5, 0.5]},
    "home_pose": [0.0, 0.0],
}

SPATIAL: dict[str, Any] = {
    **copy.deepcopy(BASE),
    "name": "cube",
    "motion": "spatial_rigid",
    "platform": {"mass": 2.0, "inertia": [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.1]]},
    "cables": [_cable([sx, sy, sz], [0.1 * sx, 0.1 * sy, 0.1 * sz])
               for sz in (1.0, -1.0) for sx, sy in ((-1, -1), (1, -1), (1, 1), (-1, 1))],
    "workspace": None,
    "home_pose": None,
}


def _write(tmp_path: Path, data: Any, name: str = "robot.yaml") -> Path:
    path = tmp_path / name
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _refused(tmp_path: Path, data: Any, *fragments: str) -> str:
    path = _write(tmp_path, data)
    with pytest.raises(ConfigError) as err:
        load_robot(path)
    msg = str(err.value)
    assert str(path) in msg
    for f in fragments:
        assert f in msg, f"{f!r} not in {msg!r}"
    return msg


def _variant(base: dict[str, Any] | None = None) -> dict[str, Any]:
    return copy.deepcopy(BASE if base is None else base)


def test_valid_files_load(tmp_path):
    robot = load_robot(_write(tmp_path, BASE))
    assert robot.n_cables == 4 and robot.n_dof == 2
    spatial = load_robot(_write(tmp_path, SPATIAL, "cube.yaml"))
    assert spatial.n_dof == 6
    assert np.allclose(spatial.lower[:3], -1.0) and np.allclose(spatial.upper[:3], 1.0)
    assert np.allclose(spatial.home_pose, 0.0)


def test_cable_defaults_and_motion_alias(tmp_path):
    d = _variant()
    d["motion"] = "2T"
    d["cable_defaults"] = {"drum_radius": 0.03, "t_max": 50.0}
    for c in d["cables"]:
        del c["drum_radius"], c["t_max"]
    d["cables"][2]["t_max"] = 70.0
    robot = load_robot(_write(tmp_path, d))
    assert np.allclose(robot.drum_radius, 0.03)
    assert np.allclose(robot.t_max, [50.0, 50.0, 70.0, 50.0])


def test_unknown_field(tmp_path):
    d = _variant()
    d["cables"][1]["colour"] = "red"
    _refused(tmp_path, d, "cables[1].colour", "unknown field")


def test_unknown_top_level_field(tmp_path):
    d = _variant()
    d["speed"] = 3
    _refused(tmp_path, d, "speed", "unknown field")


def test_wrong_type(tmp_path):
    d = _variant()
    d["platform"]["mass"] = "heavy"
    _refused(tmp_path, d, "platform.mass", "heavy")


def test_wrong_type_in_a_list(tmp_path):
    d = _variant()
    d["cables"][3]["anchor"] = [1.0, "up"]
    _refused(tmp_path, d, "cables[3].anchor[1]")


def test_missing_value(tmp_path):
    d = _variant()
    del d["cables"][0]["drum_radius"]
    _refused(tmp_path, d, "cables[0].drum_radius", "missing")


def test_missing_top_level_value(tmp_path):
    d = _variant()
    del d["platform"]
    _refused(tmp_path, d, "platform", "missing")


def test_coincident_anchors(tmp_path):
    d = _variant()
    d["cables"][2]["anchor"] = [-1.0, -1.0]
    _refused(tmp_path, d, "cables[2].anchor", "coincident")


@pytest.mark.parametrize("mass", [0.0, -1.0])
def test_mass_not_positive(tmp_path, mass):
    d = _variant()
    d["platform"]["mass"] = mass
    _refused(tmp_path, d, "platform.mass")


@pytest.mark.parametrize(("t_min", "t_max"), [(10.0, 5.0), (5.0, 5.0)])
def test_t_min_not_below_t_max(tmp_path, t_min, t_max):
    d = _variant()
    d["cables"][1]["t_min"] = t_min
    d["cables"][1]["t_max"] = t_max
    _refused(tmp_path, d, "cables[1].t_min", "t_max")


def test_t_min_not_positive(tmp_path):
    d = _variant()
    d["cables"][0]["t_min"] = 0.0
    _refused(tmp_path, d, "cables[0].t_min")


@pytest.mark.parametrize("radius", [0.0, -0.01])
def test_drum_radius_not_positive(tmp_path, radius):
    d = _variant()
    d["cables"][2]["drum_radius"] = radius
    _refused(tmp_path, d, "cables[2].drum_radius")


def test_pulley_radius_not_positive(tmp_path):
    d = _variant()
    d["cables"][0]["pulley"] = {"radius": -0.01, "axis": [1, 0, 0], "reference": [0, 1, 0]}
    _refused(tmp_path, d, "cables[0].pulley.radius")


def test_pulley_reference_parallel_to_axis(tmp_path):
    d = _variant()
    d["cables"][0]["pulley"] = {"radius": 0.01, "axis": [1, 0, 0], "reference": [2, 0, 0]}
    _refused(tmp_path, d, "cables[0].pulley.reference", "parallel")


def test_planar_robot_with_z(tmp_path):
    d = _variant()
    d["cables"][1]["anchor"] = [1.0, -1.0, 0.2]
    _refused(tmp_path, d, "cables[1].anchor", "z = 0")


def test_planar_robot_with_z_zero_is_accepted(tmp_path):
    d = _variant()
    d["cables"][1]["anchor"] = [1.0, -1.0, 0.0]
    assert load_robot(_write(tmp_path, d)).n_cables == 4


def test_spatial_robot_needs_three_coordinates(tmp_path):
    d = _variant(SPATIAL)
    d["cables"][4]["attachment"] = [0.1, 0.1]
    _refused(tmp_path, d, "cables[4].attachment", "3 coordinates")


@pytest.mark.parametrize("version", [0, 2])
def test_bad_schema_version(tmp_path, version):
    d = _variant()
    d["schema_version"] = version
    _refused(tmp_path, d, "schema_version", "not supported")


def test_wrong_number_of_workspace_bounds(tmp_path):
    d = _variant()
    d["workspace"] = {"lower": [-0.5, -0.5, -0.5], "upper": [0.5, 0.5, 0.5]}
    _refused(tmp_path, d, "workspace.lower", "2 values")


def test_workspace_lower_and_upper_differ_in_length(tmp_path):
    d = _variant()
    d["workspace"] = {"lower": [-0.5, -0.5], "upper": [0.5]}
    _refused(tmp_path, d, "workspace.upper", "same length")


def test_workspace_lower_not_below_upper(tmp_path):
    d = _variant()
    d["workspace"] = {"lower": [-0.5, 0.6], "upper": [0.5, 0.5]}
    _refused(tmp_path, d, "workspace.lower[1]")


def test_home_pose_wrong_length(tmp_path):
    d = _variant()
    d["home_pose"] = [0.0, 0.0, 0.0]
    _refused(tmp_path, d, "home_pose", "2 values")


def test_home_pose_outside_bounds(tmp_path):
    d = _variant()
    d["home_pose"] = [0.9, 0.0]
    _refused(tmp_path, d, "home_pose[0]", "outside")


def test_flat_anchor_box_needs_explicit_bounds(tmp_path):
    d = _variant(SPATIAL)
    d["motion"] = "spatial_point"
    d["cables"] = d["cables"][:4]
    _refused(tmp_path, d, "workspace", "flat")


def test_duplicate_cable_names(tmp_path):
    d = _variant()
    d["cables"][0]["name"] = "a"
    d["cables"][1]["name"] = "a"
    _refused(tmp_path, d, "cables[1].name", "unique")


def test_rigid_platform_needs_positive_definite_inertia(tmp_path):
    d = _variant(SPATIAL)
    d["platform"]["inertia"] = [[0.1, 0, 0], [0, 0.1, 0], [0, 0, 0.0]]
    _refused(tmp_path, d, "platform.inertia", "positive definite")


def test_missing_source(tmp_path):
    d = _variant()
    d["metadata"] = {"source": ""}
    _refused(tmp_path, d, "metadata.source")


def test_not_yaml(tmp_path):
    _refused(tmp_path, "name: [unclosed\n", "not valid YAML")


def test_not_a_mapping(tmp_path):
    _refused(tmp_path, "- 1\n- 2\n", "mapping")


def test_missing_file(tmp_path):
    path = tmp_path / "nope.yaml"
    with pytest.raises(ConfigError, match="not found"):
        load_spec(path)


def test_several_problems_are_all_reported(tmp_path):
    d = _variant()
    d["platform"]["mass"] = -1.0
    d["cables"][3]["drum_radius"] = 0.0
    msg = _refused(tmp_path, d, "platform.mass", "cables[3].drum_radius")
    assert len(msg.splitlines()) >= 2


def test_unknown_library_name():
    with pytest.raises(UnknownNameError, match="known robots") as err:
        load_spec("not_a_robot")
    assert "planar4" in str(err.value)


def test_spec_in_code_raises_value_error():
    d = _variant()
    d["cables"][1]["t_min"] = 200.0
    with pytest.raises(ValueError, match="t_min"):
        RobotSpec.model_validate(d)
