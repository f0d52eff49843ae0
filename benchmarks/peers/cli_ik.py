"""Peer of ``cdpr ik``: a one-off numba script a user writes for one pose of a YAML robot.

``python benchmarks/peers/cli_ik.py ROBOT.yaml --pose "x,y,z,alpha,beta,gamma"`` (m, then
degrees, as ``cdpr ik``) reads a point-exit spatial robot file (``cable_defaults`` merged into
each cable), computes the home lengths and then the pose's lengths, unit vectors, ``W`` and
motor angles with the cached one-pose numba kernel of :mod:`peers.ik`, and prints them as one
JSON object with the keys of ``cdpr ik --json``. The whole process is what is timed: Python,
NumPy, numba and its cache load, YAML, the two kernel calls, the JSON.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np
import yaml

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from peers.ik import numba_ik_one


def main(argv: list[str]) -> int:
    path, flag, text = argv
    assert flag == "--pose"
    doc = yaml.safe_load(Path(path).read_text())
    cables = [{**doc.get("cable_defaults", {}), **c} for c in doc["cables"]]
    A = np.array([c["anchor"] for c in cables], float)
    B = np.array([c["attachment"] for c in cables], float)
    gear = np.array([c["gear_ratio"] for c in cables], float)
    drum = np.array([c["drum_radius"] for c in cables], float)
    v = [float(s) for s in text.replace(",", " ").split()]
    q = np.array(v[:3] + [math.radians(a) for a in v[3:]])
    m = A.shape[0]
    L, U, W, MA = np.empty(m), np.empty((m, 3)), np.empty((6, m)), np.empty(m)
    zero = np.zeros(m)
    numba_ik_one(np.array(doc["home_pose"], float), A, B, zero, gear, drum, L, U, W, MA)
    home = L.copy()
    numba_ik_one(q, A, B, home, gear, drum, L, U, W, MA)
    sys.stdout.write(json.dumps({"pose": q.tolist(), "lengths": L.tolist(),
                                 "unit_vectors": U.tolist(), "structure_matrix": W.tolist(),
                                 "motor_angles": MA.tolist()}) + "\n")
    return 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
