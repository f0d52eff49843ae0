"""The ``cdpr`` command line: parse, call the library, present. No physics here.

Each command group lives in its own module with a ``register(app)`` function. With
``--json`` a command prints one JSON object (SI units) and nothing else; without it, rich
tables. A :class:`~cdprkit.errors.CdprError` (a user mistake) is printed as one clear
message on stderr with exit code 2, never as a traceback.

A run imports only the module of the command it names (:data:`COMMANDS`): ``cdpr ik`` does
not load the simulator, the tension solvers or the plotting code. ``cdpr``, ``cdpr --help``
and a command this table does not know build the whole command line (:data:`app`).
"""

from __future__ import annotations

import importlib
import pkgutil
import sys
import warnings
from typing import Any

import typer

from ..errors import CdprError

#: command-group modules registered first, in this order (``cdpr --help`` lists them so); every
#: other public module of this package with a ``register(app)`` function follows, by name, so a
#: new command group is one new module
_FIRST = ("kinematics", "statics", "simulate", "analysis", "studies")

#: the module (of this package) that registers each top-level command: a run imports that
#: module only. ``tests/test_cli_imports.py`` checks this table against what the modules
#: register; a command missing here still works (the whole command line is built).
COMMANDS = {
    "robots": "kinematics", "show": "kinematics", "ik": "kinematics", "fk": "kinematics",
    "tensions": "statics", "workspace": "statics",
    "simulate": "simulate", "dynamics": "simulate",
    "analyze": "analysis", "trajectory": "analysis", "report": "analysis",
    "study": "studies", "demo": "studies",
    "estimate": "estimate", "gui": "gui", "hw": "hardware", "mocap": "mocap",
    "tune": "tuning", "sweep": "tuning", "warmup": "warmup",
}

#: registered in every app: the root callback (``--version``), which also keeps a one-command
#: app a group (typer would otherwise run its single command without its name)
_ALWAYS = ("version",)


def _command_modules() -> list[str]:
    names = [i.name for i in pkgutil.iter_modules(__path__) if not i.name.startswith("_")]
    return [n for n in _FIRST if n in names] + sorted(n for n in names if n not in _FIRST)


def build_app(modules: list[str] | None = None) -> typer.Typer:
    """A ``cdpr`` app with the commands of ``modules`` (default: every command module).

    Modules register in the order of :func:`_command_modules`, so ``cdpr --help`` lists the
    commands in the same order whichever subset is built.
    """
    wanted = None if modules is None else set(modules) | set(_ALWAYS)
    app = typer.Typer(name="cdpr", no_args_is_help=True, add_completion=False,
                      pretty_exceptions_enable=False,
                      help="cdprkit: cable-driven parallel robots - models, kinematics, "
                           "tensions, workspaces, simulation, control and paper studies.")
    for name in _command_modules():
        if wanted is not None and name not in wanted:
            continue
        module = importlib.import_module(f"{__name__}.{name}")
        if callable(getattr(module, "register", None)):
            module.register(app)
    return app


def _command_of(argv: list[str]) -> str | None:
    """The top-level command named in ``argv``: its first word that is not an option (the
    root has flags only: ``--version``, ``--help``); None if there is none."""
    for word in argv:
        if word == "--":
            return None
        if not word.startswith("-"):
            return word
    return None


def _app_for(argv: list[str]) -> typer.Typer:
    """The app for one run: only the named command's module when :data:`COMMANDS` knows it
    (``cdpr --help ik`` prints the root help: the whole command line)."""
    command = _command_of(argv)
    module = COMMANDS.get(command or "")
    if module is None or "--help" in argv[:argv.index(command)]:
        return build_app()
    return build_app([module])


def __getattr__(name: str) -> Any:
    """``cdprkit.cli.app``: the whole command line, built on first use (PEP 562)."""
    if name == "app":
        value = globals()["app"] = build_app()
        return value
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


def main(argv: list[str] | None = None) -> int:
    """Entry point of the ``cdpr`` console script; returns the exit code.

    Exit codes: 0 success, 2 a user mistake (one ``error:`` line on stderr), 130 Ctrl-C
    (one ``interrupted`` line). Warnings show as one ``warning: <message>`` line each.
    """
    from ._common import Interrupted, print_error, print_interrupted, show_warning
    from ._fastload import fast_cache_loads

    args = sys.argv[1:] if argv is None else list(argv)
    try:
        with warnings.catch_warnings(), fast_cache_loads():
            warnings.showwarning = show_warning  # restored when the block ends
            code = _app_for(args)(args=argv, standalone_mode=False)
    except CdprError as e:
        print_error(str(e))
        return 2
    except Interrupted as e:
        print_interrupted(str(e))
        return 130
    except typer.Abort:
        print_error("aborted")
        return 130
    except KeyboardInterrupt:
        print_interrupted()
        return 130
    except typer.Exit as e:
        code = e.exit_code
    except Exception as e:
        # Usage errors of the click layer under typer (missing option, extra argument,
        # unknown command): typer ships its own copy of click, so test by behaviour.
        if callable(getattr(e, "show", None)) and isinstance(getattr(e, "exit_code", None), int):
            e.show()
            return int(e.exit_code)
        raise
    # typer returns the code of a typer.Exit, and turns a KeyboardInterrupt into 130
    code = int(code) if isinstance(code, int) else 0
    if code == 130:
        print_interrupted()
    return code


if __name__ == "__main__":
    sys.exit(main())
