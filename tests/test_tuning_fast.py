"""The cheap parts of a tuning generation (issue 16): ``with_params`` through the plain gains
and the batched metric kernel, each equal to the full computation it replaces."""

from __future__ import annotations

import numpy as np
import pytest

from cdprkit.control.base import build_controller
from cdprkit.errors import ConfigError
from cdprkit.sim import prepare

BASE = {"name": "p4", "robot": "planar4", "duration": 0.05, "control_rate": 1000.0,
        "plant": {"model": "rigid_winch"},
        "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0}}
CONTROLLERS = [
    {"type": "cartesian_pid", "kp": 400.0, "ki": 1000.0, "kd": 40.0},
    {"type": "cartesian_pid", "kp": 400.0, "ki": 0.0, "kd": 0.0, "tracking_time": 0.2,
     "anti_windup": "back_calculation"},
    {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
    {"type": "computed_torque", "kp": 400.0, "kd": 40.0},
    {"type": "smc"},
]


def _same(q, ref) -> None:
    np.testing.assert_array_equal(q.params, ref.params)
    np.testing.assert_array_equal(q.cstate0, ref.cstate0)
    assert q.controller.config == ref.controller.config
    assert q.scenario.controller == ref.controller.config.model_dump()
    assert q.controller.param_names == ref.controller.param_names
    assert (q.controller.n_state, q.controller.workspace_size, q.controller.aux_names) == (
        ref.controller.n_state, ref.controller.workspace_size, ref.controller.aux_names)


@pytest.mark.parametrize("ctrl", CONTROLLERS, ids=lambda c: c["type"])
def test_plain_gains_equal_the_rebuilt_controller(ctrl):
    p = prepare({**BASE, "controller": ctrl})
    gains = type(p.controller).plain_gains
    assert gains  # the fast path is declared for this controller
    rng = np.random.default_rng(len(gains))
    n = p.robot.n_dof
    for trial in range(6):
        f = gains[trial % len(gains)]
        axis = p.robot.dof_names[trial % n]
        value = float(rng.uniform(0.0, 900.0))
        cur = p.controller.config.model_dump()[f]
        vec = list(cur) if isinstance(cur, list) else [float(cur)] * n
        vec[trial % n] = value
        # a whole gain, one entry of it, and an integer all take the fast path
        for change, field_value in (({f"controller.{f}": value}, value),
                                    ({f"controller.{f}_{axis}": value}, vec),
                                    ({f"controller.{f}": int(value)}, float(int(value)))):
            fast = p.controller.with_gains({f: field_value})
            assert fast is not None and fast.params is not p.controller.params
            q = p.with_params(change)
            ref = prepare({**BASE, "controller": {**ctrl, f: field_value}})
            _same(q, ref)
            assert q.refs is p.refs  # the preparation is shared
        assert p.controller.config.model_dump()[f] == cur  # the original is untouched


def test_fast_path_refuses_what_the_config_refuses():
    p = prepare({**BASE, "controller": CONTROLLERS[0]})
    with pytest.raises(ConfigError, match=r"'kp'.*>= 0"):
        p.with_params(kp=-1.0)
    with pytest.raises(ConfigError, match=r"'kd'.*finite"):
        p.with_params(kd=float("nan"))
    with pytest.raises(ConfigError, match=r"'kp'.*list of 2"):
        p.with_params(kp=[1.0, 2.0, 3.0])
    with pytest.raises(ConfigError, match="kp"):
        p.with_params(kp="fast")  # not a number: the full validation names it
    # a field outside the plain gains (a limit, a flag) is rebuilt, derived entries included
    assert p.controller.with_gains({"i_limit": 3.0}) is None
    q = p.with_params({"controller.i_limit": 3.0, "controller.kp": 700.0})
    _same(q, prepare({**BASE, "controller": {**CONTROLLERS[0], "i_limit": 3.0, "kp": 700.0}}))
    # the derived tracking time follows the changed gains
    c = p.controller.with_gains({"ki": 90.0})  # Tt = sqrt(Ti Td) = sqrt(kd / ki)
    ref = build_controller({**CONTROLLERS[0], "ki": 90.0}, p.robot)
    np.testing.assert_array_equal(c.params, ref.params)
    assert c.param("tracking_time_x") != p.controller.param("tracking_time_x")
