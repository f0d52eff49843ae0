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

from ..errors import UnknownNameError
from .common import Figure, Study, StudyResult, write_study


def _discover() -> dict[str, Study]:
    """Every module of this package that defines ``STUDY`` (a :class:`Study`), by name: a new
    study is one new module ending in ``STUDY = Study(NAME, TITLE, SEED, DESCRIPTION, run)``."""
    import importlib
    import pkgutil

    found: dict[str, Study] = {}
    for info in sorted(pkgutil.iter_modules(__path__), key=lambda i: i.name):
        if info.name.startswith("_") or info.name == "common":
            continue
        study = getattr(importlib.import_module(f"{__name__}.{info.name}"), "STUDY", None)
        if isinstance(study, Study):
            found[study.name] = study
    return found


STUDIES: dict[str, Study] = _discover()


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


def run_study(name: str, quick: bool = False, out: str | Path | None = None,
              **options: Any) -> tuple[StudyResult, dict[str, Any]]:
    """Run study ``name`` and write its outputs atomically into ``out``.

    ``options`` go to the study's ``run`` (e.g. ``port=...`` for ``latifi-rehab`` on
    hardware); an option the study does not take is refused before any work.

    Returns the result and the written paths (``dir``, ``report``, ``table``, ``csv``,
    ``figures``).
    """
    import inspect

    from ..errors import InputError

    study = get_study(name)
    params = inspect.signature(study.run).parameters
    for key in options:
        if key == "quick" or key not in params:
            raise InputError(f"--{key.replace('_', '-')}: study {study.name!r} has no such "
                             "option (only latifi-rehab runs on hardware, with --port)")
    res = study.run(quick, **options)
    paths = write_study(res, out if out is not None else default_out(name))
    return res, paths


__all__ = ["STUDIES", "Figure", "Study", "StudyResult", "default_out", "get_study",
           "known_studies", "run_study", "write_study"]
