"""Tension distribution: which cable tensions balance the wrench on the platform.

Convention: ``W t + w = 0`` with ``W`` (n, m) the structure matrix of
:func:`cdprkit.kinematics.structure_matrix` and ``w`` (n,) the external wrench on the
platform (its weight plus any applied wrench, forces in N, moments in N m, in the robot's
DOF). The cables must produce ``f = -w``.

Methods (by name, see :data:`METHODS`):

``closed-form``
    Pott, Bruckmann, Mikelsons (ARK 2009): the solution nearest to the mid-range tensions,
    bounds checked afterwards.
``improved-closed-form``
    Pott (ARK 2013): clamp the worst violating cable at its bound and re-solve, at most
    ``m - n`` times. Compiled (:func:`cdprkit.statics._kernels.icf_into`).
``qp``
    ``min |t - t_ref|^2`` s.t. ``W t = f``, ``t_min <= t <= t_max``, solved with daqp; the
    active set daqp returns (tensions within ``SNAP_TOL (t_max - t_min)`` of a bound) is
    polished by an exact equality-constrained solve. When daqp finds the QP infeasible the
    result carries the least-violation tensions: within bounds, ``|W t - f|`` minimal (BVLS).
``barycenter``
    ``m = n + 2`` only: centroid of the feasible polygon in the null space (Gouttefarde et al.,
    IEEE T-RO 2015). Compiled.
``least-squares``
    ``min |W t - f|`` s.t. bounds (scipy BVLS); the method of under-actuated robots
    (``m < n + 1``), whose residual is in general not zero.
``pseudo-inverse``
    ``t = W^+ f`` without bounds (seed 001), reported infeasible if it violates a bound.

No method reports a tension outside ``[t_min, t_max]`` as feasible.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import lru_cache
from typing import Any, NamedTuple

import numpy as np

from .._entry import FastCall
from ..errors import InputError, UnknownNameError
from ..kinematics import structure_matrix
from ..kinematics._kernels import pose_to_frame
from ..kinematics.inverse import robot_constants
from ..kinematics.poses import as_poses
from ..model.robot import Robot
from . import _fused as SF
from . import _kernels as K

METHODS = ("improved-closed-form", "closed-form", "qp", "barycenter", "least-squares",
           "pseudo-inverse")
STATUS_NAMES = {0: "feasible", 1: "infeasible", 2: "rank-deficient"}
RESIDUAL_TOL = SF.RESIDUAL_TOL  # 1e-9, relative to 1 + |w|: the wrench equation holds to this
SNAP_TOL = 1e-7  # relative to t_max - t_min: QP tensions this close to a bound are put on it


class TensionResult(NamedTuple):
    """Tensions of one pose and their status.

    An immutable named tuple (built in one ``tuple.__new__`` on the fast path: a frozen
    dataclass's ``__init__`` cost a third of the compiled solve).

    Attributes
    ----------
    tensions : (m,) cable tensions (N). Within ``[t_min, t_max]`` whenever ``feasible``.
    feasible : True iff ``W t + w = 0`` (to ``RESIDUAL_TOL``) and every bound holds.
    method : name of the method that produced ``tensions``.
    residual : ``|W t + w|`` (N, N m mixed Euclidean norm).
    violations : ``(cable name, "t_min" | "t_max", amount in N)`` for every violated bound.
    status : ``"feasible"``, ``"infeasible"`` or ``"rank-deficient"``.
    wrench : (n,) external wrench ``w`` that was balanced (weight included if requested).
    reason : a sentence saying why an infeasible result is infeasible ("" when feasible).
    """

    tensions: np.ndarray
    feasible: bool
    method: str
    residual: float
    violations: list[tuple[str, str, float]]
    status: str
    wrench: np.ndarray
    reason: str = ""

    def as_dict(self) -> dict[str, Any]:
        """JSON-ready dict with the CLI keys."""
        return {"tensions": self.tensions, "feasible": bool(self.feasible),
                "method": self.method, "residual": float(self.residual),
                "violations": [{"cable": c, "bound": b, "amount": float(a)}
                               for c, b, a in self.violations],
                "status": self.status, "wrench": self.wrench, "reason": self.reason}


@dataclass(frozen=True)
class BatchTensionResult:
    """Tensions of a batch of poses (leading dimensions ``...``).

    Attributes
    ----------
    tensions : (..., m) N. feasible : (...,) bool. residual : (...,) ``|W t + w|``.
    status : (...,) int, 0 feasible, 1 infeasible, 2 rank deficient. method : str.
    wrench : (..., n) external wrenches balanced.
    """

    tensions: np.ndarray
    feasible: np.ndarray
    residual: np.ndarray
    status: np.ndarray
    method: str
    wrench: np.ndarray = field(repr=False)


# --------------------------------------------------------------------------- inputs
def tension_limits(robot: Robot, t_min: object = None, t_max: object = None
                   ) -> tuple[np.ndarray, np.ndarray]:
    """The robot's tension limits (m,) each, with optional overrides (scalar or (m,), N).

    Raises
    ------
    InputError
        Wrong length, non-finite or negative values, or ``t_min >= t_max`` for a cable.
    """
    m = robot.n_cables
    out = []
    for name, val, default in (("t_min", t_min, robot.t_min), ("t_max", t_max, robot.t_max)):
        if val is None:
            out.append(np.array(default, float))
            continue
        try:
            a = np.asarray(val, dtype=float)
        except (TypeError, ValueError):
            raise InputError(f"{name} must be a number or {m} numbers, got {val!r}") from None
        if a.ndim == 0:
            a = np.full(m, float(a))
        if a.shape != (m,):
            raise InputError(f"{name} needs 1 or {m} values (one per cable), got {a.size}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name} must be finite, got {a.tolist()}")
        if np.any(a < 0):
            raise InputError(f"{name} must not be negative (cables only pull), got "
                             f"{a.tolist()} N")
        out.append(a)
    lo, hi = out
    bad = np.nonzero(lo >= hi)[0]
    if bad.size:
        i = int(bad[0])
        raise InputError(f"tension limits of cable {robot.cable_names[i]}: t_min = {lo[i]:g} N "
                         f"must be below t_max = {hi[i]:g} N (fmin < fmax)")
    return lo, hi


def _as_wrench(robot: Robot, wrench: object, lead: tuple[int, ...]) -> np.ndarray:
    n = robot.n_dof
    if wrench is None:
        return np.zeros(lead + (n,))
    try:
        w = np.asarray(wrench, dtype=float)
    except (TypeError, ValueError):
        raise InputError(f"wrench must be numbers, got {wrench!r}") from None
    if w.ndim == 0 or w.shape[-1] != n:
        got = w.shape[-1] if w.ndim else 1
        raise InputError(f"wrench of robot {robot.name!r} needs {n} components (one per DOF "
                         f"{robot.dof_names}: forces in N, moments in N m), got {got}")
    if not np.all(np.isfinite(w)):
        raise InputError("wrench contains non-finite values (nan or inf)")
    try:
        return np.broadcast_to(w, lead + (n,)).copy()
    except ValueError:
        raise InputError(f"wrench shape {w.shape} does not match the poses {lead}") from None


def gravity_wrench(robot: Robot, poses: object) -> np.ndarray:
    """Weight of the platform as a wrench in the robot's DOF, (..., n) for poses (..., n).

    Parameters
    ----------
    robot : Robot
    poses : array_like (..., n)
        Positions (m) and angles (rad); bounds are not checked.

    Returns
    -------
    ndarray (..., n)
        ``w_g = [m g ; (R c) x m g]`` restricted to the DOF (N, N m), with ``c`` the centre of
        mass in the platform frame and ``g`` the robot's gravity (world frame). A planar
        robot keeps the in-plane components ``(F_x, F_y[, M_z])``: a horizontal planar robot
        with ``g = (0, 0, -9.81)`` gets zero.

    Notes
    -----
    The moment is taken about the platform frame origin, the point the structure matrix's
    moments refer to (``W[:, i] = [u_i ; R b_i x u_i]``).
    """
    q = as_poses(robot, poses, check_bounds=False)
    n = robot.n_dof
    flat = q.reshape(-1, n)
    out = np.empty_like(flat)
    p = np.empty(3)
    R = np.empty((3, 3))
    com = np.ascontiguousarray(robot.com, dtype=float)
    g = np.ascontiguousarray(robot.gravity, dtype=float)
    code = robot.motion.code
    for k in range(flat.shape[0]):
        pose_to_frame(code, flat[k], p, R)
        K.gravity_wrench_into(code, R, robot.mass, com, g, out[k])
    return out.reshape(q.shape)


# --------------------------------------------------------------------------- null space
def null_space(W: object, rtol: float = 1e-10) -> np.ndarray:
    """Orthonormal basis of the null space of ``W``.

    Parameters
    ----------
    W : array_like (n, m) or (..., n, m)

    Returns
    -------
    ndarray (m, m - r) for one matrix of rank ``r``; for a batch (..., m, m - n), assuming
    full row rank (use one matrix at a time near singular poses).

    Notes
    -----
    From the SVD ``W = U S V^T``: the last ``m - r`` right singular vectors. Any tension
    ``t = t_p + N lambda`` adds the internal force ``N lambda`` (pretension) without changing
    the wrench, since ``W N = 0``.
    """
    A = np.asarray(W, dtype=float)
    if A.ndim < 2:
        raise InputError(f"W must be a matrix (n, m), got shape {A.shape}")
    n, m = A.shape[-2:]
    _, s, Vt = np.linalg.svd(A, full_matrices=True)
    if A.ndim == 2:
        r = int(np.sum(s > rtol * max(s[0] if s.size else 0.0, 1e-300)))
        return Vt[r:].T.copy()
    return np.swapaxes(Vt[..., min(n, m):, :], -1, -2).copy()


def decompose(W: object, w: object) -> tuple[np.ndarray, np.ndarray]:
    """The ``W^+ f + N lambda`` decomposition of every solution of ``W t + w = 0``.

    Parameters
    ----------
    W : (n, m) structure matrix. w : (n,) external wrench (N, N m).

    Returns
    -------
    t_p : (m,) minimum-norm solution ``W^+ f`` with ``f = -w`` (N).
    N : (m, m - r) orthonormal null-space basis (:func:`null_space`).

    Notes
    -----
    ``t(lambda) = W^+ f + N lambda`` (e.g. seed 004: ``tau_d = J^+ f_d + Q``); choose
    ``lambda`` to keep every cable above ``t_min`` (see :func:`with_pretension`).
    """
    A = np.asarray(W, dtype=float)
    f = -np.asarray(w, dtype=float)
    return np.linalg.pinv(A) @ f, null_space(A)


def with_pretension(W: object, w: object, t_min: object, t_max: object | None = None
                    ) -> np.ndarray:
    """``W^+ f + N lambda`` with the smallest ``lambda`` (least squares) lifting every cable to
    at least ``t_min``; a convenience for controllers (not a feasibility test: use
    :func:`solve` for that). Returns (m,) tensions (N), clipped to ``t_max`` if given."""
    tp, N = decompose(W, w)
    lo = np.broadcast_to(np.asarray(t_min, float), tp.shape)
    if N.shape[1] == 0:
        t = tp
    else:
        from scipy.optimize import linprog

        # minimise sum(N lambda) s.t. tp + N lambda >= t_min
        res = linprog(N.sum(axis=0), A_ub=-N, b_ub=tp - lo, bounds=[(None, None)] * N.shape[1])
        t = tp + N @ res.x if res.status == 0 else tp
    if t_max is not None:
        t = np.minimum(t, np.broadcast_to(np.asarray(t_max, float), t.shape))
    return t


# --------------------------------------------------------------------------- solvers
def _qp(W: np.ndarray, f: np.ndarray, lo: np.ndarray, hi: np.ndarray, tref: np.ndarray
        ) -> tuple[np.ndarray, int]:
    """Bounded least-distance QP with daqp, then an exact solve on its active set."""
    import daqp

    n, m = W.shape
    H = np.eye(m)
    c = -tref
    bu = np.concatenate([hi, f])
    bl = np.concatenate([lo, f])
    sense = np.concatenate([np.zeros(m, np.int32), np.full(n, 5, np.int32)])
    x, _, flag, _ = daqp.solve(H, c, np.ascontiguousarray(W), bu, bl, sense)
    if flag < 1:  # infeasible: the tensions within bounds that violate W t = f the least
        return _least_squares(W, f, lo, hi), 1
    x = np.asarray(x, float)
    tol = SNAP_TOL * (hi - lo)  # relative to the span: a narrow band must not snap whole
    at_lo = x <= lo + tol
    at_hi = x >= hi - tol
    free = ~(at_lo | at_hi)
    t = np.where(at_lo, lo, np.where(at_hi, hi, x))
    if free.any():
        Wf = W[:, free]
        rhs = f - W[:, ~free] @ t[~free] - Wf @ tref[free]
        t[free] = tref[free] + np.linalg.lstsq(Wf, rhs, rcond=None)[0]
    if np.all(t >= lo - 1e-12 * (1 + np.abs(hi))) and np.all(t <= hi * (1 + 1e-12)):
        return np.clip(t, lo, hi), 0
    return np.clip(x, lo, hi), 0


def _least_squares(W: np.ndarray, f: np.ndarray, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    from scipy.optimize import lsq_linear

    res = lsq_linear(W, f, bounds=(lo, hi), method="bvls", tol=1e-13, max_iter=1000)
    return np.clip(res.x, lo, hi)


def solve(W: object, w: object, t_min: object, t_max: object, *,
          method: str = "improved-closed-form", t_ref: object = None,
          cable_names: tuple[str, ...] | None = None) -> TensionResult:
    """Tension distribution for a given structure matrix (no robot needed).

    Parameters
    ----------
    W : (n, m) structure matrix (``W t + w = 0``).
    w : (n,) external wrench on the platform (N, N m), weight included.
    t_min, t_max : (m,) tension bounds (N), ``0 <= t_min < t_max``.
    method : one of :data:`METHODS`.
    t_ref : (m,) reference tensions for ``qp`` (N); default mid-range ``(t_min + t_max) / 2``.
    cable_names : names used in ``violations`` (default ``c1 ... cm``).

    Returns
    -------
    TensionResult

    Notes
    -----
    See the module docstring for each method's equation and source. ``feasible`` is
    recomputed here from the returned tensions: every bound must hold exactly and
    ``|W t + w| <= RESIDUAL_TOL (1 + |w|)``.
    """
    improved = _CLOSED_FORMS.get(method)
    if improved is not None:
        # the fast path (inline: a function call is a tenth of it): float64 C-ordered
        # writable arrays W (n, m > n), w (n,), t_min, t_max (m,), a closed form, one fused
        # kernel. Its one compiled signature makes the dispatcher refuse anything else
        # (another dtype or layout, a read-only array, a list) with TypeError, the kernel
        # checks the shapes and the feasibility: no test here costs a Python attribute lookup.
        try:
            t = _empty(W.shape[1])  # type: ignore[union-attr]
            st, code, residual, wnorm = SF.solve_cf(W, w, t_min, t_max, improved, t)
        except (AttributeError, IndexError, TypeError):
            st = 1  # SF.FALLBACK
        if st == 0:  # SF.OK: feasible
            return _tuple_new(TensionResult, (t, True, method, residual, [], "feasible", w, ""))
        if st == 2:  # SF.INFEASIBLE
            return _result(t, code, method, residual, wnorm, t_min, t_max,
                           cable_names or tuple(f"c{i + 1}" for i in range(t.shape[0])), w)
    A = np.ascontiguousarray(np.asarray(W, dtype=float))
    wv = np.asarray(w, dtype=float)
    if A.ndim != 2:
        raise InputError(f"W must be (n, m), got shape {A.shape}")
    n, m = A.shape
    if wv.shape != (n,):
        raise InputError(f"wrench needs {n} components, got {wv.size}")
    lo = np.ascontiguousarray(np.broadcast_to(np.asarray(t_min, float), (m,)))
    hi = np.ascontiguousarray(np.broadcast_to(np.asarray(t_max, float), (m,)))
    names = cable_names or tuple(f"c{i + 1}" for i in range(m))
    if method not in METHODS:
        raise UnknownNameError(f"unknown tension method {method!r}; known: {', '.join(METHODS)}")
    f = np.ascontiguousarray(-wv)
    t = np.empty(m)
    if method in ("improved-closed-form", "closed-form", "qp") and m < n + 1:
        method = "least-squares"  # under-actuated: the wrench cannot in general be balanced
    if method == "improved-closed-form":
        code = K.icf_into(A, f, lo, hi, t, np.empty(K.icf_workspace_size(n, m)))
    elif method == "closed-form":
        code = K.closed_form_into(A, f, lo, hi, t, np.empty(K.icf_workspace_size(n, m)))
    elif method == "barycenter":
        if m != n + 2:
            raise InputError(f"method 'barycenter' needs m = n + 2 cables (here n = {n}, "
                             f"m = {m}); use 'qp' or 'improved-closed-form'")
        code = K.barycenter_into(A, f, lo, hi, t, np.empty(K.barycenter_workspace_size(n, m)))
    elif method == "qp":
        tr = 0.5 * (lo + hi) if t_ref is None else np.broadcast_to(
            np.asarray(t_ref, float), (m,)).astype(float)
        if np.linalg.matrix_rank(A) < n:
            code = 2
            t[:] = np.clip(tr, lo, hi)
        else:
            t, code = _qp(A, f, lo, hi, tr)
    elif method == "least-squares":
        t = _least_squares(A, f, lo, hi)
        code = 0
    else:  # pseudo-inverse
        t = np.linalg.pinv(A) @ f
        code = 0
    if code == 2:
        t = np.full(m, np.nan)
        return TensionResult(t, False, method, float("nan"), [], "rank-deficient", wv,
                             "the structure matrix is rank deficient (singular pose): no "
                             "tension distribution exists")
    residual, wnorm = SF.residual_norms(A, np.ascontiguousarray(t, dtype=float),
                                        np.ascontiguousarray(wv))
    return _result(t, code, method, residual, wnorm, lo, hi, names, wv)


_CLOSED_FORMS = {"improved-closed-form": True, "closed-form": False}
_F64 = np.dtype(np.float64)
_tuple_new = tuple.__new__
_empty = np.empty
#: the fused one-pose kernel of :func:`distribute`, past its dispatcher once compiled (its
#: fast path checks every argument's type: a float64 C-contiguous pose of the robot's shape,
#: the robot's own constants, fresh outputs)
_DISTRIBUTE_CF = FastCall(SF.distribute_cf)


def _result(t: np.ndarray, code: int, method: str, residual: float, wnorm: float,
            lo: np.ndarray, hi: np.ndarray, names: tuple[str, ...], wv: np.ndarray
            ) -> TensionResult:
    """The :class:`TensionResult` of tensions ``t`` found with status ``code`` (0 or 1)."""
    m = t.shape[0]
    reason = ""
    violations: list[tuple[str, str, float]] = []
    for i in range(m):
        if t[i] < lo[i]:
            violations.append((names[i], "t_min", float(lo[i] - t[i])))
        elif t[i] > hi[i]:
            violations.append((names[i], "t_max", float(t[i] - hi[i])))
    ok_res = residual <= RESIDUAL_TOL * (1.0 + wnorm)
    feasible = bool(code == 0 and not violations and ok_res)
    if not feasible:
        if violations:
            reason = "tensions violate their bounds: " + ", ".join(
                f"{c} {'below t_min' if b == 't_min' else 'above t_max'} by {a:.4g} N"
                for c, b, a in violations)
        elif not ok_res:
            reason = (f"the cables cannot balance the wrench within bounds (residual "
                      f"{residual:.4g})")
        else:
            reason = f"method {method!r} found no tensions within bounds"
    return TensionResult(t, feasible, method, residual, violations,
                         "feasible" if feasible else "infeasible", wv, reason)


def distribute(robot: Robot, pose: object, wrench: object = None, *,
               method: str = "improved-closed-form", gravity: bool = True,
               t_min: object = None, t_max: object = None, t_ref: object = None,
               check_bounds: bool = True) -> TensionResult:
    """Tension distribution of ``robot`` at one pose.

    Parameters
    ----------
    robot : Robot
    pose : (n,) positions (m) and angles (rad).
    wrench : (n,) external wrench on the platform in its DOF (N, N m), added to the weight;
        default zero.
    method : one of :data:`METHODS`; under-actuated robots (``m < n + 1``) use
        ``least-squares`` for the closed forms and ``qp``.
    gravity : include the platform weight (:func:`gravity_wrench`).
    t_min, t_max : tension limit overrides (scalar or (m,), N); default the robot's.
    t_ref : (m,) reference tensions of ``qp`` (N), default mid-range.
    check_bounds : refuse poses outside the robot's bounds.

    Returns
    -------
    TensionResult
        ``W t + w = 0`` with ``w = w_g + wrench``; see :func:`solve`.

    Raises
    ------
    PoseError, InputError, UnknownNameError, KinematicsError (singular pose).
    """
    if method in _CLOSED_FORMS and wrench is None and t_min is None and t_max is None:
        p = pose
        if type(p) is not np.ndarray or p.dtype is not _F64:
            try:
                p = np.asarray(pose, dtype=float)
            except (TypeError, ValueError):
                p = None  # the general path names the problem
        res = None if p is None else _distribute_fast(robot, p, method, gravity, check_bounds)
        if res is not None:
            return res
    q = as_poses(robot, pose, check_bounds=check_bounds)
    if q.ndim != 1:
        raise InputError(f"distribute takes one pose ({robot.n_dof} values); use "
                         "distribute_batch for several")
    lo, hi = tension_limits(robot, t_min, t_max)
    w = _as_wrench(robot, wrench, ())
    if gravity:
        w = w + gravity_wrench(robot, q)
    W = structure_matrix(robot, q, check_bounds=False)
    return solve(W, w, lo, hi, method=method, t_ref=t_ref, cable_names=robot.cable_names)


@dataclass(frozen=True, eq=False)
class _StaticsConstants:
    """Writable copies of a robot's statics constants for :func:`_distribute_fast`; ``S``
    the tension bounds, mass, centre of mass and gravity packed for the kernel
    (:func:`~._fused.pack_statics`)."""

    t_min: np.ndarray
    t_max: np.ndarray
    names: tuple[str, ...]
    S: np.ndarray


@lru_cache(maxsize=256)
def _statics_constants(robot: Robot) -> _StaticsConstants:
    lo, hi = tension_limits(robot)
    return _StaticsConstants(np.array(lo, float), np.array(hi, float), tuple(robot.cable_names),
                             SF.pack_statics(lo, hi, float(robot.mass), robot.com,
                                             robot.gravity))


def _distribute_fast(robot: Robot, pose: np.ndarray, method: str, gravity: bool,
                     check_bounds: bool) -> TensionResult | None:
    """:func:`distribute` of one float64 pose with the robot's own limits, no extra wrench
    and a closed form, in one fused kernel; None to take the general path."""
    c = robot_constants(robot)
    if pose.shape != c.shape or c.m < c.n + 1 or not pose.flags.c_contiguous:
        return None
    s = _statics_constants(robot)
    t = _empty(c.m)
    w = _empty(c.n)
    st, code, residual, wnorm = _DISTRIBUTE_CF.fn(c.code, pose, c.K, bool(check_bounds), s.S,
                                                  bool(gravity), _CLOSED_FORMS[method], t, w)
    if st != 0:  # SF.OK
        return None
    if code == 0 and residual <= RESIDUAL_TOL * (1.0 + wnorm):
        return _tuple_new(TensionResult, (t, True, method, residual, [], "feasible", w, ""))
    return _result(t, code, method, residual, wnorm, s.t_min, s.t_max, s.names, w)


def distribute_batch(robot: Robot, poses: object, wrenches: object = None, *,
                     method: str = "improved-closed-form", gravity: bool = True,
                     t_min: object = None, t_max: object = None, t_ref: object = None,
                     check_bounds: bool = True) -> BatchTensionResult:
    """Tension distribution of a batch of poses (..., n), wrenches (..., n) or (n,).

    The closed forms run compiled and in parallel (:func:`~._kernels.icf_batch`); the other
    methods call :func:`solve` per pose. ``result.tensions[i]`` equals
    ``distribute(robot, poses[i], wrenches[i], ...).tensions``.
    """
    q = as_poses(robot, poses, check_bounds=check_bounds)
    lead = q.shape[:-1]
    n, m = robot.n_dof, robot.n_cables
    lo, hi = tension_limits(robot, t_min, t_max)
    w = _as_wrench(robot, wrenches, lead)
    if gravity:
        w = w + gravity_wrench(robot, q)
    W = structure_matrix(robot, q, check_bounds=False)
    Wf = np.ascontiguousarray(W.reshape(-1, n, m))
    wf = w.reshape(-1, n)
    N = Wf.shape[0]
    if method not in METHODS:
        raise UnknownNameError(f"unknown tension method {method!r}; known: {', '.join(METHODS)}")
    if method in ("improved-closed-form", "closed-form") and m >= n + 1:
        T = np.empty((N, m))
        st = np.empty(N, np.int64)
        K.icf_batch(Wf, np.ascontiguousarray(-wf), lo, hi, T, st,
                    method == "improved-closed-form")
        T[st == 2] = np.nan
        res = np.linalg.norm(np.einsum("kij,kj->ki", Wf, T) + wf, axis=1)
        inb = np.all((T >= lo) & (T <= hi), axis=1)
        feas = (st == 0) & inb & (res <= RESIDUAL_TOL * (1 + np.linalg.norm(wf, axis=1)))
        used = method
    else:
        T = np.empty((N, m))
        st = np.empty(N, np.int64)
        feas = np.empty(N, bool)
        res = np.empty(N)
        used = method
        for k in range(N):
            r = solve(Wf[k], wf[k], lo, hi, method=method, t_ref=t_ref,
                      cable_names=robot.cable_names)
            T[k], feas[k], res[k] = r.tensions, r.feasible, r.residual
            st[k] = {"feasible": 0, "infeasible": 1, "rank-deficient": 2}[r.status]
            used = r.method
    return BatchTensionResult(T.reshape(lead + (m,)), feas.reshape(lead),
                              res.reshape(lead), st.reshape(lead), used, w)


def icf_numpy(W: np.ndarray, f: np.ndarray, t_min: np.ndarray, t_max: np.ndarray,
              improved: bool = True) -> tuple[np.ndarray, int]:
    """Plain-NumPy (improved) closed form, the reference of the compiled kernel.

    Same equations as :func:`~._kernels.icf_into` (``W t = f``, ``f = -w``) written with
    ``np.linalg.pinv``; returns ``(t, status)`` with status 0 / 1 / 2.
    """
    n, m = W.shape
    if m < n or np.linalg.matrix_rank(W) < n:
        return np.full(m, np.nan), 2
    t = np.empty(m)
    free = np.ones(m, bool)
    fr = np.array(f, float)
    tm = 0.5 * (t_min + t_max)
    for _ in range((m - n if improved else 0) + 1):
        Wf = W[:, free]
        if np.linalg.matrix_rank(Wf) < n:
            return t, 1
        t[free] = tm[free] + np.linalg.pinv(Wf) @ (fr - Wf @ tm[free])
        tol = K.BOUND_TOL * (1 + np.abs(t_max))
        low = np.where(free, t_min - t, -np.inf)
        high = np.where(free, t - t_max, -np.inf)
        v = np.maximum(low, high)
        i = int(np.argmax(v))
        if v[i] <= tol[i]:
            return np.clip(t, t_min, t_max), 0
        if free.sum() <= n or not improved:
            return t, 1
        b = t_min[i] if low[i] >= high[i] else t_max[i]
        t[i] = b
        free[i] = False
        fr = fr - W[:, i] * b
    return t, 1
