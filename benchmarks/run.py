"""Run the benchmarks: ``python benchmarks/run.py [--quick] [--json] [-k PATTERN]``.

Discovers ``benchmarks/bench_*.py``; each module defines ``cases(quick) -> list[Case]``
(see ``_harness.py``). Every case first checks that the peer agrees with cdprkit (if it has a
check), then times cdprkit (``ours``) and its peer interleaved in this one process and reports
the medians in microseconds per call, the median of the paired ratios ``peer / ours`` (> 1:
cdprkit is faster), the threads of both sides, whether ours is the public API or a kernel,
the throughput and the target. Targets are informational: a slow case never fails the run;
only a case that raises (a disagreeing peer included) gives a non-zero exit code.

``--json`` prints one JSON list of objects with keys ``name``, ``ours_us``, ``peer``,
``peer_us``, ``ratio``, ``items``, ``target``, ``threads`` (``{"ours": k, "peer": j}``) and
``api`` (``"public"`` or ``"kernel"``) and nothing else on stdout; a case that measures a
figure other than a time (a peak-memory ratio) has ``ours_us`` null and ``value`` and
``unit`` instead.
"""

from __future__ import annotations

import argparse
import importlib
import json
import sys
import traceback
from pathlib import Path

HERE = Path(__file__).resolve().parent
if str(HERE) not in sys.path:
    sys.path.insert(0, str(HERE))

from _harness import Case, time_call, time_pair  # noqa: E402


def discover(quick: bool, pattern: str | None = None) -> list[Case]:
    """All cases of ``bench_*.py`` whose name contains ``pattern`` (case-insensitive)."""
    out: list[Case] = []
    for path in sorted(HERE.glob("bench_*.py")):
        mod = importlib.import_module(path.stem)
        for case in mod.cases(quick):
            if pattern is None or pattern.lower() in case.name.lower():
                out.append(case)
    return out


def run_case(case: Case, quick: bool) -> dict[str, object]:
    if case.check is not None:
        case.check()
    if case.value is not None:  # a measured figure, not a time
        return {"name": case.name, "ours_us": None, "peer": case.peer or None, "peer_us": None,
                "ratio": None, "items": case.items, "target": case.target,
                "threads": {"ours": case.threads, "peer": None}, "api": case.api,
                "value": float(case.value()), "unit": case.unit}
    if case.peer_fn is not None:
        o, p, ratio = time_pair(case.ours, case.peer_fn, quick=quick)
        ours, peer_us = o * 1e6, p * 1e6
    else:
        ours, peer_us, ratio = time_call(case.ours, quick=quick) * 1e6, None, None
    return {"name": case.name, "ours_us": ours, "peer": case.peer or None, "peer_us": peer_us,
            "ratio": ratio, "items": case.items, "target": case.target,
            "threads": {"ours": case.threads,
                        "peer": case.peer_threads if case.peer_fn is not None else None},
            "api": case.api}


def _fmt(x: object, spec: str = ".3g") -> str:
    return "-" if x is None else format(x, spec) if isinstance(x, float) else str(x)


def print_table(rows: list[dict[str, object]]) -> None:
    head = ["case", "api", "ours_us", "peer", "peer_us", "ratio", "threads", "items/s",
            "target"]
    body = []
    for r in rows:
        rate = r["items"] / (r["ours_us"] * 1e-6) if r.get("ours_us") else None
        ours = (_fmt(r.get("ours_us")) if r.get("value") is None
                else f"{r['value']:.3g} {r.get('unit', '')}".strip())
        th = r.get("threads") or {}
        threads = f"{th.get('ours', '-')}/{th['peer']}" if th.get("peer") else str(
            th.get("ours", "-"))
        body.append([str(r["name"]), str(r.get("api", "")), ours,
                     _fmt(r.get("peer")), _fmt(r.get("peer_us")), _fmt(r.get("ratio"), ".2f"),
                     threads, _fmt(rate, ".3g"), str(r.get("target") or "")])
    try:
        from rich.console import Console
        from rich.table import Table
    except ImportError:  # plain text
        widths = [max(len(h), *(len(b[i]) for b in body)) for i, h in enumerate(head)]
        for line in [head, *body]:
            print("  ".join(c.ljust(w) for c, w in zip(line, widths, strict=True)))
        return
    table = Table(title="cdprkit benchmarks (median per call)")
    for i, h in enumerate(head):
        table.add_column(h, justify="left" if i in (0, 1, 3, 8) else "right", no_wrap=True)
    for b in body:
        table.add_row(*b)
    console = Console()
    Console(width=max(console.width, 230)).print(table)


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="small inputs, short timing")
    ap.add_argument("--json", action="store_true", help="print a JSON list only")
    ap.add_argument("-k", dest="pattern", default=None, help="only cases whose name contains it")
    args = ap.parse_args(argv)
    rows, failed = [], 0
    for case in discover(args.quick, args.pattern):
        try:
            rows.append(run_case(case, args.quick))
        except Exception:  # a broken case is reported, the others still run
            failed += 1
            print(f"case {case.name} failed:\n{traceback.format_exc()}", file=sys.stderr)
    if args.json:
        print(json.dumps(rows, indent=1))
    else:
        print_table(rows)
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
