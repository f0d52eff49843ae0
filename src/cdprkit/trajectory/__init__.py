"""Reference trajectories: paths, via points and time scaling, head-neck rehab mapping."""

from .paths import ConstantPose, PlacedPath, PointToPoint, SplinePath, Trajectory
from .spec import SHAPES, TrajectorySpec, build_trajectory, check_bounds, parse_trajectory_spec

__all__ = ["SHAPES", "ConstantPose", "PlacedPath", "PointToPoint", "SplinePath", "Trajectory",
           "TrajectorySpec", "build_trajectory", "check_bounds", "parse_trajectory_spec"]
