"""``steprot walk --viewer``: a whole-body walk served live to the browser, with controls.

The walk runs in the calling thread (:meth:`WalkRunner.run`); viser's GUI callbacks run in
its own threads and only set values this loop reads. The viewer observes the walk: the
loop tells it every MPC step (the latest plan), the plant every IK step (a frame), and the
frame callback is where the walk is paced (speed), held (pause, single step), drawn (at
``ViewerSettings.update_rate``) and interrupted (restart, stop). The reference velocity is
read from the sliders every MPC step, so they act at once (a scripted walk,
``steprot walk square_walk --viewer``, runs its script instead); a changed method, Δθ, I or
seed rebuilds the walk. A :class:`~steprot.plants.wholebody.log.WalkLog` records the walk
as ``steprot walk --log`` would, and the charts (:mod:`steprot.viewer.plots`) are drawn from
it at ``ViewerSettings.plot_rate``.
"""

from __future__ import annotations

import logging
import math
import threading
import time
from typing import Any

import mujoco
import numpy as np

from steprot.crowd import CrowdSpec
from steprot.errors import SteprotError
from steprot.loop import Observer, Tick
from steprot.loop.segments import GoTo
from steprot.mpc.diagnosis import total_relaxation
from steprot.mpc.plan import Plan
from steprot.plants.wholebody.checks import Monitor
from steprot.plants.wholebody.log import WalkLog
from steprot.plants.wholebody.plant import Frame
from steprot.plants.wholebody.result import WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner
from steprot.viewer.controls import Controls
from steprot.viewer.frames import (
    FootView,
    RobotPose,
    SceneFrame,
    SceneGeometry,
    fallback_of,
    foot_views,
    pushes_shown,
)
from steprot.viewer.plot_panel import PlotPanel
from steprot.viewer.plots import walk_plots
from steprot.viewer.scene import WalkScene
from steprot.viewer.server import ViewerSettings, start_server, stop_server

logger = logging.getLogger(__name__)


class _Interrupt(Exception):
    """Raised inside ``on_frame`` to leave the walk (restart or stop)."""


def _geometry(case: WalkCase) -> SceneGeometry:
    return SceneGeometry.from_settings(
        case.walking_mpc,
        pedestrian_radius=case.pedestrian_radius,
        pedestrian_height=case.pedestrian_height,
        robot=case.robot,
    )


class LiveViewer(Observer):
    """Serves a walk live; see the module docstring.

    Args:
        case: The walk to start with.
        crowd_spec: Crowd distribution, to draw a new crowd when the seed changes (``None``:
            the seed control keeps ``case.crowd``).
        seed: Seed shown at start (crowd ``crowd_for(crowd_spec, seed, crowd_id)``).
        crowd_id: Stored crowd index used with the seed.
        settings: Server and rendering settings.
        runner: Reuses its compiled worlds.
    """

    def __init__(
        self,
        case: WalkCase,
        *,
        crowd_spec: CrowdSpec | None = None,
        seed: int = 0,
        crowd_id: int = 0,
        settings: ViewerSettings | None = None,
        runner: WalkRunner | None = None,
    ):
        self.settings = settings or ViewerSettings()
        self.base_case = case
        self.case = case
        self.crowd_spec, self.crowd_id = crowd_spec, crowd_id
        self.runner = runner or WalkRunner()
        self.server = start_server(self.settings)
        self.scene = WalkScene(self.server, _geometry(case))
        self.controls = Controls(self.server, case, seed=seed, on_rebuild=self.request_restart)
        self.scene.add_layer_controls()
        goals = None if case.crowd is None else case.crowd.goals
        self.scene.show_goals(_goal(case), np.zeros((0, 2)) if goals is None else goals)
        self.plots = PlotPanel(self.server)
        self.log = WalkLog()
        self._stop = threading.Event()
        self._restart = threading.Event()
        self.sim_time = -math.inf  # [s] time of the latest IK step
        self.walks = 0
        self._reset_walk_state()

    # -- public control --------------------------------------------------------------------
    @property
    def port(self) -> int:
        """The port the page is served on."""
        return int(self.server.get_port())

    def request_restart(self) -> None:
        """Rebuild the walk from the controls (thread-safe)."""
        self._restart.set()

    def stop(self) -> None:
        """Make :meth:`run` return soon (thread-safe)."""
        self._stop.set()

    def close(self) -> None:
        """Stop the server."""
        self.stop()
        stop_server(self.server)

    def run(self) -> None:
        """Walk, again and again on restarts, until :meth:`stop`; then return."""
        while not self._stop.is_set():
            self._restart.clear()
            try:
                self.case = self.controls.build_case(self.base_case, self.crowd_spec, self.crowd_id)
            except SteprotError as e:  # e.g. Δθ beyond the critical interval: keep waiting
                self.controls.show_status(f"cannot start: {e}")
                self._wait_for_restart()
                continue
            self.scene.reset(_geometry(self.case))
            try:
                self._walk(self.case)
            except _Interrupt:
                continue
            self._wait_for_restart()

    # -- the walk --------------------------------------------------------------------------
    def _reset_walk_state(self) -> None:
        self._plan: Plan | None = None  # the latest MPC plan
        self._monitor: Monitor | None = None
        self._plan_drawn: Any = None
        self._executed: list[FootView] = []
        self._trail: list[np.ndarray] = []
        self._trail_array: np.ndarray | None = None
        self._last_draw = -math.inf
        self._last_plot = -math.inf
        self._anchor: tuple[float, float, float] | None = None  # wall, sim time, speed
        self._rate_window: list[tuple[float, float]] = []
        self._step_until = -math.inf
        self._min_pedestrian = math.inf
        self._com_acted_on: np.ndarray | None = None  # (2,) the estimate the controller used
        self._pushes = (np.zeros(0), np.zeros(0), np.zeros((0, 2)))  # at, duration, dv

    def _wait_for_restart(self) -> None:
        while not (self._stop.is_set() or self._restart.is_set()):
            self._stop.wait(0.05)

    def _walk(self, case: WalkCase) -> None:
        self._reset_walk_state()
        self.log = WalkLog()
        world = self.runner.world(case)
        self._base = world.model.body(world.robot.names.base_body).id
        pushes = case.pushes()  # a push scheduled after a fall is never reached
        self._pushes = (
            np.array([p.at_s for p in pushes]),
            np.array([p.duration_s for p in pushes]),
            np.array([p.dv for p in pushes]).reshape(-1, 2),
        )
        self.walks += 1
        self.controls.show_status(
            f"walking ({case.mpc.method}, Δθ = "
            f"{math.degrees(case.mpc.dtheta):.0f}°, I = "
            f"{case.mpc.iterations})"
        )
        # A scripted walk runs as written (the runner's own reference, so that it walks the
        # script gait); otherwise the sliders set the speed and heading.
        reference = None if case.script else self.controls.reference(case.reference())
        # The log first: a frame is in it when this viewer charts the walk.
        result = self.runner.run(case, reference=reference, observers=[self.log, self])
        self._draw(world.data, self.sim_time, force=True)
        self._plot(force=True)
        passed = WalkSummary.of(result).passed
        self.controls.show_status(
            f"{result.outcome.value}: {result.distance_m:.2f} m, "
            f"{len(result.landings)} steps"
            + (f" ({result.event})" if result.event else "")
            + ("; passed" if passed else "; checks failed")
        )

    def on_tick(self, tick: Tick) -> None:
        """Keep the latest plan (a loop observer)."""
        self._plan = tick.plan

    def on_frame(self, frame: object) -> None:
        """Draw the IK step's frame, paced to real time; block while paused."""
        if not isinstance(frame, Frame):
            return
        self.sim_time = frame.time
        self._monitor = frame.monitor
        # With an estimate (not the simulator's truth), the CoM the controller acted on.
        sensed = frame.com_sensed
        estimated = frame.com_estimated is not None and sensed is not None
        self._com_acted_on = sensed[0].copy() if estimated and sensed is not None else None
        self._hold(frame.data, frame.time)
        self._pace(frame.time)
        self._draw(frame.data, frame.time)
        self._plot()

    def _interrupt_if_asked(self) -> None:
        if self._stop.is_set() or self._restart.is_set():
            raise _Interrupt

    def _hold(self, data: mujoco.MjData, t: float) -> None:
        """Block while paused, except for the MPC step a "step" click asked for."""
        self._interrupt_if_asked()
        if self.controls.playing or t < self._step_until:
            return
        self._draw(data, t, force=True)
        self._plot(force=True)
        while not (self.controls.playing or self.controls.take_step_request()):
            self._interrupt_if_asked()
            time.sleep(0.02)
        self._anchor = None
        if not self.controls.playing:
            self._step_until = t + self.case.mpc.sampling_time

    def _pace(self, t: float) -> None:
        """Sleep so that the sim advances at ``speed`` times real time (if the CPU keeps up)."""
        speed, now = self.controls.speed, time.perf_counter()
        if self._anchor is None or self._anchor[2] != speed:
            self._anchor = (now, t, speed)
        wall0, t0, _ = self._anchor
        delay = wall0 + (t - t0) / speed - now
        if delay > 0.0:
            time.sleep(delay)
        elif delay < -0.25:  # behind: do not race to catch up
            self._anchor = (now, t, speed)

    # -- drawing ---------------------------------------------------------------------------
    def _plot(self, *, force: bool = False) -> None:
        """Chart the walk so far (at ``plot_rate``; from its first IK step of walking)."""
        now = time.perf_counter()
        if not force and now - self._last_plot < 1.0 / self.settings.plot_rate:
            return
        arrays = self.log.arrays()
        if len(arrays["mpc_t"]) == 0 or len(arrays["t"]) == 0:
            return
        self._last_plot = now
        self.plots.update(walk_plots(arrays))

    def _draw(self, data: mujoco.MjData, t: float, *, force: bool = False) -> None:
        now = time.perf_counter()
        if not force and now - self._last_draw < 1.0 / self.settings.update_rate:
            return
        self._last_draw = now
        case = self.case
        com = data.subtree_com[self._base].copy()
        plan = self._plan
        support: FootView | None = None
        planned: tuple[FootView, ...] = ()
        if plan is not None:
            support, planned = foot_views(plan)
        if support is not None and plan is not self._plan_drawn:
            self._plan_drawn = plan
            if not self._executed or (self._executed[-1].x, self._executed[-1].y) != (
                support.x,
                support.y,
            ):
                self._executed.append(support)
            self._trail.append(com[:2])
            self._trail_array = np.array(self._trail)
        peds = np.zeros((0, 2)) if case.crowd is None else case.crowd.positions(max(t, 0.0))
        if len(peds):
            d = float(np.min(np.linalg.norm(peds - com[:2], axis=1)))
            self._min_pedestrian = min(self._min_pedestrian, d)
        self.scene.update(
            SceneFrame(
                time=t,
                com=com,
                robot=RobotPose(data.qpos.copy()),
                pedestrians=peds,
                support=support,
                planned=planned,
                executed=tuple(self._executed),
                com_preview=None if plan is None else plan.com,
                cop_preview=None if plan is None else plan.cop,
                com_trail=self._trail_array,
                infeasible_causes=() if plan is None else plan.causes,
                infeasible_by=0.0 if plan is None else total_relaxation(plan.relaxation),
                fallback="" if plan is None else fallback_of(plan),
                pushes=pushes_shown(t, *self._pushes),
                com_estimated=self._com_acted_on,
            )
        )
        self._rate_window = [(w, s) for w, s in self._rate_window if now - w < 2.0]
        self._rate_window.append((now, t))
        (w0, s0), (w1, s1) = self._rate_window[0], self._rate_window[-1]
        rtf = (s1 - s0) / (w1 - w0) if w1 > w0 else math.nan
        self.controls.show_readouts(
            t, plan, rtf, self._monitor, self._min_pedestrian, case.mpc.safety_distance
        )


__all__ = ["LiveViewer"]


def _goal(case: WalkCase) -> np.ndarray | None:
    """The walk's goal: its script's last goto's target (``None``: it has none)."""
    targets = [seg.target for seg in case.script if isinstance(seg, GoTo)]
    return np.asarray(targets[-1], dtype=float) if targets else None
