"""The live view's GUI panel: playback, reference, MPC settings and readouts.

Handles are created once; GUI callbacks (viser threads) only store values or set a flag,
which the walk loop reads. Angles are degrees here, radians everywhere else.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable
from typing import Any, cast

import numpy as np

from steprot.crowd import CrowdSpec, crowd_for, crowd_model
from steprot.geometry.constraints import critical_interval
from steprot.loop import Reference
from steprot.mpc.plan import Plan, QPStatus
from steprot.mpc.settings import METHODS, Method
from steprot.plants.wholebody.session import WalkCase
from steprot.viewer.frames import fallback_of


class Controls:
    """GUI of :class:`~steprot.viewer.live.LiveViewer`.

    Args:
        server: The viser server.
        case: The initial walk (initial values of the controls).
        seed: Initial crowd seed.
        on_rebuild: Called (from a viser thread) when a change needs a new walk.
    """

    def __init__(self, server: Any, case: WalkCase, *, seed: int, on_rebuild: Callable[[], None]):
        gui, r = server.gui, case.mpc.robot
        self._step_requested = threading.Event()
        with gui.add_folder("Playback"):
            self.play = gui.add_checkbox("Play", True, hint="pause / resume the simulation")
            self.step = gui.add_button("Step", hint="advance one MPC step (0.1 s), paused")
            self.speed_slider = gui.add_slider("Speed (× real time)", 0.1, 4.0, 0.1, 1.0)
        with gui.add_folder("Reference velocity"):
            self.ref_speed = gui.add_slider("Speed [m/s]", 0.0, 1.0, 0.05, round(case.speed, 2))
            self.ref_heading = gui.add_slider("Heading offset [deg]", -90.0, 90.0, 5.0, 0.0)
        max_dtheta = math.floor(math.degrees(critical_interval(r.foot_length, r.foot_width)))
        with gui.add_folder("MPC (rebuilds the walk)"):
            self.method = gui.add_dropdown("Method", METHODS, initial_value=case.mpc.method)
            self.dtheta = gui.add_slider(
                "Δθ [deg]",
                0.0,
                float(max_dtheta - 1),
                1.0,
                float(round(math.degrees(case.mpc.dtheta))),
            )
            self.iterations = gui.add_slider("I (Newton iterations)", 1, 5, 1, case.mpc.iterations)
            self.seed = gui.add_number("Crowd seed", seed, min=0, step=1)
            self.restart = gui.add_button("Restart")
            self.new_seed = gui.add_button("Restart with a new seed")
        with gui.add_folder("Readouts"):
            self.sim_time = gui.add_text("Sim time [s]", "-", disabled=True)
            self.mpc_time = gui.add_text("MPC iteration [ms]", "-", disabled=True)
            self.qp_status = gui.add_text("QP status", "-", disabled=True)
            self.rtf = gui.add_text("Real-time factor", "-", disabled=True)
            self.checks = gui.add_text("Checks", "-", disabled=True)
            self.status = gui.add_text("Status", "starting", disabled=True)
        self.step.on_click(lambda _: self._step_requested.set())
        for handle in (self.method, self.dtheta, self.iterations, self.seed):
            handle.on_update(lambda _: on_rebuild())
        self.restart.on_click(lambda _: on_rebuild())
        self.new_seed.on_click(lambda _: self.new_seed_clicked())

    def new_seed_clicked(self) -> None:
        """Next seed, and a new walk (through the seed's ``on_update``)."""
        self.seed.value = int(self.seed.value) + 1

    # -- values the loop reads ---------------------------------------------------------------
    @property
    def playing(self) -> bool:
        """Whether the simulation runs freely."""
        return bool(self.play.value)

    @property
    def speed(self) -> float:
        """Pacing factor (× real time)."""
        return max(float(self.speed_slider.value), 0.05)

    def take_step_request(self) -> bool:
        """Whether "step" was clicked since the last call (clears the request)."""
        if self._step_requested.is_set():
            self._step_requested.clear()
            return True
        return False

    def reference(self, base: Reference) -> Reference:
        """The walk's reference, its norm and heading taken from the sliders at call time.

        Args:
            base: The case's reference (its direction, e.g. a turn, is kept).
        """
        return _SliderReference(base, self)

    def build_case(self, base: WalkCase, crowd_spec: CrowdSpec | None, crowd_id: int) -> WalkCase:
        """The walk the controls describe.

        Raises:
            ConfigError: The settings are invalid (e.g. Δθ too large for the foot).
        """
        mpc = dataclasses.replace(
            base.mpc,
            method=cast(Method, str(self.method.value)),
            dtheta=math.radians(float(self.dtheta.value)),
            iterations=int(self.iterations.value),
        )
        crowd = base.crowd
        if crowd_spec is not None and crowd is not None:  # the seed of the slider, same model
            crowd = crowd_model(
                crowd_for(crowd_spec, int(self.seed.value), crowd_id),
                crowd_spec,
                period=mpc.sampling_time,
                robot_radius=mpc.robot.body_radius,
            )
        return dataclasses.replace(base, mpc=mpc, crowd=crowd)

    # -- readouts ----------------------------------------------------------------------------
    def show_status(self, text: str) -> None:
        """Show what the loop is doing."""
        self.status.value = text

    def show_readouts(
        self,
        time_s: float,
        plan: Plan | None,
        realtime_factor: float,
        monitor: Any,
        min_pedestrian: float,
        safety_distance: float,
    ) -> None:
        """Update the readouts.

        Args:
            time_s: Sim time [s].
            plan: Latest MPC plan, or ``None``.
            realtime_factor: Sim seconds per wall second, recently.
            monitor: The walk's :class:`~steprot.plants.wholebody.checks.Monitor`, or ``None``.
            min_pedestrian: Smallest CoM-to-pedestrian distance so far [m].
            safety_distance: ``D`` [m].
        """
        self.sim_time.value = f"{time_s:.2f}"
        self.rtf.value = "-" if math.isnan(realtime_factor) else f"{realtime_factor:.2f}"
        if plan is not None and plan.iterates:
            ms = [1e3 * (it.build_time + it.solve_time) for it in plan.iterates]
            self.mpc_time.value = " / ".join(f"{m:.1f}" for m in ms)
            bad = sum(it.status is not QPStatus.OPTIMAL for it in plan.iterates)
            amounts = ", ".join(_amount(name, v) for name, v in plan.relaxation.items())
            causes = f" ({amounts})" if amounts else ""
            self.qp_status.value = (
                ", ".join(it.status.value for it in plan.iterates)
                + causes
                + ("" if plan.feasible else f"; executing the {fallback_of(plan)}")
                + (f" [{bad} not optimal]" if bad else "")
            )
        parts = []
        if monitor is not None:
            parts.append("FELL" if monitor.fell else "standing")
            parts.append(f"crossings {monitor.foot_crossings}")
        if math.isfinite(min_pedestrian):
            flag = " COLLISION" if min_pedestrian < safety_distance else ""
            parts.append(f"closest pedestrian {min_pedestrian:.2f} m{flag}")
        self.checks.value = ", ".join(parts) or "-"


class _SliderReference(Reference):
    """A reference whose speed and heading offset are the sliders' values when asked."""

    def __init__(self, base: Reference, controls: Controls):
        self.base, self.controls = base, controls

    def reset(self) -> None:
        self.base.reset()

    def velocity(self, time_s: float, p_world_com: np.ndarray, heading: float) -> np.ndarray:
        v = np.asarray(self.base.velocity(time_s, p_world_com, heading), dtype=float)
        n = float(np.linalg.norm(v))
        heading = math.atan2(v[1], v[0]) if n > 1e-9 else 0.0
        psi = heading + math.radians(float(self.controls.ref_heading.value))
        return float(self.controls.ref_speed.value) * np.array([math.cos(psi), math.sin(psi)])


def _amount(family: str, value: float) -> str:
    """One family of a least relaxation in words: ``cop 5.3 mm``, ``intervals 1.2°``."""
    if family == "intervals":
        return f"{family} {math.degrees(value):.1f}°"
    return f"{family} {1e3 * value:.1f} mm"
