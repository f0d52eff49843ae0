"""Regenerate the screenshots of docs/gui.md: serve ``cdpr gui`` and drive it with Debian's
headless Chromium (Playwright), 1280 x 800.

    PYTHONPATH=src python docs/img/gui_tour.py [--out docs/img]

Writes gui-*.png; the run folder is a temporary directory.
"""

from __future__ import annotations

import argparse
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from playwright.sync_api import sync_playwright

ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-background-networking",
        "--disable-component-update", "--disable-sync", "--no-first-run"]


def choose(page, label: str, option: str) -> None:
    page.get_by_role("combobox", name=label, exact=True).click()
    page.get_by_role("option", name=option, exact=True).click()


def wait_sim_time(page, t: float, timeout: float = 300.0) -> None:
    deadline = time.monotonic() + timeout
    while float(re.search(r"([\d.]+) s", page.get_by_text(
            re.compile("^simulated time")).inner_text()).group(1)) < t:
        if time.monotonic() > deadline:
            raise SystemExit(f"the simulated time did not reach {t} s")
        page.wait_for_timeout(100)


def tour(url: str, out: Path) -> None:
    with sync_playwright() as p:
        b = p.chromium.launch(executable_path=shutil.which("chromium"), args=ARGS)
        pg = b.new_page(viewport={"width": 1280, "height": 800})
        pg.set_default_timeout(120_000)
        pg.goto(url)
        pg.get_by_text("state: idle").wait_for()
        pg.get_by_label("kp (1/s^2)").fill("900")
        pg.get_by_label("kd (1/s)").fill("60")
        pg.get_by_label("duration (s)", exact=True).fill("6")
        pg.get_by_role("button", name="Run", exact=True).click()
        pg.get_by_text("state: running").wait_for()
        wait_sim_time(pg, 2.5)
        pg.locator(".q-scrollarea__container").first.evaluate("e => { e.scrollTop = 0; }")
        pg.screenshot(path=out / "gui-main.png")
        pg.get_by_role("button", name="Stop", exact=True).click()
        pg.get_by_text(re.compile("^Run stopped")).wait_for()
        pg.get_by_role("button", name="Save run", exact=True).click()
        pg.get_by_text(re.compile("^saved to ")).wait_for()
        pg.locator(".q-table").scroll_into_view_if_needed()
        pg.screenshot(path=out / "gui-metrics.png")
        # a second run with other gains, to overlay
        pg.get_by_label("kp (1/s^2)").fill("100")
        pg.get_by_label("kd (1/s)").fill("20")
        pg.get_by_label("name", exact=True).fill("soft-gains")
        pg.get_by_label("duration (s)", exact=True).fill("2")
        choose(pg, "speed", "as fast as possible")
        pg.get_by_role("button", name="Run", exact=True).click()
        pg.get_by_text(re.compile("^Run completed")).wait_for()
        pg.get_by_role("button", name="Save run", exact=True).click()
        pg.get_by_text(re.compile("^saved to ")).wait_for()
        # invalid gain
        pg.get_by_label("kp (1/s^2)").fill("fast")
        pg.get_by_role("button", name="Run", exact=True).click()
        pg.get_by_text("not started: fix the fields marked in red").wait_for()
        pg.get_by_label("kp (1/s^2)").scroll_into_view_if_needed()
        pg.screenshot(path=out / "gui-invalid-gain.png")
        pg.get_by_label("kp (1/s^2)").fill("900")
        # saved runs overlaid
        pg.get_by_role("tab", name=re.compile("Saved runs")).click()
        pg.get_by_role("button", name=re.compile("Refresh")).click()
        pg.get_by_role("combobox", name="saved runs").click()
        for opt in pg.get_by_role("option").all()[:2]:
            opt.click()
        pg.keyboard.press("Escape")
        pg.get_by_role("button", name=re.compile("Overlay")).click()
        pg.wait_for_timeout(1500)
        pg.screenshot(path=out / "gui-runs.png")
        # workspace with the current pose
        pg.get_by_role("tab", name=re.compile("Workspace")).click()
        choose(pg, "criterion", "wrench-feasible")
        pg.get_by_role("button", name=re.compile("Compute")).click()
        pg.get_by_text(re.compile("grid poses feasible")).wait_for()
        pg.wait_for_timeout(1500)
        pg.screenshot(path=out / "gui-workspace.png")
        # tuning the gains of the planar run
        pg.get_by_role("tab", name=re.compile("Simulate")).click()
        pg.get_by_label("duration (s)", exact=True).fill("1")
        pg.get_by_role("tab", name=re.compile("Tuning")).click()
        pg.get_by_role("button", name=re.compile("Start tuning")).click()
        pg.get_by_text(re.compile("^(best: |no feasible)")).wait_for(timeout=600_000)
        pg.wait_for_timeout(500)
        pg.screenshot(path=out / "gui-tuning.png")
        # a spatial robot in 3-D
        pg.get_by_role("tab", name=re.compile("Simulate")).click()
        choose(pg, "robot", "cogiro")
        choose(pg, "controller", "computed_torque")
        pg.get_by_text("Trajectory", exact=True).click()
        pg.get_by_label("trajectory radius (m)").fill("0.5")
        pg.get_by_label("trajectory period (s)").fill("8")
        pg.get_by_label("duration (s)", exact=True).fill("8")
        choose(pg, "speed", "1× (real time)")
        pg.get_by_role("button", name="Run", exact=True).click()
        pg.get_by_text("state: running").wait_for()
        wait_sim_time(pg, 3.0)
        pg.screenshot(path=out / "gui-3d.png")
        pg.get_by_role("button", name="Stop", exact=True).click()
        pg.get_by_text(re.compile("^Run stopped")).wait_for()
        # a planar robot with idler pulleys: the wraps on the pulleys
        choose(pg, "robot", "rehab1r2t")
        choose(pg, "controller", "cartesian_pd")
        pg.get_by_label("trajectory radius (m)").fill("0.1")
        pg.get_by_label("trajectory period (s)").fill("4")
        pg.get_by_label("duration (s)", exact=True).fill("8")
        pg.get_by_role("button", name="Run", exact=True).click()
        pg.get_by_text("state: running").wait_for()
        wait_sim_time(pg, 3.0)
        pg.locator('[aria-label="2-D view of the robot"]').screenshot(path=out / "gui-pulleys.png")
        pg.get_by_role("button", name="Stop", exact=True).click()
        # a study
        pg.get_by_role("tab", name=re.compile("Studies")).click()
        pg.get_by_role("button", name=re.compile("Run study")).click()
        pg.get_by_role("link", name="open the study report").wait_for(timeout=600_000)
        pg.screenshot(path=out / "gui-study.png")
        b.close()


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("--out", type=Path, default=Path(__file__).parent)
    args = ap.parse_args()
    with socket.socket() as s:
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    with tempfile.TemporaryDirectory() as tmp:
        env = {k: v for k, v in os.environ.items() if k != "PYTEST_CURRENT_TEST"}
        src = Path(__file__).resolve().parents[2] / "src"
        env["PYTHONPATH"] = os.pathsep.join([str(src), *filter(None, [env.get("PYTHONPATH")])])
        proc = subprocess.Popen([sys.executable, "-m", "cdprkit.cli", "gui", "--no-browser",
                                 "--port", str(port), "--run-folder", f"{tmp}/runs"], cwd=tmp,
                                env=env)
        try:
            deadline = time.monotonic() + 90
            while True:
                try:
                    socket.create_connection(("127.0.0.1", port), timeout=1).close()
                    break
                except OSError:
                    if time.monotonic() > deadline or proc.poll() is not None:
                        raise SystemExit("cdpr gui did not start") from None
                    time.sleep(0.2)
            tour(f"http://127.0.0.1:{port}/", args.out.resolve())
        finally:
            proc.send_signal(signal.SIGINT)
            proc.wait(20)


if __name__ == "__main__":
    main()
