"""Closed-loop simulation benchmarks (issues 4, 11): planar4 step, batch, 8-cable elastic.

Peers: hand-written numba loops (``peers/sim_planar.py``: one RK4 closed loop and a
``prange`` batch, checked to agree with ours before timing) for ``simulate`` end to end and
``simulate_batch``; ``prepare`` on its own; the peak memory of a batch over its recorded
output; a plain NumPy RK4 loop on an independent NumPy implementation of the same model and
controller (:class:`NumpyPlanar`). ``scipy.integrate.solve_ivp`` per control step is an
accuracy reference (``tests/test_benchmarks_smoke.py`` checks our run against it), not a speed
peer. The MuJoCo case does NOT model the same system: MuJoCo's ``rollout`` integrates an
open-loop twin (a free body on pull-only spring tendons, winches locked, no controller),
while ours runs the closed loop (feed-forward controller, winch dynamics); its name says so
and its ratio compares the cost per step of two different models, nothing more.
"""

from __future__ import annotations

import numba
import numpy as np

from _harness import Case
from cdprkit.sim import prepare, run_prepared, simulate, simulate_batch
from peers.sim_planar import PlanarModel

PLANAR = {"robot": "planar4", "control_rate": 1000.0, "plant": {"model": "rigid_winch"},
          "controller": {"type": "cartesian_pd", "kp": 400.0, "kd": 40.0},
          "initial": {"pose": [0.02, -0.01]}}


def _planar(duration: float):
    return prepare({**PLANAR, "duration": duration})


class NumpyPlanar:
    """What one writes without cdprkit: a planar point robot on rigid cables with winch
    inertia and damping (seed 000 eqs. 8-14), and a Cartesian PD with inverse dynamics and
    the improved closed-form tension distribution, in plain NumPy (vectorised per step,
    written independently of cdprkit's kernels; checked against ``run_prepared`` in
    ``tests/test_benchmarks_smoke.py``). Tension commands, no sensor model."""

    def __init__(self, p) -> None:
        r = p.robot
        assert r.n_dof == 2 and p.controller.kind == 0 and not r.has_pulleys
        self.a = np.asarray(r.anchors, float)[:, :2]
        self.b = np.asarray(r.attachments, float)[:, :2]
        rd = np.asarray(r.drum_radius, float)
        self.dj = np.asarray(r.winch_inertia, float) / rd**2  # drum inertia at the cable
        self.dc = np.asarray(r.winch_damping, float) / rd**2
        self.mass = float(r.mass)
        self.mg = self.mass * np.asarray(r.gravity, float)[:2]
        self.tmin = np.asarray(r.t_min, float)
        self.tmax = np.asarray(r.t_max, float)
        gains = p.params  # [kp (2) | kd (2) | feed-forward weight]
        self.kp, self.kd, self.ff = gains[0:2], gains[2:4], gains[4]

    def cables(self, q):
        c = self.a - (q + self.b)
        L = np.sqrt((c * c).sum(axis=1))
        U = c / L[:, None]
        return L, U

    def rhs(self, x, cmd, wext):
        """``(M + W D_J W^T) a = W (t_cmd + D_J lvp + D_C l_dot) + w_ext + m g``."""
        q, v = x[:2], x[2:]
        L, U = self.cables(q)
        uv = U @ v
        lvp = (v @ v - uv * uv) / L
        A = self.mass * np.eye(2) + (U.T * self.dj) @ U
        f = U.T @ (cmd + self.dj * lvp - self.dc * uv) + wext + self.mg
        return np.concatenate([v, np.linalg.solve(A, f)])

    def icf(self, W, f):
        """Improved closed form: ``t = t_m + W^+ (f - W t_m)``, clamping the worst cable."""
        tm = 0.5 * (self.tmin + self.tmax)
        t = tm.copy()
        free = np.ones(t.shape[0], bool)
        fr = f.copy()
        for _ in range(t.shape[0] - W.shape[0] + 1):
            Wf = W[:, free]
            t[free] = tm[free] + Wf.T @ np.linalg.solve(Wf @ Wf.T, fr - Wf @ tm[free])
            viol = np.where(free, np.maximum(self.tmin - t, t - self.tmax), 0.0)
            i = int(np.argmax(viol))
            if viol[i] <= 0 or free.sum() <= W.shape[0]:
                break
            t[i] = self.tmin[i] if t[i] < self.tmin[i] else self.tmax[i]
            free[i] = False
            fr = fr - W[:, i] * t[i]
        return t

    def control(self, x, ref):
        q, qd = x[:2], x[2:]
        acc = self.ff * ref[4:6] + self.kp * (ref[0:2] - q) + self.kd * (ref[2:4] - qd)
        _L, U = self.cables(q)
        return self.icf(U.T, self.mass * acc - self.mg)

    def rk4(self, p, steps: int) -> np.ndarray:
        """States ``x_k`` (steps, 4): RK4, one step per control period, command held."""
        x = p.x0.copy()
        h = p.dt
        xs = np.empty((steps, x.shape[0]))
        for k in range(steps):
            xs[k] = x
            cmd = self.control(x, p.refs[k])
            w = p.wext[k]
            k1 = self.rhs(x, cmd, w)
            k2 = self.rhs(x + 0.5 * h * k1, cmd, w)
            k3 = self.rhs(x + 0.5 * h * k2, cmd, w)
            k4 = self.rhs(x + h * k3, cmd, w)
            x = x + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
        return xs

    def solve_ivp(self, p, steps: int) -> np.ndarray:
        """The same loop with ``scipy.integrate.solve_ivp`` (DOP853) per control period."""
        from scipy.integrate import solve_ivp

        x = p.x0.copy()
        xs = np.empty((steps, x.shape[0]))
        for k in range(steps):
            xs[k] = x
            cmd = self.control(x, p.refs[k])
            sol = solve_ivp(lambda _t, y, c, w: self.rhs(y, c, w), (0.0, p.dt), x,
                            method="DOP853", rtol=1e-8, atol=1e-10, args=(cmd, p.wext[k]))
            x = sol.y[:, -1]
        return xs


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


#: the end-to-end case: a 2 s circle, looped for the scenario's duration
CIRCLE = {**PLANAR, "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0},
          "trajectory_end": "loop"}


def _loop_peer(p):
    """The numba RK4 loop peer on ``p``'s inputs: a zero-argument callable returning its
    output array (K, 4 + m: state and commanded tensions per period), allocated per call as
    ``simulate`` allocates its record."""
    model = PlanarModel(p)
    return lambda: model.loop(p.x0, p.refs, p.wext, p.dt, np.empty((p.K, 4 + model.m)))


def _check_loop(run, rec) -> None:
    """The peer's states and commands equal ours (an independent implementation of the same
    model and controller: round-off only)."""
    ours = np.column_stack([run["x"], run["y"], run["v_x"], run["v_y"]])
    if np.abs(ours[-1] - ours[0]).max() < 1e-3:
        raise AssertionError("the compared run does not move")
    np.testing.assert_allclose(rec[:, :4], ours, rtol=0, atol=1e-10)
    np.testing.assert_allclose(rec[:, 4:], run.signals("cmd_"), rtol=1e-9, atol=1e-7)


def _batch_variants(count: int, duration: float) -> list[dict]:
    return [{**CIRCLE, "duration": duration, "record": ["x", "y", "v_x", "v_y", "cmd"],
             "controller": {"type": "cartesian_pd", "kp": 300.0 + i, "kd": 40.0 + 0.1 * i}}
            for i in range(count)]


def _dotted(gains: list[dict]) -> list[dict]:
    return [{f"controller.{k}": v for k, v in g.items()} for g in gains]


def _batch_peer(preps):
    """The numba ``prange`` batch peer on the variants' inputs (gains per variant): a
    zero-argument callable returning its record (N, K, 4 + m)."""
    p0 = preps[0]
    model = PlanarModel(p0)
    X0 = np.ascontiguousarray(np.stack([q.x0 for q in preps]))
    KP = np.ascontiguousarray(np.stack([q.params[0:2] for q in preps]))
    KD = np.ascontiguousarray(np.stack([q.params[2:4] for q in preps]))
    shape = (len(preps), p0.K, 4 + model.m)  # allocated per call, as simulate_batch does
    return lambda: model.batch(X0, p0.refs, p0.wext, p0.dt, KP, KD, np.empty(shape))


def _check_batch(runs, REC) -> None:
    for j, r in enumerate(runs):
        ours = np.column_stack([r["x"], r["y"], r["v_x"], r["v_y"]])
        np.testing.assert_allclose(REC[j, :, :4], ours, rtol=0, atol=1e-10)
        np.testing.assert_allclose(REC[j, :, 4:], r.signals("cmd_"), rtol=1e-9, atol=1e-7)


def _clear_prepare_caches() -> None:
    """Forget what ``prepare`` remembers between calls (the first preparation's cost)."""
    from cdprkit.dynamics import plants
    from cdprkit.model import packing
    from cdprkit.sim import loop

    loop._SHARED.clear()
    loop._ROBOTS.clear()
    loop._LIBRARY.clear()
    loop._columns.cache_clear()
    plants._LIMITS.clear()
    packing._PACKED.clear()


def batch_memory_ratio(count: int, duration: float, record_every: int = 1) -> float:
    """Peak memory (tracemalloc, every NumPy allocation) of ``simulate_batch`` of ``count``
    planar4 scenario dicts of ``duration`` s recording every column at ``record_every``,
    over the bytes of the recorded output (the runs' ``data``)."""
    import gc
    import tracemalloc

    variants = [{**CIRCLE, "duration": duration,
                 "controller": {"type": "cartesian_pd", "kp": 300.0 + i, "kd": 40.0}}
                for i in range(count)]
    gc.collect()
    tracemalloc.start()
    try:
        runs = simulate_batch(variants, record_every=record_every)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    out = sum(r.data.nbytes for r in runs)
    return peak / out


def cases(quick: bool) -> list[Case]:
    steps = 2000 if quick else 20000
    p = _planar((steps - 1) / 1000.0)
    run_prepared(p)  # compile
    peer_steps = 50 if quick else 200
    ps = _planar((peer_steps - 1) / 1000.0)  # same number of steps as the peers
    npy = NumpyPlanar(ps)
    variants = [{**PLANAR, "duration": 0.999,
                 "controller": {"type": "cartesian_pd", "kp": 300.0 + i, "kd": 40.0}}
                for i in range(64 if quick else 256)]
    preps = [prepare(v) for v in variants]
    simulate_batch(preps[:2], record_every=100)
    el_steps = 200 if quick else 2000
    pe = prepare({**ELASTIC, "duration": (el_steps - 1) / 1000.0})
    run_prepared(pe)
    mj = _mujoco_rollout(pe, el_steps)
    threads = numba.get_num_threads()
    # simulate end to end (scenario dict in, Run out) against the numba RK4 loop peer
    dur = 1.999 if quick else 9.999
    e2e = {**CIRCLE, "duration": dur}
    pe2e = prepare(e2e)
    loop_peer = _loop_peer(pe2e)
    # the batch: N variants differing in gains, against the numba prange peer
    nb, bdur = (64, 1.999) if quick else (256, 9.999)
    bvars = _batch_variants(nb, bdur)
    bpreps = [prepare(v) for v in bvars]
    batch_peer = _batch_peer(bpreps)
    base = bpreps[0]
    gains = [{"kp": 300.0 + i, "kd": 40.0 + 0.1 * i} for i in range(nb)]
    simulate_batch(bpreps[:2])  # compile
    mem_n, mem_dur = (64, 1.999) if quick else (256, 9.999)
    peer_cases = [
        Case("sim.planar4_simulate_vs_numba_loop", lambda: simulate(e2e),
             peer="numba RK4 loop (benchmarks/peers/sim_planar.py)", peer_fn=loop_peer,
             items=pe2e.K, target="ours <= 1.5x the peer's time (ratio >= 0.67)",
             check=lambda: _check_loop(simulate(e2e), loop_peer())),
        Case("sim.planar4_run_prepared_vs_numba_loop", lambda: run_prepared(pe2e),
             peer="numba RK4 loop (benchmarks/peers/sim_planar.py)", peer_fn=loop_peer,
             items=pe2e.K, target="ratio >= 0.67", api="kernel",
             check=lambda: _check_loop(run_prepared(pe2e), loop_peer())),
        Case(f"sim.planar4_batch{nb}_dicts_vs_numba_prange",
             lambda: simulate_batch(bvars), peer="numba prange batch (peers/sim_planar.py)",
             peer_fn=batch_peer, items=nb * base.K, target="ratio >= 1.0",
             threads=threads, peer_threads=threads,
             check=lambda: _check_batch(simulate_batch(bvars), batch_peer())),
        Case(f"sim.planar4_batch{nb}_with_params_vs_numba_prange",
             lambda: simulate_batch([base.with_params(g) for g in _dotted(gains)]),
             peer="numba prange batch (peers/sim_planar.py)", peer_fn=batch_peer,
             items=nb * base.K, target="ratio >= 1.0", threads=threads,
             peer_threads=threads,
             check=lambda: _check_batch(
                 simulate_batch([base.with_params(g) for g in _dotted(gains)]), batch_peer())),
        Case("sim.prepare_planar4_10s", lambda: prepare({**CIRCLE, "duration": 10.0}),
             target="<= 500 us (a library robot)"),
        Case("sim.prepare_planar4_10s_first", lambda: (_clear_prepare_caches(), prepare(
            {**CIRCLE, "duration": 10.0})), target="the first preparation (caches empty)"),
        Case(f"sim.planar4_batch{mem_n}_peak_memory_over_output", lambda: None,
             value=lambda: batch_memory_ratio(mem_n, mem_dur), unit="x",
             items=mem_n * round(mem_dur * 1000 + 1), threads=threads,
             target="<= 1.3x (record_every=1, every column; tracemalloc)"),
    ]
    return peer_cases + [
        Case("sim.planar4_closed_loop_step", lambda: run_prepared(p), items=steps,
             target="<= 1 us/step"),
        Case("sim.planar4_vs_numpy_rk4", lambda: run_prepared(ps), peer="numpy RK4 loop",
             peer_fn=lambda: npy.rk4(ps, peer_steps), items=peer_steps,
             target=">= 50x numpy RK4"),
        Case("sim.planar4_batch", lambda: simulate_batch(preps, record_every=100),
             items=len(preps) * 1000, target=">= 5e6 robot-steps/s on 2 cores",
             threads=numba.get_num_threads()),
        Case(f"sim.ipanema1_elastic_step_{pe.nsub}sub", lambda: run_prepared(pe),
             items=el_steps, target="<= 5 us/step (8 cables, 6 DOF, elastic)"),
        Case("sim.ipanema1_elastic_closed_loop_vs_mujoco_open_loop_tendons",
             lambda: run_prepared(pe),
             peer="mujoco.rollout, open-loop locked-winch tendon model (different model)"
             if mj is not None else "", peer_fn=mj, items=el_steps,
             target="cost per step only; not the same system"),
    ]
