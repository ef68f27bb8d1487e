"""``steprot view RUN.npz``: a saved run in the browser, with a timeline slider and play.

viser 1.1.1 has no timeline widget: a time slider and a play checkbox make one. Moving the
slider draws that instant; while playing, a loop moves the slider at ``speed`` times real
time (wrapping at the end when "Loop" is on). The "Plots" folder charts the whole run
(:mod:`steprot.viewer.plots`).
"""

from __future__ import annotations

import logging
import math
import threading
import time

import numpy as np

from steprot.viewer.frames import PUSH_HOLD
from steprot.viewer.plot_panel import PlotPanel
from steprot.viewer.plots import recording_plots
from steprot.viewer.recording import Recording
from steprot.viewer.scene import PUSH_SCALE, WalkScene
from steprot.viewer.server import ViewerSettings, start_server, stop_server

logger = logging.getLogger(__name__)


def layers_legend(recording: Recording) -> str:
    """What the pushes and estimated-CoM layers show for this run, in words."""
    if not recording.full_robot:
        return "Pushes and the estimated CoM: not saved in reduced runs."
    if recording.has_pushes:
        n = recording.push_count
        pushes = (
            f"{n} push{'es' if n != 1 else ''}, magenta arrows at the base "
            f"({PUSH_SCALE:g} m per m/s of Δv, while acting and {PUSH_HOLD:g} s after)"
            if n
            else "none"
        )
    else:
        pushes = "not recorded (a log written before pushes were logged)"
    estimate = (
        "the one the controller acted on (light-blue wireframe) around the true one (red), "
        "with their ground rings and distance"
        if recording.has_estimate
        else "the controller read the simulator's (the true one, red)"
    )
    return f"Pushes: {pushes}.  \nCoM: {estimate}."


def metrics_legend(recording: Recording) -> str:
    """The walk's social-navigation figures in words ("" when the log has none)."""
    m = recording.social
    if not m or not recording.arrays.get("crowd_model", np.array("")).item():
        return ""
    model = str(recording.arrays["crowd_model"].item())

    def yes(key: str) -> str:
        return "yes" if m.get(key, 0.0) > 0.5 else "no"

    parts = [f"pedestrians: {model}", f"success {yes('success')}", f"contact {yes('contact')}"]
    if math.isfinite(m.get("time_to_goal_s", math.nan)):
        parts.append(f"goal at {m['time_to_goal_s']:.1f} s")
    elif recording.robot_goal is not None:
        parts.append("goal not reached")
    if math.isfinite(m.get("min_body_gap_m", math.nan)):
        parts.append(f"closest body gap {m['min_body_gap_m']:.2f} m")
    parts.append(f"personal space {m.get('personal_space_s', 0.0):.1f} s")
    return "Walk: " + ", ".join(parts) + "."


class ReplayViewer:
    """Serves a :class:`~steprot.viewer.recording.Recording` with a timeline.

    Args:
        recording: The run to show.
        settings: Server and rendering settings (``replay_fps`` sets the slider step).
    """

    def __init__(self, recording: Recording, settings: ViewerSettings | None = None):
        self.recording = recording
        self.settings = settings or ViewerSettings()
        self.server = start_server(self.settings)
        self.scene = WalkScene(self.server, recording.geometry, full_robot=recording.full_robot)
        gui = self.server.gui
        t0, t1 = float(recording.times[0]), float(recording.times[-1])
        step = 1.0 / self.settings.replay_fps
        with gui.add_folder("Timeline"):
            self.time = gui.add_slider("Time [s]", t0, max(t1, t0 + step), step, t0)
            self.play = gui.add_checkbox("Play", True)
            self.loop = gui.add_checkbox("Loop", True)
            self.speed = gui.add_slider("Speed (× real time)", 0.1, 4.0, 0.1, 1.0)
        kind = "whole-body walk" if recording.full_robot else "reduced run (robot = CoM)"
        gui.add_markdown(
            f"**{recording.source.name if recording.source else 'run'}**: "
            f"{kind}, {recording.duration:.1f} s"
        )
        self.scene.add_layer_controls()
        gui.add_markdown(layers_legend(recording))
        metrics = metrics_legend(recording)
        if metrics:
            gui.add_markdown(metrics)
        self.scene.show_goals(recording.robot_goal, recording.pedestrian_goals)
        self.plots = PlotPanel(self.server)
        self.plots.update(recording_plots(recording))
        self._stop = threading.Event()
        self.shown_time = t0
        self.time.on_update(lambda _: self.show(float(self.time.value)))
        self.show(t0)

    @property
    def port(self) -> int:
        """The port the page is served on."""
        return int(self.server.get_port())

    def show(self, time_s: float) -> None:
        """Draw the run at a time [s]."""
        self.shown_time = time_s
        self.scene.update(self.recording.frame_at(time_s))

    def run(self) -> None:
        """Advance the timeline while "Play" is on, until :meth:`stop`."""
        period = 1.0 / self.settings.replay_fps
        t0, t1 = float(self.time.min), float(self.time.max)
        last = time.perf_counter()
        while not self._stop.wait(period):
            now = time.perf_counter()
            dt, last = now - last, now
            if not self.play.value:
                continue
            t = float(self.time.value) + dt * float(self.speed.value)
            if t > t1:
                if not self.loop.value:
                    self.play.value = False
                    continue
                t = t0
            self.time.value = round(t / period) * period  # its on_update draws the frame

    def stop(self) -> None:
        """Make :meth:`run` return (thread-safe)."""
        self._stop.set()

    def close(self) -> None:
        """Stop the loop and the server."""
        self.stop()
        stop_server(self.server)
