"""The live-view elements: one websocket message per frame, applied in the browser.

A NiceGUI element update re-renders the whole page's virtual DOM (the root renders every
element), which at 30 frames/s costs more than the frames themselves. So during a run
nothing on the page is updated through NiceGUI's element state: :class:`LiveFrames` sends
each frame as one method call (new plot rows, the robot's state, the 3-D scene calls, the
status) to a small Vue component (``live.js``) that applies it in
``requestAnimationFrame`` to the time plots (:class:`StripChart`, one canvas redrawn from the
rows kept in the browser), the robot view and its own status text, and acknowledges it.
:class:`Robot2D` is the planar robot as an SVG (``robot2d.js``) whose frame update is a few
attribute changes. After a run the time plots are an ECharts chart again (zoom, tooltips).
"""

from __future__ import annotations

import time
from typing import Any

from nicegui.element import Element

#: seconds after which an unanswered frame no longer counts as in flight (a hidden tab,
#: a lost message)
ACK_TIMEOUT = 1.0


class Robot2D(Element, component="robot2d.js"):
    """A planar robot drawn as an SVG: ``geometry`` from
    :func:`cdprkit.gui.views.robot2d_geometry`; :meth:`keep` stores a final frame that a
    re-mounted view draws again."""

    def __init__(self, geometry: dict[str, Any]) -> None:
        super().__init__()
        self._props["geometry"] = geometry
        self._props["final"] = None

    def keep(self, state: dict[str, Any], trace: list[list[float]]) -> None:
        self._props["final"] = {"state": state, "trace": trace}
        self.update()


class StripChart(Element, component="strip.js"):
    """The live time plots: stacked panels sharing the time axis on one canvas
    (``strip.js``), drawn by :class:`LiveFrames` from the rows it keeps; the panels' layout
    comes with a run's first frame (:func:`cdprkit.gui.views.strip_panels`)."""


class LiveFrames(Element, component="live.js"):
    """The status text (simulated time, update rate, wall time) and the frame channel.

    Parameters
    ----------
    plots : StripChart
        The live time plots (they receive the rows).
    """

    def __init__(self, plots: Element) -> None:
        super().__init__()
        self._props["plots"] = plots.id
        self._props["robot"] = None
        self._props["scene"] = None
        self.sent = 0
        self.acked = 0
        self._sent_at = 0.0
        self.on("ack", self._on_ack, ["seq"])

    def target(self, robot: Element | None, scene: Element | None) -> None:
        """Where robot frames go: a :class:`Robot2D` or a ``ui.scene`` (or neither)."""
        self._props["robot"] = None if robot is None else robot.id
        self._props["scene"] = None if scene is None else scene.id
        self.update()

    @property
    def in_flight(self) -> int:
        """Frames sent and not yet applied by the browser (0 after :data:`ACK_TIMEOUT`)."""
        if self.sent > self.acked and time.perf_counter() - self._sent_at > ACK_TIMEOUT:
            self.acked = self.sent
        return self.sent - self.acked

    def send(self, msg: dict[str, Any]) -> None:
        """Send one frame (``seq`` is added)."""
        self.sent += 1
        self._sent_at = time.perf_counter()
        self.run_method("frame", {**msg, "seq": self.sent})

    def _on_ack(self, e: Any) -> None:
        seq = int(e.args.get("seq", 0)) if isinstance(e.args, dict) else 0
        self.acked = max(self.acked, min(seq, self.sent))
