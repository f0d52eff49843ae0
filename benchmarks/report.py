"""Markdown table of a ``run.py --json`` output: ``python benchmarks/report.py results.json``.

``python benchmarks/report.py --update`` regenerates every block of ``RESULTS.md`` marked
``<!-- table: results/FILE.json -->`` (or ``gui:``) ... ``<!-- end -->`` from its JSON;
``tests/test_benchmarks_smoke.py`` fails when a block is stale.

The tables in ``RESULTS.md`` are printed by this script from the JSON of a real run (kept
beside it), so that no number there is typed by hand.
"""

from __future__ import annotations

import json
import re
import sys
from pathlib import Path

HERE = Path(__file__).resolve().parent
_NUM = r"([0-9]+(?:\.[0-9]*)?(?:e[+-]?[0-9]+)?)"


def _us(x: float | None, items: int) -> str:
    if x is None:
        return "-"
    v = x / items
    return f"{v:.3g}" if v < 1e4 else f"{v:.3e}"


def verdict(row: dict[str, object]) -> str:
    """Whether a row meets its target, computed from the row: "yes", "no", or "" when the
    target states nothing checkable (an informational case).

    The target's clauses read as: ``<= X us`` (ours per item at most X µs), ``< X s`` (ours
    per call), ``>= Yx`` or ``ratio >= Y`` (the paired ratio peer / ours at least Y; when
    both forms appear, e.g. "ours <= 1.5x the peer's time (ratio >= 0.67)", the ratio
    clause), ``> Y (`` (ratio above Y), ``>= Z /s`` / ``robot-steps/s`` / ``poses/s``
    (items per second), and for a case reporting a value, ``<= Vx`` (the value at most V).
    """
    target = str(row.get("target") or "")
    items = int(row.get("items") or 1)  # type: ignore[arg-type]
    ours = row.get("ours_us")
    ratio = row.get("ratio")
    value = row.get("value")
    checks: list[bool] = []
    if value is not None:
        for v in re.findall(rf"<=\s*{_NUM}\s*x", target):
            checks.append(float(value) <= float(v))  # type: ignore[arg-type]
        return "" if not checks else ("yes" if all(checks) else "no")
    per_item = None if ours is None else float(ours) / items  # type: ignore[arg-type]
    if per_item is not None:
        for v in re.findall(rf"<=\s*{_NUM}\s*us", target):
            checks.append(per_item <= float(v))
        for v in re.findall(rf"(?<![<>=])<\s*{_NUM}\s*s\b", target):
            checks.append(float(ours) * 1e-6 < float(v))  # type: ignore[arg-type]
        for v in re.findall(rf">=\s*{_NUM}\s*(?:/s|robot-steps/s|poses/s)", target):
            checks.append(1e6 / per_item >= float(v))
    if ratio is not None:
        explicit = re.findall(rf"ratio\s*>=\s*{_NUM}", target)
        for v in explicit or re.findall(rf">=\s*{_NUM}\s*x", target):
            checks.append(float(ratio) >= float(v))  # type: ignore[arg-type]
        for v in re.findall(rf"^\s*>\s*{_NUM}\s*\(", target):
            checks.append(float(ratio) > float(v))  # type: ignore[arg-type]
    return "" if not checks else ("yes" if all(checks) else "no")


def table(rows: list[dict[str, object]]) -> str:
    """One markdown row per case: per-item medians, paired ratio, threads, api, target (a
    case measuring another figure, e.g. a memory ratio, shows its value and unit instead of
    a time)."""
    out = ["| case | api | ours (µs/item) | peer | peer (µs/item) | ratio (median of pairs) "
           "| threads ours/peer | target | meets target |", "|---|---|---|---|---|---|---|---|---|"]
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
                   f"| {r.get('target') or ''} | {verdict(r) or '-'} |")
    return "\n".join(out)


def gui_rate(rate: dict[str, object]) -> str:
    """One sentence from the browser test's ``update_rate.json``
    (``tests/test_gui_browser.py``): the plot's drawn frames per second and what a frame
    cost."""
    per = rate.get("per_frame") or {}
    assert isinstance(per, dict)
    load = rate.get("load_average") or [None]
    return (f"{rate['updates'] / rate['seconds']:.1f} updates/s ({rate['updates']} frames "  # type: ignore[operator]
            f"drawn in {rate['seconds']:.2f} s, {rate['simulated_seconds']:.2f} s simulated; "
            f"{rate['ws_messages_per_frame']:.2f} websocket messages and "
            f"{rate['ws_bytes_per_frame']:.0f} bytes per frame; renderer CPU "
            f"{rate['renderer_cpu_ms_per_frame']:.1f} ms and script "
            f"{per.get('ScriptDuration_ms', float('nan')):.1f} ms per frame; browser main "
            f"thread busy {rate['main_thread_busy']:.0%}; load average "
            f"{load[0]:.2f})")  # type: ignore[index]


def blocks(text: str) -> list[tuple[str, str, str]]:
    """The generated blocks of RESULTS.md: ``(kind, json file, body)`` (the body with its
    final newline) for every
    ``<!-- table: FILE -->`` / ``<!-- gui: FILE -->`` ... ``<!-- end -->``."""
    pat = re.compile(r"<!-- (table|gui): (\S+) -->\n((?:(?!<!--).)*?)<!-- end -->", re.S)
    return [(m.group(1), m.group(2), m.group(3)) for m in pat.finditer(text)]


def render(kind: str, path: Path) -> str:
    """The body of a generated block from its JSON file."""
    data = json.loads(path.read_text())
    return table(data) if kind == "table" else gui_rate(data)


def main(argv: list[str]) -> int:
    if argv == ["--update"]:  # regenerate every block of RESULTS.md from its JSON
        page = HERE / "RESULTS.md"
        text = page.read_text()
        for kind, name, body in blocks(text):
            text = text.replace(f"<!-- {kind}: {name} -->\n{body}<!-- end -->",
                                f"<!-- {kind}: {name} -->\n{render(kind, HERE / name)}\n"
                                "<!-- end -->")
        page.write_text(text)
        return 0
    if len(argv) != 1:
        print(__doc__.splitlines()[0], file=sys.stderr)
        return 2
    print(table(json.loads(Path(argv[0]).read_text())))
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
