"""One exception hierarchy for cdprkit.

Every user mistake (bad config, wrong shape, unknown name) raises a subclass of
:class:`CdprError` whose message says what was wrong and what was expected. The CLI
prints that message without a traceback and exits with a non-zero code. Numerical
outcomes inside a computation (FK that did not converge, infeasible tensions) are
reported in result objects instead, not raised.
"""

from __future__ import annotations


class CdprError(Exception):
    """Base class of every error cdprkit raises on purpose."""


class ConfigError(CdprError, ValueError):
    """A robot or scenario file (or the spec built in code) is invalid."""


class UnknownNameError(CdprError, KeyError):
    """A name (robot, controller, method, study) is not known; the message lists the known ones."""

    def __str__(self) -> str:  # KeyError would quote the message
        return str(self.args[0]) if self.args else ""


class InputError(CdprError, ValueError):
    """An argument has the wrong shape, a non-finite value or lies outside its allowed range."""


class PoseError(InputError):
    """A pose has the wrong number of values, non-finite values, or lies outside the bounds."""


class KinematicsError(CdprError):
    """A kinematic computation is impossible for the given input (e.g. a singular pose)."""


class InfeasibleTensionError(CdprError):
    """Raised only where a caller explicitly asks for an exception instead of a status."""


class SimulationError(CdprError):
    """A simulation could not start (bad scenario, unstable step size...)."""


class HardwareError(CdprError):
    """A hardware bus or device failed or answered unexpectedly."""
