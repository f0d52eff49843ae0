"""The NiceGUI page of ``cdpr gui``: set-up, live run, results, runs, workspace, studies.

Every browser tab gets its own :class:`SimPage` (NiceGUI calls the root function once per
tab), so tabs share nothing except the run folder where saved runs, uploads, reports and
study outputs go. The page only collects inputs, calls the library (validation,
:func:`~cdprkit.sim.prepare` / :func:`~cdprkit.sim.run_prepared` through
:class:`~cdprkit.gui.session.LiveRun`, :func:`~cdprkit.runs.run_metrics`, the run
writers, :func:`~cdprkit.analysis.report.make_report`, :func:`~cdprkit.statics.workspace`,
:func:`~cdprkit.studies.run_study`) and draws the results.
"""

from __future__ import annotations

import os
import time
from dataclasses import dataclass, field
from datetime import UTC, datetime
from pathlib import Path
from typing import Any, get_args

import numpy as np
from nicegui import app, run, ui

from ..errors import CdprError
from ..kinematics.pulleys import pulley_wraps
from . import forms, uploads, views
from .live import LiveFrames, Robot2D, StripChart
from .session import DONE, FAILED, PAUSED, RUNNING, LiveRun

SPEEDS = {0.25: "0.25× (slow motion)", 0.5: "0.5×", 1.0: "1× (real time)", 2.0: "2×",
          5.0: "5×", 10.0: "10×", 50.0: "50×", 0.0: "as fast as possible"}
#: top-level scenario fields shown in the "Run settings" section
_TOP = ("name", "duration", "control_rate", "seed")
_SECTIONS = (("plant", "Plant"), ("actuator", "Actuator (position servo)"),
             ("disturbance", "Disturbance"), ("sensors", "Sensors and noise"),
             ("model_errors", "Model errors"), ("initial", "Initial state"),
             ("stop", "Divergence stop"))
FILES_URL = "/files"
#: frames sent to the browser and not yet applied, at most
IN_FLIGHT = 2


def _simulated_user() -> bool:
    """NiceGUI's test mode (``nicegui.testing.user_simulation``): no browser answers calls."""
    return os.environ.get("NICEGUI_USER_SIMULATION") == "true"

@dataclass
class GuiConfig:
    """Server-wide settings (the same for every tab).

    Attributes
    ----------
    run_folder : Path
        Where saved runs, uploads, reports and study outputs are written (nothing else is).
    allow_python : bool
        Accept scenarios that name Python code (``cdpr gui --allow-python``).
    fps : float
        Live-view frames per second offered to the browser (the chunk size follows it; the
        page polls for a new chunk twice per frame). 40, so that the page still shows 30 or
        more when the browser or the machine skips a frame now and then.
    """

    run_folder: Path = field(default_factory=lambda: Path("out") / "gui")
    allow_python: bool = False
    fps: float = 40.0


def trajectory_models() -> dict[str, Any]:
    """Trajectory type name -> its pydantic config model (from the library's union)."""
    from ..trajectory import spec

    union = get_args(spec.TrajectorySpec)[0]
    out = {}
    for cls in get_args(union):
        for name in get_args(cls.model_fields["type"].annotation):
            out[name] = cls
    return dict(sorted(out.items()))


def _stamp() -> str:
    return datetime.now(UTC).strftime("%Y%m%d-%H%M%S-%f")[:-3]


def _url(config: GuiConfig, path: Path) -> str:
    rel = Path(path).resolve().relative_to(config.run_folder.resolve())
    return f"{FILES_URL}/{rel.as_posix()}"


class FormView:
    """Inputs generated from :class:`~cdprkit.gui.forms.FormField` s, with inline errors."""

    def __init__(self, fields: list[forms.FormField], marker: str, aria: str = "") -> None:
        self.fields = fields
        self.inputs: dict[str, Any] = {}
        for f in fields:
            if f.kind == "bool":
                el = ui.checkbox(f.label, value=bool(f.default))
            elif f.kind == "choice":
                el = ui.select(list(f.choices), value=f.default, label=f.label)
            else:
                hint = "default" if f.default is None else None
                el = ui.input(f.label, value=forms.to_text(f, f.default), placeholder=hint)
            el.props(f'dense hide-bottom-space aria-label="{aria}{f.label}"').classes("w-full")
            if f.help:
                el.tooltip(f.help)
            self.inputs[f.name] = el.mark(f"{marker}-{f.name}")

    def values(self) -> dict[str, Any]:
        return {n: el.value for n, el in self.inputs.items()}

    def fill(self, data: dict[str, Any], prefix: str = "") -> None:
        """Set the inputs from a mapping (nested mappings by dotted name)."""
        for f in self.fields:
            v: Any = data
            for p in f.name.removeprefix(prefix).split("."):
                v = v.get(p, forms.MISSING) if isinstance(v, dict) else forms.MISSING
            if v is forms.MISSING:
                v = f.default
            el = self.inputs[f.name]
            el.value = bool(v) if f.kind == "bool" else (
                v if f.kind == "choice" else forms.to_text(f, v))

    def show_errors(self, errors: dict[str, str]) -> int:
        """Mark the inputs named in ``errors`` (others cleared); returns how many."""
        shown = 0
        for name, el in self.inputs.items():
            msg = errors.get(name, "")
            if isinstance(el, ui.checkbox):
                continue
            el.props["error"] = bool(msg)
            el.props["error-message"] = msg
            el.update()
            shown += bool(msg)
        return shown


class Scene3D:
    """A spatial robot in ``ui.scene``: frame, anchors, cables coloured by tension,
    platform, reference and actual traces (z up, metres)."""

    def __init__(self, robot: Any) -> None:
        self.robot = robot
        A = np.asarray(robot.anchors)
        lo, hi = A.min(axis=0), A.max(axis=0)
        self.scene = ui.scene(width=560, height=420, grid=False, fps=30).classes("w-full")
        self.scene.props('aria-label="3-D view of the robot"')
        with self.scene:
            c = [[lo[0], lo[1], lo[2]], [hi[0], hi[1], hi[2]]]
            for i in range(3):  # the 12 edges of the frame's bounding box
                for a in (0, 1):
                    for b in (0, 1):
                        p, q = [0.0] * 3, [0.0] * 3
                        j, k = [d for d in range(3) if d != i]
                        p[i], q[i] = c[0][i], c[1][i]
                        p[j] = q[j] = c[a][j]
                        p[k] = q[k] = c[b][k]
                        self.scene.line(p, q).material("#888888")
            span = float(max(hi - lo))
            for a in A:
                self.scene.box(span * 0.02, span * 0.02, span * 0.02).move(*a).material("#333")
            self.cables = [self.scene.line([0, 0, 0], [1, 0, 0]) for _ in A]
            self.platform = [self.scene.sphere(span * 0.01).material("#111") for _ in A]
            self.ref = self.scene.point_cloud([], point_size=span * 0.004)
            self.act = self.scene.point_cloud([], point_size=span * 0.004)
        mid = 0.5 * (lo + hi)
        self.scene.move_camera(x=mid[0] + 0.9 * span, y=mid[1] - 1.1 * span,
                               z=mid[2] + 0.7 * span, look_at_x=mid[0], look_at_y=mid[1],
                               look_at_z=mid[2], duration=0)

    def calls(self, pose: np.ndarray, tensions: np.ndarray, ref: np.ndarray,
              act: np.ndarray) -> list[list[Any]]:
        """Update the scene's objects to ``pose`` and return the scene method calls this
        makes, for the frame message (the objects' state stays current on the server, so a
        re-mounted scene shows the last frame)."""
        calls: list[list[Any]] = []
        self.scene._batched_calls = calls  # NiceGUI's own batching (ui.scene._batch_calls)
        try:
            self._update(pose, tensions, ref, act)
        finally:
            self.scene._batched_calls = None
        return calls

    def _update(self, pose: np.ndarray, tensions: np.ndarray, ref: np.ndarray,
                act: np.ndarray) -> None:
        r = self.robot
        w = pulley_wraps(r, pose)
        B = w.attachment
        colours = views.tension_colours(tensions, r.t_min, r.t_max)
        # each cable from where it leaves its pulley (the anchor for a point exit)
        for line, a, b, col in zip(self.cables, w.tangent, B, colours, strict=True):
            d = a - b
            L = float(np.linalg.norm(d)) or 1e-9
            x = d / L
            y = np.cross([0.0, 0.0, 1.0], x) if abs(x[2]) < 0.9 else np.cross([1.0, 0, 0], x)
            y /= np.linalg.norm(y)
            R = np.stack([x, y, np.cross(x, y)], axis=1)
            line.move(*b).rotate_R(R.tolist()).scale(L, 1.0, 1.0).material(col)
        for s, b in zip(self.platform, B, strict=True):
            s.move(*b)
        self.ref.set_points(np.round(ref, 4).tolist(), [[0.17, 0.63, 0.17]] * len(ref))
        self.act.set_points(np.round(act, 4).tolist(), [[1.0, 0.5, 0.05]] * len(act))


class SimPage:
    """One browser tab: its own scenario forms, live run, plots and results."""

    def __init__(self, config: GuiConfig) -> None:
        from ..control import controller_class, known_controllers
        from ..model.loading import library_names
        from ..sim.scenario import Scenario

        self.config = config
        self.controller_class = controller_class
        self.live: LiveRun | None = None
        self.finished: LiveRun | None = None
        self.robot: Any = None
        self.view2d: Robot2D | None = None
        self.view3d: Scene3D | None = None
        self.shown_rows = 0
        self.sampler = views.RowSampler()
        self._cols: dict[str, list[int]] = {}
        self.robot_options = {n: n for n in library_names()}
        self.traj_models = trajectory_models()
        self.scenario_fields = forms.form_fields(
            Scenario, skip=("type", "schema_version", "robot", "controller", "trajectory"))
        self.controllers = known_controllers()
        self.saved_dir: Path | None = None
        self._build()

    # ------------------------------------------------------------------------------ layout
    def _build(self) -> None:
        ui.add_css(".cdpr-help{white-space:pre-wrap;font-size:12px;color:#444}"
                   ".cdpr-live>span{display:inline-block;height:1.5em;white-space:nowrap;"
                   "overflow:hidden;contain:strict;font-variant-numeric:tabular-nums}"
                   "body{font-size:14px}")
        with ui.header().classes("items-center py-1 px-3"):
            ui.label("cdprkit · interactive simulation").classes("text-lg font-medium")
            ui.space()
            ui.label(f"run folder: {self.config.run_folder}").classes("text-xs")
        with ui.tabs().classes("w-full") as tabs:
            t_sim = ui.tab("Simulate", icon="play_circle")
            t_runs = ui.tab("Saved runs", icon="stacked_line_chart")
            t_ws = ui.tab("Workspace", icon="grid_on")
            t_st = ui.tab("Studies", icon="science")
            t_tu = ui.tab("Tuning", icon="tune")
        with ui.tab_panels(tabs, value=t_sim).classes("w-full"):
            with ui.tab_panel(t_sim).classes("p-1"):
                with ui.row().classes("w-full no-wrap gap-2"):
                    with ui.scroll_area().style("width:370px;min-width:330px;"
                                                "height:calc(100vh - 110px)"):
                        self._setup_panel()
                    with ui.column().classes("gap-1 grow").style(
                            "min-width:0;height:calc(100vh - 110px);overflow-y:auto"):
                        self._run_panel()
            with ui.tab_panel(t_runs):
                self._runs_panel()
            with ui.tab_panel(t_ws):
                self._workspace_panel()
            with ui.tab_panel(t_st):
                self._studies_panel()
            with ui.tab_panel(t_tu):
                self._tuning_panel()
        # twice per frame: a chunk that lands just after a tick waits half a frame, not a
        # whole one (a tick without a new chunk sends nothing)
        self.timer = ui.timer(0.5 / self.config.fps, self._tick)
        self._on_robot()

    def _setup_panel(self) -> None:
        with ui.expansion("Robot", icon="precision_manufacturing", value=True) \
                .classes("w-full").props("dense"):
            self.robot_select = ui.select(self.robot_options, value="planar4", label="robot",
                                          on_change=lambda _: self._on_robot()) \
                .classes("w-full").mark("robot").props('aria-label="robot"')
            ui.upload(label="upload a robot YAML", auto_upload=True,
                      max_file_size=uploads.MAX_UPLOAD_BYTES,
                      on_upload=self._on_robot_upload,
                      on_rejected=lambda: self._robot_errors([("", "file too large (limit "
                                                                f"{uploads.MAX_UPLOAD_BYTES}"
                                                                " bytes)")])) \
                .props('accept=".yaml,.yml" flat dense').classes("w-full").mark("robot-upload")
            self.robot_err = ui.column().classes("gap-0").mark("robot-errors")
            self.robot_info = ui.label().classes("text-xs")
        with ui.expansion("Controller", icon="settings_input_component", value=True) \
                .classes("w-full").props("dense"):
            self.ctrl_select = ui.select(self.controllers, value="cartesian_pd",
                                         label="controller",
                                         on_change=lambda _: self._on_controller()) \
                .classes("w-full").mark("controller").props('aria-label="controller"')
            self.ctrl_box = ui.column().classes("w-full gap-0")
        with ui.expansion("Trajectory", icon="timeline", value=False) \
                .classes("w-full").props("dense"):
            self.traj_select = ui.select(["none", *self.traj_models], value="circle",
                                         label="trajectory (none: hold the start pose)",
                                         on_change=lambda _: self._on_trajectory()) \
                .classes("w-full").mark("trajectory")
            self.traj_box = ui.column().classes("w-full gap-0")
        with ui.expansion("Run settings", icon="schedule", value=True) \
                .classes("w-full").props("dense"):
            top = [f for f in self.scenario_fields if f.name in _TOP]
            self.top_form = FormView(top, "scenario")
        self.section_forms: dict[str, FormView] = {}
        for key, title in _SECTIONS:
            with ui.expansion(title, value=False).classes("w-full").props("dense"):
                fs = [f for f in self.scenario_fields if f.name.startswith(key + ".")]
                self.section_forms[key] = FormView(fs, "scenario")
        with ui.expansion("Scenario file", icon="description", value=False) \
                .classes("w-full").props("dense"):
            ui.upload(label="load a scenario YAML", auto_upload=True,
                      max_file_size=uploads.MAX_UPLOAD_BYTES,
                      on_upload=self._on_scenario_upload).props('accept=".yaml,.yml" flat dense') \
                .classes("w-full").mark("scenario-upload")
            ui.button("Save scenario YAML", icon="download", on_click=self._save_scenario) \
                .props("outline dense").mark("save-scenario")
            self.scenario_msg = ui.label().classes("text-xs").mark("scenario-msg")
        self.form_msg = ui.column().classes("gap-0").mark("form-errors")
        self._on_controller()
        self._on_trajectory()
        # start from examples/planar4_pd_circle.yaml's set-up (rigid cables)
        self.top_form.fill({"name": "gui-run", "duration": 4.0, "control_rate": 1000.0})
        self.section_forms["plant"].fill({"plant": {"model": "rigid"}})

    def _run_panel(self) -> None:
        with ui.row().classes("items-center gap-2"):
            self.b_run = ui.button("Run", icon="play_arrow", on_click=self.start) \
                .mark("run").props('aria-label="Run"')
            self.b_pause = ui.button("Pause", icon="pause", on_click=self.toggle_pause) \
                .mark("pause").props('outline aria-label="Pause"')
            self.b_stop = ui.button("Stop", icon="stop", on_click=self.stop, color="negative") \
                .mark("stop").props('outline aria-label="Stop"')
            self.b_reset = ui.button("Reset", icon="restart_alt", on_click=self.reset) \
                .mark("reset").props('flat aria-label="Reset"')
            self.speed = ui.select(SPEEDS, value=1.0, label="speed").style("width:190px") \
                .mark("speed").props('dense aria-label="speed"')
        self.b_run.page = self  # type: ignore[attr-defined]  # how tests find this tab's page
        status = ui.row().classes("items-center gap-6 text-sm")
        with status:
            self.l_state = ui.label("state: idle").mark("state")
        self.l_error = ui.label().classes("text-negative text-sm").mark("run-error")
        with ui.row().classes("w-full no-wrap gap-2"):
            self.view_box = ui.column().classes("gap-0").style("width:44%;min-width:300px")
            # the time plots: during a run a canvas strip chart (cheap to redraw 30 times
            # a second), after it ECharts (zoom, tooltips); one of the two is shown
            with ui.column().classes("gap-0 grow").style("min-width:0") \
                    .props('aria-label="tracking error, cable tensions and cable lengths '
                           'against time" role="img"'):
                self.strip = StripChart().style("height:460px").classes("w-full cdpr-strip") \
                    .mark("live-plots")
                self.plots = ui.echart({}, renderer="canvas").style("height:460px") \
                    .classes("w-full").mark("plots")
                self.plots.set_visibility(False)
        with status:  # simulated time, update rate, wall time: written by the browser
            self.live_frames = LiveFrames(self.strip).classes("flex gap-6").mark("live")
        self.results = ui.column().classes("w-full gap-1").mark("results")
        self._buttons()

    def _runs_panel(self) -> None:
        ui.label("Runs saved by any tab (in the run folder). Pick several to overlay them.") \
            .classes("text-sm")
        with ui.row().classes("items-center gap-2"):
            self.runs_select = ui.select({}, multiple=True, label="saved runs") \
                .style("min-width:420px").mark("runs-select").props("use-chips")
            ui.button("Refresh", icon="refresh", on_click=self._refresh_runs).props("flat")
            ui.button("Overlay", icon="stacked_line_chart", on_click=self._overlay) \
                .mark("overlay")
            ui.button("Comparison report", icon="article", on_click=self._compare) \
                .props("outline").mark("compare")
        self.overlay_chart = ui.echart({}).style("height:320px").classes("w-full") \
            .mark("overlay-chart")
        self.compare_box = ui.column()
        self._refresh_runs()

    def _workspace_panel(self) -> None:
        with ui.row().classes("items-center gap-2"):
            self.ws_crit = ui.select(["static", "wrench-feasible"], value="static",
                                     label="criterion").style("width:180px").mark("ws-criterion")
            self.ws_res = ui.input("grid step (m)", value="").props('placeholder="auto"') \
                .style("width:140px").mark("ws-resolution")
            ui.button("Compute", icon="grid_on", on_click=self._workspace).mark("ws-compute")
        self.ws_msg = ui.label().classes("text-sm").mark("ws-msg")
        self.ws_box = ui.column().classes("w-full")

    def _studies_panel(self) -> None:
        from ..studies import known_studies

        with ui.row().classes("items-center gap-2"):
            self.st_select = ui.select(known_studies(), value=known_studies()[0],
                                       label="study").style("width:220px").mark("study")
            self.st_quick = ui.checkbox("quick version", value=True).mark("study-quick")
            self.st_button = ui.button("Run study", icon="science", on_click=self._study) \
                .mark("study-run")
        self.st_msg = ui.label().classes("text-sm").mark("study-msg")
        self.st_box = ui.column().classes("w-full")

    def _tuning_panel(self) -> None:
        from ..tuning import ALGORITHMS

        ui.label("Tune the scenario of the Simulate tab (cdprkit.tuning.tune: every "
                 "generation is one batch of closed-loop runs). Keep its duration short.") \
            .classes("text-sm")
        with ui.row().classes("w-full gap-4 items-start"):
            with ui.column().classes("gap-1").style("width:420px"):
                self.tu_params = ui.textarea(
                    "parameters, one per line: dotted.path=LO:HI (or LO:HI:log)",
                    value="controller.kp=100:2000\ncontroller.kd=10:200") \
                    .classes("w-full").mark("tune-params").props("dense outlined")
                self.tu_obj = ui.input("objective (over run metrics: rmse, ise, effort, ...)",
                                       value="rmse").classes("w-full").mark("tune-objective")
                self.tu_cons = ui.textarea("constraints, one per line (e.g. no_slack)",
                                           value="").classes("w-full").props("dense outlined")
                with ui.row().classes("gap-2"):
                    self.tu_alg = ui.select(list(ALGORITHMS), value="pso", label="algorithm") \
                        .style("width:110px")
                    self.tu_pop = ui.input("population", value="12").style("width:100px")
                    self.tu_gen = ui.input("generations", value="8").style("width:100px")
                with ui.row().classes("gap-2"):
                    self.tu_start = ui.button("Start tuning", icon="tune",
                                              on_click=self.start_tuning).mark("tune-start")
                    self.tu_stop = ui.button("Stop", icon="stop", on_click=self._stop_tuning,
                                             color="negative").props("outline")
                    self.tu_stop.set_enabled(False)
                self.tu_msg = ui.label().classes("text-sm").mark("tune-msg")
            with ui.column().classes("grow gap-1").style("min-width:0"):
                self.tu_chart = ui.echart({}).style("height:340px").classes("w-full") \
                    .mark("tune-chart")
                self.tu_box = ui.column().classes("gap-1")
        self._tune: dict[str, Any] | None = None
        self.tu_timer = ui.timer(0.25, self._tune_tick)

    def start_tuning(self) -> bool:
        """Start :func:`cdprkit.tuning.tune` on the set-up's scenario in a worker thread."""
        import threading

        from ..tuning import tune

        if self._tune is not None and self._tune["thread"].is_alive():
            return False
        data, errors = self.scenario_data()
        self.show_errors(errors)
        if data is None:
            self.tu_msg.text = "not started: fix the set-up fields marked in red"
            return False
        try:
            pop, gen = int(self.tu_pop.value), int(self.tu_gen.value)
        except ValueError:
            self.tu_msg.text = "population and generations are whole numbers"
            return False
        params = [ln.strip() for ln in (self.tu_params.value or "").splitlines() if ln.strip()]
        cons = [ln.strip() for ln in (self.tu_cons.value or "").splitlines() if ln.strip()]
        name = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in data["name"])
        out = self.config.run_folder / "tuning" / f"{name}-{_stamp()}"
        state: dict[str, Any] = {"progress": [], "result": None, "error": "", "out": out,
                                 "cancel": threading.Event(), "shown": -1}

        def work() -> None:
            try:
                state["result"] = tune(
                    data, params, self.tu_obj.value or "rmse", constraints=cons,
                    algorithm=self.tu_alg.value, population=pop, generations=gen, out=out,
                    cancel=state["cancel"],
                    progress=lambda done, total, best: state["progress"].append(
                        (done, total, best)))
            except CdprError as e:
                state["error"] = str(e)
            except Exception as e:  # a bug: shown, not swallowed
                state["error"] = f"{type(e).__name__}: {e}"

        state["thread"] = threading.Thread(target=work, name="cdpr-gui-tune", daemon=True)
        self._tune = state
        self.tu_box.clear()
        self.tu_msg.text = f"tuning ({self.tu_alg.value}, {pop} x {gen}) ..."
        self.tu_start.set_enabled(False)
        self.tu_stop.set_enabled(True)
        state["thread"].start()
        return True

    def _stop_tuning(self) -> None:
        if self._tune is not None:
            self._tune["cancel"].set()
            self.tu_msg.text = "stopping after the current generation ..."

    def _tune_tick(self) -> None:
        st = self._tune
        if st is None:
            return
        prog = list(st["progress"])
        if len(prog) != st["shown"]:
            st["shown"] = len(prog)
            pts = [[d, b] for d, _, b in prog if b is not None]
            self.tu_chart.options.clear()
            self.tu_chart.options.update({
                "animation": False, "title": {"text": "best feasible objective"},
                "tooltip": {"trigger": "axis"},
                "grid": {"left": 70, "right": 16, "top": 40, "bottom": 40},
                "xAxis": {"type": "value", "name": "generation", "minInterval": 1,
                          "nameLocation": "middle", "nameGap": 24,
                          "max": prog[-1][1] if prog else None},
                "yAxis": {"type": "log" if all(b > 0 for _, b in pts) and pts else "value",
                          "name": self.tu_obj.value, "scale": True},
                "series": [{"type": "line", "data": pts, "name": "best"}]})
            self.tu_chart.update()
            if prog:
                d, total, best = prog[-1]
                self.tu_msg.text = (f"generation {d} of {total}: best "
                                    f"{'none feasible yet' if best is None else f'{best:.4g}'}")
        if st["thread"].is_alive():
            return
        self._tune = None
        self.tu_start.set_enabled(True)
        self.tu_stop.set_enabled(False)
        if st["error"]:
            self.tu_msg.text = f"tuning failed: {st['error']}"
            return
        res = st["result"]
        self.tu_msg.text = (f"tuning {res.status} after {res.generations_done} generations "
                            f"({res.elapsed_s:.1f} s); written to {st['out']}")
        with self.tu_box:
            if res.best_params is None:
                ui.label("no feasible parameters found").mark("tune-best")
                return
            ui.label("best: " + ", ".join(f"{k} = {v:.4g}" for k, v in res.best_params.items())
                     + f"; objective {res.best_objective:.4g}").mark("tune-best")
            ui.button("Use these in the set-up", icon="input",
                      on_click=lambda: self._use_tuned(res.best_scenarios[0])).props("outline")

    def _use_tuned(self, data: dict[str, Any]) -> None:
        from ..sim.scenario import scenario_from_dict

        self.fill_from(scenario_from_dict(data))
        self.tu_msg.text = "the set-up now holds the best parameters (Simulate tab)"

    # ------------------------------------------------------------------------------ set-up
    def _robot_errors(self, lines: list[tuple[str, str]]) -> None:
        self.robot_err.clear()
        with self.robot_err:
            for path, msg in lines:
                ui.label(f"{path}: {msg}" if path else msg).classes("text-negative text-xs")

    def _on_robot(self) -> None:
        from ..model import load_robot

        try:
            self.robot = load_robot(self.robot_select.value)
        except CdprError as e:
            self._robot_errors(uploads.error_lines(e))
            return
        r = self.robot
        self.robot_info.text = (f"{r.name}: {r.motion.value}, {r.n_cables} cables, DOF "
                                f"{', '.join(r.dof_names)}; mass {r.mass:g} kg")
        self._robot_errors([])
        self._make_view(r)

    async def _on_robot_upload(self, e: Any) -> None:
        content = await e.file.read()
        self.add_robot_upload(content, e.file.name)

    def add_robot_upload(self, content: bytes, name: str) -> str | None:
        """Validate, store and select an uploaded robot; returns its path (None if refused)."""
        try:
            spec = uploads.validate_robot_upload(content, name)
        except CdprError as err:
            self._robot_errors(uploads.error_lines(err))
            return None
        path = str(uploads.store_upload(self.config.run_folder, content, "robot"))
        self.robot_options[path] = f"{spec.name} (uploaded)"
        self.robot_select.set_options(self.robot_options, value=path)
        return path

    def _on_controller(self) -> None:
        cls = self.controller_class(self.ctrl_select.value).config_cls
        self.ctrl_box.clear()
        with self.ctrl_box:
            self.ctrl_form = FormView(forms.form_fields(cls), "gain")
            if not self.ctrl_form.fields:
                ui.label("no gains").classes("text-xs")
            ui.label((cls.__doc__ or "").strip()).classes("cdpr-help")

    def _on_trajectory(self) -> None:
        self.traj_box.clear()
        name = self.traj_select.value
        with self.traj_box:
            if name == "none":
                self.traj_form = None
                return
            cls = self.traj_models[name]
            self.traj_form = FormView(forms.form_fields(cls), "traj", aria="trajectory ")
            ui.label((cls.__doc__ or "").strip()).classes("cdpr-help")
        if name == "circle":  # a circle that fits the small library robots
            self.traj_form.fill({"radius": 0.05, "period": 2.0, "cycles": 2})

    def scenario_data(self) -> tuple[dict[str, Any] | None, dict[str, str]]:
        """The scenario mapping of the forms, and the errors by dotted field name."""
        from ..control import build_controller
        from ..sim.scenario import Scenario

        errors: dict[str, str] = {}
        ctrl_type = self.ctrl_select.value
        cls = self.controller_class(ctrl_type).config_cls
        ctrl = forms.form_data(self.ctrl_form.fields, self.ctrl_form.values(),
                               {"type": ctrl_type})
        cfg, e1 = forms.validate_form(cls, ctrl)
        errors.update({f"controller.{k}": v for k, v in e1.items()})
        if cfg is not None and self.robot is not None:
            try:
                build_controller(cfg, self.robot)
            except CdprError as err:
                msg = str(err)
                key = next((f.name for f in self.ctrl_form.fields if f"'{f.name}'" in msg), "")
                errors[f"controller.{key}"] = msg
        traj = None
        if self.traj_form is not None:
            traj = forms.form_data(self.traj_form.fields, self.traj_form.values(),
                                   {"type": self.traj_select.value})
            _, e2 = forms.validate_form(self.traj_models[self.traj_select.value], traj)
            errors.update({f"trajectory.{k}": v for k, v in e2.items()})
        fields = self.top_form.fields + [f for fv in self.section_forms.values()
                                         for f in fv.fields]
        values = self.top_form.values()
        for fv in self.section_forms.values():
            values.update(fv.values())
        data = forms.form_data(fields, values)
        data.update({"robot": self.robot_select.value, "controller": ctrl})
        if traj is not None:
            data["trajectory"] = traj
        if not errors:
            _, e3 = forms.validate_form(Scenario, data)
            errors.update(e3)
        return (None if errors else data), errors

    def show_errors(self, errors: dict[str, str]) -> None:
        self.ctrl_form.show_errors({k.removeprefix("controller."): v for k, v in errors.items()
                                    if k.startswith("controller.")})
        if self.traj_form is not None:
            self.traj_form.show_errors({k.removeprefix("trajectory."): v
                                        for k, v in errors.items()
                                        if k.startswith("trajectory.")})
        self.top_form.show_errors(errors)
        for fv in self.section_forms.values():
            fv.show_errors(errors)
        self.form_msg.clear()
        with self.form_msg:
            for k, v in errors.items():
                ui.label(f"{k or 'scenario'}: {v}").classes("text-negative text-xs")

    def fill_from(self, sc: Any) -> None:
        """Set every form from a validated scenario."""
        data = sc.model_dump(mode="json")
        rob = data["robot"]
        if rob not in self.robot_options:
            self.robot_options[rob] = f"{Path(rob).stem} (uploaded)"
            self.robot_select.set_options(self.robot_options)
        self.robot_select.value = rob
        self.ctrl_select.value = data["controller"]["type"]
        self._on_controller()
        self.ctrl_form.fill(data["controller"])
        traj = data.get("trajectory")
        self.traj_select.value = traj["type"] if traj else "none"
        self._on_trajectory()
        if traj and self.traj_form is not None:
            self.traj_form.fill(traj)
        self.top_form.fill(data)
        for fv in self.section_forms.values():
            fv.fill(data)

    async def _on_scenario_upload(self, e: Any) -> None:
        self.load_scenario_bytes(await e.file.read(), e.file.name)

    def load_scenario_bytes(self, content: bytes, name: str) -> bool:
        """Validate an uploaded scenario and fill the forms; False (message shown) if refused."""
        try:
            sc = uploads.validate_scenario_upload(content, name, self.config.run_folder,
                                                  self.config.allow_python)
        except CdprError as err:
            self.scenario_msg.text = ""
            self.show_errors({p: m for p, m in uploads.error_lines(err)})
            return False
        self.fill_from(sc)
        self.scenario_msg.text = f"loaded {name}"
        self.show_errors({})
        return True

    def scenario_yaml(self) -> str | None:
        import yaml

        from ..sim.scenario import scenario_from_dict

        data, errors = self.scenario_data()
        self.show_errors(errors)
        if data is None:
            return None
        return yaml.safe_dump(scenario_from_dict(data).model_dump(mode="json"), sort_keys=False)

    def _save_scenario(self) -> None:
        from ..io.files import write_atomic

        text = self.scenario_yaml()
        if text is None:
            self.scenario_msg.text = "not saved: fix the fields marked in red"
            return
        name = self.top_form.values()["name"] or "scenario"
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
        path = self.config.run_folder / "scenarios" / f"{safe}-{_stamp()}.yaml"
        path.parent.mkdir(parents=True, exist_ok=True)
        write_atomic(path, text)
        ui.download.content(text.encode(), f"{safe}.yaml")
        self.scenario_msg.text = f"saved {path}"

    # ------------------------------------------------------------------------------ run
    def start(self) -> bool:
        """Validate the forms and start a live run; False (errors shown) if refused."""
        from ..sim.scenario import scenario_from_dict

        if self.live is not None and self.live.active:
            return False
        data, errors = self.scenario_data()
        self.show_errors(errors)
        if data is None:
            self.l_error.text = "not started: fix the fields marked in red"
            return False
        try:
            data = uploads.resolve_python(data, self.config.allow_python, "scenario")
            sc = scenario_from_dict(data)
        except CdprError as err:
            self.show_errors(dict(uploads.error_lines(err)))
            self.l_error.text = "not started"
            return False
        self.l_error.text = ""
        speed = float(self.speed.value)
        self.live = LiveRun(sc, speed=speed or None, fps=self.config.fps, robot=self.robot,
                            allow_python=self.config.allow_python)
        self.finished = None
        self.saved_dir = None
        self.results.clear()
        self._reset_frames()
        self.t_start = time.perf_counter()
        self.live.start()
        self._buttons()
        return True

    def toggle_pause(self) -> None:
        if self.live is None:
            return
        if self.live.state == RUNNING:
            self.live.pause()
        elif self.live.state == PAUSED:
            self.live.resume()
        self._buttons()

    def stop(self) -> None:
        if self.live is not None:
            self.live.stop()
        self._buttons()

    def reset(self) -> None:
        if self.live is not None and self.live.active:
            self.live.stop()
            self.live.join(5.0)
        self.live = self.finished = None
        self.saved_dir = None
        self.results.clear()
        self.l_state.text = "state: idle"
        self.l_error.text = ""
        self._make_view(self.robot)
        self._buttons()

    def _buttons(self) -> None:
        live = self.live
        active = live is not None and live.active
        self.b_run.set_enabled(not active)
        self.b_pause.set_enabled(active)
        self.b_stop.set_enabled(active)
        self.b_pause.text = "Resume" if live is not None and live.state == PAUSED else "Pause"

    # ------------------------------------------------------------------------------ views
    def _make_view(self, robot: Any) -> None:
        self.view_box.clear()
        self.view2d = self.view3d = None
        with self.view_box:
            if robot.motion.is_planar:
                self.view2d = Robot2D(views.robot2d_geometry(robot)) \
                    .style("height:420px").classes("w-full").mark("robot-view")
                self.view2d.props('aria-label="2-D view of the robot" role="img"')
                self.view2d.keep(views.robot2d_state(robot, robot.home_pose, None), [])
            else:
                self.view3d = Scene3D(robot)
                self.view3d.scene.mark("robot-view")
            note = ""
            if robot.has_pulleys:
                note = ("; grey circles: pulleys with the cable wrap (the first one magnified)"
                        if robot.motion.is_planar else
                        "; cables drawn from where they leave their pulleys")
            ui.label("cables: blue = t_min, red = t_max, grey = slack; dashed green: "
                     "reference, orange: actual" + note).classes("text-xs")
        self.live_frames.target(self.view2d, self.view3d.scene if self.view3d else None)
        self.plots.options.clear()
        self.plots.update()
        self._reset_frames()

    def _show_live_plots(self, live: bool) -> None:
        """The strip chart (a run under way, or none yet) or the after-run ECharts plots."""
        if self.strip.visible != live:
            self.strip.set_visibility(live)
            self.plots.set_visibility(not live)

    def _reset_frames(self) -> None:
        """Start the live views afresh (a new run or robot): no rows shown yet."""
        self.shown_rows = 0
        self.sampler = views.RowSampler()
        self._fresh = True
        self._state_shown = ""
        self._show_live_plots(True)
        self.live_frames.send({"reset": True, "time": 0.0, "wall": None})

    def _tick(self) -> None:
        """One frame: new rows -> robot view, plots and status. At most :data:`IN_FLIGHT`
        frames are on their way to the browser: a slow browser gets fewer frames, never a
        backlog."""
        live = self.live
        if live is None:
            return
        if self.live_frames.in_flight >= IN_FLIGHT and not _simulated_user():
            return
        self._frame(live)

    def _frame(self, live: LiveRun) -> None:
        if live.state == FAILED:
            self.l_state.text = f"state: {live.state}"
            self.l_error.text = live.error
            self.live = None
            self._buttons()
            return
        n = live.n_rows
        if live.state != self._state_shown:  # a page label: only when it changes
            self._state_shown = live.state
            self.l_state.text = f"state: {live.state}"
        if n > self.shown_rows and live.columns:
            self._draw(live, n)
            self.shown_rows = n
        done = live.state == DONE and live.n_rows == self.shown_rows
        if done:
            if self.shown_rows:
                self._keep_final(live)
            self.finished, self.live = live, None
            reason = live.run.termination.get("reason", "") if live.run is not None else ""
            self.l_state.text = f"state: {'stopped' if reason == 'interrupted' else reason}"
            self._buttons()
            self._show_results()

    def _columns(self, live: LiveRun) -> dict[str, list[int]]:
        """Column indices of the plotted quantities (per run)."""
        r, ci = live.robot, {c: i for i, c in enumerate(live.columns)}
        dof = list(r.dof_names)
        npos = r.motion.n_position
        return {"pose": [ci[d] for d in dof], "ref": [ci[f"{d}_ref"] for d in dof],
                "tension": [ci[f"tension_{c}"] for c in r.cable_names],
                "length": [ci[f"length_{c}"] for c in r.cable_names],
                "trace": [ci[f"{d}_ref"] for d in dof[:npos]] + [ci[d] for d in dof[:npos]]}

    def _plot_rows(self, D: np.ndarray) -> np.ndarray:
        """Rows ``[t, e..., tensions..., lengths...]`` of the time plots."""
        c = self._cols
        return np.column_stack([D[:, 0], D[:, c["pose"]] - D[:, c["ref"]],
                                D[:, c["tension"]], D[:, c["length"]]])

    def _panels(self, live: LiveRun, P: np.ndarray) -> list[tuple[str, str, np.ndarray,
                                                                   list[str]]]:
        r = live.robot
        dof, cables = list(r.dof_names), list(r.cable_names)
        k = len(dof)
        m = len(cables)
        return [("tracking error e = actual − reference", "m, rad", P[:, 1:1 + k],
                 [f"e_{d}" for d in dof]),
                ("cable tensions", "N", P[:, 1 + k:1 + k + m], cables),
                ("cable lengths", "m", P[:, 1 + k + m:], cables)]

    def _draw(self, live: LiveRun, n: int) -> None:
        """Send one frame: the rows new since the last one (sampled by :attr:`sampler`),
        the latest row, the robot's state."""
        if self._fresh:
            self._cols = self._columns(live)
            self._trace3d = np.zeros((0, len(self._cols["trace"])))
            empty = self._plot_rows(np.zeros((0, len(live.columns))))
            self._show_live_plots(True)
        idx, thin = self.sampler.take(n)
        start = min(int(idx[0]), self.shown_rows) if len(idx) else self.shown_rows
        D = live.rows_since(start)[:n - start]
        sel, last = D[idx - start], D[-1]
        t = float(last[0])
        stamp = f"t = {t:.3f} s"
        c = self._cols
        titles = [p[0] for p in self._panels(live, self._plot_rows(sel[:0]))]
        titles[-1] += f"   [{stamp}]"
        pose, ten = last[c["pose"]], last[c["tension"]]
        msg: dict[str, Any] = {
            "reset": self._fresh, "thin": thin, "time": t,
            "wall": time.perf_counter() - self.t_start,
            "rows": views.rounded(self._plot_rows(sel)),
            "tip": views.rounded(self._plot_rows(last[None])[0]), "titles": titles}
        if self._fresh:
            msg["panels"] = views.strip_panels(self._panels(live, empty))
        self._fresh = False
        npos = live.robot.motion.n_position
        if self.view2d is not None:
            msg["robot"] = views.robot2d_state(live.robot, pose, ten, stamp)
            msg["trace"] = views.rounded(sel[:, c["trace"]])
            msg["trace_tip"] = views.rounded(last[c["trace"]])
        elif self.view3d is not None:  # the sampled traces, kept here (a point cloud is set
            for _ in range(thin):          # whole), thinned as the browser thins its rows
                self._trace3d = self._trace3d[::2]
            self._trace3d = np.concatenate([self._trace3d, sel[:, c["trace"]]])
            T = np.concatenate([self._trace3d, last[None, c["trace"]]])
            msg["scene"] = self.view3d.calls(pose, ten, T[:, :npos], T[:, npos:])
        self.live_frames.send(msg)

    def _keep_final(self, live: LiveRun) -> None:
        """Store the final frame in the elements' state (a re-mounted view shows it)."""
        D = live.rows_since(0)
        idx = views.decimate(D.shape[0])
        P = self._plot_rows(D[idx])
        c, last = self._cols, D[-1]
        stamp = f"t = {last[0]:.3f} s"
        self.plots.options.clear()
        self.plots.options.update(views.time_panels_option(P[:, 0], stamp,
                                                           self._panels(live, P)))
        self.plots.update()
        self._show_live_plots(False)
        if self.view2d is not None:
            self.view2d.keep(views.robot2d_state(live.robot, last[c["pose"]],
                                                 last[c["tension"]], stamp),
                             views.rounded(D[idx][:, c["trace"]]))

    # ------------------------------------------------------------------------------ results
    def metrics(self) -> dict[str, Any]:
        from ..runs import run_metrics

        assert self.finished is not None and self.finished.run is not None
        return run_metrics(self.finished.run, self.finished.robot.dof_names)

    def _show_results(self) -> None:
        fin = self.finished
        if fin is None or fin.run is None:
            return
        m = self.metrics()
        term = fin.run.termination
        self.results.clear()
        with self.results:
            reason = "stopped" if term.get("reason") == "interrupted" else term.get("reason")
            ui.label(f"Run {reason} at t = {term.get('time', 0):.4g} s "
                     f"({term.get('steps', 0)} control periods)").classes("font-medium")
            tr = m.get("tracking")
            if tr:
                keys = ("ISE", "IAE", "ITAE", "MSE", "RMSE", "max_abs")
                # per axis, then the error norms of the positions and of the angles (each in
                # its own unit; the deprecated mixed "overall" norm is not shown)
                norms = [k for k in ("position", "orientation") if k in tr]
                rows = [{"axis": ax, **{k: f"{tr[k][ax]:.4g}" for k in keys}}
                        for ax in tr["ISE"]]
                rows += [{"axis": f"|e| {nm}", **{k: f"{tr[nm][k]:.4g}" for k in keys}}
                         for nm in norms]
                cols = [{"name": "axis", "label": "axis", "field": "axis", "align": "left"}]
                units = {"ISE": "m²s", "IAE": "m s", "ITAE": "m s²", "MSE": "m²", "RMSE": "m",
                         "max_abs": "m"}
                cols += [{"name": k, "label": f"{k.replace('_abs', ' |e|')} ({u})",
                          "field": k} for k, u in units.items()]
                ui.table(columns=cols, rows=rows, row_key="axis") \
                    .props("dense flat bordered").mark("metrics-table")
                ui.label("angles in rad instead of m; e = actual − reference").classes(
                    "text-xs")
            ev = m.get("events", {})
            ui.label("events: " + ", ".join(f"{k.replace('_', ' ')} {v}" for k, v in ev.items())
                     + (f"; tensions {m['min_tension']:.4g} N to {m['max_tension']:.4g} N"
                        if "min_tension" in m else "")).classes("text-sm").mark("events")
            with ui.row().classes("items-center gap-2"):
                ui.button("Save run", icon="save", on_click=self.save_run).mark("save-run") \
                    .props('aria-label="Save run"')
                self.saved_label = ui.label().classes("text-sm").mark("saved-path")
                self.report_link = ui.link("", "#", new_tab=True).mark("report-link")
                self.report_link.set_visibility(False)

    def write_run(self) -> Path:
        """Write the finished run's directory (and its HTML report) into the run folder."""
        from ..analysis.report import make_report
        from ..runs import RunWriter, finish_run_dir, open_run_dir, write_scenario

        fin = self.finished
        assert fin is not None and fin.run is not None
        name = fin.scenario.name
        safe = "".join(ch if ch.isalnum() or ch in "-_" else "_" for ch in name)
        out = self.config.run_folder / "runs" / f"{safe}-{_stamp()}"
        if out.exists():
            raise FileExistsError(out)
        out = open_run_dir(out)
        write_scenario(out, fin.scenario.model_dump(mode="json"))
        RunWriter(out, fin.run.columns).write_chunk(fin.run.data)
        finish_run_dir(out, fin.run, fin.robot.dof_names)
        make_report([out], out / "report", title=f"cdprkit run {out.name}")
        return out

    async def save_run(self) -> None:
        if self.finished is None:
            return
        self.saved_label.text = "saving ..."
        try:
            out = await run.io_bound(self.write_run)
        except CdprError as e:
            self.saved_label.text = f"not saved: {e}"
            return
        self.saved_dir = out
        self.saved_label.text = f"saved to {out}"
        self.report_link.text = "open the HTML report"
        self.report_link.props(f'href="{_url(self.config, out / "report" / "index.html")}"')
        self.report_link.set_visibility(True)
        self._refresh_runs()

    # ------------------------------------------------------------------------------ runs
    def saved_runs(self) -> dict[str, str]:
        folder = self.config.run_folder / "runs"
        if not folder.is_dir():
            return {}
        dirs = sorted((d for d in folder.iterdir() if (d / "timeseries").is_dir()),
                      key=lambda d: d.name, reverse=True)
        return {str(d): d.name for d in dirs}

    def _refresh_runs(self) -> None:
        opts = self.saved_runs()
        keep = [v for v in (self.runs_select.value or []) if v in opts]
        self.runs_select.set_options(opts, value=keep)

    def _overlay(self) -> None:
        from ..runs import read_run_dir

        series = []
        t_max = 0.0
        for d in self.runs_select.value or []:
            rr = read_run_dir(d)
            dof = [c for c in rr.columns if f"{c}_ref" in rr.columns]
            npos = 2 if dof[:3] != ["x", "y", "z"] else 3
            e = np.stack([rr[x] - rr[f"{x}_ref"] for x in dof[:npos]], axis=1)
            idx = views.decimate(len(rr), 600)
            norm = np.sqrt((e[idx] ** 2).sum(axis=1))
            t_max = max(t_max, float(rr.t[-1]))
            series.append({"name": Path(d).name, "type": "line", "symbol": "none",
                           "data": np.round(np.stack([rr.t[idx], norm], 1), 7).tolist()})
        self.overlay_chart.options.clear()
        self.overlay_chart.options.update({
            "animation": False, "title": {"text": "position error |e| (m)"},
            "tooltip": {"trigger": "axis"}, "legend": {"top": 24, "type": "scroll"},
            "grid": {"left": 64, "right": 16, "top": 60, "bottom": 36},
            "xAxis": {"type": "value", "name": "t (s)", "max": t_max},
            "yAxis": {"type": "value", "name": "m"}, "series": series})
        self.overlay_chart.update()

    async def _compare(self) -> None:
        from ..analysis.report import make_report

        runs = list(self.runs_select.value or [])
        self.compare_box.clear()
        if not runs:
            with self.compare_box:
                ui.label("pick at least one saved run")
            return
        out = self.config.run_folder / "reports" / f"compare-{_stamp()}"
        res = await run.io_bound(make_report, runs, out, "cdprkit run comparison")
        with self.compare_box:
            ui.link("open the comparison report", _url(self.config, res["html"]),
                    new_tab=True).mark("compare-link")

    # ------------------------------------------------------------------------------ workspace
    def current_pose(self) -> np.ndarray:
        live = self.live or self.finished
        r = self.robot
        if live is not None and live.n_rows and live.robot is r:
            ci = {c: i for i, c in enumerate(live.columns)}
            last = live.rows_since(live.n_rows - 1)[-1]
            return np.array([last[ci[d]] for d in r.dof_names])
        return np.asarray(r.home_pose, float)

    async def _workspace(self) -> None:
        from ..statics.workspace import workspace

        r = self.robot
        text = (self.ws_res.value or "").strip()
        try:
            res = float(text) if text else None
        except ValueError:
            self.ws_res.props["error"] = True
            self.ws_res.props["error-message"] = "a grid step in metres, or empty"
            self.ws_res.update()
            return
        self.ws_res.props["error"] = False
        self.ws_res.update()
        self.ws_msg.text = "computing ..."
        try:
            result = await run.io_bound(workspace, r, self.ws_crit.value, resolution=res)
        except CdprError as e:
            self.ws_msg.text = str(e)
            return
        pose = self.current_pose()
        unit = "m²" if result.planar else "m³"
        self.ws_msg.text = (f"{r.name}, {result.criterion}: {result.n_feasible} of "
                            f"{result.n_points} grid poses feasible ({result.fraction:.1%}), "
                            f"{'area' if result.planar else 'volume'} {result.volume:.4g} "
                            f"{unit}; current pose {np.round(pose, 4).tolist()}")
        self.ws_box.clear()
        with self.ws_box:
            if result.planar:
                ui.echart(views.workspace2d_option(result, pose)).style("height:460px") \
                    .classes("w-full").mark("ws-chart")
            else:
                sc = ui.scene(width=900, height=460, grid=False).classes("w-full") \
                    .mark("ws-chart")
                ok = result.poses[result.mask][:, :3]
                with sc:
                    sc.point_cloud(np.round(ok, 4).tolist(), [[0.2, 0.64, 0.33]] * len(ok),
                                   point_size=0.02)
                    sc.sphere(0.04).move(*pose[:3]).material("#000")
                mid = 0.5 * (result.bounds[0] + result.bounds[1])
                span = float(max(result.bounds[1] - result.bounds[0]))
                sc.move_camera(x=mid[0] + 1.5 * span, y=mid[1] - 1.5 * span,
                               z=mid[2] + span, look_at_x=mid[0], look_at_y=mid[1],
                               look_at_z=mid[2], duration=0)

    # ------------------------------------------------------------------------------ studies
    async def _study(self) -> None:
        from ..studies import run_study

        name, quick = self.st_select.value, bool(self.st_quick.value)
        out = self.config.run_folder / "studies" / f"{name}-{_stamp()}"
        self.st_button.set_enabled(False)
        self.st_msg.text = f"running {name} ({'quick' if quick else 'full'}) ..."
        self.st_box.clear()
        try:
            res, paths = await run.io_bound(run_study, name, quick, out)
        except CdprError as e:
            self.st_msg.text = f"study failed: {e}"
            return
        finally:
            self.st_button.set_enabled(True)
        self.st_msg.text = f"{res.title}: done in {res.elapsed:.1f} s; written to {out}"
        with self.st_box:
            cols = [{"name": c, "label": c, "field": c} for c in res.columns]
            rows = [{c: (f"{r[c]:.4g}" if isinstance(r.get(c), float) else r.get(c, ""))
                     for c in res.columns} for r in res.rows]
            ui.table(columns=cols, rows=rows).props("dense flat bordered").mark("study-table")
            for p in res.text:
                ui.markdown(p).classes("text-sm")
            ui.link("open the study report", _url(self.config, paths["report"]),
                    new_tab=True).mark("study-report")


def _mount_files(config: GuiConfig) -> None:
    config.run_folder.mkdir(parents=True, exist_ok=True)
    if not any(getattr(r, "path", None) == FILES_URL for r in app.routes):
        app.add_static_files(FILES_URL, config.run_folder.resolve())


def root(config: GuiConfig) -> Any:
    """The root page function for ``ui.run`` (one :class:`SimPage` per tab)."""

    def page() -> None:
        _mount_files(config)
        ui.page_title("cdprkit GUI")
        SimPage(config)

    return page


def serve(host: str = "127.0.0.1", port: int = 8080, show: bool = True,
          config: GuiConfig | None = None) -> None:
    """Serve the GUI until interrupted (blocking)."""
    config = config or GuiConfig()
    config.run_folder = config.run_folder.resolve()
    config.run_folder.mkdir(parents=True, exist_ok=True)
    ui.run(root(config), host=host, port=port, show=show, reload=False,
           title="cdprkit GUI", show_welcome_message=False, favicon="🕸", reconnect_timeout=10)
