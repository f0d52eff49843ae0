"""Paper studies: each module reproduces one seed paper's experiment as a runnable study.

``cdpr study NAME [--quick] [--out DIR] [--json]`` runs :func:`run_study`. A study builds its
scenarios, simulates them, reduces every run to a row of numbers (SI units), draws figures,
and writes a report comparing its numbers with the paper's (see ``docs/studies.md``):

============  ======  =====================================================================
name          seed    experiment
============  ======  =====================================================================
inel-smc      000     sliding mode control vs a tuned PID on planar4 / larm8 (Table 2)
aras-wbc      004     wave-based vs cascade control on arascam with anchor errors (Figs 6-10)
============  ======  =====================================================================
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from ...errors import UnknownNameError
from . import aras_wbc, inel_smc
from .common import Figure, Study, StudyResult, write_study

STUDIES: dict[str, Study] = {
    inel_smc.NAME: Study(inel_smc.NAME, inel_smc.TITLE, "000",
                         "SMC (paper gains) vs tuned Cartesian PID on planar4 and larm8: "
                         "spiral, sinusoidal, square, rectangle, triangle", inel_smc.run),
    aras_wbc.NAME: Study(aras_wbc.NAME, aras_wbc.TITLE, "004",
                         "Wave-based vs cascade control of arascam on a 0.4 m circle with "
                         "perturbed anchors: error, jerk, slack events", aras_wbc.run),
}


def known_studies() -> list[str]:
    """Registered study names, sorted."""
    return sorted(STUDIES)


def get_study(name: str) -> Study:
    """The registered study ``name``.

    Raises
    ------
    UnknownNameError
        Listing the known study names.
    """
    if name not in STUDIES:
        raise UnknownNameError(f"unknown study {name!r}; known studies: "
                               f"{', '.join(known_studies())}")
    return STUDIES[name]


def default_out(name: str) -> Path:
    """Default output directory ``out/study-NAME``."""
    return Path("out") / f"study-{name}"


def run_study(name: str, quick: bool = False,
              out: str | Path | None = None) -> tuple[StudyResult, dict[str, Any]]:
    """Run study ``name`` and write its outputs atomically into ``out``.

    Returns the result and the written paths (``dir``, ``report``, ``table``, ``csv``,
    ``figures``).
    """
    study = get_study(name)
    res = study.run(quick)
    paths = write_study(res, out if out is not None else default_out(name))
    return res, paths


__all__ = ["STUDIES", "Figure", "Study", "StudyResult", "default_out", "get_study",
           "known_studies", "run_study", "write_study"]
