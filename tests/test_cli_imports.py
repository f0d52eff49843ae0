"""The import graph of a one-pose command: ``cdpr ik`` loads what it uses, nothing else.

Each check runs a fresh interpreter and asserts on its ``sys.modules`` (no timing here; the
start-up time is a benchmark, ``benchmarks/bench_cli.py``).
"""

from __future__ import annotations

import json
import subprocess
import sys

import pytest

#: modules a one-pose ``cdpr ik`` must not import: other layers, optional heavy dependencies,
#: and numba's lowering registries (imported only to compile, or by numba's own cache loader)
NOT_ON_IK_PATH = (
    "scipy.linalg", "scipy.optimize", "matplotlib", "pyarrow", "nicegui", "dask", "daqp",
    "qpsolvers", "cdprkit.sim", "cdprkit.statics", "cdprkit.dynamics", "cdprkit.control",
    "cdprkit.trajectory", "cdprkit.analysis", "cdprkit.studies", "cdprkit.tuning",
    "cdprkit.gui", "cdprkit.kinematics.forward", "cdprkit.model.linkage", "cdprkit.cli.statics",
    "cdprkit.cli.simulate", "cdprkit.cli._linkage", "numba.np.arraymath", "numba.np.linalg",
)


def _modules_after(code: str) -> tuple[set[str], str]:
    """Run ``code`` in a fresh interpreter; the names in its sys.modules and its stdout
    before them (the code's own output)."""
    script = (f"{code}\nimport sys\nprint('\\n@@MODULES@@')\n"
              "print('\\n'.join(sorted(sys.modules)))")
    out = subprocess.run([sys.executable, "-c", script], capture_output=True, text=True,
                         check=True).stdout
    head, _, mods = out.partition("\n@@MODULES@@\n")
    return set(mods.split()), head


def _loaded(mods: set[str], name: str) -> bool:
    return any(m == name or m.startswith(name + ".") for m in mods)


@pytest.mark.parametrize("robot,pose", [("planar4", "0.05,0"), ("ipanema1", "0.1,0,1,0,0,5")])
def test_ik_command_imports_only_its_path(robot, pose):
    mods, out = _modules_after(
        "from cdprkit.cli import main\n"
        f"assert main(['ik', {robot!r}, '--pose', {pose!r}, '--json']) == 0")
    assert json.loads(out)["robot"] == robot  # the command ran and answered
    assert "cdprkit.kinematics._fused" in mods and "cdprkit.cli.kinematics" in mods
    loaded = [name for name in NOT_ON_IK_PATH if _loaded(mods, name)]
    assert loaded == [], f"cdpr ik imported {loaded}"


def test_import_cdprkit_is_cheap_and_ik_is_reachable():
    mods, out = _modules_after(
        "import sys, cdprkit as ck\n"
        "print('numba' in sys.modules, 'importlib.metadata' in sys.modules)\n"
        "print(ck.ik(ck.load_robot('planar4'), [0.05, 0.0]).lengths.shape)\n"
        "print(isinstance(ck.__version__, str))")
    assert out.split() == ["False", "False", "(4,)", "True"]  # __version__ loads on use
    assert not _loaded(mods, "cdprkit.kinematics.forward")  # ck.ik alone: no FK solvers
    assert not _loaded(mods, "cdprkit.model.linkage")


def test_command_table_matches_the_modules():
    import typer

    from cdprkit import cli

    found = {}
    for name in cli._command_modules():
        app = typer.Typer()
        module = __import__(f"cdprkit.cli.{name}", fromlist=["register"])
        module.register(app)
        for c in app.registered_commands:
            found[c.name or c.callback.__name__] = name
        for g in app.registered_groups:
            found[g.name] = name
    assert found == cli.COMMANDS


def test_subset_app_runs_and_full_help_lists_every_command(capsys):
    from cdprkit.cli import COMMANDS, main

    assert main(["robots", "--json"]) == 0
    assert "planar4" in json.loads(capsys.readouterr().out)["robots"]
    for argv in (["--help"], ["--help", "ik"]):  # the root help: the whole command line
        assert main(argv) == 0
        listed = capsys.readouterr().out
        assert all(f" {name} " in listed for name in COMMANDS), argv


def test_fast_cache_loads_give_the_library_numbers_and_restore_numba():
    from numba.core import caching

    from cdprkit.cli._fastload import fast_cache_loads

    before = caching.Cache.__dict__["load_overload"]
    with fast_cache_loads():
        assert caching.Cache.__dict__["load_overload"] is not before
        with fast_cache_loads():  # nested: unchanged
            pass
        assert caching.Cache.__dict__["load_overload"] is not before
    assert caching.Cache.__dict__["load_overload"] is before
    # the CLI (fast loads) and the library (numba's loader) print the same numbers, bit for bit
    pose = "0.1,-0.2,1.1,5,-3,10"
    _, cli_out = _modules_after(
        "from cdprkit.cli import main\n"
        f"assert main(['ik', 'ipanema1', '--pose', {pose!r}, '--json']) == 0")
    _, lib_out = _modules_after(
        "import json, math, cdprkit as ck\nfrom cdprkit.io.files import to_jsonable\n"
        "r = ck.load_robot('ipanema1')\n"
        f"v = [float(x) for x in {pose!r}.split(',')]\n"
        "q = v[:3] + [math.radians(a) for a in v[3:]]\n"
        "res = ck.ik(r, q)\n"
        "print(json.dumps(to_jsonable({'lengths': res.lengths, 'unit_vectors': "
        "res.unit_vectors, 'structure_matrix': res.structure_matrix, 'motor_angles': "
        "res.motor_angles})))")
    cli_res, lib_res = json.loads(cli_out), json.loads(lib_out)
    for key, value in lib_res.items():
        assert cli_res[key] == value, key


def test_warm_ik_command_compiles_nothing():
    """With a warm cache ``cdpr ik`` loads its kernels and compiles none (the first run of a
    fresh checkout may compile; the second must not)."""
    code = (
        "from numba.core import event\n"
        "compiled = []\n"
        "class Spy(event.Listener):\n"
        "    def on_start(self, ev):\n"
        "        compiled.append(getattr(ev.data.get('dispatcher'), '__name__', '?'))\n"
        "    def on_end(self, ev):\n"
        "        pass\n"
        "event.register('numba:compile', Spy())\n"
        "from cdprkit.cli import main\n"
        "assert main(['ik', 'ipanema1', '--pose', '0.1,0,1,0,0,5', '--json']) == 0\n"
        "print('COMPILED', compiled)")
    _modules_after(code)  # warms the cache if it is cold
    _, out = _modules_after(code)
    assert out.strip().splitlines()[-1] == "COMPILED []"
