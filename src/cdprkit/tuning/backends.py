"""Where a population is evaluated: this machine, or a Dask distributed cluster.

A backend has ``evaluate(setup, X, keep_metrics, cancel) -> dict`` (the arrays of
:meth:`cdprkit.tuning.evaluate.Evaluator.evaluate`) and ``close()``. :class:`LocalBackend`
runs one batched rollout per scenario on this machine's cores. :class:`DaskBackend` splits
the population into chunks and evaluates each on a worker with
:func:`~cdprkit.tuning.evaluate.evaluate_chunk`; the :class:`~cdprkit.tuning.evaluate.Setup`
(scenarios, robot specs, disturbance tables) travels with every task, so the workers need
cdprkit installed but no access to the client's files. All random numbers are drawn on the
client, and each individual's result depends only on its parameters, so any chunking gives
the numbers of a local run. A task whose worker dies is rerun elsewhere by the scheduler
(Dask's ``distributed.scheduler.allowed-failures``); one that raises is retried ``retries``
times.
"""

from __future__ import annotations

import logging
from collections.abc import Callable
from typing import Any

import numpy as np

from ..errors import InputError
from .evaluate import Evaluator, Setup, check_cancel, evaluate_chunk


class LocalBackend:
    """Evaluate on this machine (``simulate_batch`` runs in parallel over its cores)."""

    name = "local"

    def __init__(self) -> None:
        self._ev: dict[str, Evaluator] = {}

    def evaluate(self, setup: Setup, X: np.ndarray, keep_metrics: bool = False,
                 cancel: Any = None) -> dict[str, Any]:
        """Evaluate ``X`` (N, d); ``cancel`` is checked before every scenario's batch
        (:class:`~cdprkit.tuning.evaluate.Cancelled` when set)."""
        ev = self._ev.get(setup.token)
        if ev is None:
            ev = self._ev[setup.token] = Evaluator(setup)
        return ev.evaluate(X, keep_metrics, cancel)

    def describe(self) -> str:
        import os

        return f"local ({os.cpu_count()} cores)"

    def close(self) -> None:
        self._ev.clear()


def merge(parts: list[dict[str, Any]]) -> dict[str, Any]:
    """Concatenate the results of consecutive chunks of one population."""
    out: dict[str, Any] = {}
    for k in ("objective", "constraints", "completed", "status"):
        out[k] = np.concatenate([p[k] for p in parts], axis=0)
    if "metrics" in parts[0]:
        out["metrics"] = [{k: np.concatenate([p["metrics"][s][k] for p in parts])
                           for k in parts[0]["metrics"][s]}
                          for s in range(len(parts[0]["metrics"]))]
    return out


def parse_cluster(text: str) -> int:
    """``local:N`` -> N (workers of a local cluster)."""
    kind, _, n = text.partition(":")
    if kind != "local" or not n.isdigit() or int(n) < 1:
        raise InputError(f"--cluster {text!r}: expected local:N with N >= 1 workers "
                         "(for a remote cluster use --scheduler tcp://HOST:PORT)")
    return int(n)


class DaskBackend:
    """Evaluate population chunks on a Dask distributed cluster.

    Parameters
    ----------
    scheduler : str, optional
        Address of a running scheduler (``tcp://HOST:PORT``); refused with a clear message
        when it does not answer within ``timeout`` seconds.
    local_workers : int, optional
        Start a :class:`distributed.LocalCluster` of that many single-threaded process
        workers on the loopback interface instead (closed by :meth:`close`).
    chunks : int, optional
        Chunks per population (default: two per worker thread).
    retries : int
        Reruns of a task that raised.
    timeout : float
        Seconds to wait for the scheduler.
    task : callable, optional
        The chunk function ``task(setup, X, keep_metrics)`` (default
        :func:`~cdprkit.tuning.evaluate.evaluate_chunk`).
    """

    name = "dask"

    def __init__(self, scheduler: str | None = None, local_workers: int | None = None,
                 chunks: int | None = None, retries: int = 2, timeout: float = 10.0,
                 task: Callable[..., dict[str, Any]] | None = None) -> None:
        from distributed import Client, LocalCluster

        if (scheduler is None) == (local_workers is None):
            raise InputError("give either a scheduler address or a number of local workers")
        self._cluster = None
        self.address = scheduler
        if local_workers is not None:
            self._cluster = LocalCluster(n_workers=local_workers, threads_per_worker=1,
                                         processes=True, host="127.0.0.1",
                                         dashboard_address=None, silence_logs=logging.ERROR)
            self.client = Client(self._cluster)
            self.address = self._cluster.scheduler_address
        else:
            assert scheduler is not None
            if "://" not in scheduler:
                raise InputError(f"--scheduler {scheduler!r}: expected an address such as "
                                 "tcp://HOST:PORT")
            try:
                self.client = Client(scheduler, timeout=timeout)
            except (OSError, TimeoutError) as e:
                raise InputError(f"--scheduler {scheduler}: no Dask scheduler answered within "
                                 f"{timeout:g} s ({type(e).__name__}: {e}); start one with "
                                 "`dask scheduler` and workers with `dask worker ADDRESS`") \
                    from None
        self.chunks = chunks
        self.retries = retries
        self.task = task if task is not None else evaluate_chunk

    def n_threads(self) -> int:
        return max(1, sum(self.client.nthreads().values()))

    def describe(self) -> str:
        workers = self.client.nthreads()
        return (f"dask {self.address} ({len(workers)} workers, "
                f"{sum(workers.values())} threads)")

    def evaluate(self, setup: Setup, X: np.ndarray, keep_metrics: bool = False,
                 cancel: Any = None) -> dict[str, Any]:
        """Evaluate ``X`` (N, d) in chunks; ``cancel`` is polled while they run (set: the
        chunks are cancelled and :class:`~cdprkit.tuning.evaluate.Cancelled` raised)."""
        from distributed import wait

        X = np.atleast_2d(np.asarray(X, float))
        n = self.chunks if self.chunks is not None else 2 * self.n_threads()
        parts = [c for c in np.array_split(X, max(1, min(n, X.shape[0]))) if c.shape[0]]
        check_cancel(cancel)
        futures = [self.client.submit(self.task, setup, c, keep_metrics, pure=False,
                                      retries=self.retries) for c in parts]
        try:
            while cancel is not None and wait(futures, timeout=0.2,
                                              return_when="ALL_COMPLETED").not_done:
                check_cancel(cancel)
            return merge(self.client.gather(futures))
        except BaseException:
            self.client.cancel(futures)
            raise

    def close(self) -> None:
        self.client.close()
        if self._cluster is not None:
            self._cluster.close()


def make_backend(scheduler: str | None = None, cluster: str | None = None,
                 chunks: int | None = None) -> LocalBackend | DaskBackend:
    """The backend of the ``--scheduler`` / ``--cluster`` options (local when neither)."""
    if scheduler is not None and cluster is not None:
        raise InputError("give --scheduler or --cluster, not both")
    if scheduler is not None:
        return DaskBackend(scheduler=scheduler, chunks=chunks)
    if cluster is not None:
        return DaskBackend(local_workers=parse_cluster(cluster), chunks=chunks)
    return LocalBackend()
