"""Start-up of a one-pose command: ``cdpr ik ipanema1 --pose ...`` as a whole process.

A one-pose command is almost all process start-up (Python, NumPy, numba, loading the cached
kernel, validating the robot file), so the case times the process, from spawn to exit, with
the command line a user types (``python -m cdprkit``, the same interpreter and the same
cdprkit as this run; warm numba cache: the harness runs both sides once before timing).

Peers, each a whole process timed interleaved with ours:

* ``numba script``: ``peers/cli_ik.py``, the one-off script a user writes for the same
  question: read the YAML robot, compute the home lengths and the pose's lengths, unit
  vectors, ``W`` and motor angles with a cached one-pose numba kernel, print JSON. Checked
  to agree with ``cdpr ik --json`` before timing.
* ``python -c "import numba"``: the floor of any process that runs a numba kernel (informational:
  ours cannot go below it; the ratio says how close ours is).
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
from pathlib import Path

import numpy as np

import cdprkit
from _harness import Case

HERE = Path(__file__).resolve().parent
POSE = "0.1,-0.2,1.1,5,-3,10"  # m, then degrees (alpha, beta, gamma)
_ENV = {**os.environ, "PYTHONPATH": os.pathsep.join(
    [str(Path(cdprkit.__file__).resolve().parents[1]), str(HERE),
     *filter(None, [os.environ.get("PYTHONPATH")])])}


def _run(args: list[str]) -> str:
    """Run ``python ARGS`` to completion; its stdout."""
    out = subprocess.run([sys.executable, *args], env=_ENV, capture_output=True, text=True,
                         check=True)
    return out.stdout


def _ours() -> str:
    return _run(["-m", "cdprkit", "ik", "ipanema1", "--pose", POSE, "--json"])


def _peer_script() -> str:
    from cdprkit.model.loading import library_path

    return _run([str(HERE / "peers" / "cli_ik.py"), str(library_path("ipanema1")), "--pose",
                 POSE])


def _import_numba() -> str:
    return _run(["-c", "import numba"])


def _check() -> None:
    ours, peer = json.loads(_ours()), json.loads(_peer_script())
    for key in ("pose", "lengths", "unit_vectors", "structure_matrix", "motor_angles"):
        np.testing.assert_allclose(ours[key], peer[key], rtol=0, atol=1e-12, err_msg=key)


def cases(quick: bool) -> list[Case]:
    return [
        Case("cli.ik_process", _ours, peer="numba script (peers/cli_ik.py)",
             peer_fn=_peer_script, target="< 0.5 s", check=_check),
        Case("cli.ik_process_vs_import_numba", _ours, peer='python -c "import numba"',
             peer_fn=_import_numba, target="informational: the floor"),
    ]
