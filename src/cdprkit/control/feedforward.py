"""Feed-forward control: inverse dynamics of the reference + tension distribution.

``f = M(q_ref) nu_dot_ref + h(q_ref, nu_ref)`` (the cable wrench that makes the model follow
the reference, gravity included) is distributed over the cables with the improved closed form
``W(q_ref) t = f``, ``t_min <= t <= t_max`` (:func:`cdprkit.statics._kernels.icf_into`).
Command kind: cable tensions. No feedback: a reference for the loop and a building block.
"""

from __future__ import annotations

from typing import Literal

import numpy as np
from numba import njit

from ..dynamics._kernels import (
    ik_into,
    platform_bias_into,
    platform_mass_into,
    twist_acc_from_pose_into,
)
from ..statics._kernels import icf_into, icf_workspace_size
from .base import CommandKind, Controller, ControllerConfig, register_controller


class FeedforwardConfig(ControllerConfig):
    """``controller: {type: feedforward}``: no gains."""

    type: Literal["feedforward"] = "feedforward"


def wrench_ws_size(n: int, m: int) -> int:
    """Scratch of :func:`tensions_for_accel`."""
    return 4 * m + 2 * n * m + 2 * n * n + 8 * n + 32 + icf_workspace_size(n, m)


@njit(cache=True, inline="always")
def tensions_for_accel(q: np.ndarray, qd: np.ndarray, qdd: np.ndarray, rob: np.ndarray,
                       ws: np.ndarray, t: np.ndarray) -> int:
    """Tensions (m,) making the model platform at ``(q, qd)`` accelerate by ``qdd`` (pose
    coordinates); returns the ICF status (0 feasible, 1 infeasible, 2 rank deficient)."""
    motion = int(rob[0])
    n = int(rob[1])
    m = int(rob[2])
    o = 19 + 16 * m
    geom = rob[19:o].reshape((m, 16))
    tmin = rob[o + 4 * m:o + 5 * m]
    tmax = rob[o + 5 * m:o + 6 * m]
    j = 0
    L = ws[j:j + m]
    j += m
    U = ws[j:j + 3 * m].reshape((m, 3))
    j += 3 * m
    W = ws[j:j + n * m].reshape((n, m))
    j += n * m
    M = ws[j:j + n * n].reshape((n, n))
    j += n * n
    nu = ws[j:j + n]
    j += n
    nud = ws[j:j + n]
    j += n
    h = ws[j:j + n]
    j += n
    f = ws[j:j + n]
    j += n
    p = ws[j:j + 3]
    j += 3
    R = ws[j:j + 9].reshape((3, 3))
    j += 9
    bw = ws[j:j + 3]
    j += 3
    iw = ws[j:]
    ik_into(motion, q, geom, L, U, W, p, R, bw)
    twist_acc_from_pose_into(motion, q, qd, qdd, nu, nud)
    platform_mass_into(motion, R, rob[3], rob[4:7], rob[7:16].reshape((3, 3)), M)
    platform_bias_into(motion, R, rob[3], rob[4:7], rob[7:16].reshape((3, 3)), rob[16:19],
                       nu, h)
    for a in range(n):
        s = h[a]
        for b in range(n):
            s += M[a, b] * nud[b]
        f[a] = s
    return icf_into(W, f, tmin, tmax, t, iw)


@njit(cache=True)
def feedforward_step(t, dt, meas, ref, params, state, rob, ws, out):
    """Tensions from the reference's inverse dynamics; aux: ``[icf_status]``."""
    n = int(rob[1])
    m = int(rob[2])
    st = tensions_for_accel(ref[0:n], ref[n:2 * n], ref[2 * n:3 * n], rob, ws, out[0:m])
    out[m] = st


@register_controller
class Feedforward(Controller):
    """Inverse-dynamics feed-forward with the improved closed-form tension distribution."""

    config_cls = FeedforwardConfig
    kind = CommandKind.TENSION
    step = staticmethod(feedforward_step)

    def build_params(self) -> np.ndarray:
        n, m = self.robot.n_dof, self.robot.n_cables
        self.workspace_size = wrench_ws_size(n, m)
        self.aux_names = ("icf_status",)
        return np.zeros(1)
