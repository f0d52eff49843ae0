"""Tuning benchmarks (issue 16): one generation of 64 planar4 runs of 2 s.

``ours`` evaluates a generation the way ``cdpr tune`` does (variants built from the
parameter rows, one ``simulate_batch``, metrics, objective and constraints). Peers:

* the rollouts alone: :meth:`Evaluator.rollouts` of the same 64 variants, prepared
  beforehand: the very ``simulate_batch`` calls an evaluation makes (same recorded
  columns, ``record_every`` and batch parts), so the ratio ``peer / ours`` is the share of
  the wall time spent in the rollouts and the tuning overhead (building the variants,
  reducing the runs to metrics, objective and constraints) is ``1 - ratio`` (target
  <= 10 %);
* the same generation with every individual's scenario edited and prepared in full instead
  of variants of one preparation (``Prepared.with_params_many``, the gains of the whole
  population at once);
* one ``simulate`` call per individual (what a tuning loop without batches does);
* the same generation on a 2-worker Dask ``LocalCluster`` (process workers, loopback)
  against the local evaluation.

Items are robot-steps (64 x 2001). numba's thread count is in the case names; the machine's
other load is not controlled, so compare ratios measured in the same run.
"""

from __future__ import annotations

import atexit

import numba
import numpy as np

from _harness import Case
from cdprkit.sim import simulate
from cdprkit.tuning import DaskBackend, LocalBackend, ParamSpec, make_setup
from cdprkit.tuning.evaluate import Evaluator
from cdprkit.tuning.metrics import batch_metrics

SCENARIO = {"name": "bench-p4", "robot": "planar4", "duration": 2.0, "control_rate": 1000.0,
            "plant": {"model": "rigid_winch"},
            "controller": {"type": "cartesian_pid", "kp": 400.0, "ki": 1000.0, "kd": 40.0},
            "trajectory": {"type": "circle", "radius": 0.05, "period": 2.0}}
PARAMS = [ParamSpec("controller.kp", 100.0, 3000.0), ParamSpec("controller.kd", 5.0, 100.0)]


def population(n: int, seed: int = 0) -> np.ndarray:
    """``n`` parameter rows (n, 2) drawn uniformly in the bounds."""
    rng = np.random.default_rng(seed)
    return np.stack([p.decode(rng.uniform(size=n)) for p in PARAMS], axis=1)


def cases(quick: bool) -> list[Case]:
    n = 8 if quick else 64
    X = population(n)
    setup = make_setup([SCENARIO], [p.path for p in PARAMS], "rmse",
                       ["min_tension >= t_min"])
    local = LocalBackend()
    ev = Evaluator(setup)
    by_dict = Evaluator(setup)
    by_dict.with_params = False  # every individual's scenario prepared in full
    by_dict.evaluate(X[:2])
    preps = ev.variants(0, X)
    ev.rollouts(0, preps[:2])  # compile / load the batch kernel
    local.evaluate(setup, X[:2])

    def same_rollouts() -> None:
        """The peer's runs are the evaluation's: the same objective from their metrics."""
        env = batch_metrics(ev.rollouts(0, preps), ev._layouts[0])
        want = local.evaluate(setup, X)["objective"]
        if not np.array_equal(ev.objective(env), want):
            raise AssertionError("the rollouts peer does not run the evaluation's rollouts")
    dicts = [{**SCENARIO, "controller": {**SCENARIO["controller"], "kp": float(x[0]),
                                         "kd": float(x[1])}} for x in X]
    steps = n * 2001
    th = numba.get_num_threads()
    out = [
        Case(f"tuning.generation_{n}x2s_vs_raw_batch_{th}thr",
             lambda: local.evaluate(setup, X),
             peer="the evaluation's own rollouts (simulate_batch of its prepared variants)",
             peer_fn=lambda: ev.rollouts(0, preps), items=steps, threads=th, peer_threads=th,
             target="ratio >= 0.9 (tuning overhead <= 10 %)", check=same_rollouts),
        Case(f"tuning.generation_{n}x2s_with_params_vs_prepare_each_{th}thr",
             lambda: local.evaluate(setup, X), peer="variants prepared from edited scenarios",
             peer_fn=lambda: by_dict.evaluate(X), items=steps,
             target="> 1 (one preparation shared by the generation)"),
        Case(f"tuning.generation_{n}x2s_vs_simulate_each_{th}thr",
             lambda: local.evaluate(setup, X), peer="one simulate per individual",
             peer_fn=lambda: [simulate(d) for d in dicts], items=steps,
             target="> 1 (batched generation faster)"),
    ]
    dask = DaskBackend(local_workers=2)
    atexit.register(dask.close)
    dask.evaluate(setup, X[:4])  # workers import cdprkit and load the kernels
    out.append(Case(f"tuning.generation_{n}x2s_dask_2workers_vs_local_{th}thr",
                    lambda: dask.evaluate(setup, X), peer="local evaluation (same process)",
                    peer_fn=lambda: local.evaluate(setup, X), items=steps,
                    target="informational: ratio < 1 is the cost of shipping chunks on "
                           "one 2-core machine"))
    return out


def overhead(generations: int = 7, n: int = 64) -> dict[str, float]:
    """The share of a generation's wall time spent outside the rollouts, measured inside
    the same calls (``simulate_batch`` timed where the evaluator calls it), so the machine's
    load shifts both parts alike. Both variant paths, interleaved generation by generation.

    Returns medians over ``generations`` (s), the overhead fractions, and the shares of the
    wall time spent building the variants (``Evaluator.variants``: ``with_params_many`` of
    one preparation) and reducing the runs to metrics (``batch_metrics``) on that path.
    """
    import statistics
    import time

    import cdprkit.sim as sim
    import cdprkit.tuning.evaluate as evaluate

    setup = make_setup([SCENARIO], [p.path for p in PARAMS], "rmse",
                       ["min_tension >= t_min"])
    fast, slow = Evaluator(setup), Evaluator(setup)
    slow.with_params = False
    raw, raw_metrics, raw_variants = sim.simulate_batch, evaluate.batch_metrics, fast.variants
    inside: dict[str, list[float]] = {"rollouts": [], "metrics": [], "variants": []}

    def timer(fn, key):
        def timed(*a, **k):
            t = time.perf_counter()
            try:
                return fn(*a, **k)
            finally:
                inside[key].append(time.perf_counter() - t)
        return timed

    sim.simulate_batch = timer(raw, "rollouts")
    evaluate.batch_metrics = timer(raw_metrics, "metrics")
    fast.variants = timer(raw_variants, "variants")
    try:
        fast.evaluate(population(4)), slow.evaluate(population(4))
        res: dict[str, list[float]] = {"total": [], "rollouts": [], "metrics": [],
                                       "variants": [], "total_dict": [], "rollouts_dict": []}
        for g in range(generations):
            X = population(n, seed=g)
            for ev, suffix in ((fast, ""), (slow, "_dict")):
                for v in inside.values():
                    v.clear()
                t = time.perf_counter()
                ev.evaluate(X)
                res["total" + suffix].append(time.perf_counter() - t)
                res["rollouts" + suffix].append(sum(inside["rollouts"]))
                if not suffix:
                    res["metrics"].append(sum(inside["metrics"]))
                    res["variants"].append(sum(inside["variants"]))
    finally:
        sim.simulate_batch, evaluate.batch_metrics = raw, raw_metrics
    out = {k: statistics.median(v) for k, v in res.items()}
    out["overhead"] = statistics.median(
        1 - r / t for r, t in zip(res["rollouts"], res["total"], strict=True))
    out["overhead_dict"] = statistics.median(
        1 - r / t for r, t in zip(res["rollouts_dict"], res["total_dict"], strict=True))
    for key in ("metrics", "variants"):
        out[f"{key}_share"] = statistics.median(
            v / t for v, t in zip(res[key], res["total"], strict=True))
    out["robot_steps_per_s"] = n * 2001 / out["total"]
    out["numba_threads"] = numba.get_num_threads()
    return out


if __name__ == "__main__":
    import json

    print(json.dumps(overhead(), indent=1))
