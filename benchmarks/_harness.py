"""The benchmark case type and the timing helpers shared by ``benchmarks/run.py``.

A benchmark module ``benchmarks/bench_*.py`` defines ``cases(quick: bool) -> list[Case]``.
Each case times ``ours`` (cdprkit) and, when there is one, ``peer_fn`` (what a user would
otherwise use, named by ``peer``) on the same input in the same run.
"""

from __future__ import annotations

import statistics
import timeit
from collections.abc import Callable
from dataclasses import dataclass


@dataclass(frozen=True)
class Case:
    """One timed comparison.

    Attributes
    ----------
    name : unique case name (``module.case``).
    ours : zero-argument callable running cdprkit's code once.
    peer : name of the peer library or implementation ("" when there is none).
    peer_fn : zero-argument callable running the peer once, or None.
    items : poses / steps processed per call (for the throughput column).
    target : the goal, informational (e.g. "<= 2 us", ">= 2e6 /s").
    """

    name: str
    ours: Callable[[], object]
    peer: str = ""
    peer_fn: Callable[[], object] | None = None
    items: int = 1
    target: str = ""


def time_call(fn: Callable[[], object], *, quick: bool = False) -> float:
    """Median seconds per call: warm up, pick the loop count adaptively, a few repeats."""
    fn()  # warm-up (numba compilation, caches)
    timer = timeit.Timer(fn)
    budget = 0.02 if quick else 0.2
    number = 1
    while True:
        t = timer.timeit(number)
        if t >= budget or number >= 10**7:
            break
        number = max(number * 2, int(number * budget / max(t, 1e-9) * 1.1))
    repeats = 3 if quick else 7
    return statistics.median(timer.repeat(repeat=repeats, number=number)) / number
