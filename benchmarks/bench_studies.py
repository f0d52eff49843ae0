"""Wall time of the quick paper study ``cdpr study inel-smc --quick`` (target < 30 s).

Runs the study in a fresh interpreter each time (as a user does), so the numba compilation
of the loop for each controller is included. No peer: a wall-time report.
"""

from __future__ import annotations

import subprocess
import sys
import tempfile

from _harness import Case


def _run_quick_study() -> None:
    with tempfile.TemporaryDirectory() as d:
        subprocess.run([sys.executable, "-m", "cdprkit.cli", "study", "inel-smc", "--quick",
                        "--out", f"{d}/study", "--json"], check=True,
                       stdout=subprocess.DEVNULL)


def cases(quick: bool) -> list[Case]:
    return [Case(name="studies.inel_smc_quick", ours=_run_quick_study, peer="",
                 peer_fn=None, items=1, target="< 30 s (30e6 us)")]
