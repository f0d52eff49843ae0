"""Compiled closed-loop kernels: measure -> sense -> (controller) -> record -> integrate.

One control period ``k`` is :func:`pre_step` (true signals of ``x_k``, divergence checks,
sensor model), the controller's ``step``, then :func:`post_step` (records row ``k`` and
integrates the plant over ``[t_k, t_k + dt)`` under the held command). :func:`run_steps`
is the compiled loop; the Python loop in :mod:`cdprkit.sim.loop` calls the same two
functions around a Python ``step``, so both give the same numbers.

With an estimator (:mod:`cdprkit.estimation`), its step runs between :func:`pre_step` and
the controller: it turns the measurement ``meas`` into ``emeas`` (same layout), which the
controller reads and whose pose and pose rate are recorded.

Every packed vector has its layout in :mod:`cdprkit.layouts`: the record row (``RECORD``, then
``A`` controller aux signals, then the estimate's pose and pose rate, ``2n``, and the
estimator's aux signals (:data:`~cdprkit.layouts.EST_AUX_RECORDED`), if any), the
status (``STATUS``), the sensor configuration (``SENSOR``), the robot (``ROB``).
"""

from __future__ import annotations

import hashlib
import inspect
import re
import types as pytypes

import numpy as np
from numba import njit, prange, types

from .._views import borrow
from ..dynamics._kernels import twist_from_pose_rate
from ..dynamics.cable_family import CABLE
from ..dynamics.cable_family import true_signals as true_signals
from ..dynamics.family import PlantFamily
from ..layouts import (
    MEAS_FIELD_SIZES,
    MEAS_LENGTHS,
    MEAS_MOTOR_ANGLES,
    MEAS_MOTOR_SPEEDS,
    MEAS_SPEEDS,
    NOISE_TONES,
    RECORD,
    ROB_DRUM_RADIUS,
    ROB_GEAR_RATIO,
    ROB_HOME_LENGTHS,
    SC_DELAY,
    SC_FROM_ENCODERS,
    SC_QUANTIZE,
    SC_QUANTUM,
    SC_STD,
    SC_TONE_AMPLITUDE,
    SC_TONE_DT,
    SC_TONE_FREQ,
    SC_TONE_PHASE,
    SC_TONE_RELATIVE,
    SC_WITHHELD,
    SENSOR_SWITCHES,
    ST_K_STOP,
    ST_REASON,
    ST_ROWS,
    STOP_REASONS,
    PlantCode,
    StopReason,
    at,
)
from ..layouts import STATUS_SIZE as STATUS_SIZE

OK = int(StopReason.OK)
NONFINITE = int(StopReason.NONFINITE)
OUT_OF_BOUNDS = int(StopReason.OUT_OF_BOUNDS)
ZERO_LENGTH = int(StopReason.ZERO_LENGTH)
BAD_COMMAND = int(StopReason.BAD_COMMAND)
INTERRUPTED = int(StopReason.INTERRUPTED)
BAD_ESTIMATE = int(StopReason.BAD_ESTIMATE)
REASONS = STOP_REASONS
_ELASTIC = int(PlantCode.ELASTIC)
#: first column of the cable block of a record row (after t and the four n-blocks)
_REC_CABLES = RECORD.coef("lengths")


# ----------------------------------------------------------------------------- step type
_A1 = types.Array(types.float64, 1, "C")
_A2 = types.Array(types.float64, 2, "C")
_A3 = types.Array(types.float64, 3, "C")
_L1 = types.Array(types.int64, 1, "C")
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


@njit(cache=True, inline="always", error_model="numpy")
def sense(k: int, mt: np.ndarray, sc: np.ndarray, rob_c: np.ndarray, rng: np.ndarray,
          mbuf: np.ndarray, meas: np.ndarray) -> None:
    """Sensor model: encoder quantisation, sinusoidal and Gaussian noise per field, delay of
    whole periods, fields the sensors do not provide (NaN).

    ``sc`` (layout :data:`cdprkit.layouts.SENSOR`). Without any of them ``meas`` is a copy of
    the true signals ``mt`` (inlined, the common case); otherwise :func:`_sense_model` runs.
    """
    ideal = True
    for f in range(SENSOR_SWITCHES):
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
    D = int(sc[SC_DELAY])
    row = meas if D == 0 else mbuf[k % (D + 1)]  # no delay: no buffer
    for j in range(M):
        row[j] = mt[j]
    oa = at(MEAS_MOTOR_ANGLES, n, m)
    ow = at(MEAS_MOTOR_SPEEDS, n, m)
    if sc[SC_QUANTIZE] > 0.0:
        for i in range(m):
            qn = sc[SC_QUANTUM + i]
            row[oa + i] = qn * np.floor(row[oa + i] / qn + 0.5)
    if sc[SC_FROM_ENCODERS] > 0.0:
        rd = rob_c[at(ROB_DRUM_RADIUS, n, m):at(ROB_DRUM_RADIUS, n, m) + m]
        gr = rob_c[at(ROB_GEAR_RATIO, n, m):at(ROB_GEAR_RATIO, n, m) + m]
        Lh = rob_c[at(ROB_HOME_LENGTHS, n, m):at(ROB_HOME_LENGTHS, n, m) + m]
        ol = at(MEAS_LENGTHS, n, m)
        os_ = at(MEAS_SPEEDS, n, m)
        for i in range(m):
            row[ol + i] = Lh[i] + row[oa + i] * rd[i] / gr[i]
            row[os_ + i] = row[ow + i] * rd[i] / gr[i]
    o = 0
    for f in range(8):
        size = at(MEAS_FIELD_SIZES[f], n, m)
        a = sc[SC_TONE_AMPLITUDE + f]
        if a > 0.0 and sc[SC_WITHHELD + f] == 0.0:
            _tones(k, o, size, a, sc, n, m, row)
        s = sc[SC_STD + f]
        if s > 0.0:
            for j in range(o, o + size):
                row[j] += s * _normal(rng)
        o += size
    if D > 0:
        src = mbuf[(k - D if k >= D else 0) % (D + 1)]
        for j in range(M):
            meas[j] = src[j]
    o = 0
    for f in range(8):  # fields the sensors do not provide
        size = at(MEAS_FIELD_SIZES[f], n, m)
        if sc[SC_WITHHELD + f] > 0.0:
            for j in range(o, o + size):
                meas[j] = np.nan
        o += size


@njit(cache=True, inline="always", error_model="numpy")
def _tones(k: int, o: int, size: int, a: float, sc: np.ndarray, n: int, m: int,
           row: np.ndarray) -> None:
    """Sinusoidal noise of amplitude ``a`` on channels ``o <= c < o + size`` of ``row`` at
    ``t = k dt``: ``s_c = (1 / T) sum_j sin(2 pi f_cj t + phi_cj)`` (``T`` =
    :data:`~cdprkit.layouts.NOISE_TONES`), ``y (1 + a s_c)`` (relative) or ``y + a s_c``;
    the value of :func:`cdprkit.dynamics.underactuated.sinusoid_noise` at sample ``k``."""
    dt = sc[at(SC_TONE_DT, n, m)]
    rel = sc[at(SC_TONE_RELATIVE, n, m)] > 0.0
    of = at(SC_TONE_FREQ, n, m)
    op = at(SC_TONE_PHASE, n, m)
    t = k * dt
    for c in range(o, o + size):
        s = 0.0
        for j in range(NOISE_TONES):
            s += np.sin(2 * np.pi * sc[of + c * NOISE_TONES + j] * t
                        + sc[op + c * NOISE_TONES + j])
        s = s / NOISE_TONES
        if rel:
            row[c] = row[c] * (1.0 + a * s)
        else:
            row[c] = row[c] + a * s


# the loop's plant: the cable family's kernels (:mod:`cdprkit.dynamics.cable_family`),
# rebound per plant family by :func:`family_loops`
plant_setup = CABLE.setup
plant_measure = CABLE.measure
plant_react = CABLE.react
plant_record = CABLE.record
plant_advance = CABLE.advance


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
    scenario's margin); leaving them, a non-finite state or a stop of the plant family's
    ``measure`` (a cable length <= 0 for cable robots; the family's own reasons, with their
    detail in ``status``, for the others) stops.
    """
    n = int(rob_p[1])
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
        code = plant_measure(x, cmd_prev, wext, rob_p, pc, pws, iws, mt, status)
    if code != OK:
        status[ST_REASON] = code
        status[ST_K_STOP] = k
        return code
    sense(k, mt, sc, rob_c, rng, mbuf, meas)
    return OK


@njit(cache=True, inline="always", error_model="numpy")
def post_step(k: int, row: int, t: float, dt: float, nsub: int, method: int, x: np.ndarray,
              out: np.ndarray, cmd_prev: np.ndarray, ref: np.ndarray, wext: np.ndarray,
              rob_p: np.ndarray, pc: np.ndarray, pws: np.ndarray, iws: np.ndarray,
              mt: np.ndarray, rec: np.ndarray, status: np.ndarray, do_record: bool,
              emeas: np.ndarray, has_est: bool, estate: np.ndarray,
              xdist: np.ndarray) -> int:
    """Record row ``row`` (if ``do_record``) and integrate over one control period; ``mt``
    the true signals of ``x_k`` from :func:`pre_step` (the recorded motor angles and
    speeds), ``emeas`` the estimate (recorded after the aux signals when ``has_est``), then
    the last ``E`` entries of the estimator state ``estate`` (its
    :data:`~cdprkit.layouts.EST_AUX_RECORDED`), ``E`` the columns left in the row.

    ``xdist`` (S,) or (0,): the state disturbance ``tau_d`` (``disturbance: {kind: state}``),
    added after the integration as ``x_{k+1} = x(t_k + dt) + dt tau_d``."""
    n = int(rob_p[1])
    m = int(rob_p[2])
    A = out.shape[0] - m
    for i in range(m):
        if not np.isfinite(out[i]):
            status[ST_REASON] = BAD_COMMAND
            status[ST_K_STOP] = k
            return BAD_COMMAND
        cmd_prev[i] = out[i]
    plant_react(x, out, wext, rob_p, pc, pws, iws, status)  # x_k was measured by pre_step
    if do_record:
        r = rec[row]
        r[0] = t
        for a in range(n):
            r[1 + a] = ref[a]
            r[1 + n + a] = x[a]
            r[1 + 2 * n + a] = x[n + a]
        b = 1 + 3 * n
        twist_from_pose_rate(int(rob_p[0]), ref[0:n], ref[n:2 * n], r[b:b + n])
        b = plant_record(r, b + n, out, mt, rob_p, pws)
        for j in range(A):
            r[b + j] = out[m + j]
        if has_est:
            e = b + A
            for a in range(n):
                r[e + a] = emeas[a]
                r[e + n + a] = emeas[n + a]
            e += 2 * n
            E = r.shape[0] - e
            S = estate.shape[0]
            for j in range(E):
                r[e + j] = estate[S - E + j]
        status[ST_ROWS] = row + 1
    plant_advance(x, dt / nsub, nsub, method, out, wext, rob_p, pc, pws, iws)
    for j in range(xdist.shape[0]):
        x[j] += dt * xdist[j]
    return OK


@njit(cache=True, inline="always", error_model="numpy")
def select_row(full: np.ndarray, sel: np.ndarray, row: np.ndarray) -> None:
    """``row[j] = full[sel[j]]``: the recorded columns of a full record row."""
    for j in range(sel.shape[0]):
        row[j] = full[sel[j]]


@njit(cache=True, inline="always", error_model="numpy")
def estimate(k: int, t: float, dt: float, est, meas: np.ndarray, cmd_prev: np.ndarray,
             eparams: np.ndarray, estate: np.ndarray, rob_c: np.ndarray, ews: np.ndarray,
             emeas: np.ndarray, status: np.ndarray) -> int:
    """The estimator stage: ``emeas`` from ``meas``; a non-finite estimated pose or pose rate
    stops the run (:data:`BAD_ESTIMATE`)."""
    est(t, dt, meas, cmd_prev, eparams, estate, rob_c, ews, emeas)
    n = int(rob_c[1])
    for a in range(2 * n):
        if not np.isfinite(emeas[a]):
            status[ST_REASON] = BAD_ESTIMATE
            status[ST_K_STOP] = k
            return BAD_ESTIMATE
    return OK


@njit(cache=True, error_model="numpy")
def no_estimator(t, dt, meas, cmd, params, state, rob, ws, out):
    """The estimator pointer of a run without an estimator (never called)."""
    for j in range(meas.shape[0]):
        out[j] = meas[j]


_RUN_SIG = _I(STEP_TYPE, STEP_TYPE, types.boolean, _I, _I, _F, _I, _I, _I, _A1, _A1, _A1, _A1,
              _A1, _A1, _A1, _A2, _A2, _A1, _A1, _A1, _A1, _A2, _U1, _A1, _A1, _A1, _A2, _A2,
              _A1, _A1, _A1, _A1, _A1, _L1, _A2, _A1, _A1)
_BATCH_SIG = types.void(STEP_TYPE, STEP_TYPE, types.boolean, _I, _F, _I, _I, _I, _A2, _A2, _A2,
                        _A2, _A2, _A1, _A2, _A2, _A3, _A2, _U1, _A2, _I, _I, _I, _I, _A3, _A2,
                        _A2, _A2, _I, _L1, _I, _A1, _A2)


def _run_steps(step, est, has_est: bool, k0: int, k1: int, dt: float, nsub: int, method: int,
               rec_every: int, x, cstate, params, rob_p, rob_c, pc, sc, refs, wext, cmd_prev,
               out, mt, meas, mbuf, rng, cws, pws, iws, bounds, rec, status, eparams, estate,
               ews, emeas, sel, rsc, flag, xdist) -> int:
    """The compiled loop over control periods ``k0 <= k < k1`` (row ``(k - k0) // rec_every``).

    ``step`` is the controller's numba step function, ``est`` the estimator's (called only
    when ``has_est``; its output ``emeas`` is then what the controller reads). Returns the
    stop reason (0 when all periods ran).

    ``sel`` (C,) int64: the record columns kept (indices into the full record row), in
    ``rec`` (rows, C); empty: ``rec`` holds full rows, written in place. With a selection the
    full row is built in the scratch ``rsc`` (1, full width) and the chosen columns copied.
    ``flag`` (1,): polled every period; non-zero stops the run before period ``k`` with
    :data:`INTERRUPTED` (another thread cancels a batch running without the GIL).
    ``xdist`` the state disturbance (see :func:`post_step`).
    """
    # no reference counting inside the loop and its callees (the caller owns every array)
    x, cstate, params, rob_p, rob_c = borrow(x), borrow(cstate), borrow(params), \
        borrow(rob_p), borrow(rob_c)
    pc, sc, refs, wext, cmd_prev = borrow(pc), borrow(sc), borrow(refs), borrow(wext), \
        borrow(cmd_prev)
    out, mt, meas, mbuf, rng = borrow(out), borrow(mt), borrow(meas), borrow(mbuf), borrow(rng)
    cws, pws, iws, bounds, rec = borrow(cws), borrow(pws), borrow(iws), borrow(bounds), \
        borrow(rec)
    status, eparams, estate, ews, emeas = borrow(status), borrow(eparams), borrow(estate), \
        borrow(ews), borrow(emeas)
    sel, rsc, flag, xdist = borrow(sel), borrow(rsc), borrow(flag), borrow(xdist)
    plant_setup(rob_p, pc, pws)  # the plant's evaluation path, once per run (chunk)
    row = 0
    phase = 0  # (k - k0) % rec_every, without a division per period
    narrow = sel.shape[0] > 0
    target = rsc if narrow else rec
    for k in range(k0, k1):
        if flag[0] != 0.0:
            status[ST_REASON] = INTERRUPTED
            status[ST_K_STOP] = k
            return INTERRUPTED
        code = pre_step(k, x, cmd_prev, wext[k], rob_p, rob_c, pc, sc, pws, iws, mt, rng,
                        mbuf, meas, bounds, status)
        if code != OK:
            return code
        t = k * dt
        if has_est:
            code = estimate(k, t, dt, est, meas, cmd_prev, eparams, estate, rob_c, ews, emeas,
                            status)
            if code != OK:
                return code
            step(t, dt, emeas, refs[k], params, cstate, rob_c, cws, out)
        else:
            step(t, dt, meas, refs[k], params, cstate, rob_c, cws, out)
        code = post_step(k, 0 if narrow else row, t, dt, nsub, method, x, out, cmd_prev,
                         refs[k], wext[k], rob_p, pc, pws, iws, mt, target, status, phase == 0,
                         emeas, has_est, estate, xdist)
        if code != OK:
            return code
        if narrow and phase == 0:
            select_row(rsc[0], sel, rec[row])
            status[ST_ROWS] = row + 1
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
run_steps = njit(cache=True, nogil=True, error_model="numpy")(_run_steps)
#: the loop specialised on the step dispatcher (the step a compile-time constant): compiled
#: per step function and per process (numba cannot cache it); only for numba steps that do
#: not compile to STEP_SIG
run_steps_specialised = njit(nogil=True, error_model="numpy")(_run_steps)


@njit(cache=True, inline="always", error_model="numpy")
def _variant_scratch(D: int, S: int, n_meas: int, n_out: int, cws_size: int, pws_size: int,
                     ews_size: int, rec_width: int):
    """Scratch of one batch variant: previous command, controller output, true and delayed
    measurement, the delay buffer of ``D`` periods, controller, plant and integrator
    workspaces, the estimator's workspace and output, a full record row (``rec_width``)."""
    return (np.zeros(n_out), np.zeros(n_out), np.zeros(n_meas), np.zeros(n_meas),
            np.zeros((D + 1, n_meas)), np.zeros(cws_size), np.zeros(pws_size), np.zeros(5 * S),
            np.zeros(ews_size), np.zeros(n_meas), np.zeros((1, rec_width)))


@njit(cache=True, parallel=True, nogil=True, error_model="numpy")
def run_batch(step, est, has_est: bool, K: int, dt: float, nsub: int, method: int,
              rec_every: int, X, CS, P, ROBP, ROBC, pc, SC, refs, WEXT, CMD0, RNG, bounds,
              n_meas: int, n_out: int, cws_size: int, pws_size: int, REC, STATUS, EP, ES,
              ews_size: int, sel, rec_width: int, flag, XD) -> None:
    """``N`` independent runs in parallel (variant ``j`` = row ``j`` of every batched input;
    ``CMD0`` (N, m) the commands held before ``t = 0``; ``WEXT`` (N, K, n), or (1, K, n) when
    the variants share one disturbance; ``XD`` (N, S) or (N, 0) the state disturbances);
    scratch allocated once per variant.
    ``step``, ``sel`` (record columns; ``rec_width`` the full row's width) and ``flag``
    (cancels every variant) as in :data:`run_steps`."""
    N = X.shape[0]
    S = X.shape[1]
    for j in prange(N):
        cmd_prev, out, mt, meas, mbuf, cws, pws, iws, ews, emeas, rsc = _variant_scratch(
            int(SC[j, SC_DELAY]), S, n_meas, n_out, cws_size, pws_size, ews_size, rec_width)
        cmd_prev[:CMD0.shape[1]] = CMD0[j]
        rng = RNG[j:j + 1]
        run_steps(step, est, has_est, 0, K, dt, nsub, method, rec_every, X[j], CS[j], P[j],
                  ROBP[j], ROBC[j], pc, SC[j], refs, WEXT[j % WEXT.shape[0]], cmd_prev, out, mt,
                  meas, mbuf, rng, cws, pws, iws, bounds, REC[j], STATUS[j], EP[j], ES[j], ews,
                  emeas, sel, rsc, flag, XD[j])


@njit(parallel=True, nogil=True, error_model="numpy")
def run_batch_specialised(step, est, has_est: bool, K: int, dt: float, nsub: int, method: int,
                          rec_every: int, X, CS, P, ROBP, ROBC, pc, SC, refs, WEXT, CMD0, RNG,
                          bounds, n_meas: int, n_out: int, cws_size: int, pws_size: int, REC,
                          STATUS, EP, ES, ews_size: int, sel, rec_width: int, flag,
                          XD) -> None:
    """:func:`run_batch` specialised on the step (see :data:`run_steps_specialised`)."""
    N = X.shape[0]
    S = X.shape[1]
    for j in prange(N):
        cmd_prev, out, mt, meas, mbuf, cws, pws, iws, ews, emeas, rsc = _variant_scratch(
            int(SC[j, SC_DELAY]), S, n_meas, n_out, cws_size, pws_size, ews_size, rec_width)
        cmd_prev[:CMD0.shape[1]] = CMD0[j]
        rng = RNG[j:j + 1]
        run_steps_specialised(step, est, has_est, 0, K, dt, nsub, method, rec_every, X[j],
                              CS[j], P[j], ROBP[j], ROBC[j], pc, SC[j], refs,
                              WEXT[j % WEXT.shape[0]],
                              cmd_prev, out, mt, meas, mbuf, rng, cws, pws, iws, bounds,
                              REC[j], STATUS[j], EP[j], ES[j], ews, emeas, sel, rsc, flag,
                              XD[j])


class FamilyLoops:
    """The compiled loops of one plant family: ``run_steps`` and ``run_batch`` (the step and
    the estimator as function pointers, compiled once for their one signature and cached on
    disk), the Python loop's ``pre_step`` / ``post_step``, and loops specialised on a step
    that does not compile to :data:`STEP_SIG`."""

    def __init__(self, family: PlantFamily, run_steps, run_batch, pre, post, specialise):
        self.family = family
        self.run_steps = run_steps
        self.run_batch = run_batch
        self.pre_step = pre
        self.post_step = post
        self._specialise = specialise
        self._ready = [False, False]
        self._special: dict[str, object] = {}
        self._pointer_ok: dict[object, bool] = {}

    def ensure(self, batch: bool = False) -> None:
        """Compile (or load from the disk cache) the function-pointer loops for their one
        signature and freeze them (a call with a step dispatcher then converts it to
        :data:`STEP_TYPE` instead of specialising)."""
        if not self._ready[0]:
            self.run_steps.compile(_RUN_SIG.args)
            self.run_steps.disable_compile()
            self._ready[0] = True
        if batch and not self._ready[1]:
            self.run_batch.compile(_BATCH_SIG.args)
            self.run_batch.disable_compile()
            self._ready[1] = True

    def step_pointer_ok(self, step, batch: bool = False) -> bool:
        """True when the numba ``step`` compiles to :data:`STEP_SIG` (so the cached
        function-pointer loops can call it); compiles it for that signature if needed. The
        answer is remembered per step (the check costs ~30 us, a short run's whole budget)."""
        self.ensure(batch)
        known = self._pointer_ok.get(step)
        if known is not None:
            return known
        try:
            step.compile(STEP_SIG.args)
            ok = True
        except Exception:  # a step written for other types: use the specialised loops
            ok = False
        self._pointer_ok[step] = ok
        return ok

    def run_steps_specialised(self):
        """The loop specialised on the step dispatcher (compiled per step, per process)."""
        return self._specialised("run")

    def run_batch_specialised(self):
        """:meth:`run_steps_specialised` for batches."""
        return self._specialised("batch")

    def _specialised(self, which: str):
        if which not in self._special:
            self._special.update(zip(("run", "batch"), self._specialise(), strict=True))
        return self._special[which]


def _rebound(fn, name: str, bindings: dict, **options):
    """``fn``'s source compiled with other globals (``bindings``) under the qualified name
    ``name``: numba caches it on disk under that name, beside ``fn``'s own cache."""
    g = dict(fn.__globals__)
    g.update(bindings)
    clone = pytypes.FunctionType(fn.__code__, g, name, fn.__defaults__, fn.__closure__)
    clone.__qualname__ = name
    clone.__doc__ = fn.__doc__
    return njit(**options)(clone)


#: ``from X import a, b`` / ``from X import (a, b)`` statements (also inside functions)
_IMPORT_RE = re.compile(r"^[ \t]*from[ \t]+(\.*)([\w.]*)[ \t]+import[ \t]+(\([^)]*\)|[^\n]*)",
                        re.M)


def _compiled_in(value) -> bool:
    """True for what numba compiles into a caller: a jitted function, a module (its
    attributes), a numeric constant or a tuple of them (frozen at compile time)."""
    if isinstance(value, pytypes.ModuleType) or hasattr(value, "py_func"):
        return True
    if isinstance(value, bool | int | float | np.number):
        return True
    return isinstance(value, tuple) and all(_compiled_in(v) for v in value)


def _kernel_modules(family: PlantFamily) -> list[pytypes.ModuleType]:
    """The ``cdprkit`` modules whose code or constants the family loop inlines, sorted by
    name: the loop's own module and those of the five kernels, then, transitively, every
    module they import a jitted function, a submodule or a numeric constant from (the
    linkage kernels inline the dynamics and kinematics kernels, which read the packed-robot
    offsets of the model). Read from the modules' ``from ... import`` statements (how
    cdprkit imports)."""
    import importlib
    import sys

    roots = [getattr(f, "py_func", f).__module__ for f in
             (family.setup, family.measure, family.react, family.record, family.advance)]
    todo = [__name__, *roots]
    seen: dict[str, pytypes.ModuleType] = {}
    while todo:
        name = todo.pop()
        if name in seen or not name.startswith("cdprkit."):
            continue
        mod = seen[name] = sys.modules.get(name) or importlib.import_module(name)
        package = mod.__name__ if hasattr(mod, "__path__") else mod.__package__
        for dots, where, names in _IMPORT_RE.findall(inspect.getsource(mod)):
            base = (importlib.util.resolve_name(dots + where, package) if dots else where)
            if not base.startswith("cdprkit"):
                continue
            src = importlib.import_module(base)
            for item in re.sub(r"#[^\n]*", "", names).strip("() \n").split(","):
                attr = item.split(" as ")[0].strip()
                value = getattr(src, attr, None) if attr else None
                if isinstance(value, pytypes.ModuleType):
                    todo.append(value.__name__)
                elif _compiled_in(value):
                    todo.append(base)
    return [seen[k] for k in sorted(seen)]


def _family_tag(family: PlantFamily) -> str:
    """Family name and a hash of the source of every module the family loop inlines
    (:func:`_kernel_modules`): numba's cache checks only the loop's own file, so a changed
    kernel, or a changed kinematics or dynamics function a kernel inlines, must give the loop
    a new cache name."""
    h = hashlib.sha1()
    for mod in _kernel_modules(family):
        h.update(mod.__name__.encode())
        h.update(inspect.getsource(mod).encode())
    return f"{re.sub(r'[^0-9a-zA-Z_]', '_', family.name)}_{h.hexdigest()[:10]}"


_LOOPS: dict[str, FamilyLoops] = {}


def family_loops(family: PlantFamily | None = None) -> FamilyLoops:
    """The loops of ``family`` (default: the cable robots'), built once per process: the same
    loop source as :func:`run_steps` with the family's kernels inlined in place of the cable
    robots' (see :mod:`cdprkit.dynamics.family`)."""
    family = family or CABLE
    hit = _LOOPS.get(family.name)
    if hit is not None and hit.family is family:
        return hit
    if family is CABLE:
        loops = FamilyLoops(CABLE, run_steps, run_batch, pre_step, post_step,
                            lambda: (run_steps_specialised, run_batch_specialised))
    else:
        tag = _family_tag(family)
        kern = {"plant_setup": family.setup, "plant_measure": family.measure,
                "plant_react": family.react, "plant_record": family.record,
                "plant_advance": family.advance}
        inl = {"cache": True, "inline": "always", "error_model": "numpy"}
        pre = _rebound(pre_step.py_func, f"pre_step__{tag}", kern, **inl)
        post = _rebound(post_step.py_func, f"post_step__{tag}", kern, **inl)
        body = {**kern, "pre_step": pre, "post_step": post}
        run = _rebound(_run_steps, f"run_steps__{tag}", body, cache=True, nogil=True,
                       error_model="numpy")
        batch = _rebound(run_batch.py_func, f"run_batch__{tag}", {**body, "run_steps": run},
                         cache=True, parallel=True, nogil=True, error_model="numpy")

        def specialise():
            srun = _rebound(_run_steps, f"run_steps_sp__{tag}", body, nogil=True,
                            error_model="numpy")
            sbatch = _rebound(run_batch.py_func, f"run_batch_sp__{tag}",
                              {**body, "run_steps": srun}, parallel=True, nogil=True,
                              error_model="numpy")
            return srun, sbatch

        loops = FamilyLoops(family, run, batch, pre, post, specialise)
    _LOOPS[family.name] = loops
    return loops


def ensure_loops(batch: bool = False) -> None:
    """Compile (or load) the cable robots' function-pointer loops (see
    :meth:`FamilyLoops.ensure`)."""
    family_loops().ensure(batch)


def step_pointer_ok(step, batch: bool = False) -> bool:
    """:meth:`FamilyLoops.step_pointer_ok` of the cable robots' loops."""
    return family_loops().step_pointer_ok(step, batch)
