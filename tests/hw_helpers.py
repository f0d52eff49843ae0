"""Shared helpers of the hardware tests: a hard deadline per test (no test can hang CI) and
the emulator in its own process."""

from __future__ import annotations

import json
import os
import select
import signal
import subprocess
import sys
from pathlib import Path

import pytest

BAUD = "1000000"
SRC = str(Path(__file__).resolve().parents[1] / "src")


class Deadline(Exception):
    pass


@pytest.fixture(autouse=True)
def deadline():
    """Fail a test that runs longer than 300 s (SIGALRM in the main thread): room for a
    first numba compilation on a clean clone, never a hang."""

    def _boom(signum, frame):
        raise Deadline("hardware test exceeded its 300 s deadline")

    old = signal.signal(signal.SIGALRM, _boom)
    signal.alarm(300)
    try:
        yield
    finally:
        signal.alarm(0)
        signal.signal(signal.SIGALRM, old)


def subprocess_env() -> dict[str, str]:
    env = dict(os.environ)
    env["PYTHONPATH"] = SRC + os.pathsep + env.get("PYTHONPATH", "")
    return env


def default_sigint() -> None:
    """``preexec_fn`` of a child that must see SIGINT: its default disposition, so that the
    child's Python raises KeyboardInterrupt. A shell starts a background job (``make test &``,
    ``nohup ... &``) with SIGINT ignored, every child inherits that, and Python then installs no
    SIGINT handler: the signal would be lost whatever the command does."""
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


class EmulatorProcess:
    """`cdpr hw emulate rehab1r2t --json` in its own process (no GIL contention with the
    client); ``port`` is its pty."""

    def __init__(self, *args: str) -> None:
        self.proc = subprocess.Popen(
            [sys.executable, "-m", "cdprkit", "hw", "emulate", "rehab1r2t", "--json",
             "--baud", BAUD, *args], stdout=subprocess.PIPE, stderr=subprocess.PIPE,
            env=subprocess_env(), text=True)
        r, _, _ = select.select([self.proc.stdout], [], [], 240)  # a clean clone compiles
        if not r:
            self.proc.kill()
            raise RuntimeError("the emulator did not start within 240 s")
        self.info = json.loads(self.proc.stdout.readline())
        self.port = self.info["port"]

    def stop(self) -> int:
        self.proc.send_signal(signal.SIGTERM)
        try:
            return self.proc.wait(timeout=20)
        except subprocess.TimeoutExpired:
            self.proc.kill()
            raise
