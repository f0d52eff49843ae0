"""The simulated robot behind the emulated servos: cdprkit's servo model drives its plant.

Nothing here is new physics: :func:`cdprkit.sim.loop.prepare` resolves a scenario (the robot,
the ``rigid_winch`` or ``elastic`` plant, motor-angle commands to the position-servo model)
into the arrays of the compiled kernels, and :meth:`PlantSim.advance` calls
:func:`cdprkit.dynamics._kernels.integrate` and :func:`cdprkit.sim._loop.true_signals`
exactly as the simulator's loop does. The servo's Position P/I/D Gain registers set the
servo model's gains through :func:`cdprkit.control.joint_pid.dynamixel_gains_to_si`.

Each motor's firmware profile (Profile Velocity / Acceleration) is a trapezoid from the
profile's position when the goal is written to the goal
(:func:`cdprkit.trajectory.profiles.trapezoid_eval`); a new goal re-plans from rest at the
current profile position (the real firmware keeps the current profile velocity). With the
torque off on any motor the plant holds still (an emulator simplification: the servo model
has one set of gains for every motor, so a single limp drum cannot be represented).
"""

from __future__ import annotations

import math

import numpy as np

from ...model import Robot, load_robot

DT = 1e-3
"""Plant step of the emulator (s)."""


class Profile:
    """Trapezoidal setpoint generator of one servo (angles in rad, from the drum zero)."""

    def __init__(self, start: float) -> None:
        self.start = self.goal = float(start)
        self.t0 = 0.0
        self.T = 0.0
        self.v = 0.0
        self.a = 1.0

    def retarget(self, now: float, goal: float, v_max: float, a_max: float) -> None:
        from ...trajectory.profiles import trapezoid_duration

        pos = self.at(now)
        self.start, self.goal, self.t0 = pos, float(goal), now
        d = abs(self.goal - pos)
        if v_max <= 0.0 or d == 0.0:  # Profile Velocity 0: no profile (a step)
            self.start, self.T, self.v = self.goal, 0.0, 0.0
            return
        self.a = a_max if a_max > 0.0 else 1e9  # Profile Acceleration 0: unlimited
        self.v = min(v_max, math.sqrt(self.a * d))
        self.T = float(trapezoid_duration(d, self.v, self.a)) if self.v > 0 else 0.0

    def at(self, now: float | np.ndarray) -> float | np.ndarray:
        """The setpoint (rad) at ``now`` (s); an array of times gives an array (the same
        numbers, element by element: the emulator evaluates a whole catch-up at once)."""
        from ...trajectory.profiles import trapezoid_eval

        t = np.asarray(now, dtype=float)
        if self.T <= 0.0:
            return self.goal if t.ndim == 0 else np.full(t.shape, self.goal)
        s, _, _ = trapezoid_eval(t - self.t0, np.asarray(self.goal - self.start),
                                 np.asarray(self.v), self.a, np.asarray(self.T))
        out = np.where(t >= self.t0 + self.T, self.goal, self.start + s)
        return float(out) if t.ndim == 0 else out

    def moving(self, now: float) -> bool:
        return self.T > 0.0 and now < self.t0 + self.T


class PlantSim:
    """The robot's platform, cables and drums under motor-angle setpoints.

    Parameters
    ----------
    robot : Robot or str
        The robot (library name or file).
    pose : (n,) array_like, optional
        Initial pose (default: the robot's home pose).
    model : {"rigid_winch", "elastic"}
        Plant model (default ``rigid_winch``: the drum angles then give the geometric cable
        lengths exactly, as the encoders of inextensible cables do; on ``elastic`` they give
        the unstretched lengths).
    """

    def __init__(self, robot: Robot | str, pose: object | None = None,
                 model: str = "rigid_winch") -> None:
        from ...sim.loop import prepare

        self.robot = robot if isinstance(robot, Robot) else load_robot(robot)
        n, m = self.robot.n_dof, self.robot.n_cables
        q0 = self.robot.home_pose if pose is None else np.asarray(pose, float)
        sc = {"robot": self.robot.name, "duration": DT, "control_rate": 1.0 / DT,
              "plant": {"model": model, "integrator": "rk4", "substeps": "auto"},
              "controller": {"type": "joint_pid", "output": "servo", "feedforward": "none"},
              "initial": {"pose": [float(v) for v in q0]}}
        p = prepare(sc, robot=self.robot)
        self.n, self.m = n, m
        self.x = p.x0.copy()
        self.rob = p.rob_p
        self.pc = p.pc.copy()
        self.nsub = p.nsub
        self.method = p.method
        self.cmd = p.cmd0.copy()  # motor angles (rad, zero at home)
        self.wext = np.zeros(n)
        from ...dynamics import _kernels as DK

        self._DK = DK
        self.pws = np.zeros(DK.plant_ws_size(n, m))
        self.iws = np.zeros(DK.integrator_ws_size(self.x.shape[0]))
        self.xdot = np.zeros_like(self.x)
        from ...control.base import meas_offsets, meas_size

        self.mt = np.zeros(meas_size(n, m))
        self._off = meas_offsets(n, m)
        self.t = 0.0
        self.holding = False  # True: torque off somewhere, the plant stands still
        self._signals()
        # load the compiled integrator now (from numba's cache: ~1 s the first time), not
        # while a client waits for a status packet
        DK.integrate(self.x.copy(), DT / self.nsub, 1, self.method, self.cmd, self.wext,
                     self.rob, self.pc, np.zeros_like(self.pws), np.zeros_like(self.iws),
                     False)

    def set_gains(self, kp: float, ki: float, kd: float) -> None:
        """Servo-model gains (N m/rad, N m/(rad s), N m s/rad)."""
        from ...layouts import PC_KD, PC_KI, PC_KP

        self.pc[PC_KP], self.pc[PC_KI], self.pc[PC_KD] = kp, ki, kd

    def set_command_kind(self, kind: str) -> None:
        """``motor_angle``: :meth:`advance` takes servo setpoints (the servo model closes
        the loop); ``torque``: it takes motor torques (N m, reel-in positive) directly."""
        from ...layouts import PC_KIND, CommandKind

        code = {"motor_angle": CommandKind.MOTOR_ANGLE, "torque": CommandKind.TORQUE}[kind]
        self.pc[PC_KIND] = float(int(code))

    def set_motor_limits(self, stall_torque: float, no_load_speed: float) -> None:
        """Stall torque (N m) and no-load speed (rad/s) of the servo model."""
        from ...layouts import PC_OMEGA_NOLOAD, PC_TAU_STALL

        self.pc[PC_TAU_STALL], self.pc[PC_OMEGA_NOLOAD] = stall_torque, no_load_speed

    def _signals(self) -> None:
        from ...sim import _loop as L

        L.true_signals(self.x, self.cmd, self.wext, self.rob, self.pc, self.pws, self.xdot,
                       self.mt)

    def advance(self, t_end: float, setpoint: object, constant: object = None) -> None:
        """Step the plant from :attr:`t` to ``t_end`` in steps of :data:`DT`; ``setpoint``
        is a callable ``f(times) -> (steps, m)`` motor angles (rad) at an array of times
        (s), or a fixed (m,) array (motor torques in N m under :meth:`set_command_kind`
        ``torque``); ``constant(t0, t1)`` (optional) tells that ``f`` is constant on
        ``[t0, t1]``. The setpoints of a whole catch-up are evaluated in one call: one per
        step cost more than the step itself, and a loaded machine then fell behind real
        time."""
        steps = int((t_end - self.t) / DT)
        if steps <= 0:
            return
        if self.holding:
            self.t += steps * DT
            return
        steps = min(steps, 20000)  # a long pause: catch up at most 20 s
        h = DT / self.nsub
        t1 = self.t + steps * DT
        if callable(setpoint) and not (constant is not None and constant(self.t, t1)):
            # the step times as the step-by-step sum t += DT gives them (accumulate adds in
            # order), then every setpoint at once
            times = np.add.accumulate(np.concatenate(([self.t], np.full(steps, DT))))[1:]
            targets = np.asarray(setpoint(times), dtype=float)
            for j in range(steps):
                self.cmd[:] = targets[j]
                self._DK.integrate(self.x, h, self.nsub, self.method, self.cmd, self.wext,
                                   self.rob, self.pc, self.pws, self.iws, False)
            self.t = float(times[-1])
        else:  # one setpoint over the interval: one call of the compiled integrator
            self.cmd[:] = setpoint(np.array([t1]))[0] if callable(setpoint) else setpoint
            self._DK.integrate(self.x, h, self.nsub * steps, self.method, self.cmd, self.wext,
                               self.rob, self.pc, self.pws, self.iws, False)
            self.t = t1
        if not np.all(np.isfinite(self.x)):
            raise FloatingPointError("the emulated plant diverged")
        self._signals()

    @property
    def pose(self) -> np.ndarray:
        return self.x[:self.n].copy()

    @property
    def motor_angles(self) -> np.ndarray:
        return self.mt[self._off["motor_angles"]].copy()

    @property
    def motor_speeds(self) -> np.ndarray:
        return self.mt[self._off["motor_speeds"]].copy()

    @property
    def torques(self) -> np.ndarray:
        """Motor torques (N m, reel-in positive) holding the cable tensions statically
        (``r t / g``) at the last signals."""
        t = self.mt[self._off["tensions"]]
        return self.robot.drum_radius * t / self.robot.gear_ratio
