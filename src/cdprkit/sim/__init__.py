"""Closed-loop simulation: scenarios, the compiled loop, batches, run results."""

from .loop import Prepared, prepare, run_prepared, simulate, simulate_batch
from .run import Run, column_names
from .scenario import Scenario, load_scenario, parse_overrides, scenario_from_dict, set_dotted

__all__ = ["Prepared", "Run", "Scenario", "column_names", "load_scenario", "parse_overrides",
           "prepare", "run_prepared", "scenario_from_dict", "set_dotted", "simulate",
           "simulate_batch"]
