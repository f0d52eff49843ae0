"""Where a closed-loop period goes (issue 11): the compiled loop's two halves timed alone.

One planar4 period of ``simulate`` is the plant half and the controller half. The plant half
covers the state checks, the plant's true signals at ``x_k``, the ideal sensors, the command
check, the plant's reaction to the new command, the record row and the RK4 step. The
controller half is the controller's step: Cartesian PD, inverse dynamics and tension
distribution.

Both halves come from one recorded run:
- **Plant half:** the loop itself (``run_prepared``) with the controller swapped for one that
  replays the recorded commands (:func:`_replay_step`, a table lookup). It must give the
  recorded run back bit for bit.
- **Controller half:** the controller's step at each recorded measurement, in a small
  compiled loop.

Each half is timed against the same half of the hand-written numba loop
(``peers/sim_planar.py``: ``plant_half``, ``control_half``) on the same states. Each harness
pays its own loop overhead, so together the halves take a little more than the whole loop
(``sim.planar4_run_prepared_vs_numba_loop``); the rows say which half holds the gap.
"""

from __future__ import annotations

import copy
import dataclasses

import numpy as np
from numba import njit

from _harness import Case
from bench_sim import CIRCLE, PlanarModel
from cdprkit._views import borrow
from cdprkit.control.base import meas_size
from cdprkit.sim import prepare, run_prepared
from cdprkit.sim._loop import true_signals
from peers import sim_planar as SP


@njit(cache=True, error_model="numpy")
def _replay_step(t, dt, meas, ref, params, state, rob, ws, out):
    """A controller step (the loop's signature) that replays a recorded command table:
    ``params`` (K * n_out,) row by row, the period counted in ``state[0]``."""
    k = int(state[0])
    state[0] = k + 1.0
    w = out.shape[0]
    for j in range(w):
        out[j] = params[k * w + j]


@njit(error_model="numpy")  # not cached: the controller step is an argument
def _control_half(step, MEAS, dt, refs, params, cstate, rob_c, cws, OUT):
    """The controller's step at each measurement ``MEAS[k]``; commands into ``OUT[k]``. The
    arrays are borrowed, as the loop borrows them (no reference counting of the row views
    passed to the step)."""
    MEAS, refs, params, cstate = borrow(MEAS), borrow(refs), borrow(params), borrow(cstate)
    rob_c, cws, OUT = borrow(rob_c), borrow(cws), borrow(OUT)
    for k in range(MEAS.shape[0]):
        step(k * dt, dt, MEAS[k], refs[k], params, cstate, rob_c, cws, OUT[k])


class Halves:
    """The inputs of both halves from one recorded run of ``p`` (states, commands, the
    measurements the controller saw) and the four zero-argument callables."""

    def __init__(self, p) -> None:
        m = p.robot.n_cables
        self.p, self.K = p, p.K
        self.run = run_prepared(p)
        self.X = np.ascontiguousarray(np.column_stack(
            [self.run[c] for c in ("x", "y", "v_x", "v_y")]))
        self.CMD = np.zeros((p.K, p.n_out))
        self.CMD[:, :m] = self.run.signals("cmd_")
        self.MEAS = _measurements(p, self.X, self.CMD)
        ctrl = copy.copy(p.controller)
        ctrl.step = _replay_step
        self.replay = dataclasses.replace(p, controller=ctrl, params=self.CMD.ravel(),
                                          cstate0=np.zeros(1))
        self.cws = np.zeros(max(int(p.controller.workspace_size), 1))
        self.OUT = np.empty((p.K, p.n_out))
        self.model = PlanarModel(p)
        self.prec = np.empty((p.K, 4 + m))
        self.PXN = np.empty_like(self.X)
        self.PCMD = np.empty((p.K, m))

    def plant(self) -> object:
        return run_prepared(self.replay)

    def control(self) -> None:
        q = self.p
        _control_half(q.controller.step, self.MEAS, q.dt, q.refs, q.params,
                      q.cstate0.copy(), q.rob_c, self.cws, self.OUT)

    def peer_plant(self) -> None:
        M = self.model
        SP.plant_half(self.X, self.CMD, self.p.wext, self.p.dt, M.a, M.b, M.dj, M.dc, M.mass,
                      M.mg, self.prec, self.PXN)

    def peer_control(self) -> None:
        M = self.model
        SP.control_half(self.X, self.p.refs, M.kp, M.kd, M.ff, M.a, M.b, M.mass, M.mg,
                        M.tmin, M.tmax, self.PCMD)

    def check(self) -> None:
        """Both sides of each half compute what the run did: the replayed loop gives the run
        back bit for bit; the controller at the run's measurements its commands exactly; the
        peer's halves the commands and the next states to round-off."""
        m = self.p.robot.n_cables
        np.testing.assert_array_equal(self.plant().data, self.run.data)
        self.control()
        np.testing.assert_array_equal(self.OUT[:, :m], self.CMD[:, :m])
        self.peer_control()
        np.testing.assert_allclose(self.PCMD, self.CMD[:, :m], rtol=1e-9, atol=1e-7)
        self.peer_plant()
        np.testing.assert_allclose(self.PXN[:-1], self.X[1:], rtol=0, atol=1e-10)


def _measurements(p, X: np.ndarray, CMD: np.ndarray) -> np.ndarray:
    """The measurement the controller read at each period: the plant's true signals at
    ``X[k]`` under the command held from the period before (planar4 has ideal sensors),
    from the library's kernel ``true_signals`` (the loop's measurement)."""
    n, m = p.robot.n_dof, p.robot.n_cables
    held = np.zeros_like(CMD)
    held[0, :m] = p.cmd0
    held[1:] = CMD[:-1]
    out = np.empty((X.shape[0], meas_size(n, m)))
    pws, xdot = np.zeros(p.pws_size), np.zeros(X.shape[1])
    for k in range(X.shape[0]):
        true_signals(np.ascontiguousarray(X[k]), held[k], p.wext[k], p.rob_p, p.pc, pws,
                     xdot, out[k])
    return out


def cases(quick: bool) -> list[Case]:
    h = Halves(prepare({**CIRCLE, "duration": 1.999 if quick else 9.999,
                        "record": ["x", "y", "v_x", "v_y", "cmd"]}))
    h.check()
    peer = "the same half of the numba RK4 loop (peers/sim_planar.py)"
    return [
        Case("sim.planar4_plant_half_vs_numba_loop", h.plant, peer=peer, peer_fn=h.peer_plant,
             items=h.K, api="kernel", target="informational: where the loop's time goes",
             check=h.check),
        Case("sim.planar4_control_half_vs_numba_loop", h.control, peer=peer,
             peer_fn=h.peer_control, items=h.K, api="kernel",
             target="informational: where the loop's time goes"),
    ]
