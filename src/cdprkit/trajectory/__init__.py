"""Reference trajectories: paths, via points and time scaling, head-neck rehab mapping.

``build_trajectory(spec, robot)`` is the entry point; ``units`` holds the rpm / rev/min^2 /
Dynamixel profile-unit conversions.
"""

from . import units
from .paths import ConstantPose, PlacedPath, PointToPoint, SplinePath, Trajectory
from .rehab import RangeOfMotion, check_range_of_motion, rehab_exercise
from .spec import SHAPES, TrajectorySpec, build_trajectory, check_bounds, parse_trajectory_spec
from .timing import SEED_NUMBERS, ViaPointTrajectory, sample_via_points

__all__ = ["SEED_NUMBERS", "SHAPES", "ConstantPose", "PlacedPath", "PointToPoint",
           "RangeOfMotion", "SplinePath", "Trajectory", "TrajectorySpec", "ViaPointTrajectory",
           "build_trajectory", "check_bounds", "check_range_of_motion",
           "parse_trajectory_spec", "rehab_exercise", "sample_via_points", "units"]
