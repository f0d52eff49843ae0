"""The emulated plant evaluates a whole catch-up's profile setpoints in one call (one call per
1 ms step cost more than the step and let a loaded machine fall behind real time); the numbers
are those of the step-by-step evaluation."""

from __future__ import annotations

import numpy as np

from cdprkit.hardware.emulator.plant import DT, PlantSim, Profile


def _profiles() -> list[Profile]:
    out = [Profile(0.1 * i) for i in range(4)]
    for i, p in enumerate(out):
        p.retarget(0.0, 1.0 + 0.5 * i, 0.3 + 0.1 * i, 2.0)
    return out


def test_a_profile_at_an_array_of_times_equals_it_time_by_time() -> None:
    times = np.add.accumulate(np.concatenate(([0.0], np.full(12000, DT))))[1:]
    for p in _profiles():
        assert p.T > 1.0
        np.testing.assert_array_equal(p.at(times), [p.at(float(t)) for t in times])
        assert p.at(p.t0 + p.T + 1.0) == p.goal and isinstance(p.at(0.5), float)
    still = Profile(0.3)
    assert still.at(2.0) == 0.3
    np.testing.assert_array_equal(still.at(np.array([0.0, 1.0])), [0.3, 0.3])


def test_the_catch_up_equals_the_step_by_step_advance() -> None:
    profiles = _profiles()

    def setpoints(t: np.ndarray) -> np.ndarray:
        return np.column_stack([p.at(t) for p in profiles])

    whole, steps = PlantSim("rehab1r2t"), PlantSim("rehab1r2t")
    for plant in (whole, steps):
        plant.set_command_kind("motor_angle")
    whole.advance(0.5, setpoints)
    for _ in range(500):  # one step at a time: the setpoint of each step alone
        steps.advance(steps.t + DT * 1.0000001, setpoints)
    assert whole.t == steps.t
    np.testing.assert_array_equal(whole.x, steps.x)
    assert np.max(np.abs(whole.motor_angles)) > 0.01  # it moved
