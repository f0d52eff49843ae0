"""Compiled closed-loop kernels: measure -> sense -> (controller) -> record -> integrate.

One control period ``k`` is :func:`pre_step` (true signals of ``x_k``, divergence checks,
sensor model), the controller's ``step``, then :func:`post_step` (records row ``k`` and
integrates the plant over ``[t_k, t_k + dt)`` under the held command). :func:`run_steps`
is the compiled loop; the Python loop in :mod:`cdprkit.sim.loop` calls the same two
functions around a Python ``step``, so both give the same numbers.

Record row (``1 + 4n + 8m + A`` columns): ``t | ref pose (n) | pose (n) | twist (n) | ref
twist (n) | lengths | speeds | tensions | torques | motor angles | motor speeds | slack |
command (m each) | aux (A)``.

Status vector (``STATUS_SIZE + m``): ``[reason, k_stop, slack_onsets, slack_steps,
tmax_steps, tmin_steps, nonfinite_cmd, rows] | previous slack flags (m)``.
"""

from __future__ import annotations

import numpy as np
from numba import njit, prange, types

from .._views import borrow
from ..dynamics._kernels import (
    ELASTIC,
    integrate_prepared,
    plant_setup,
    rhs_prepared_into,
    rhs_reuse_into,
    twist_from_pose_rate,
)

STATUS_SIZE = 8
OK = 0
NONFINITE = 1
OUT_OF_BOUNDS = 2
ZERO_LENGTH = 3
BAD_COMMAND = 4
INTERRUPTED = 5
REASONS = ("completed", "non-finite state", "platform left the bounds", "cable length <= 0",
           "non-finite command", "interrupted")

N_SENSOR_HEAD = 11  # 8 noise stds, quantize, delay, lengths_from_encoders


# ----------------------------------------------------------------------------- step type
_A1 = types.Array(types.float64, 1, "C")
_A2 = types.Array(types.float64, 2, "C")
_A3 = types.Array(types.float64, 3, "C")
_U1 = types.Array(types.uint64, 1, "C")
_I = types.int64
_F = types.float64
#: the controller step ``step(t, dt, meas, ref, params, state, rob, ws, out) -> None`` as a
#: numba first-class function type: the loops below take the step as a function pointer, so
#: one compiled (and disk-cached) loop serves every controller; no per-controller compile.
STEP_SIG = types.void(_F, _F, _A1, _A1, _A1, _A1, _A1, _A1, _A1)
STEP_TYPE = types.FunctionType(STEP_SIG)


@njit(cache=True, inline="always", error_model="numpy")
def _splitmix(rng: np.ndarray) -> float:
    """Uniform in (0, 1) from a SplitMix64 state ``rng`` (uint64 (1,))."""
    rng[0] += np.uint64(0x9E3779B97F4A7C15)
    z = rng[0]
    z = (z ^ (z >> np.uint64(30))) * np.uint64(0xBF58476D1CE4E5B9)
    z = (z ^ (z >> np.uint64(27))) * np.uint64(0x94D049BB133111EB)
    z = z ^ (z >> np.uint64(31))
    return (float(z >> np.uint64(11)) + 0.5) * (1.0 / 9007199254740992.0)


@njit(cache=True, inline="always", error_model="numpy")
def _normal(rng: np.ndarray) -> float:
    u1 = _splitmix(rng)
    u2 = _splitmix(rng)
    return np.sqrt(-2.0 * np.log(u1)) * np.cos(2.0 * np.pi * u2)


@njit(cache=True, error_model="numpy")
def true_signals(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                 pc: np.ndarray, pws: np.ndarray, xdot: np.ndarray, mt: np.ndarray) -> None:
    """Evaluate the plant at ``x`` under ``cmd``; write the measurement layout into ``mt``
    (any ``pws``: prepares it with :func:`~cdprkit.dynamics._kernels.plant_setup`)."""
    plant_setup(rob, pc, pws)
    _true_signals(x, cmd, wext, rob, pc, pws, xdot, mt)


@njit(cache=True, inline="always", error_model="numpy")
def _true_signals(x: np.ndarray, cmd: np.ndarray, wext: np.ndarray, rob: np.ndarray,
                  pc: np.ndarray, pws: np.ndarray, xdot: np.ndarray, mt: np.ndarray) -> None:
    """:func:`true_signals` into a ``pws`` prepared for this run."""
    n = int(rob[1])
    m = int(rob[2])
    rhs_prepared_into(x, cmd, wext, rob, pc, xdot, pws)
    o = 19 + 16 * m
    rd = rob[o:o + m]
    gr = rob[o + 3 * m:o + 4 * m]
    Lh = rob[o + 6 * m:o + 7 * m]
    for a in range(n):
        mt[a] = x[a]
        mt[n + a] = xdot[a]
        mt[2 * n + a] = x[n + a]
    b = 3 * n
    for i in range(m):
        mt[b + i] = pws[i]
        mt[b + m + i] = pws[m + i]
        mt[b + 2 * m + i] = pws[2 * m + i]
        if int(pc[0]) == ELASTIC:
            mt[b + 3 * m + i] = gr[i] * x[2 * n + i]
            mt[b + 4 * m + i] = gr[i] * x[2 * n + m + i]
        else:
            mt[b + 3 * m + i] = gr[i] * (pws[i] - Lh[i]) / rd[i]
            mt[b + 4 * m + i] = gr[i] * pws[m + i] / rd[i]


@njit(cache=True, inline="always", error_model="numpy")
def sense(k: int, mt: np.ndarray, sc: np.ndarray, rob_c: np.ndarray, rng: np.ndarray,
          mbuf: np.ndarray, meas: np.ndarray) -> None:
    """Sensor model: encoder quantisation, Gaussian noise per field, delay of whole periods.

    ``sc``: ``[std pose, pose_rate, twist, lengths, speeds, tensions, motor_angles,
    motor_speeds, quantize, delay_steps, lengths_from_encoders] | angle quantum (m)``.
    Without any of them ``meas`` is a copy of the true signals ``mt`` (inlined, the common
    case); otherwise :func:`_sense_model` runs.
    """
    ideal = True
    for f in range(N_SENSOR_HEAD):
        if sc[f] > 0.0:
            ideal = False
    if ideal:
        for j in range(mt.shape[0]):
            meas[j] = mt[j]
    else:
        _sense_model(k, mt, sc, rob_c, rng, mbuf, meas)


@njit(cache=True, error_model="numpy")
def _sense_model(k: int, mt: np.ndarray, sc: np.ndarray, rob_c: np.ndarray, rng: np.ndarray,
                 mbuf: np.ndarray, meas: np.ndarray) -> None:
    """:func:`sense` with a sensor model."""
    n = int(rob_c[1])
    m = int(rob_c[2])
    M = mt.shape[0]
    D = int(sc[9])
    row = meas if D == 0 else mbuf[k % (D + 1)]  # no delay: no buffer
    for j in range(M):
        row[j] = mt[j]
    b = 3 * n
    if sc[8] > 0.0:
        for i in range(m):
            qn = sc[N_SENSOR_HEAD + i]
            row[b + 3 * m + i] = qn * np.floor(row[b + 3 * m + i] / qn + 0.5)
    if sc[10] > 0.0:
        o = 19 + 16 * m
        rd = rob_c[o:o + m]
        gr = rob_c[o + 3 * m:o + 4 * m]
        Lh = rob_c[o + 6 * m:o + 7 * m]
        for i in range(m):
            row[b + i] = Lh[i] + row[b + 3 * m + i] * rd[i] / gr[i]
            row[b + m + i] = row[b + 4 * m + i] * rd[i] / gr[i]
    sizes = (n, n, n, m, m, m, m, m)
    o = 0
    for f in range(8):
        s = sc[f]
        if s > 0.0:
            for j in range(o, o + sizes[f]):
                row[j] += s * _normal(rng)
        o += sizes[f]
    if D > 0:
        src = mbuf[(k - D if k >= D else 0) % (D + 1)]
        for j in range(M):
            meas[j] = src[j]


@njit(cache=True, inline="always", error_model="numpy")
def pre_step(k: int, x: np.ndarray, cmd_prev: np.ndarray, wext: np.ndarray,
             rob_p: np.ndarray, rob_c: np.ndarray, pc: np.ndarray, sc: np.ndarray,
             pws: np.ndarray, iws: np.ndarray, mt: np.ndarray, rng: np.ndarray,
             mbuf: np.ndarray, meas: np.ndarray, bounds: np.ndarray,
             status: np.ndarray) -> int:
    """Measure ``x_k``, check it, and fill ``meas``; returns a stop reason (0 = go on).

    ``pws`` prepared for the run by :func:`~cdprkit.dynamics._kernels.plant_setup` (as the
    loops do once, before the first period).

    ``bounds`` (2, n): lower and upper pose limits (the workspace box widened by the
    scenario's margin); leaving them, a non-finite state or a cable length <= 0 stops.
    """
    n = int(rob_p[1])
    m = int(rob_p[2])
    S = x.shape[0]
    code = OK
    for j in range(S):
        if not np.isfinite(x[j]):
            code = NONFINITE
    if code == OK:
        for a in range(n):
            if x[a] < bounds[0, a] or x[a] > bounds[1, a]:
                code = OUT_OF_BOUNDS
    if code == OK:
        _true_signals(x, cmd_prev, wext, rob_p, pc, pws, iws[S:2 * S], mt)
        for i in range(m):
            if not (pws[i] > 0.0):
                code = ZERO_LENGTH
    if code != OK:
        status[0] = code
        status[1] = k
        return code
    sense(k, mt, sc, rob_c, rng, mbuf, meas)
    return OK


@njit(cache=True, inline="always", error_model="numpy")
def post_step(k: int, row: int, t: float, dt: float, nsub: int, method: int, x: np.ndarray,
              out: np.ndarray, cmd_prev: np.ndarray, ref: np.ndarray, wext: np.ndarray,
              rob_p: np.ndarray, pc: np.ndarray, pws: np.ndarray, iws: np.ndarray,
              mt: np.ndarray, rec: np.ndarray, status: np.ndarray, do_record: bool) -> int:
    """Record row ``row`` (if ``do_record``) and integrate over one control period; ``mt``
    the true signals of ``x_k`` from :func:`pre_step` (the recorded motor angles and
    speeds)."""
    n = int(rob_p[1])
    m = int(rob_p[2])
    S = x.shape[0]
    A = out.shape[0] - m
    for i in range(m):
        if not np.isfinite(out[i]):
            status[0] = BAD_COMMAND
            status[1] = k
            return BAD_COMMAND
        cmd_prev[i] = out[i]
    rhs_reuse_into(x, out, wext, rob_p, pc, iws[0:S], pws)  # x_k was measured by pre_step
    o = 19 + 16 * m
    tmin = rob_p[o + 4 * m:o + 5 * m]
    tmax = rob_p[o + 5 * m:o + 6 * m]
    for i in range(m):
        sl = pws[4 * m + i]
        if sl > 0.5:
            status[3] += 1
            if status[STATUS_SIZE + i] < 0.5:
                status[2] += 1
        status[STATUS_SIZE + i] = sl
        ti = pws[2 * m + i]
        if ti > tmax[i]:
            status[4] += 1
        if sl < 0.5 and ti < tmin[i]:
            status[5] += 1
    if do_record:
        r = rec[row]
        r[0] = t
        for a in range(n):
            r[1 + a] = ref[a]
            r[1 + n + a] = x[a]
            r[1 + 2 * n + a] = x[n + a]
        b = 1 + 3 * n
        twist_from_pose_rate(int(rob_p[0]), ref[0:n], ref[n:2 * n], r[b:b + n])
        b += n
        for i in range(m):
            r[b + i] = pws[i]
            r[b + m + i] = pws[m + i]
            r[b + 2 * m + i] = pws[2 * m + i]
            r[b + 3 * m + i] = pws[3 * m + i]
            r[b + 4 * m + i] = mt[3 * n + 3 * m + i]
            r[b + 5 * m + i] = mt[3 * n + 4 * m + i]
            r[b + 6 * m + i] = pws[4 * m + i]
            r[b + 7 * m + i] = out[i]
        for j in range(A):
            r[b + 8 * m + j] = out[m + j]
        status[7] = row + 1
    integrate_prepared(x, dt / nsub, nsub, method, out, wext, rob_p, pc, pws, iws, True)
    return OK


_RUN_SIG = _I(STEP_TYPE, _I, _I, _F, _I, _I, _I, _A1, _A1, _A1, _A1, _A1, _A1, _A1, _A2, _A2,
              _A1, _A1, _A1, _A1, _A2, _U1, _A1, _A1, _A1, _A2, _A2, _A1)
_BATCH_SIG = types.void(STEP_TYPE, _I, _F, _I, _I, _I, _A2, _A2, _A2, _A2, _A2, _A1, _A2, _A2,
                        _A3, _A2, _U1, _A2, _I, _I, _I, _I, _A3, _A2)


def _run_steps(step, k0: int, k1: int, dt: float, nsub: int, method: int, rec_every: int,
               x, cstate, params, rob_p, rob_c, pc, sc, refs, wext, cmd_prev, out, mt, meas,
               mbuf, rng, cws, pws, iws, bounds, rec, status) -> int:
    """The compiled loop over control periods ``k0 <= k < k1`` (row ``(k - k0) // rec_every``).

    ``step`` is the controller's numba step function. Returns the stop reason (0 when all
    periods ran).
    """
    # no reference counting inside the loop and its callees (the caller owns every array)
    x, cstate, params, rob_p, rob_c = borrow(x), borrow(cstate), borrow(params), \
        borrow(rob_p), borrow(rob_c)
    pc, sc, refs, wext, cmd_prev = borrow(pc), borrow(sc), borrow(refs), borrow(wext), \
        borrow(cmd_prev)
    out, mt, meas, mbuf, rng = borrow(out), borrow(mt), borrow(meas), borrow(mbuf), borrow(rng)
    cws, pws, iws, bounds, rec = borrow(cws), borrow(pws), borrow(iws), borrow(bounds), \
        borrow(rec)
    status = borrow(status)
    plant_setup(rob_p, pc, pws)  # the plant's evaluation path, once per run (chunk)
    row = 0
    phase = 0  # (k - k0) % rec_every, without a division per period
    for k in range(k0, k1):
        code = pre_step(k, x, cmd_prev, wext[k], rob_p, rob_c, pc, sc, pws, iws, mt, rng,
                        mbuf, meas, bounds, status)
        if code != OK:
            return code
        t = k * dt
        step(t, dt, meas, refs[k], params, cstate, rob_c, cws, out)
        code = post_step(k, row, t, dt, nsub, method, x, out, cmd_prev, refs[k], wext[k],
                         rob_p, pc, pws, iws, mt, rec, status, phase == 0)
        if code != OK:
            return code
        phase += 1
        if phase == rec_every:
            phase = 0
            row += 1
    return OK


#: the loop with the step as a function pointer (:data:`STEP_TYPE`): compiled once, cached on
#: disk, shared by every controller (a fresh process loads it instead of compiling). Its one
#: signature ``_RUN_SIG`` is loaded on first use by :func:`ensure_loops` (not at import).
#: :func:`pre_step`, :func:`post_step`, the ideal-sensor path of :func:`sense` and the
#: integrator are inlined into it: a numba call passes each array as seven words, which
#: cost ~0.1 us per period in calls alone (measured on planar4: 0.44 -> 0.26 us per step
#: with the fused point-mass RK4). ``error_model="numpy"``: the inlined kernels compile with
#: the caller's error model, and a zero length must give NaN (then a clean stop), not raise.
run_steps = njit(cache=True, error_model="numpy")(_run_steps)
#: the loop specialised on the step dispatcher (the step a compile-time constant): compiled
#: per step function and per process (numba cannot cache it); only for numba steps that do
#: not compile to STEP_SIG
run_steps_specialised = njit(error_model="numpy")(_run_steps)


@njit(cache=True, inline="always", error_model="numpy")
def _variant_scratch(D: int, S: int, n_meas: int, n_out: int, cws_size: int, pws_size: int):
    """Scratch of one batch variant: previous command, controller output, true and delayed
    measurement, the delay buffer of ``D`` periods, controller, plant and integrator
    workspaces."""
    return (np.zeros(n_out), np.zeros(n_out), np.zeros(n_meas), np.zeros(n_meas),
            np.zeros((D + 1, n_meas)), np.zeros(cws_size), np.zeros(pws_size), np.zeros(5 * S))


@njit(cache=True, parallel=True, error_model="numpy")
def run_batch(step, K: int, dt: float, nsub: int, method: int, rec_every: int, X, CS, P,
              ROBP, ROBC, pc, SC, refs, WEXT, CMD0, RNG, bounds, n_meas: int, n_out: int,
              cws_size: int, pws_size: int, REC, STATUS) -> None:
    """``N`` independent runs in parallel (variant ``j`` = row ``j`` of every batched input;
    ``CMD0`` (N, m) the commands held before ``t = 0``); scratch allocated once per variant.
    ``step`` as in :data:`run_steps`."""
    N = X.shape[0]
    S = X.shape[1]
    for j in prange(N):
        cmd_prev, out, mt, meas, mbuf, cws, pws, iws = _variant_scratch(
            int(SC[j, 9]), S, n_meas, n_out, cws_size, pws_size)
        cmd_prev[:CMD0.shape[1]] = CMD0[j]
        rng = RNG[j:j + 1]
        run_steps(step, 0, K, dt, nsub, method, rec_every, X[j], CS[j], P[j], ROBP[j],
                  ROBC[j], pc, SC[j], refs, WEXT[j], cmd_prev, out, mt, meas, mbuf, rng, cws,
                  pws, iws, bounds, REC[j], STATUS[j])


@njit(parallel=True, error_model="numpy")
def run_batch_specialised(step, K: int, dt: float, nsub: int, method: int, rec_every: int, X,
                          CS, P, ROBP, ROBC, pc, SC, refs, WEXT, CMD0, RNG, bounds,
                          n_meas: int, n_out: int, cws_size: int, pws_size: int, REC,
                          STATUS) -> None:
    """:func:`run_batch` specialised on the step (see :data:`run_steps_specialised`)."""
    N = X.shape[0]
    S = X.shape[1]
    for j in prange(N):
        cmd_prev, out, mt, meas, mbuf, cws, pws, iws = _variant_scratch(
            int(SC[j, 9]), S, n_meas, n_out, cws_size, pws_size)
        cmd_prev[:CMD0.shape[1]] = CMD0[j]
        rng = RNG[j:j + 1]
        run_steps_specialised(step, 0, K, dt, nsub, method, rec_every, X[j], CS[j], P[j],
                              ROBP[j], ROBC[j], pc, SC[j], refs, WEXT[j], cmd_prev, out, mt,
                              meas, mbuf, rng, cws, pws, iws, bounds, REC[j], STATUS[j])


_READY: list[bool] = []


def ensure_loops(batch: bool = False) -> None:
    """Compile (or load from the disk cache) the function-pointer loops for their one
    signature and freeze them (a call with a step dispatcher then converts it to
    :data:`STEP_TYPE` instead of specialising)."""
    if not _READY:
        run_steps.compile(_RUN_SIG.args)
        run_steps.disable_compile()
        _READY.append(False)
    if batch and not _READY[0]:
        run_batch.compile(_BATCH_SIG.args)
        run_batch.disable_compile()
        _READY[0] = True


def step_pointer_ok(step, batch: bool = False) -> bool:
    """True when the numba ``step`` compiles to :data:`STEP_SIG` (so the cached
    function-pointer loops can call it); compiles it for that signature if needed. The
    answer is remembered per step (the check costs ~30 us, a short run's whole budget)."""
    ensure_loops(batch)
    known = _POINTER_OK.get(step)
    if known is not None:
        return known
    try:
        step.compile(STEP_SIG.args)
        ok = True
    except Exception:  # a step written for other types: use the specialised loops
        ok = False
    _POINTER_OK[step] = ok
    return ok


_POINTER_OK: dict[object, bool] = {}
