"""Integrators: compiled fixed-step RK4 (default) and semi-implicit Euler, and a scipy
``solve_ivp`` path for accuracy checks.

The compiled steps are :func:`cdprkit.dynamics._kernels.rk4_step` and
:func:`~cdprkit.dynamics._kernels.semi_implicit_euler_step`; the loop runs them in lockstep
with the controller (``substeps`` per control period, command held). ``plant.integrator:
solve_ivp`` integrates each control period with :func:`step_solve_ivp` instead (DOP853,
adaptive, ``rtol = 1e-10``, ``atol = 1e-12``) on the Python loop: slow, for checking the
fixed-step runs.
"""

from __future__ import annotations

import numpy as np

from . import _kernels as K

METHODS = ("rk4", "semi_implicit_euler", "solve_ivp")
#: method code of ``solve_ivp``: the compiled kernels leave the state alone (no step) and the
#: Python loop integrates the period with :func:`step_solve_ivp`
SOLVE_IVP = 2


def method_code(name: str) -> int:
    return METHODS.index(name)


def rhs(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
        pc: np.ndarray) -> np.ndarray:
    """Plant state derivative (allocates; for Python callers and ``solve_ivp``)."""
    n, m = int(rob[1]), int(rob[2])
    xd = np.zeros_like(x)
    K.rhs_into(np.ascontiguousarray(x, float), cmd, wext, rob, pc, xd,
               np.zeros(K.plant_ws_size(n, m)))
    return xd


def step_fixed(x: np.ndarray, h: float, nsub: int, method: str, cmd: np.ndarray,
               wext: np.ndarray, rob: np.ndarray, pc: np.ndarray) -> np.ndarray:
    """``nsub`` compiled steps of length ``h`` from ``x`` (returns a new array)."""
    n, m = int(rob[1]), int(rob[2])
    y = np.array(x, float)
    K.integrate(y, h, nsub, method_code(method), cmd, wext, rob, pc,
                np.zeros(K.plant_ws_size(n, m)), np.zeros(K.integrator_ws_size(y.shape[0])),
                False)
    return y


def step_solve_ivp(x: np.ndarray, dt: float, cmd: np.ndarray, wext: np.ndarray,
                   rob: np.ndarray, pc: np.ndarray, rtol: float = 1e-10,
                   atol: float = 1e-12) -> np.ndarray:
    """One control period with ``scipy.integrate.solve_ivp`` (DOP853), command held."""
    from scipy.integrate import solve_ivp

    sol = solve_ivp(lambda _t, y: rhs(y, cmd, wext, rob, pc), (0.0, dt), np.asarray(x, float),
                    method="DOP853", rtol=rtol, atol=atol)
    if not sol.success:
        from ..errors import SimulationError

        raise SimulationError(f"solve_ivp (DOP853) failed over a {dt:g} s period: "
                              f"{sol.message}")
    return sol.y[:, -1]
