"""End to end: ``cdpr gui`` served on 127.0.0.1, driven by Debian's headless Chromium.

The server runs as a subprocess on a free port (stopped at the end); every wait is bounded.
Screenshots go to pytest's ``tmp_path`` (kept by pytest for the last runs). The update rate
seen by the browser is measured (frames drawn by the live time plots), with what each
frame costs there (websocket messages and bytes, the renderer processes' CPU time,
main-thread script and task time from the DevTools protocol's ``Performance.getMetrics``)
and the load average, and written to
``update_rate.json`` next to the screenshots: figures, not assertions. With
``CDPR_GUI_RATE_JSON=PATH`` set, the same JSON is also written to ``PATH`` (an existing file
is not overwritten), e.g. ``benchmarks/results/DATE-quiet-gui-rate.json`` for
``benchmarks/RESULTS.md``.
"""

from __future__ import annotations

import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import time
from collections.abc import Iterator
from pathlib import Path

import pytest

pytest.importorskip("nicegui")
sync_api = pytest.importorskip("playwright.sync_api")

CHROMIUM = shutil.which("chromium")
ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]
pytestmark = pytest.mark.skipif(CHROMIUM is None, reason="Debian's chromium is not installed "
                                "(make browser installs it)")
ROOT = Path(__file__).resolve().parents[1]
WAIT = 60_000  # ms, the longest single wait

#: counts the frames the live time plots (the strip chart's canvas) draw in ``ms``
#: milliseconds, with the simulated time of their last title at both ends
RATE_JS = """(ms) => new Promise(res => {
  const strip = getElement(document.querySelector('canvas.cdpr-strip'));
  const n0 = strip.drawn, first = strip.titleText, t0 = performance.now();
  setTimeout(() => res({updates: strip.drawn - n0, seconds: (performance.now() - t0) / 1000,
                        first, last: strip.titleText}), ms);
})"""


#: DevTools ``Performance.getMetrics`` durations (s) reported per frame
METRICS = ("ScriptDuration", "TaskDuration", "LayoutDuration", "RecalcStyleDuration")


def _renderer_cpu() -> float | None:
    """CPU seconds used so far by the Chromium renderer processes started by this test
    process (Linux ``/proc``; None elsewhere): what a frame costs, whatever the load."""
    proc = Path("/proc")
    if not (proc / "self" / "stat").exists():
        return None
    parent: dict[int, int] = {}
    for d in proc.iterdir():
        if d.name.isdigit():
            try:
                parent[int(d.name)] = int((d / "stat").read_text().rsplit(")", 1)[1].split()[1])
            except (OSError, IndexError, ValueError):
                continue
    mine, total, tick = {os.getpid()}, 0.0, os.sysconf("SC_CLK_TCK")
    grew = True
    while grew:
        grew = False
        for pid, pp in parent.items():
            if pp in mine and pid not in mine:
                mine.add(pid)
                grew = True
    for pid in mine:
        try:
            if b"--type=renderer" in (proc / str(pid) / "cmdline").read_bytes():
                f = (proc / str(pid) / "stat").read_text().rsplit(")", 1)[1].split()
                total += (int(f[11]) + int(f[12])) / tick
        except (OSError, IndexError, ValueError):
            continue
    return total


def _metrics(cdp: object) -> dict[str, float]:
    return {m["name"]: m["value"] for m in cdp.send("Performance.getMetrics")["metrics"]}


def _measure(page: object, ms: int = 2000) -> dict[str, object]:
    """Frames the plot rendered in ``ms``, and their cost in the browser (see the module
    docstring)."""
    received, sent = page.ws_frames  # type: ignore[attr-defined]  # see _open
    cdp = page.context.new_cdp_session(page)
    cdp.send("Performance.enable")
    r0, b0, s0 = len(received), sum(received), len(sent)
    m0, c0 = _metrics(cdp), _renderer_cpu()
    rate = page.evaluate(RATE_JS, ms)
    m1, c1 = _metrics(cdp), _renderer_cpu()
    n = max(rate["updates"], 1)
    if c0 is not None and c1 is not None:
        rate["renderer_cpu_ms_per_frame"] = round(1000 * (c1 - c0) / n, 2)
    rate["ws_messages_per_frame"] = round((len(received) - r0) / n, 3)
    rate["ws_bytes_per_frame"] = round((sum(received) - b0) / n, 1)
    rate["ws_acks_per_frame"] = round((len(sent) - s0) / n, 3)
    stamps = [float(re.search(r"t = ([\d.]+) s", rate[k]).group(1)) for k in ("first", "last")]
    rate["simulated_seconds"] = round(stamps[1] - stamps[0], 3)  # real time: about `seconds`
    rate["per_frame"] = {f"{k}_ms": round(1000 * (m1[k] - m0[k]) / n, 3) for k in METRICS}
    rate["main_thread_busy"] = round((m1["TaskDuration"] - m0["TaskDuration"])
                                     / rate["seconds"], 3)
    cdp.detach()
    return rate


def _free_port() -> int:
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@pytest.fixture(scope="module")
def server(tmp_path_factory: pytest.TempPathFactory) -> Iterator[tuple[str, Path]]:
    """``cdpr gui`` on a free port of 127.0.0.1; yields (url, run folder)."""
    work = tmp_path_factory.mktemp("gui-server")
    folder = work / "runs"
    port = _free_port()
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(
        [str(ROOT / "src"), *filter(None, [os.environ.get("PYTHONPATH")])])}
    env.pop("PYTEST_CURRENT_TEST", None)  # else NiceGUI takes the port of its own test mode
    log = (work / "server.log").open("w")
    proc = subprocess.Popen([sys.executable, "-m", "cdprkit.cli", "gui", "--no-browser",
                             "--port", str(port), "--run-folder", str(folder)],
                            cwd=work, env=env, stdout=log, stderr=subprocess.STDOUT)
    try:
        deadline = time.monotonic() + 90
        while True:
            try:
                socket.create_connection(("127.0.0.1", port), timeout=1).close()
                break
            except OSError:
                if proc.poll() is not None or time.monotonic() > deadline:
                    raise RuntimeError("cdpr gui did not start: "
                                       + (work / "server.log").read_text()) from None
                time.sleep(0.2)
        yield f"http://127.0.0.1:{port}/", folder
    finally:
        proc.send_signal(signal.SIGINT)
        try:
            proc.wait(15)
        except subprocess.TimeoutExpired:
            proc.kill()
            proc.wait(15)
        log.close()


@pytest.fixture(scope="module")
def browser() -> Iterator[object]:
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=CHROMIUM, args=ARGS, timeout=WAIT)
        try:
            yield b
        finally:
            b.close()


def _open(browser: object, url: str) -> object:
    page = browser.new_page(viewport={"width": 1280, "height": 800})
    page.set_default_timeout(WAIT)
    received: list[int] = []
    sent: list[int] = []

    def on_ws(ws: object) -> None:  # the sizes of the websocket messages, both ways
        ws.on("framereceived", lambda d: received.append(len(d)))
        ws.on("framesent", lambda d: sent.append(len(d)))

    page.on("websocket", on_ws)
    page.ws_frames = (received, sent)
    page.goto(url)
    page.get_by_text("state: idle").wait_for()
    return page


def _choose(page: object, label: str, option: str) -> None:
    page.get_by_role("combobox", name=label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def _sim_time(page: object) -> float:
    text = page.get_by_text(re.compile(r"^simulated time")).inner_text()
    return float(re.search(r"([\d.]+) s", text).group(1))


def _wait_time_above(page: object, t: float, timeout: float = 60.0) -> float:
    deadline = time.monotonic() + timeout
    while (now := _sim_time(page)) <= t:
        assert time.monotonic() < deadline, f"simulated time stuck at {now} s"
        page.wait_for_timeout(100)
    return now


def test_run_watch_stop_metrics_save(server: tuple[str, Path], browser: object,
                                     tmp_path: Path) -> None:
    url, folder = server
    page = _open(browser, url)
    _choose(page, "robot", "planar4")
    _choose(page, "controller", "computed_torque")
    page.get_by_label("kp (1/s^2)").wait_for()
    _choose(page, "controller", "cartesian_pd")
    page.get_by_role("checkbox", name="feedforward").wait_for()  # the new form is there
    page.get_by_label("kp (1/s^2)").fill("900")
    page.get_by_label("kd (1/s)").fill("60")
    page.get_by_label("duration (s)", exact=True).fill("60")  # long: stopped by hand below
    # the value travels to the server as an event; on a loaded machine give it time before
    # Run reads the form (a CI run once started the default 4 s run, which ended before Stop
    # was clicked)
    page.keyboard.press("Tab")
    page.wait_for_timeout(500)
    page.screenshot(path=tmp_path / "1-setup.png")
    assert page.get_by_label("kp (1/s^2)").input_value() == "900"
    plot = page.locator('[aria-label^="tracking error, cable tensions"]')
    before = plot.screenshot()
    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text("state: running").wait_for()
    t1 = _wait_time_above(page, 0.2)
    rate = _measure(page, 2000)
    t2 = _wait_time_above(page, t1)
    assert t2 > t1
    page.screenshot(path=tmp_path / "2-running.png")
    assert plot.screenshot() != before  # the plot has drawn the run
    page.get_by_role("button", name="Stop", exact=True).click()
    page.get_by_text(re.compile(r"^Run stopped at t = ")).wait_for()
    table = page.locator(".q-table")
    assert table.get_by_text("ISE").count() == 1 and table.get_by_text("|e| position").count() == 1
    page.screenshot(path=tmp_path / "3-metrics.png", full_page=True)
    page.get_by_role("button", name="Save run", exact=True).click()
    saved = page.get_by_text(re.compile(r"^saved to "))
    saved.wait_for()
    d = Path(saved.inner_text().removeprefix("saved to "))
    assert d.parent == folder / "runs"
    assert (d / "metrics.json").is_file() and (d / "report" / "index.html").is_file()
    assert json.loads((d / "metadata.json").read_text())["termination"]["reason"] == \
        "interrupted"
    link = page.get_by_role("link", name="open the HTML report")
    report = page.context.request.get(url.rstrip("/") + link.get_attribute("href"))
    assert report.ok and "Tracking metrics" in report.text()
    rate.update(sim_start=t1, load_average=os.getloadavg())
    (tmp_path / "update_rate.json").write_text(json.dumps(rate, indent=1))
    if out := os.environ.get("CDPR_GUI_RATE_JSON"):
        with Path(out).open("x") as f:  # never overwrites a measurement
            f.write(json.dumps(rate, indent=1) + "\n")
    print(f"\nbrowser update rate: {rate['updates'] / rate['seconds']:.1f} per s "
          f"({rate}); screenshots in {tmp_path}")
    page.close()


def test_invalid_gain_inline_error_starts_nothing(server: tuple[str, Path], browser: object,
                                                  tmp_path: Path) -> None:
    page = _open(browser, server[0])
    kp = page.get_by_label("kp (1/s^2)")
    kp.fill("fast")
    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text("not started: fix the fields marked in red").wait_for()
    field = page.locator(".q-field--error")
    assert field.count() == 1
    assert "valid number" in field.inner_text()
    page.wait_for_timeout(500)
    assert page.get_by_text("state: idle").count() == 1 and _sim_time(page) == 0.0
    page.screenshot(path=tmp_path / "invalid-gain.png")
    page.close()


def test_two_tabs_run_independently(server: tuple[str, Path], browser: object,
                                    tmp_path: Path) -> None:
    ctx = browser.new_context(viewport={"width": 1280, "height": 800})
    a, b = ctx.new_page(), ctx.new_page()
    for p in (a, b):
        p.set_default_timeout(WAIT)
        p.goto(server[0])
        p.get_by_text("state: idle").wait_for()
    b.bring_to_front()  # a page in the background gets no animation frames (menus)
    _choose(b, "controller", "feedforward")
    b.get_by_text("no gains", exact=True).wait_for()
    assert a.get_by_label("kp (1/s^2)").count() == 1  # a keeps its own controller
    a.bring_to_front()
    _choose(a, "speed", "as fast as possible")
    a.get_by_label("duration (s)", exact=True).fill("1")
    a.get_by_role("button", name="Run", exact=True).click()
    a.get_by_text(re.compile(r"^Run completed at t = 1 s")).wait_for()
    assert b.get_by_text("state: idle").count() == 1 and _sim_time(b) == 0.0
    b.bring_to_front()
    b.get_by_label("duration (s)", exact=True).fill("0.5")
    _choose(b, "speed", "as fast as possible")
    b.get_by_role("button", name="Run", exact=True).click()
    b.get_by_text(re.compile(r"^Run completed at t = 0.5 s")).wait_for()
    assert _sim_time(a) == 1.0 and _sim_time(b) == 0.5
    a.screenshot(path=tmp_path / "tab-a.png")
    b.screenshot(path=tmp_path / "tab-b.png")
    ctx.close()


def test_pulley_wraps_drawn_for_a_robot_with_pulleys(server: tuple[str, Path], browser: object,
                                                     tmp_path: Path) -> None:
    page = _open(browser, server[0])
    _choose(page, "robot", "rehab1r2t")
    page.get_by_text(re.compile("grey circles: pulleys with the cable wrap")).wait_for()
    _choose(page, "speed", "as fast as possible")
    page.get_by_label("duration (s)", exact=True).fill("0.5")
    page.get_by_role("button", name="Run", exact=True).click()
    page.get_by_text(re.compile(r"^Run completed at t = 0.5 s")).wait_for()
    view = page.locator('[aria-label="2-D view of the robot"]')
    # one pulley circle (1 cm radius, drawn to scale) and one wrap arc per cable, the arc
    # ending where the cable line starts (the tangent point)
    drawn = view.evaluate("""svg => {
      const circles = [...svg.querySelectorAll(':scope > circle')].map(
        c => +c.getAttribute('r'));
      const lines = [...svg.querySelectorAll(':scope > line[stroke-width="3"]')];
      const arcs = [...svg.querySelectorAll(':scope > polyline[stroke-width="3"]')].map(
        p => p.getAttribute('points').trim().split(' '));
      const gap = arcs.map((a, i) => Math.hypot(+a[a.length - 1].split(',')[0]
          - +lines[i].getAttribute('x1'), +a[a.length - 1].split(',')[1]
          - +lines[i].getAttribute('y1')));
      const inset = svg.querySelector(':scope > svg');  // the first pulley magnified
      return {circles, arcs: arcs.map(a => a.length), gap,
              zoom: inset ? inset.getAttribute('viewBox').split(' ').map(Number) : null};
    }""")
    assert len(drawn["circles"]) == 4 and all(r > 1 for r in drawn["circles"])
    assert drawn["arcs"] == [12] * 4 and max(drawn["gap"]) < 0.2
    assert drawn["zoom"] is not None and abs(drawn["zoom"][2] - 0.06) < 1e-9  # 6 r, r = 1 cm
    view.screenshot(path=tmp_path / "pulleys.png")
    page.close()
