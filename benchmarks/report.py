"""Markdown table of a ``run.py --json`` output: ``python benchmarks/report.py results.json``.

The tables in ``RESULTS.md`` are printed by this script from the JSON of a real run (kept
beside it), so that no number there is typed by hand.
"""

from __future__ import annotations

import json
import sys
from pathlib import Path


def _us(x: float | None, items: int) -> str:
    if x is None:
        return "-"
    v = x / items
    return f"{v:.3g}" if v < 1e4 else f"{v:.3e}"


def table(rows: list[dict[str, object]]) -> str:
    """One markdown row per case: per-item medians, paired ratio, threads, api, target (a
    case measuring another figure, e.g. a memory ratio, shows its value and unit instead of
    a time)."""
    out = ["| case | api | ours (µs/item) | peer | peer (µs/item) | ratio (median of pairs) "
           "| threads ours/peer | target |", "|---|---|---|---|---|---|---|---|"]
    for r in rows:
        items = int(r.get("items") or 1)  # type: ignore[arg-type]
        th = r.get("threads") or {}
        assert isinstance(th, dict)
        threads = f"{th.get('ours', '-')}/{th.get('peer') or '-'}"
        ratio = r.get("ratio")
        ours = (_us(r["ours_us"], items) if r.get("value") is None  # type: ignore[arg-type]
                else f"{r['value']:.3g} {r.get('unit') or ''}".strip())
        out.append(f"| `{r['name']}` | {r.get('api', '')} | {ours} "
                   f"| {r.get('peer') or '-'} | {_us(r.get('peer_us'), items)} "  # type: ignore[arg-type]
                   f"| {'-' if ratio is None else format(ratio, '.2f') + '×'} | {threads} "
                   f"| {r.get('target') or ''} |")
    return "\n".join(out)


def main(argv: list[str]) -> int:
    if len(argv) != 1:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    print(table(json.loads(Path(argv[0]).read_text())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
