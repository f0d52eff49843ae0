"""Plant models (Python layer): configs, initial states, stable step sizes, accelerations.

Three cable models (see :func:`cdprkit.dynamics._kernels._rhs` for the equations):

* ``rigid``: inextensible cables as ideal tension sources, no winch dynamics;
* ``rigid_winch``: inextensible cables with the drum inertia ``J`` and viscous damping ``C``
  coupled in (seed 000, eqs. 8-14), giving ``M(X) X_dd + N(X, X_d) = S(X) tau``;
* ``elastic``: axial springs ``EA / L0`` with damping, force only while stretched (slack is a
  state), the drum angles as separate states driven by the motor torque.

Platform models follow from the robot's motion type: planar point mass (2 DOF), planar rigid
body (3), spatial point mass (3), spatial rigid body (6, Newton-Euler about the origin with the
centre-of-mass offset, gravity).
"""

from __future__ import annotations

import math
import warnings
from typing import Literal

import numpy as np
from pydantic import BaseModel, ConfigDict, Field, field_validator

from ..errors import InputError, SimulationError
from ..layouts import ROB
from ..model.packing import pack_robot
from ..model.robot import Robot
from . import _kernels as K

PlantName = Literal["rigid", "rigid_winch", "elastic"]
#: the fixed-step integrators, whose step :func:`check_step` checks
METHODS_FIXED = ("rk4", "semi_implicit_euler")


class ActuatorConfig(BaseModel):
    """Position servo for MOTOR_ANGLE / LENGTH commands (seed 002's Dynamixel MX-64 defaults).

    ``tau = -sat(kp e + ki int(e) - kd omega)`` with ``e`` the motor-angle error (rad), limited
    to the stall torque and by the linear torque-speed line through the no-load speed.
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    kp: float = Field(20.0, ge=0, description="N m/rad")
    ki: float = Field(0.0, ge=0, description="N m/(rad s)")
    kd: float = Field(0.5, ge=0, description="N m s/rad")
    stall_torque: float = Field(6.0, gt=0, description="N m (MX-64 at 12 V)")
    no_load_speed: float = Field(6.6, gt=0, description="rad/s (63 rpm)")


class PlantConfig(BaseModel):
    """``plant:`` section of a scenario.

    ``stable_step`` also takes YAML booleans: ``off`` / ``false`` / ``no`` mean ``"off"`` and
    ``on`` / ``true`` / ``yes`` mean ``"error"`` (the check on, as by default).
    """

    model_config = ConfigDict(extra="forbid", allow_inf_nan=False)
    model: PlantName = "rigid_winch"
    integrator: Literal["rk4", "semi_implicit_euler", "solve_ivp"] = "rk4"
    substeps: int | Literal["auto"] = Field(
        1, description="integration steps per control period (>= 1) or 'auto'",
        json_schema_extra={"unit": "1"})
    stable_step: Literal["error", "warn", "off"] = "error"

    @field_validator("substeps")
    @classmethod
    def _substeps(cls, v: int | str) -> int | str:
        if v != "auto" and int(v) < 1:
            raise ValueError("must be an integer >= 1 or 'auto'")
        return v

    @field_validator("stable_step", mode="before")
    @classmethod
    def _stable_step(cls, v: object) -> object:
        # YAML 1.1 reads off/no/false as False and on/yes/true as True
        if v is False:
            return "off"
        if v is True:
            return "error"
        return v


def plant_code(name: str) -> int:
    return K.PLANT_NAMES.index(name)


def plant_vector(plant: str, kind: int, actuator: ActuatorConfig | None = None) -> np.ndarray:
    """The ``pc`` vector of the kernels."""
    a = actuator or ActuatorConfig()
    return np.array([plant_code(plant), int(kind), a.kp, a.ki, a.kd, a.stall_torque,
                     a.no_load_speed], float)


def _platform_mass(robot: Robot, pose: np.ndarray) -> np.ndarray:
    """Platform mass matrix ``M(q)`` (n, n) of the robot at ``pose``."""
    from ..kinematics.rotations import rot_zyx

    if robot.motion.code == 3:
        R = rot_zyx(pose[3:6])
    elif robot.motion.code == 1:
        c, s = math.cos(pose[2]), math.sin(pose[2])
        R = np.array([[c, -s, 0], [s, c, 0], [0, 0, 1.0]])
    else:
        R = np.eye(3)
    n = robot.n_dof
    f = ROB.unpack(pack_robot(robot), n, robot.n_cables)
    Mp = np.zeros((n, n))
    K.platform_mass_into(robot.motion.code, R, robot.mass, f["com"], f["inertia"].reshape(3, 3),
                         Mp)
    return Mp


def _rk4_ray_limit(lam: complex) -> float:
    """Largest ``h`` with ``|R(h' lam)| <= 1`` for every ``h' <= h`` (RK4's stability
    function ``R(z) = 1 + z + z^2/2 + z^3/6 + z^4/24``); ``inf`` for ``lam = 0``."""
    a = abs(lam)
    if a == 0.0:
        return math.inf
    s = np.linspace(0.0, 3.0, 30001)[1:]
    z = s * (lam / a)
    R = np.abs(1 + z + z * z / 2 + z ** 3 / 6 + z ** 4 / 24)
    bad = np.nonzero(R > 1.0 + 1e-9)[0]
    if bad.size == 0:
        return math.inf  # not reached for the left half plane (|R| grows beyond |z| ~ 2.8)
    return float(s[bad[0] - 1] if bad[0] > 0 else 0.0) / a


def _linear_step_limit(MiK: np.ndarray, MiD: np.ndarray, integrator: str, what: str) -> float:
    """Largest stable step (s) of the linear model ``x_dd = -MiK x - MiD x_d`` (``inf`` when
    nothing limits the step).

    Parameters
    ----------
    MiK, MiD : (N, N) ndarray
        Mass-normalised stiffness ``M^-1 K`` and damping ``M^-1 D``.
    integrator : str
        ``"rk4"`` or ``"semi_implicit_euler"``.
    what : str
        The model, for the error raised when the matrices are not finite.

    Returns
    -------
    float
        The step (s).

    Notes
    -----
    RK4: ``h lambda`` must stay in RK4's stability region for every eigenvalue ``lambda`` of
    the first-order system matrix; the result keeps a 10 % margin (on the imaginary axis
    ``h |lambda| < 0.9 * 2.785``). Semi-implicit Euler (velocities first, then the positions
    with the new velocities, as the kernels step): the spectral radius of the one-step matrix
    must stay <= 1 (``h w <= 2`` for an undamped mode of frequency ``w``). The zero
    eigenvalues of rigid-body modes (Jordan blocks, round-off) are skipped. With ``M`` > 0 and
    ``K``, ``D`` >= 0 (a passive model) no eigenvalue lies in the right half plane, so the
    limit is > 0.
    """
    import scipy.linalg

    N = MiK.shape[0]
    eye = np.eye(N)
    A = np.block([[np.zeros((N, N)), eye], [-MiK, -MiD]])
    if not np.all(np.isfinite(A)):
        raise SimulationError(f"the {what} model is singular at the initial pose")
    lams = scipy.linalg.eigvals(A)
    rate = float(np.max(np.abs(lams)))
    if not math.isfinite(rate):
        raise SimulationError(f"the {what} model is singular at the initial pose")
    if rate <= 0.0:
        return math.inf
    if integrator == "rk4":
        # the rigid-body modes (lambda = 0, Jordan blocks) come out as round-off: skip them
        return 0.9 * min(_rk4_ray_limit(complex(lam)) for lam in lams
                         if abs(lam) > 1e-6 * rate)

    def unstable(h: float) -> bool:
        # spectral radius of the one-step matrix; the tolerance covers the round-off of the
        # defective eigenvalue 1 of the rigid-body modes (~ sqrt(eps))
        P = np.block([[eye - h * h * MiK, h * (eye - h * MiD)], [-h * MiK, eye - h * MiD]])
        return float(np.max(np.abs(np.linalg.eigvals(P)))) > 1.0 + 1e-6

    lo, hi = 0.0, 0.5 / rate
    while not unstable(hi):
        lo, hi = hi, 2.0 * hi
        if hi > 1e3 / rate:
            return math.inf
    for _ in range(60):
        mid = 0.5 * (lo + hi)
        lo, hi = (lo, mid) if unstable(mid) else (mid, hi)
    return lo


def largest_stable_step(robot: Robot, pose: np.ndarray, integrator: str = "rk4",
                        actuator: ActuatorConfig | None = None, servo: bool = False) -> float:
    """Largest step (s) for which the ``elastic`` plant linearised at ``pose`` stays stable.

    Parameters
    ----------
    robot : Robot
    pose : (n,) ndarray
        The pose of the linearisation (the initial pose of a run).
    integrator : str
        ``"rk4"`` or ``"semi_implicit_euler"``.
    actuator : ActuatorConfig, optional
        The position servo's gains (default :class:`ActuatorConfig`); used with ``servo``.
    servo : bool
        The controller commands motor angles or lengths through the servo: its stiffness
        ``g^2 kp`` and damping ``g^2 kd`` act on every drum.

    Returns
    -------
    float
        The step (s).

    Notes
    -----
    Platform twist coordinates ``x`` (n) and drum angles ``theta`` (m); the cable stretch
    rate is ``-W^T x_d - r theta_d`` (``W`` the structure matrix), so with ``k = EA / L`` and
    the cable damping ``c = d / L`` the linearised model has the stiffness and damping::

        K = G^T k G + blockdiag(0, g^2 kp),   D = G^T c G + blockdiag(0, C + g^2 kd),
        G = [-W^T, -diag(r)],                 mass blockdiag(M, diag(J))

    (``M`` the platform mass matrix, ``J``, ``C``, ``g`` the winch inertia, damping and gear
    ratio; the servo terms only with ``servo``, whose integral gain ``ki`` acts at low
    frequency and is left out). The step limit follows from the eigenvalues of the
    first-order system (:func:`_linear_step_limit`): for an undamped model with highest
    natural frequency ``w_max``, RK4 is stable for ``h w_max < 2.785`` (we keep 10 %,
    ``2.5``) and semi-implicit Euler for ``h w_max < 2``. The damping matters for strongly
    damped cables (``arascam``, semi-implicit Euler: 6.6 ms instead of 10.5 ms undamped) and
    for a stiff or strongly damped servo on a light drum (``g^2 kd / J`` large), which limits
    the step even where the cables do not.
    """
    import scipy.linalg

    from ..kinematics import ik

    a = actuator or ActuatorConfig()
    res = ik(robot, pose, check_bounds=False)
    W = res.structure_matrix
    n = W.shape[0]
    r = robot.drum_radius
    g = robot.gear_ratio
    G = np.hstack([-W.T, -np.diag(r)])  # cable stretch rate per (twist, drum speed)
    k = robot.stiffness_EA / res.lengths
    c = robot.cable_damping / res.lengths
    Kf = G.T @ (k[:, None] * G)
    Df = G.T @ (c[:, None] * G)
    Df[n:, n:] += np.diag(robot.winch_damping)
    if servo:
        Kf[n:, n:] += np.diag(g * g * a.kp)
        Df[n:, n:] += np.diag(g * g * a.kd)
    Mf = scipy.linalg.block_diag(_platform_mass(robot, pose), np.diag(robot.winch_inertia))
    try:
        MiK, MiD = np.linalg.solve(Mf, Kf), np.linalg.solve(Mf, Df)
    except np.linalg.LinAlgError:
        raise SimulationError("the elastic mass matrix is singular at the initial pose "
                              "(platform mass and inertia must be > 0)") from None
    return _linear_step_limit(MiK, MiD, integrator, "elastic")


def largest_stable_step_winch(robot: Robot, pose: np.ndarray, integrator: str = "rk4",
                              actuator: ActuatorConfig | None = None,
                              servo: bool = False) -> float:
    """Largest step (s) for which the ``rigid_winch`` plant linearised at ``pose`` stays
    stable (``inf`` when nothing limits it).

    Notes
    -----
    With rigid cables the winches add ``D_J = diag(J / r^2)`` to the mass and
    ``D_C = diag(C / r^2)`` as a damper (docstring of :func:`cdprkit.dynamics._kernels._rhs`);
    a position servo (``servo``, MOTOR_ANGLE / LENGTH commands) adds the stiffness
    ``g^2 kp / r^2`` and damping ``g^2 kd / r^2`` per cable (its integral gain acts at low
    frequency and is left out)::

        M = M_p + W D_J W^T,   D = W (D_C + D_kd) W^T,   K = W D_kp W^T

    For ``x_dd = -M^-1 (K x + D x_d)`` RK4 is stable while ``h lambda`` stays in its
    stability region for every eigenvalue ``lambda`` of ``[[0, I], [-M^-1 K, -M^-1 D]]`` (on
    the negative real axis ``h |lambda| < 2.785``: the winch damping alone gives
    ``lambda = -eig(M^-1 D)``); the result keeps a 10 % margin. Semi-implicit Euler: the
    spectral radius of its one-step matrix must stay <= 1 (``h eig(M^-1 D) <= 2`` without
    stiffness). A light platform on winches without inertia (``J = 0``) makes ``M^-1 D``
    large. See :func:`_linear_step_limit`.
    """
    from ..kinematics import ik

    a = actuator or ActuatorConfig()
    W = ik(robot, pose, check_bounds=False).structure_matrix
    r2 = robot.drum_radius ** 2
    g2 = robot.gear_ratio ** 2
    dj = robot.winch_inertia / r2
    dc = robot.winch_damping / r2 + (g2 * a.kd / r2 if servo else 0.0)
    dk = g2 * a.kp / r2 if servo else np.zeros_like(dj)
    M = _platform_mass(robot, pose) + (W * dj) @ W.T
    try:
        MiD = np.linalg.solve(M, (W * dc) @ W.T)
        MiK = np.linalg.solve(M, (W * dk) @ W.T)
    except np.linalg.LinAlgError:
        raise SimulationError("the rigid_winch mass matrix is singular at the initial pose "
                              "(platform mass and inertia must be > 0)") from None
    return _linear_step_limit(MiK, MiD, integrator, "rigid_winch")


def _servo_text(a: ActuatorConfig, plant: str) -> str:
    """The servo gains of ``a`` on the ``plant`` model, for a message."""
    on = "the drum inertia" if plant == "elastic" else "the drum and platform inertia"
    return (f"servo gains (actuator.kp = {a.kp:g} N m/rad, actuator.kd = {a.kd:g} "
            f"N m s/rad, acting on {on} of the {plant} plant)")


def _refuse_step(plant: PlantConfig, dt: float, nsub: int, hmax: float, what: str,
                 hint: str = "") -> None:
    """Warn about (or, with ``stable_step: error``, refuse) a substep ``dt / nsub`` above
    the largest stable step ``hmax`` of the ``what`` (for the caller of :func:`check_step`)."""
    h = dt / nsub
    if h > hmax and plant.stable_step != "off":
        msg = (f"integration step {h:.3g} s is too large for the {what}: the largest "
               f"stable {plant.integrator} step is {hmax:.3g} s; use plant.substeps >= "
               f"{math.ceil(dt / hmax)} (or 'auto'){hint} or a higher control rate")
        if plant.stable_step == "error":
            raise SimulationError(msg)
        warnings.warn(msg, RuntimeWarning, stacklevel=4)


_LIMITS: dict[tuple[object, ...], tuple[Robot, float]] = {}


def _step_limit(limit, robot: Robot, pose: np.ndarray, integrator: str,
                actuator: ActuatorConfig | None = None, servo: bool = False) -> float:
    """``limit(robot, pose, integrator, actuator, servo)`` remembered per robot object, pose
    and settings (a pure function of them; the eigenvalue analysis took most of a
    :func:`cdprkit.sim.prepare`, and the variants of a batch share it)."""
    key = (limit, id(robot), np.asarray(pose, float).tobytes(), integrator,
           None if actuator is None else actuator.model_dump_json(), servo)
    hit = _LIMITS.get(key)
    if hit is not None and hit[0] is robot:  # the robot object itself (an id may be reused)
        return hit[1]
    value = limit(robot, pose, integrator, actuator, servo)
    if len(_LIMITS) > 256:
        _LIMITS.clear()
    _LIMITS[key] = (robot, value)
    return value


def check_step(robot: Robot, pose: np.ndarray, plant: PlantConfig, dt: float, *,
               actuator: ActuatorConfig | None = None, servo: bool = False) -> int:
    """Number of substeps per control period; refuses (or warns about) unstable steps.

    ``elastic``: the cable stiffness and damping (:func:`largest_stable_step`);
    ``rigid_winch``: the winch damping (:func:`largest_stable_step_winch`); on both, with
    ``servo`` (motor-angle or length commands), also the servo gains of ``actuator``;
    ``rigid`` has no such limit. A refusal names the servo gains when the plant alone would
    be stable at the step.
    """
    if plant.substeps != "auto" and int(plant.substeps) < 1:
        raise InputError("plant.substeps must be >= 1 or 'auto'")
    if plant.model not in ("rigid_winch", "elastic") or plant.integrator not in METHODS_FIXED:
        return 1 if plant.substeps == "auto" else int(plant.substeps)
    if plant.model == "rigid_winch":
        limit = largest_stable_step_winch
        what = "winch damping (rigid_winch plant: damping C / r^2 over the platform and drum " \
               "inertia)"
    else:
        if np.any(robot.winch_inertia <= 0):
            raise SimulationError("the elastic plant needs winch_inertia > 0 for every cable "
                                  "(the drum angle is a state); set it in the robot file")
        limit = largest_stable_step
        what = "cable stiffness (elastic plant)"
    if plant.stable_step == "off" and plant.substeps != "auto":
        return int(plant.substeps)
    hmax = _step_limit(limit, robot, pose, plant.integrator, actuator, servo)
    if plant.substeps == "auto":
        return max(1, math.ceil(dt / hmax)) if math.isfinite(hmax) else 1
    nsub = int(plant.substeps)
    hint = ""
    if servo and dt / nsub > hmax and dt / nsub <= _step_limit(limit, robot, pose,
                                                                plant.integrator):
        # the plant alone is stable at this step: the servo gains are the cause
        what = _servo_text(actuator or ActuatorConfig(), plant.model)
        hint = ", lower actuator.kd / actuator.kp"
    _refuse_step(plant, dt, nsub, hmax, what, hint)
    return nsub


def forward_dynamics(robot: Robot, pose: object, twist: object, tensions: object,
                     wrench: object | None = None) -> np.ndarray:
    """Platform acceleration (twist derivative, SI) for given cable tensions.

    Rigid cables, no winch: ``M(q) nu_dot + h(q, nu) = W(q) t + w_ext``.

    Parameters
    ----------
    pose : (n,) m, rad.  twist : (n,) ``(v, omega)`` of the platform origin, world frame.
    tensions : (m,) N, finite and >= 0 (cables only pull; negative values are refused).
    wrench : (n,) external wrench without gravity (N, N m); default zero.

    Returns
    -------
    (n,) ``nu_dot`` (m/s^2, rad/s^2).

    Raises
    ------
    InputError
        Wrong counts, non-finite or negative inputs, or an acceleration that overflows (named
        per DOF), never a non-finite number returned.
    KinematicsError
        A singular pose: a cable of zero length, or an attachment inside its pulley (named).
    """
    from ..errors import KinematicsError

    n, m = robot.n_dof, robot.n_cables

    def vec(v: object, k: int, name: str) -> np.ndarray:
        a = np.asarray(v, float).reshape(-1)
        if a.shape[0] != k:
            raise InputError(f"{name} needs {k} finite values, got {a.shape[0]}")
        if not np.all(np.isfinite(a)):
            raise InputError(f"{name} needs {k} finite values, got {a.tolist()}")
        return np.ascontiguousarray(a)

    q = vec(pose, n, "pose")
    nu = vec(twist, n, "twist")
    t = vec(tensions, m, "tensions")
    if np.any(t < 0.0):
        bad = ", ".join(f"{c} = {v:.6g} N" for c, v in zip(robot.cable_names, t, strict=True)
                        if v < 0.0)
        raise InputError(f"tensions must be >= 0 (cables only pull), got {bad}")
    w = np.zeros(n) if wrench is None else vec(wrench, n, "wrench")
    acc = np.zeros(n)
    ws = np.zeros(K.plant_ws_size(n, m))
    K.forward_accel_into(pack_robot(robot), q, nu, t, w, acc, ws)
    bad = [c for c, length in zip(robot.cable_names, ws[:m], strict=True) if not length > 0.0]
    if bad:  # ws[:m]: the cable lengths of that evaluation
        which = f"cable {bad[0]} has" if len(bad) == 1 else f"cables {', '.join(bad)} have"
        raise KinematicsError(f"the pose is singular for robot {robot.name!r}: {which} zero "
                              "length (the attachment on its anchor) or the attachment is "
                              "inside its pulley; the dynamics is undefined there")
    over = [d for d, a in zip(robot.dof_names, acc, strict=True) if not np.isfinite(a)]
    if over:
        raise InputError(f"the platform acceleration overflows in {', '.join(over)} (not a "
                         f"finite number): the tensions (largest {float(np.max(t)):.3g} N), "
                         f"the twist or the wrench are too large for this platform (mass "
                         f"{float(robot.mass):.3g} kg)")
    return acc


def initial_state(robot: Robot, plant: str, servo: bool, pose: np.ndarray,
                  twist: np.ndarray, tensions: np.ndarray | None = None) -> np.ndarray:
    """Plant state at ``pose``/``twist``; elastic cables pre-stretched to ``tensions``.

    The unstretched length holding tension ``t`` at length ``L`` is
    ``L0 = EA L / (EA + t)``; the drum angle is ``(L0 - L_home) / r`` and its speed
    ``l_dot / r`` (no stretch rate).
    """
    from ..kinematics import cable_speeds, ik

    n, m = robot.n_dof, robot.n_cables
    x = np.zeros(K.state_size(n, m, plant_code(plant), servo))
    x[:n] = pose
    x[n:2 * n] = twist
    if plant == "elastic":
        L = ik(robot, pose, check_bounds=False).lengths
        t = np.zeros(m) if tensions is None else np.maximum(tensions, 0.0)
        L0 = robot.stiffness_EA * L / (robot.stiffness_EA + t)
        x[2 * n:2 * n + m] = (L0 - robot.home_lengths) / robot.drum_radius
        x[2 * n + m:2 * n + 2 * m] = cable_speeds(robot, pose, twist) / robot.drum_radius
    return x
