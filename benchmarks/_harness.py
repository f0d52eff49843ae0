"""The benchmark case type and the timing helpers shared by ``benchmarks/run.py``.

A benchmark module ``benchmarks/bench_*.py`` defines ``cases(quick: bool) -> list[Case]``.
Each case times ``ours`` (cdprkit) and, when there is one, ``peer_fn`` (the strongest thing a
user would otherwise write or pick, named by ``peer``) on the same input in the same process,
**interleaved**: one sample of ours, one of the peer, again, so that a change of machine load
hits both sides alike. A case's ``check`` (if any) runs first and must raise if ours and the
peer disagree: a peer is only timed once it is known to compute the same thing.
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
    threads : threads ours runs on (numba ``prange`` kernels: ``numba.get_num_threads()``).
    peer_threads : threads the peer runs on.
    api : ``"public"`` (the documented, validating call a user makes) or ``"kernel"`` (the
        compiled kernel or low-level path, no validation).
    check : zero-argument callable raising if ours and the peer disagree (run before timing).
    value : zero-argument callable returning a measured figure that is not a time (e.g. a
        peak-memory ratio); such a case is not timed: its row reports ``value`` in ``unit``.
    unit : the unit of ``value``.
    """

    name: str
    ours: Callable[[], object]
    peer: str = ""
    peer_fn: Callable[[], object] | None = None
    items: int = 1
    target: str = ""
    threads: int = 1
    peer_threads: int = 1
    api: str = "public"
    check: Callable[[], object] | None = None
    value: Callable[[], float] | None = None
    unit: str = ""


def _loop_count(timer: timeit.Timer, budget: float) -> int:
    """Calls per sample so that one sample takes about ``budget`` seconds."""
    number = 1
    while True:
        t = timer.timeit(number)
        if t >= budget or number >= 10**7:
            return number
        number = max(number * 2, int(number * budget / max(t, 1e-9) * 1.1))


def time_call(fn: Callable[[], object], *, quick: bool = False) -> float:
    """Median seconds per call: warm up, pick the loop count adaptively, a few repeats."""
    fn()  # warm-up (numba compilation, caches)
    timer = timeit.Timer(fn)
    number = _loop_count(timer, 0.02 if quick else 0.2)
    repeats = 3 if quick else 7
    return statistics.median(timer.repeat(repeat=repeats, number=number)) / number


def time_pair(ours: Callable[[], object], peer: Callable[[], object], *, quick: bool = False
              ) -> tuple[float, float, float]:
    """Interleaved timing of two callables.

    Returns
    -------
    (median seconds per call of ``ours``, of ``peer``, median of the paired ratios
    ``peer / ours``), the samples taken alternately (ours, peer, ours, peer, ...), each
    sample long enough (about 20 ms, 4 ms with ``quick``) to average the timer out.
    """
    ours()
    peer()
    budget = 0.004 if quick else 0.02
    t_o, t_p = timeit.Timer(ours), timeit.Timer(peer)
    n_o, n_p = _loop_count(t_o, budget), _loop_count(t_p, budget)
    rounds = 5 if quick else 21
    so, sp, ratios = [], [], []
    for _ in range(rounds):
        a = t_o.timeit(n_o) / n_o
        b = t_p.timeit(n_p) / n_p
        so.append(a)
        sp.append(b)
        ratios.append(b / a)
    return statistics.median(so), statistics.median(sp), statistics.median(ratios)
