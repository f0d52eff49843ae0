"""One tab's simulation: a worker thread that runs the library's loop in small chunks.

:class:`LiveRun` prepares a scenario with :func:`cdprkit.sim.prepare` and advances it with
:func:`cdprkit.sim.run_prepared` in chunks of a few control periods (one GUI frame's worth
at the chosen real-time factor). Between chunks the worker sleeps to keep the wall clock at
``simulated time / speed`` (real-time pacing), waits while paused, and honours Stop: with a
``cancel`` keyword in ``run_prepared`` (the library's cancellable loop) it sets the event,
otherwise it stops the run from the progress callback the way Ctrl-C does, and the partial
run comes back with its rows and termination reason ``interrupted``. The page reads the rows
recorded so far with :meth:`LiveRun.rows_since`; nothing here computes physics.
"""

from __future__ import annotations

import inspect
import threading
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from ..errors import CdprError

#: states of a :class:`LiveRun`
IDLE, PREPARING, RUNNING, PAUSED, STOPPING, DONE, FAILED = (
    "idle", "preparing", "running", "paused", "stopping", "done", "failed")


class _Stop(KeyboardInterrupt):
    """Raised from the progress callback to end the run like Ctrl-C (partial run kept)."""


def chunk_periods(rate: float, speed: float | None, fps: float) -> int:
    """Control periods per chunk so that one chunk is one GUI frame of simulated time.

    Parameters
    ----------
    rate : float
        Control rate (Hz).
    speed : float or None
        Real-time factor (1 = real time, 10 = ten times faster); ``None``: as fast as
        possible (then one chunk is 1 / fps s of simulated time at speed 100).
    fps : float
        GUI frames per second.

    Returns
    -------
    int
        ``max(1, round(rate * speed / fps))``.
    """
    s = 100.0 if speed is None else speed
    return max(1, round(rate * s / fps))


@dataclass
class LiveRun:
    """A simulation running in a worker thread (see the module docstring).

    Parameters
    ----------
    scenario : Scenario
        The validated scenario.
    speed : float or None
        Real-time factor; ``None`` runs as fast as the machine allows.
    fps : float
        Frames per second of the page (sets the chunk size).
    robot : Robot, optional
        The compiled robot (default: loaded from the scenario).
    allow_python : bool
        Let a ``controller: {type: python, object: ...}`` scenario import its code (the
        server's ``--allow-python``).
    """

    scenario: Any
    speed: float | None = 1.0
    fps: float = 30.0
    robot: Any = None
    allow_python: bool = False
    state: str = IDLE
    error: str = ""
    run: Any = None
    columns: list[str] = field(default_factory=list)
    total: int = 0
    done: int = 0
    dt: float = 0.0
    _parts: list[np.ndarray] = field(default_factory=list)
    _rows: int = 0
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _resume: threading.Event = field(default_factory=threading.Event)
    _cancel: threading.Event = field(default_factory=threading.Event)
    _thread: threading.Thread | None = None

    # --------------------------------------------------------------------------- control
    def start(self) -> None:
        """Start the worker thread (once)."""
        if self._thread is not None:
            raise RuntimeError("this run has already been started")
        self._resume.set()
        self.state = PREPARING
        self._thread = threading.Thread(target=self._work, name="cdpr-gui-run", daemon=True)
        self._thread.start()

    def pause(self) -> None:
        if self.state == RUNNING:
            self._resume.clear()
            self.state = PAUSED

    def resume(self) -> None:
        if self.state == PAUSED:
            self.state = RUNNING
            self._resume.set()

    def stop(self) -> None:
        """Ask the worker to stop after the current chunk (the rows so far are kept)."""
        if self.state in (PREPARING, RUNNING, PAUSED):
            self.state = STOPPING
            self._cancel.set()
            self._resume.set()

    def join(self, timeout: float | None = None) -> bool:
        """Wait for the worker; True when it has finished."""
        if self._thread is not None:
            self._thread.join(timeout)
            return not self._thread.is_alive()
        return True

    @property
    def active(self) -> bool:
        return self.state in (PREPARING, RUNNING, PAUSED, STOPPING)

    @property
    def sim_time(self) -> float:
        """Simulated time of the last recorded row (s)."""
        return max(self._rows - 1, 0) * self.dt

    # --------------------------------------------------------------------------- data
    def rows_since(self, start: int) -> np.ndarray:
        """The recorded rows from index ``start`` on, (k, len(columns)); only the chunks
        that hold them are copied (a live frame asks for the last few)."""
        with self._lock:
            parts, n = list(self._parts), self._rows
        if start >= n or not parts:
            return np.zeros((0, len(self.columns)))
        first, k = n, len(parts)
        while k > 0 and first > start:  # walk back over the chunks from the newest
            k -= 1
            first -= parts[k].shape[0]
        tail = parts[k:]
        data = np.concatenate(tail) if len(tail) > 1 else tail[0]
        if len(parts) > 64 and k == 0:  # a whole-history read: keep it as one chunk
            with self._lock:
                if len(self._parts) == len(parts):
                    self._parts = [data]
        return data[start - first:]

    @property
    def n_rows(self) -> int:
        return self._rows

    # --------------------------------------------------------------------------- worker
    def _work(self) -> None:
        from ..sim import prepare, run_prepared

        try:
            p = prepare(self.scenario, self.robot, allow_python=self.allow_python)
            self.robot = p.robot
            self.columns, self.total, self.dt = list(p.columns), p.K, p.dt
            chunk = chunk_periods(1.0 / p.dt, self.speed, self.fps)
            if self._cancel.is_set():
                self.state = DONE
                return
            self.state = PAUSED if not self._resume.is_set() else RUNNING
            clock = _Pacer(self.speed)
            cancellable = "cancel" in inspect.signature(run_prepared).parameters

            def on_chunk(rows: np.ndarray, first: int) -> None:
                with self._lock:
                    self._parts.append(rows.copy())
                    self._rows += rows.shape[0]

            def progress(done: int, total: int) -> None:
                self.done = done
                if not self._resume.is_set():
                    clock.pause()
                    self._resume.wait()
                    clock.resume()
                if self._cancel.is_set():
                    if cancellable:
                        return
                    raise _Stop
                clock.wait_until(done * p.dt)

            kw: dict[str, Any] = {"cancel": self._cancel} if cancellable else {}
            self.run = run_prepared(p, chunk_steps=chunk, on_chunk=on_chunk, progress=progress,
                                    on_interrupt="return", **kw)
            self.state = DONE
        except CdprError as e:
            self.error, self.state = str(e), FAILED
        except Exception as e:  # a bug: shown on the page, not swallowed silently
            self.error, self.state = f"{type(e).__name__}: {e}", FAILED


#: wall-clock lag (s) beyond which real-time pacing restarts its clock
MAX_LAG = 0.25


class _Pacer:
    """Sleeps so that ``sim_time / speed`` of wall time has passed (pauses excluded)."""

    def __init__(self, speed: float | None) -> None:
        self.speed = speed
        self.t0 = time.perf_counter()
        self._paused_at: float | None = None

    def pause(self) -> None:
        self._paused_at = time.perf_counter()

    def resume(self) -> None:
        if self._paused_at is not None:
            self.t0 += time.perf_counter() - self._paused_at
            self._paused_at = None

    def wait_until(self, sim_time: float) -> None:
        """Sleep until ``sim_time / speed`` has passed; more than :data:`MAX_LAG` behind (a
        first chunk that compiled the loop, a loaded machine) the clock restarts from now
        instead of racing to catch up."""
        if self.speed is None:
            return
        delay = self.t0 + sim_time / self.speed - time.perf_counter()
        if delay > 0:
            time.sleep(delay)
        elif delay < -MAX_LAG:
            self.t0 -= delay
