"""Gain tuning and robustness sweeps over batched closed-loop rollouts.

``tune(scenarios, params, objective, ...)`` searches dotted scenario paths
(``controller.kp=100:900``) with PSO, GA, DE (pymoo) or CMA-ES (cma) on an objective over
run metrics (``rmse + 0.01 * effort``), with constraints from the run events
(``min_tension >= t_min``, ``no_slack``); ``sweep(scenario, vary, samples, ...)`` draws model
errors, noise and disturbances and reports statistics, quantiles and a failure rate. Both
evaluate whole populations as one :func:`cdprkit.sim.simulate_batch` per scenario, on this
machine or on a Dask cluster (``scheduler="tcp://HOST:PORT"`` or ``cluster="local:N"``).
See ``docs/tuning.md``.
"""

from .algorithms import ALGORITHMS, MIN_POPULATION
from .backends import DaskBackend, LocalBackend, make_backend
from .evaluate import Cancelled, Evaluator, Setup, make_setup, read_trajectories
from .expressions import metric_names, parse_constraint, parse_expression
from .params import ParamSpec, VarySpec, parse_param, parse_vary, tunable_fields
from .sweep import SweepInterrupted, SweepResult, sweep
from .tune import TuneInterrupted, TuneResult, load_checkpoint, resume, tune

__all__ = ["ALGORITHMS", "MIN_POPULATION", "Cancelled", "DaskBackend", "Evaluator", "LocalBackend",
           "ParamSpec", "Setup", "SweepInterrupted", "SweepResult", "TuneInterrupted",
           "TuneResult", "VarySpec", "load_checkpoint", "make_backend", "make_setup",
           "metric_names", "parse_constraint", "parse_expression", "parse_param",
           "parse_vary", "read_trajectories", "resume", "sweep", "tunable_fields", "tune"]
