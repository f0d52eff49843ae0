"""Controllers: typed config -> parameters + explicit state + compiled step (see base.py)."""

from .base import (
    CommandKind,
    Controller,
    ControllerConfig,
    build_controller,
    controller_class,
    expand_gain,
    known_controllers,
    meas_offsets,
    meas_size,
    pack_robot,
    ref_size,
    register_controller,
    validate_controller_config,
)

__all__ = ["CommandKind", "Controller", "ControllerConfig", "build_controller",
           "controller_class", "expand_gain", "known_controllers", "meas_offsets", "meas_size",
           "pack_robot", "ref_size", "register_controller", "validate_controller_config"]
