"""GUI logic: schema-generated forms, uploads, the worker run, and the page driven by
NiceGUI's simulated user (``nicegui.testing.user_simulation``, what its ``user`` fixture
wraps; one ``User`` per browser tab)."""

from __future__ import annotations

import asyncio
import sys
import textwrap
import time
from pathlib import Path

import numpy as np
import pytest
import yaml

pytest.importorskip("nicegui")

from nicegui import core

try:  # the HTTP client NiceGUI's testing uses: httpx2 from NiceGUI 4, httpx before
    import httpx2 as httpx
except ImportError:  # pragma: no cover - NiceGUI < 4
    import httpx
from nicegui.testing import User
from nicegui.testing.user_simulation import user_simulation

from cdprkit.control import controller_class, known_controllers
from cdprkit.errors import CdprError, InputError
from cdprkit.gui import forms, uploads
from cdprkit.gui.app import GuiConfig, SimPage, root, trajectory_models
from cdprkit.gui.session import DONE, LiveRun, chunk_periods
from cdprkit.model.loading import library_path
from cdprkit.sim import scenario_from_dict

SHORT = {"name": "t", "robot": "planar4", "duration": 0.5, "control_rate": 500.0,
         "plant": {"model": "rigid"}, "controller": {"type": "cartesian_pd"},
         "trajectory": {"type": "circle", "radius": 0.05, "period": 0.5}}


# ------------------------------------------------------------------------------- forms
def test_every_controller_form_comes_from_its_schema() -> None:
    for name in known_controllers():
        cls = controller_class(name).config_cls
        fields = forms.form_fields(cls)
        assert [f.name for f in fields] == [k for k in cls.model_fields if k != "type"]
        # the defaults fill a valid config
        data = forms.form_data(fields, {f.name: (f.default if f.kind in ("bool", "choice")
                                                 else forms.to_text(f, f.default))
                                        for f in fields}, {"type": name})
        obj, errors = forms.validate_form(cls, data)
        assert errors == {} and obj == cls.model_validate({"type": name})


def test_units_and_kinds_are_read_from_the_schema() -> None:
    by = {f.name: f for f in forms.form_fields(controller_class("cartesian_pid").config_cls)}
    assert by["kp"].label == "kp (1/s^2)" and by["kp"].kind == "numbers"
    assert by["anti_windup"].kind == "choice"
    assert set(by["anti_windup"].choices) == {"clamping", "back_calculation"}
    by = {f.name: f for f in forms.form_fields(controller_class("joint_pid").config_cls)}
    assert by["ki"].unit == "N m/(rad s)"
    from cdprkit.sim.scenario import Scenario

    sc = {f.name: f for f in forms.form_fields(Scenario)}
    assert sc["control_rate"].unit == "Hz" and sc["model_errors.anchor_std"].unit == "m"
    assert sc["sensors.noise.pose"].kind == "number"


def _form_models() -> dict[str, type]:
    from cdprkit.sim.scenario import Scenario

    out: dict[str, type] = {f"controller {n}": controller_class(n).config_cls
                            for n in known_controllers()}
    out.update({f"trajectory {n}": cls for n, cls in trajectory_models().items()})
    out["scenario"] = Scenario
    return out


def test_every_numeric_field_shows_a_unit_or_is_declared_dimensionless() -> None:
    skip = ("type", "schema_version", "robot", "controller", "trajectory")  # as the page
    seen = 0
    for model, cls in _form_models().items():
        for f in forms.form_fields(cls, skip=skip):
            if f.kind not in forms.NUMERIC:
                continue
            seen += 1
            assert f.unit, f"{model}: {f.name} shows no unit and is not declared dimensionless"
            shown = forms.DIMENSIONLESS if f.unit == "1" else f.unit
            assert f.label.endswith(f"({shown})"), (model, f.label)
    assert seen > 100
    # the units live in the schemas (json_schema_extra), not in the GUI
    smc = controller_class("smc").config_cls.model_json_schema()["properties"]
    assert smc["c1"]["unit"] == "1" and smc["q"]["unit"] == "m/s, rad/s"
    by = {f.name: f for f in forms.form_fields(_form_models()["scenario"])}
    assert by["model_errors.mass_scale"].label == "mass scale (–)"
    assert by["sensors.noise.pose_rate"].unit == "m/s, rad/s"  # "m/s or rad/s, per ..."
    assert by["disturbance.wrench"].unit == "N, N m"  # "... one value per DOF (N, N m)."
    assert by["actuator.ki"].unit == "N m/(rad s)"
    assert by["sensors.provide"].kind == "text"  # a list of names, not of numbers


def test_invalid_gain_is_refused_with_its_field_name() -> None:
    cls = controller_class("cartesian_pd").config_cls
    fields = forms.form_fields(cls)
    data = forms.form_data(fields, {"kp": "abc", "kd": "1, 2", "feedforward": True},
                           {"type": "cartesian_pd"})
    assert data["kd"] == [1.0, 2.0]
    obj, errors = forms.validate_form(cls, data)
    assert obj is None and list(errors) == ["kp"] and "number" in errors["kp"]


def test_parse_text() -> None:
    f = forms.FormField("x", "x", "number", 0.0)
    assert forms.parse_text(f, "1e-5") == 1e-5 and forms.parse_text(f, "inf") == float("inf")
    assert forms.parse_text(f, "") is forms.MISSING and forms.parse_text(f, "a") == "a"
    g = forms.FormField("x", "x", "numbers", 0.0)
    assert forms.parse_text(g, "[3]") == [3.0] and forms.parse_text(g, "3") == 3.0


def test_trajectory_models_cover_every_shape() -> None:
    from cdprkit.trajectory.spec import SHAPES

    assert set(trajectory_models()) == set(SHAPES)


# ------------------------------------------------------------------------------- views
def test_row_sampler_sends_only_new_rows_and_keeps_a_regular_grid() -> None:
    from cdprkit.gui.views import RowSampler

    sm = RowSampler(max_points=16)
    shown: list[int] = []
    n = 0
    for step in [5, 3, 7, 1, 40, 2, 9, 100, 33, 300]:
        n += step
        idx, halvings = sm.take(n)
        for _ in range(halvings):  # the browser keeps every other row shown so far
            shown = shown[::2]
        assert np.all(idx > (shown[-1] if shown else -1)) and np.all(idx < n)
        shown += idx.tolist()
        assert len(shown) <= 16 and len(shown) == sm.count
        assert np.all(np.diff(shown) == sm.stride)  # one grid: rows k * stride
        assert shown[0] == 0 and n - 1 - shown[-1] < sm.stride
    assert sm.stride > 1


def test_strip_panels_point_at_the_columns_the_echarts_plots_use() -> None:
    from cdprkit.gui.views import strip_panels, time_panels_option

    t = np.linspace(0.0, 1.0, 5)
    panels = [("error", "m", np.ones((5, 2)), ["e_x", "e_y"]),
              ("tensions", "N", 2 * np.ones((5, 3)), ["c1", "c2", "c3"]),
              ("lengths", "m", 3 * np.ones((5, 3)), ["c1", "c2", "c3"])]
    strip = strip_panels(panels)
    assert [p["first"] for p in strip] == [1, 3, 6]
    assert [p["names"] for p in strip] == [p[3] for p in panels]
    # the live strip chart and the after-run ECharts plots read the same row columns
    option = time_panels_option(t, "", panels)
    ys = [s["encode"]["y"] for s in option["series"]]
    assert ys == [p["first"] + k for p in strip for k in range(len(p["names"]))]
    rows = np.array(option["dataset"]["source"])
    for p, (_, _, Y, _) in zip(strip, panels, strict=True):
        assert np.array_equal(rows[:, p["first"]:p["first"] + Y.shape[1]], Y)
    with pytest.raises(ValueError, match="tensions"):
        strip_panels([("tensions", "N", np.ones((5, 2)), ["c1"])])


def test_robot_view_draws_cables_from_the_pulley_tangent_points() -> None:
    from cdprkit.gui import views
    from cdprkit.kinematics.pulleys import pulley_wraps
    from cdprkit.model import load_robot

    r = load_robot("rehab1r2t")
    pose = np.array([0.1, -0.05, 0.01])
    st = views.robot2d_state(r, pose, np.full(4, 10.0), "t = 0 s", arc_points=8)
    w = pulley_wraps(r, pose)
    cables = np.array(st["cables"])
    np.testing.assert_allclose(cables[:, :2], w.tangent[:, :2], atol=1e-5)
    np.testing.assert_allclose(cables[:, 2:], w.attachment[:, :2], atol=1e-5)
    arcs = np.array(st["arcs"])
    assert arcs.shape == (4, 8, 2)
    np.testing.assert_allclose(arcs[:, -1], cables[:, :2], atol=1e-5)  # arc ends at C
    np.testing.assert_allclose(arcs[:, 0], np.asarray(r.anchors)[:, :2], atol=1e-5)
    assert np.array(st["centres"])[:, 2].tolist() == [0.01] * 4
    point = views.robot2d_state(load_robot("planar4"), np.zeros(2), None)
    assert point["arcs"] is None and point["centres"] is None  # no pulleys, no wraps
    geo = views.robot2d_geometry(r)
    assert len(geo["pulleys"]) == 4 and geo["span"] > 0.94


# ------------------------------------------------------------------------------- uploads
def test_upload_limits_and_robot_validation(tmp_path: Path) -> None:
    with pytest.raises(InputError, match="over the upload limit"):
        uploads.parse_yaml_upload(b"a: 1\n" * 100, "big.yaml", limit=100)
    with pytest.raises(InputError, match="not valid YAML"):
        uploads.parse_yaml_upload(b"a: [", "bad.yaml")
    good = library_path("planar4").read_bytes()
    assert uploads.validate_robot_upload(good, "r.yaml").name == "planar4"
    data = yaml.safe_load(good)
    data["platform"]["mass"] = -1.0
    with pytest.raises(CdprError) as e:
        uploads.validate_robot_upload(yaml.safe_dump(data).encode(), "r.yaml")
    assert ("platform.mass", ) == tuple(p for p, _ in uploads.error_lines(e.value))[:1]
    path = uploads.store_upload(tmp_path, good, "robot")
    assert path.parent == (tmp_path / "uploads").resolve() and path.read_bytes() == good


def test_scenario_upload_refuses_files_outside_the_run_folder(tmp_path: Path) -> None:
    sc = {**SHORT, "robot": "/etc/robot.yaml"}
    with pytest.raises(InputError, match=r"robot: '/etc/robot\.yaml' is neither"):
        uploads.validate_scenario_upload(yaml.safe_dump(sc).encode(), "s.yaml", tmp_path, False)
    robot = uploads.store_upload(tmp_path, library_path("planar4").read_bytes(), "robot")
    ok = uploads.validate_scenario_upload(yaml.safe_dump({**SHORT, "robot": str(robot)})
                                          .encode(), "s.yaml", tmp_path, False)
    assert ok.robot == str(robot)


def test_python_in_a_scenario_needs_allow_python(tmp_path: Path, monkeypatch) -> None:
    mod = tmp_path / "my_gui_ctrl.py"
    mod.write_text(textwrap.dedent("""
        from typing import Literal
        from cdprkit.control import register_controller
        from cdprkit.control.cartesian_pd import CartesianPD, CartesianPDConfig

        class MyConfig(CartesianPDConfig):
            type: Literal["my_gui_pd"] = "my_gui_pd"

        @register_controller
        class MyPD(CartesianPD):
            config_cls = MyConfig
    """))
    monkeypatch.syspath_prepend(str(tmp_path))
    sc = {**SHORT, "controller": {"type": "my_gui_ctrl:MyPD", "kp": 100.0}}
    text = yaml.safe_dump(sc).encode()
    with pytest.raises(uploads.PythonRefused, match="--allow-python"):
        uploads.validate_scenario_upload(text, "s.yaml", tmp_path, allow_python=False)
    assert "my_gui_ctrl" not in sys.modules  # refused before anything was imported
    ok = uploads.validate_scenario_upload(text, "s.yaml", tmp_path, allow_python=True)
    assert ok.controller == {"type": "my_gui_pd", "kp": 100.0}
    # the scenario files' own convention (cdprkit.control.python_object) is gated the same way
    sc2 = {**SHORT, "controller": {"type": "python", "object": "my_gui_ctrl2:MyPD"}}
    text2 = yaml.safe_dump(sc2).encode()
    with pytest.raises(uploads.PythonRefused, match=r"controller\.object"):
        uploads.validate_scenario_upload(text2, "s.yaml", tmp_path, allow_python=False)
    assert "my_gui_ctrl2" not in sys.modules
    ok2 = uploads.validate_scenario_upload(text2, "s.yaml", tmp_path, allow_python=True)
    assert ok2.controller["object"] == "my_gui_ctrl2:MyPD"  # imported only when it runs


# ------------------------------------------------------------------------------- worker
def test_chunk_is_one_frame_of_simulated_time() -> None:
    assert chunk_periods(1000.0, 1.0, 30.0) == 33
    assert chunk_periods(1000.0, 10.0, 30.0) == 333
    assert chunk_periods(100.0, 0.25, 30.0) == 1


def test_live_run_pause_and_stop_keep_the_partial_run() -> None:
    sc = scenario_from_dict({**SHORT, "duration": 2.0})
    live = LiveRun(sc, speed=1.0, fps=30.0)
    live.start()
    deadline = time.monotonic() + 600  # the first run may compile the loop (minutes)
    while live.n_rows < 100 and time.monotonic() < deadline:
        time.sleep(0.01)
    assert live.state == "running"
    live.pause()
    time.sleep(0.2)  # the chunk under way when pausing still lands
    n = live.n_rows
    time.sleep(0.4)
    assert live.n_rows == n and live.state == "paused"
    live.resume()
    time.sleep(0.2)
    live.stop()
    assert live.join(30.0)
    assert live.state == DONE and live.run.termination["reason"] == "interrupted"
    assert n < len(live.run) < 1001 == live.total
    assert live.rows_since(0).shape == live.run.data.shape


def test_live_run_at_full_speed_completes() -> None:
    live = LiveRun(scenario_from_dict(SHORT), speed=None)
    live.start()
    assert live.join(120.0)
    assert live.state == DONE and live.run.termination["completed"] and len(live.run) == 251


# ------------------------------------------------------------------------------- the page
@pytest.fixture
def anyio_backend() -> str:
    return "asyncio"


@pytest.fixture
async def user(anyio_backend: str, tmp_path: Path):
    """NiceGUI's simulated user on the GUI's root page (a fresh app per test)."""
    config = GuiConfig(run_folder=tmp_path / "runs")
    async with user_simulation(root=root(config)) as u:
        u.config = config
        yield u


def _page(user: User) -> SimPage:
    """The SimPage of the user's tab (the page function made one per client)."""
    return user.find(marker="run").elements.pop().page


async def _until(cond, timeout: float = 120.0) -> None:
    deadline = time.monotonic() + timeout
    while not cond():
        if time.monotonic() > deadline:
            raise AssertionError("timed out")
        await asyncio.sleep(0.05)


@pytest.mark.anyio
async def test_invalid_gain_shows_inline_error_and_starts_nothing(user: User) -> None:
    await user.open("/")
    await user.should_see(marker="gain-kp")
    user.find(marker="gain-kp").clear().type("fast")
    user.find(marker="run").click()
    await user.should_see("not started: fix the fields marked in red")
    kp = user.find(marker="gain-kp").elements.pop()
    assert kp.props["error"] is True and "number" in kp.props["error-message"]
    assert _page(user).live is None
    # a per-DOF list of the wrong length is refused by the controller, also inline
    user.find(marker="gain-kp").clear().type("1, 2, 3")
    user.find(marker="run").click()
    await user.should_see(content="expected one number or a list of 2")
    assert _page(user).live is None


@pytest.mark.anyio
async def test_controller_choice_rebuilds_the_gain_form(user: User) -> None:
    await user.open("/")
    user.find(marker="controller").elements.pop().value = "smc"
    await user.should_see(marker="gain-c1")
    await user.should_not_see(marker="gain-kp")
    c1 = user.find(marker="gain-c1").elements.pop()
    assert c1.value == "55000"


@pytest.mark.anyio
async def test_run_to_metrics_and_save(user: User) -> None:
    await user.open("/")
    user.find(marker="scenario-duration").clear().type("0.5")
    user.find(marker="speed").elements.pop().value = 0.0  # as fast as possible
    page = _page(user)
    assert page.strip.visible and not page.plots.visible  # the live plots, blank
    user.find(marker="run").click()
    await _until(lambda: page.finished is not None)
    await user.should_see(marker="metrics-table")
    table = user.find(marker="metrics-table").elements.pop()
    assert [r["axis"] for r in table.rows] == ["x", "y", "|e| position"]
    assert float(table.rows[0]["ISE"]) > 0
    # after the run the time plots are the ECharts chart (the live strip chart hidden)
    assert page.plots.visible and not page.strip.visible
    assert len(page.plots.options["series"]) == 10
    user.find(marker="save-run").click()
    await _until(lambda: page.saved_dir is not None, 60)
    d = page.saved_dir
    assert d.parent == user.config.run_folder / "runs"
    for f in ("scenario.yaml", "metrics.json", "metadata.json", "report/index.html"):
        assert (d / f).is_file(), f
    saved = yaml.safe_load((d / "scenario.yaml").read_text())
    assert saved["duration"] == 0.5 and saved["controller"]["type"] == "cartesian_pd"


@pytest.mark.anyio
async def test_scenario_round_trip_and_python_refusal(user: User, tmp_path: Path) -> None:
    await user.open("/")
    page = _page(user)
    text = page.scenario_yaml()
    assert text is not None and scenario_from_dict(yaml.safe_load(text)).robot == "planar4"
    other = {**SHORT, "controller": {"type": "smc", "c1": 1000.0}}
    assert page.load_scenario_bytes(yaml.safe_dump(other).encode(), "o.yaml")
    assert page.ctrl_select.value == "smc"
    assert user.find(marker="gain-c1").elements.pop().value == "1000"
    assert user.find(marker="scenario-duration").elements.pop().value == "0.5"
    bad = {**SHORT, "controller": {"type": "os:system"}}
    assert not page.load_scenario_bytes(yaml.safe_dump(bad).encode(), "b.yaml")
    await user.should_see(content="--allow-python")


@pytest.mark.anyio
async def test_uploaded_robot_errors_inline_then_accepted(user: User) -> None:
    await user.open("/")
    page = _page(user)
    data = yaml.safe_load(library_path("planar4").read_bytes())
    data["cables"][0]["t_max"] = "lots"
    assert page.add_robot_upload(yaml.safe_dump(data).encode(), "mine.yaml") is None
    await user.should_see(content="cables[0].t_max")
    path = page.add_robot_upload(library_path("planar4").read_bytes(), "mine.yaml")
    assert Path(path).parent == (user.config.run_folder / "uploads").resolve()
    assert page.robot_select.value == path and page.robot.name == "planar4"


@pytest.mark.anyio
async def test_two_tabs_are_independent(user: User) -> None:
    await user.open("/")
    other = User(httpx.AsyncClient(transport=httpx.ASGITransport(core.app),
                                   base_url="http://test"))
    await other.open("/")
    a, b = _page(user), _page(other)
    assert a is not b
    other.find(marker="controller").elements.pop().value = "smc"
    await other.should_see(marker="gain-c1")
    await user.should_see(marker="gain-kp")
    user.find(marker="scenario-duration").clear().type("0.3")
    user.find(marker="speed").elements.pop().value = 0.0
    user.find(marker="run").click()
    await _until(lambda: a.finished is not None)
    assert b.live is None and b.finished is None
    assert a.finished.run.metadata["scenario"]["duration"] == 0.3


# ------------------------------------------------------------------------------- CLI
def test_cdpr_gui_refuses_bad_options(tmp_path: Path, capsys) -> None:
    from cdprkit.cli import main

    assert main(["gui", "--port", "70000", "--no-browser"]) == 2
    assert "--port: expected 1..65535" in capsys.readouterr().err
    f = tmp_path / "file"
    f.write_text("x")
    assert main(["gui", "--run-folder", str(f), "--no-browser"]) == 2
    assert "is a file, expected a directory" in capsys.readouterr().err


@pytest.mark.anyio
async def test_tuning_runs_in_a_worker_and_fills_the_setup(user: User) -> None:
    await user.open("/")
    page = _page(user)
    user.find(marker="scenario-duration").clear().type("0.3")
    page.tu_pop.value, page.tu_gen.value = "4", "2"
    page.tu_params.value = "controller.kp=200:1500"
    assert page.start_tuning()
    await _until(lambda: page._tune is None, 300)
    await user.should_see(marker="tune-best")
    assert "tuning completed after 2 generations" in page.tu_msg.text
    out = next((user.config.run_folder / "tuning").iterdir())
    assert any(out.iterdir())  # the tuning run wrote its files in the run folder
    best = user.find(marker="tune-best").elements.pop().text
    kp = float(best.split("controller.kp = ")[1].split(";")[0])
    assert 200 <= kp <= 1500
    page._use_tuned({**scenario_from_dict(yaml.safe_load(page.scenario_yaml()))
                     .model_dump(mode="json"), "controller": {"type": "cartesian_pd",
                                                              "kp": kp}})
    assert float(user.find(marker="gain-kp").elements.pop().value) == pytest.approx(kp, 1e-6)
