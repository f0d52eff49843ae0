"""Dynamics: plant models (platform + winches [+ elastic cables]) and integrators."""

from .integrators import METHODS, rhs, step_fixed, step_solve_ivp
from .plants import (
    ActuatorConfig,
    PlantConfig,
    check_step,
    forward_dynamics,
    initial_state,
    largest_stable_step,
    plant_vector,
)

__all__ = ["METHODS", "ActuatorConfig", "PlantConfig", "check_step", "forward_dynamics",
           "initial_state", "largest_stable_step", "plant_vector", "rhs", "step_fixed",
           "step_solve_ivp"]
