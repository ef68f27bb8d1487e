"""What a whole-body walk counts, as an observer of its periods: stops, stumbles, IK time."""

from __future__ import annotations

import numpy as np

from steprot.loop import Observer, Tick
from steprot.mpc.settings import MPCSettings
from steprot.plants.wholebody.plant import WholeBodyAdvance
from steprot.plants.wholebody.result import WalkCounts


class WalkCounters(Observer):
    """Counts what the whole-body plant reports: in its ticks' advances, in its frames."""

    def __init__(self) -> None:
        self._reset(0.0)

    def _reset(self, sampling_time: float) -> None:
        self.sampling_time = sampling_time
        self.stops = 0
        self.steps_out = 0
        self.standing_time = 0.0
        self.stumbles = 0
        self.max_capture_error = 0.0
        self.ik_ms: list[float] = []

    def on_start(self, settings: MPCSettings) -> None:
        """A new walk: every count back to zero."""
        self._reset(settings.sampling_time)

    def on_tick(self, tick: Tick) -> None:
        """What the plant reported of the period (:class:`WholeBodyAdvance`)."""
        advance = tick.advance
        if not isinstance(advance, WholeBodyAdvance):
            return
        self.stops += int(advance.stop_started)
        self.steps_out += int(advance.stepped_out)
        self.stumbles += int(advance.stumbled)
        self.max_capture_error = max(self.max_capture_error, advance.capture_error)
        if advance.holding and advance.event is None:
            self.standing_time += self.sampling_time
        self.ik_ms.extend(advance.ik_ms)

    def counts(self) -> WalkCounts:
        """The counts so far."""
        return WalkCounts(
            stops=self.stops,
            standing_s=round(self.standing_time, 9),
            steps_out=self.steps_out,
            stumble_steps=self.stumbles,
            max_capture_point_error_m=self.max_capture_error,
            ik_solve_ms=float(np.mean(self.ik_ms)) if self.ik_ms else float("nan"),
        )
