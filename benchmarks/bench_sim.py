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


ELASTIC = {"robot": "ipanema1", "control_rate": 1000.0,
           "plant": {"model": "elastic", "substeps": "auto"},
           "controller": {"type": "feedforward"}, "initial": {"pose": [0.02, -0.01, 1.0, 0, 0, 0]}}


def _mjcf_elastic(p) -> str:
    """The MuJoCo twin of an 8-cable elastic robot: a free rigid body, spatial tendons between
    anchor and attachment sites with a pull-only spring (``springlength="0 L0"``: no force
    below the unstretched length, stiffness ``EA / L0``) and a pull-only motor per tendon;
    winches locked (fixed ``L0``), RK4 at the plant step."""
    r = p.robot
    m = r.n_cables
    n = r.n_dof
    h = p.dt / p.nsub
    geom = r.geom
    L0 = r.home_lengths + r.drum_radius * p.x0[2 * n:2 * n + m]
    sites = "".join(f'<site name="a{i}" pos="{a[0]} {a[1]} {a[2]}"/>'
                    for i, a in enumerate(geom[:, 0:3]))
    bsites = "".join(f'<site name="b{i}" pos="{b[0]} {b[1]} {b[2]}"/>'
                     for i, b in enumerate(geom[:, 3:6]))
    tendons = "".join(
        f'<spatial name="t{i}" stiffness="{r.stiffness_EA[i] / L0[i]}" '
        f'springlength="0 {L0[i]}" damping="{r.cable_damping[i] / L0[i]}">'
        f'<site site="a{i}"/><site site="b{i}"/></spatial>' for i in range(m))
    acts = "".join(f'<motor tendon="t{i}" gear="-1" ctrllimited="true" ctrlrange="0 1e4"/>'
                   for i in range(m))
    g = r.gravity
    inert = np.diag(r.inertia)
    q0 = p.x0[:3]
    return f"""<mujoco><option timestep="{h}" integrator="RK4" gravity="{g[0]} {g[1]} {g[2]}"/>
    <worldbody>{sites}
      <body name="p" pos="{q0[0]} {q0[1]} {q0[2]}"><freejoint/>
        <inertial pos="{r.com[0]} {r.com[1]} {r.com[2]}" mass="{r.mass}"
                  diaginertia="{inert[0]} {inert[1]} {inert[2]}"/>{bsites}
      </body></worldbody>
    <tendon>{tendons}</tendon><actuator>{acts}</actuator></mujoco>"""


def _mujoco_rollout(p, steps: int):
    """``mujoco.rollout`` of the tendon twin for ``steps`` control periods (``nsub`` plant
    steps each); returns a zero-argument callable, or None without mujoco."""
    try:
        import mujoco
        from mujoco import rollout
    except ImportError:
        return None
    model = mujoco.MjModel.from_xml_string(_mjcf_elastic(p))
    data = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    x0 = np.zeros(mujoco.mj_stateSize(model, spec))
    mujoco.mj_getState(model, data, x0, spec)
    ctrl = np.zeros((1, steps * p.nsub, model.nu))
    state = np.zeros((1, steps * p.nsub, x0.shape[0]))
    sens = np.zeros((1, steps * p.nsub, model.nsensordata))
    return lambda: rollout.rollout(model, data, x0[None], ctrl, state=state, sensordata=sens)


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
    el_steps = 200 if quick else 2000
    pe = prepare({**ELASTIC, "duration": (el_steps - 1) / 1000.0})
    run_prepared(pe)
    mj = _mujoco_rollout(pe, el_steps)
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
        Case(f"sim.ipanema1_elastic_step_{pe.nsub}sub", lambda: run_prepared(pe),
             peer="mujoco.rollout tendon twin" if mj is not None else "",
             peer_fn=mj, items=el_steps, target="<= 5 us/step (8 cables, 6 DOF, elastic)"),
    ]
