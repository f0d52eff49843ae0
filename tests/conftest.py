"""Shared fixtures: small robots built in code (independent of the library files).

``make_robot`` is a fixture returning a builder, so tests can vary a parameter (pulley radius,
attachments) and compile again. Other test modules may append fixtures below.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest

from cdprkit.model import Robot, RobotSpec, compile_robot

CABLE_DEFAULTS = {"drum_radius": 0.02, "gear_ratio": 2.0, "encoder_ticks": 4096,
                  "t_min": 1.0, "t_max": 100.0}

# IPAnema-1-like 8-cable frame (ROBOTS.md), corner order (-,+), (+,+), (+,-), (-,-)
_CORNERS = [(-1, 1), (1, 1), (1, -1), (-1, -1)]
IPANEMA_ANCHORS = [[2.0 * sx, 1.5 * sy, z] for z in (2.0, 0.0) for sx, sy in _CORNERS]
IPANEMA_ATTACH = [[0.06 * sx, 0.06 * sy, 0.0] for _ in (0, 1) for sx, sy in _CORNERS]


def build_robot(name: str, motion: str, anchors: Sequence[Sequence[float]],
                attachments: Sequence[Sequence[float]],
                pulleys: Sequence[dict[str, Any] | None] | None = None,
                workspace: tuple[Sequence[float], Sequence[float]] | None = None,
                home: Sequence[float] | None = None, **cable: Any) -> Robot:
    """Compile a robot from plain lists (SI units)."""
    cables = []
    for i, (a, b) in enumerate(zip(anchors, attachments, strict=True)):
        c: dict[str, Any] = {"anchor": list(a), "attachment": list(b), **CABLE_DEFAULTS, **cable}
        if pulleys is not None and pulleys[i] is not None:
            c["pulley"] = pulleys[i]
        cables.append(c)
    data: dict[str, Any] = {
        "name": name, "motion": motion, "metadata": {"source": "test fixture"},
        "platform": {"mass": 1.0, "inertia": np.diag([0.1, 0.1, 0.1]).tolist()},
        "cables": cables,
    }
    if workspace is not None:
        data["workspace"] = {"lower": list(workspace[0]), "upper": list(workspace[1])}
    if home is not None:
        data["home_pose"] = list(home)
    return compile_robot(RobotSpec.model_validate(data))


def planar_pulleys(radius: float, half: float) -> list[dict[str, Any]]:
    """Pulleys at the 4 corners (+-half, +-half) of a square planar frame.

    The cable reaches each corner along the frame edge (axis in the plane, towards the
    corner) and the reference direction is the other edge, pointing into the frame.
    """
    out = []
    for sx, sy in [(-1, -1), (1, -1), (1, 1), (-1, 1)]:
        out.append({"radius": radius, "axis": [float(sx), 0.0, 0.0],
                    "reference": [0.0, float(-sy), 0.0]})
    return out


def spatial_pulleys(radius: float) -> list[dict[str, Any]]:
    """Pulleys on the IPAnema-like frame: swivel axis vertical towards the platform layer."""
    out = []
    for k, (x, y, z) in enumerate(IPANEMA_ANCHORS):
        axis = [0.0, 0.0, -1.0] if z > 1.0 else [0.0, 0.0, 1.0]
        ref = [-x, -y, 0.0]
        out.append({"radius": radius, "axis": axis, "reference": ref})
        del k
    return out


PLANAR_ANCHORS = [[-0.5, -0.5], [0.5, -0.5], [0.5, 0.5], [-0.5, 0.5]]
PLANAR_ATTACH_RIGID = [[-0.05, -0.03], [0.05, -0.03], [0.05, 0.03], [-0.05, 0.03]]
SPATIAL_WS = ([-1.0, -0.8, 0.5, -0.3, -0.3, -0.3], [1.0, 0.8, 1.5, 0.3, 0.3, 0.3])


def zoo() -> dict[str, Robot]:
    """One robot per motion type and exit model."""
    return {
        "planar_point": build_robot("t_planar_point", "planar_point", PLANAR_ANCHORS,
                                    [[0.0, 0.0]] * 4,
                                    workspace=([-0.35, -0.35], [0.35, 0.35])),
        "planar_rigid": build_robot("t_planar_rigid", "planar_rigid", PLANAR_ANCHORS,
                                    PLANAR_ATTACH_RIGID,
                                    workspace=([-0.3, -0.3, -0.5], [0.3, 0.3, 0.5])),
        "planar_rigid_pulley": build_robot(
            "t_planar_rigid_pulley", "planar_rigid", PLANAR_ANCHORS, PLANAR_ATTACH_RIGID,
            pulleys=planar_pulleys(0.02, 0.5),
            workspace=([-0.3, -0.3, -0.5], [0.3, 0.3, 0.5])),
        "spatial_point": build_robot("t_spatial_point", "spatial_point", IPANEMA_ANCHORS[:4],
                                     [[0.0, 0.0, 0.0]] * 4,
                                     workspace=([-1.0, -0.8, 0.3], [1.0, 0.8, 1.5]),
                                     home=[0.0, 0.0, 1.0]),
        "spatial_rigid": build_robot("t_spatial_rigid", "spatial_rigid", IPANEMA_ANCHORS,
                                     IPANEMA_ATTACH, workspace=SPATIAL_WS,
                                     home=[0, 0, 1.0, 0, 0, 0]),
        "spatial_rigid_pulley": build_robot(
            "t_spatial_rigid_pulley", "spatial_rigid", IPANEMA_ANCHORS, IPANEMA_ATTACH,
            pulleys=spatial_pulleys(0.05), workspace=SPATIAL_WS, home=[0, 0, 1.0, 0, 0, 0]),
    }


_ZOO: dict[str, Robot] = {}


@pytest.fixture(scope="session")
def robots() -> dict[str, Robot]:
    """Dict of test robots keyed by kind (see :func:`zoo`)."""
    if not _ZOO:
        _ZOO.update(zoo())
    return _ZOO


@pytest.fixture(scope="session")
def make_robot() -> Callable[..., Robot]:
    """The :func:`build_robot` builder."""
    return build_robot


def random_poses(robot: Robot, n: int, seed: int = 0, shrink: float = 0.8) -> np.ndarray:
    """``n`` poses uniformly inside the central ``shrink`` fraction of the robot's bounds."""
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(robot.lower), np.asarray(robot.upper)
    mid, half = 0.5 * (lo + hi), 0.5 * (hi - lo) * shrink
    return mid + half * rng.uniform(-1.0, 1.0, size=(n, robot.n_dof))


# ------------------------------------------------------------------ CLI helpers
def run_json(capsys, *args: str) -> dict:
    """Run ``cdpr ARGS --json``; assert exit 0 and return the one JSON object it printed."""
    import json

    from cdprkit.cli import main

    code = main([*args, "--json"])
    out = capsys.readouterr().out
    assert code == 0, out
    return json.loads(out)


def run_error(capsys, *args: str) -> str:
    """Run ``cdpr ARGS`` expecting a user error: exit 2, no traceback; returns the message."""
    from cdprkit.cli import main

    code = main(list(args))
    captured = capsys.readouterr()
    assert code == 2, captured
    assert "Traceback" not in captured.err + captured.out
    return " ".join((captured.err + captured.out).split())


def wide_planar4_file(folder, name: str = "t_wide"):
    """planar4 with bounds +-0.4 m (wide enough to put an attachment on its anchor), written
    to ``folder/<name>.yaml``; returns ``(path, robot)``."""
    import yaml

    from cdprkit.model import load_robot

    d = load_robot("planar4").spec.model_dump(mode="json")
    d["name"] = name
    d["workspace"] = {"lower": [-0.4, -0.4], "upper": [0.4, 0.4]}
    path = folder / f"{name}.yaml"
    path.write_text(yaml.safe_dump(d))
    return path, load_robot(str(path))
