"""Forward kinematics: the pose from cable lengths (or motor angles).

Two families:

* :func:`fk` - Levenberg-Marquardt with the analytic Jacobian ``dL/dq = -W^T G(q)``, warm
  started from a guess, for every robot (pulleys included). It never returns a wrong pose
  silently: the result carries ``converged``, ``iterations`` and ``residual`` (largest
  cable-length mismatch, m).
* :func:`fk_closed_form` - exact solutions for point-exit translational robots with four
  cables: the planar 4-cable robot (linear least squares on differences of squared
  lengths) and the suspended 4-cable robot of seed 004 (three cables give the position, the
  fourth is a consistency check).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

from .._entry import FastCall
from ..errors import InputError, KinematicsError
from ..model.robot import Robot
from ..model.spec import Motion
from . import _fused as F
from . import _kernels as K
from .inverse import robot_constants
from .motor import lengths_from_motor_angles
from .poses import as_poses

FK_PARALLEL_THRESHOLD = 64  # fewer length sets than this run serially (no thread start-up)


@dataclass(frozen=True)
class FKResult:
    """Forward kinematics of a batch (leading dimensions ``...``).

    Attributes
    ----------
    pose : (..., n) solution (m, rad); the last iterate when not converged. Angles are
        canonical (in [-pi, pi), Euler beta in [-pi/2, pi/2]; see
        :func:`~cdprkit.kinematics._kernels.canonical_angles`).
    converged : (...) bool, residual below the tolerance AND the pose inside the robot's
        bounds (a mirror solution above the anchors of a suspended robot is not a
        measurement of the platform).
    iterations : (...) int, solver iterations (0 for closed form).
    residual : (...) float, largest |L(pose) - lengths| (m).
    in_bounds : (...) bool, the pose lies inside ``[robot.lower, robot.upper]``.

    Notes
    -----
    For an under-actuated robot (fewer cables than DOF, e.g. ``underactuated4``) the lengths do
    not determine the pose: ``converged`` then means that *a* pose inside the bounds has these
    lengths, not that it is the platform's pose.
    """

    pose: np.ndarray
    converged: np.ndarray
    iterations: np.ndarray
    residual: np.ndarray
    in_bounds: np.ndarray


_new = object.__new__
_F64 = np.dtype(np.float64)
#: the fused one-pose kernel, past its dispatcher once compiled (:func:`_fk_fast` checks
#: every argument's type: float64 C-contiguous lengths and guess of the robot's shapes, the
#: robot's own constants, a fresh output; ``max_iter`` int, ``tol`` float)
_FK_ONE = FastCall(F.fk_one)


def _fk_fast(robot: Robot, L: np.ndarray, guess: object, max_iter: int,
             tol: float) -> FKResult | None:
    """One length set (m,) and a guess (n,) (float64 arrays, or None for home) through one
    fused kernel (:func:`~cdprkit.kinematics._fused.fk_one`); None to take the general path.
    The result is the general path's, field by field (0-d arrays for one pose)."""
    c = robot_constants(robot)
    if L.shape != (c.m,):
        return None
    if guess is None:
        g = c.home
    elif (type(guess) is np.ndarray and guess.dtype is _F64 and guess.shape == c.shape
          and guess.flags.c_contiguous):
        g = guess
    else:
        return None
    q = np.empty(c.n)
    st, it, r, _stat, inside = _FK_ONE.fn(c.code, L, g, c.C, c.lower, c.upper, max_iter, tol,
                                          q)
    if st != F.OK:
        return None
    res = _new(FKResult)
    d = res.__dict__  # FKResult(...) without the frozen-dataclass __init__: the same object
    d["pose"] = q
    d["converged"] = np.array(r <= tol and inside)
    d["iterations"] = np.array(it, np.int64)
    d["residual"] = np.array(r)
    d["in_bounds"] = np.array(inside)
    return res


@njit(cache=True)
def _in_bounds_kernel(Q: np.ndarray, lo: np.ndarray, hi: np.ndarray, out: np.ndarray) -> None:
    """``out[k]`` = every component of ``Q[k]`` in ``[lo, hi]`` widened by 1e-9 (1 + span)."""
    for k in range(Q.shape[0]):
        ok = True
        for a in range(Q.shape[1]):
            slack = 1e-9 * (1.0 + abs(hi[a] - lo[a]))
            if not (lo[a] - slack <= Q[k, a] <= hi[a] + slack):
                ok = False
                break
        out[k] = ok


def _in_bounds(robot: Robot, q: np.ndarray) -> np.ndarray:
    """(...) bool: every component of ``q`` (..., n) inside the bounds (1e-9 slack)."""
    q = np.asarray(q, dtype=float)
    Q = np.ascontiguousarray(q.reshape(-1, robot.n_dof))
    out = np.empty(Q.shape[0], np.bool_)
    _in_bounds_kernel(Q, robot.lower, robot.upper, out)
    return out.reshape(q.shape[:-1])


def _lengths(robot: Robot, lengths: object) -> np.ndarray:
    L = np.asarray(lengths, dtype=float)
    if L.ndim == 0 or L.shape[-1] != robot.n_cables:
        got = L.shape[-1] if L.ndim else 1
        raise InputError(f"lengths of robot {robot.name!r} need {robot.n_cables} values "
                         f"(one per cable), got {got}")
    # one pass each for min and max (nan propagates through min): cheap for a single pose
    if not (L.min() > 0 and L.max() < np.inf):
        raise InputError("lengths must be finite and positive (metres)")
    return L


def fk(robot: Robot, lengths: object, guess: object | None = None, *, max_iter: int = 100,
       tol: float = 1e-10) -> FKResult:
    """Numerical forward kinematics of cable lengths (..., m).

    Parameters
    ----------
    lengths : array_like (..., m)
        Cable lengths (m).
    guess : array_like (..., n) or (n,), optional
        Warm start (default: the robot's home pose).
    max_iter : int
        Iteration bound per pose.
    tol : float
        Convergence tolerance on the largest cable-length residual (m). With measured,
        inconsistent lengths of a redundant robot the residual cannot reach zero: raise
        ``tol`` to the measurement accuracy.

    Returns
    -------
    FKResult
    """
    if max_iter < 1:
        raise InputError("max_iter must be >= 1")
    if not tol > 0:
        raise InputError("tol must be > 0")
    if type(lengths) is np.ndarray and lengths.dtype is _F64 and lengths.flags.c_contiguous:
        res = _fk_fast(robot, lengths, guess, int(max_iter), float(tol))
        if res is not None:
            return res
    L = _lengths(robot, lengths)
    lead = L.shape[:-1]
    n, m = robot.n_dof, robot.n_cables
    Lf = np.ascontiguousarray(L.reshape(-1, m))
    N = Lf.shape[0]
    if guess is None:
        Q = np.tile(robot.home_pose, (N, 1))
    else:
        g = as_poses(robot, guess, check_bounds=False, name="guess")
        # always a fresh, writable copy: the kernel updates it in place (a broadcast view is
        # read-only, and the caller's guess must not be modified)
        if g.shape != lead + (n,):
            g = np.broadcast_to(g, lead + (n,))
        Q = np.array(g, dtype=float, order="C").reshape(N, n)
    iters = np.empty(N, np.int64)
    resid = np.empty(N)
    stat = np.empty(N, np.bool_)
    kern = K.fk_batch if N >= FK_PARALLEL_THRESHOLD else K.fk_serial
    kern(robot.motion.code, Lf, robot.geom, Q, max_iter, tol, iters, resid, stat,
         K.workspace_size(n, m))
    inside = _in_bounds(robot, Q)
    conv = (resid <= tol) & inside
    return FKResult(Q.reshape(lead + (n,)), conv.reshape(lead), iters.reshape(lead),
                    resid.reshape(lead), inside.reshape(lead))


def fk_from_motor_angles(robot: Robot, motor_angles: object, guess: object | None = None,
                         **kwargs: float) -> FKResult:
    """FK from motor angles (..., m) in rad: angles -> lengths -> pose (as seed 000 measures)."""
    return fk(robot, lengths_from_motor_angles(robot, motor_angles), guess, **kwargs)


def has_closed_form(robot: Robot) -> bool:
    """True for point-exit translational robots with 4 cables (planar or spatial)."""
    return (robot.motion in (Motion.planar_point, Motion.spatial_point)
            and robot.n_cables == 4 and not robot.has_pulleys)


def fk_closed_form(robot: Robot, lengths: object, *, tol: float = 1e-9) -> FKResult:
    """Closed-form FK of a 4-cable translational robot with point exits.

    Notes
    -----
    With ``c_i = a_i - b_i`` (the attachment offsets do not rotate),
    ``|p - c_i|^2 = L_i^2``. Subtracting the first equation from the others gives the linear
    system ``2 (c_i - c_1)^T p = L_1^2 - L_i^2 + |c_i|^2 - |c_1|^2``.

    * planar (x, y): three equations in two unknowns, solved by least squares; the
      consistency residual is reported.
    * spatial (x, y, z), seed 004 sec. III-B: cables 1-3 give the position. If the three
      centres' differences span only x-y (all exits at one height, as ARAS-CAM) the linear
      system gives (x, y) and ``z = z_1 - sqrt(L_1^2 - (x - x_1)^2 - (y - y_1)^2)`` (the
      platform hangs below); in general it is sphere trilateration, taking the solution
      below the plane of the three centres. Cable 4 is the consistency check: its length
      mismatch enters ``residual``.
    """
    if not has_closed_form(robot):
        raise KinematicsError(f"robot {robot.name!r} has no closed-form FK (needs 4 cables, "
                              "point exits, translational motion); use fk()")
    L = _lengths(robot, lengths)
    c = (robot.anchors - robot.attachments)[:, : robot.motion.n_position]
    if robot.motion is Motion.planar_point:
        A = 2.0 * (c[1:] - c[0])
        rhs = (L[..., :1] ** 2 - L[..., 1:] ** 2) + (c[1:] ** 2).sum(1) - (c[0] ** 2).sum()
        p = np.einsum("ij,...j->...i", np.linalg.pinv(A), rhs)
    else:
        p = _trilaterate(c[:3], L[..., :3])
    d = np.linalg.norm(p[..., None, :] - c, axis=-1)
    resid = np.max(np.abs(d - L), axis=-1)
    inside = _in_bounds(robot, p)
    conv = np.isfinite(resid) & (resid <= tol * np.maximum(1.0, L.max(axis=-1))) & inside
    return FKResult(p, conv, np.zeros(p.shape[:-1], np.int64), resid, inside)


def _trilaterate(c: np.ndarray, L: np.ndarray) -> np.ndarray:
    """Intersection of three spheres (centres c (3, 3), radii L (..., 3)), lower solution."""
    ex = c[1] - c[0]
    d = np.linalg.norm(ex)
    ex = ex / d
    i = ex @ (c[2] - c[0])
    ey = c[2] - c[0] - i * ex
    j = np.linalg.norm(ey)
    if d < 1e-12 or j < 1e-12:
        raise KinematicsError("closed-form FK needs three non-collinear exit points")
    ey = ey / j
    ez = np.cross(ex, ey)
    if ez[2] > 0:  # take the solution below the plane of the centres (suspended robot)
        ez = -ez
    r1, r2, r3 = L[..., 0], L[..., 1], L[..., 2]
    x = (r1**2 - r2**2 + d**2) / (2 * d)
    y = (r1**2 - r3**2 + i**2 + j**2) / (2 * j) - (i / j) * x
    z2 = r1**2 - x**2 - y**2
    z = np.sqrt(np.where(z2 >= 0, z2, np.nan))  # nan: the three spheres do not meet
    return c[0] + x[..., None] * ex + y[..., None] * ey + z[..., None] * ez
