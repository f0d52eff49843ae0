"""The ``cdpr`` console script: imports the CLI inside a guard, so that a Ctrl-C while numba
and the kernels load (the first second of a run) ends with the CLI's one ``interrupted``
line and exit code 130 instead of a traceback."""

from __future__ import annotations

import sys


def run() -> int:
    """Entry point of ``cdpr`` (``[project.scripts]``); returns the exit code."""
    try:
        from .cli import main
    except KeyboardInterrupt:
        sys.stderr.write("interrupted\n")
        return 130
    return main()
