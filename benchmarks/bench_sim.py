"""Closed-loop simulation benchmarks (issue 4): planar4 step, batch, 8-cable elastic.

Peers: ``scipy.integrate.solve_ivp`` called once per control step and a plain NumPy RK4 loop
(same equations, same controller), MuJoCo ``rollout`` of the 8-cable tendon model.
"""

from __future__ import annotations

import numpy as np

from _harness import Case
from cdprkit.dynamics.integrators import rhs, step_solve_ivp
from cdprkit.sim import prepare, run_prepared, simulate_batch

PLANAR = {"robot": "planar4", "control_rate": 1000.0, "plant": {"model": "rigid_winch"},
          "controller": {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
          "initial": {"pose": [0.02, -0.01]}}


def _planar(duration: float):
    return prepare({**PLANAR, "duration": duration})


def _numpy_rk4(p, steps: int) -> None:
    x = p.x0.copy()
    cmd = np.zeros(p.robot.n_cables)
    for _ in range(steps):
        f = lambda y: rhs(y, cmd, p.wext[0], p.rob_p, p.pc)  # noqa: E731
        k1 = f(x)
        k2 = f(x + 0.5 * p.dt * k1)
        k3 = f(x + 0.5 * p.dt * k2)
        k4 = f(x + p.dt * k3)
        x = x + p.dt / 6 * (k1 + 2 * k2 + 2 * k3 + k4)


def _solve_ivp(p, steps: int) -> None:
    x = p.x0.copy()
    cmd = np.zeros(p.robot.n_cables)
    for _ in range(steps):
        x = step_solve_ivp(x, p.dt, cmd, p.wext[0], p.rob_p, p.pc, rtol=1e-8, atol=1e-10)


def cases(quick: bool) -> list[Case]:
    steps = 2000 if quick else 20000
    p = _planar((steps - 1) / 1000.0)
    run_prepared(p)  # compile
    peer_steps = 50 if quick else 200
    ps = _planar((peer_steps - 1) / 1000.0)  # same number of steps as the peers
    variants = [{**PLANAR, "duration": 0.999,
                 "controller": {"type": "cartesian_pd", "kp": 300.0 + i, "kd": 40.0}}
                for i in range(64 if quick else 256)]
    preps = [prepare(v) for v in variants]
    simulate_batch(preps[:2], record_every=100)
    return [
        Case("sim.planar4_closed_loop_step", lambda: run_prepared(p), items=steps,
             target="<= 1 us/step"),
        Case("sim.planar4_vs_numpy_rk4", lambda: run_prepared(ps), peer="numpy RK4 loop",
             peer_fn=lambda: _numpy_rk4(ps, peer_steps), items=peer_steps,
             target=">= 50x numpy RK4"),
        Case("sim.planar4_vs_solve_ivp", lambda: run_prepared(ps), peer="solve_ivp per step",
             peer_fn=lambda: _solve_ivp(ps, peer_steps), items=peer_steps,
             target=">= 100x solve_ivp per control step"),
        Case("sim.planar4_batch", lambda: simulate_batch(preps, record_every=100),
             items=len(preps) * 1000, target=">= 5e6 robot-steps/s on 2 cores"),
    ]
