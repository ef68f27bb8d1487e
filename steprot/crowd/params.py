"""The settings of the crowd models (``[crowd] model`` and its tables), apart from the models.

Kept free of the model libraries so that reading a scenario imports none of them.
"""

from __future__ import annotations

from dataclasses import dataclass

from steprot.config import check, setting

MODELS = ("constant_velocity", "orca")
"""The crowd models a ``[crowd] model`` can name: the paper's pedestrians, who ignore the
robot and each other, and ORCA (:mod:`steprot.crowd.orca`)."""


@dataclass(frozen=True)
class OrcaParams:
    """The ``[crowd.orca]`` table.

    Attributes:
        neighbor_dist: Agents within this are taken into account [m].
        max_neighbors: At most this many of them.
        time_horizon: Velocities are collision-free for this long against other agents [s].
        radius: A pedestrian's radius as ORCA sees it [m] (its body, ``[crowd] radius``,
            when 0).
        safety_space: Added to every radius (pedestrians keep this much apart) [m].
        max_speed_ratio: A pedestrian's top speed over its preferred speed.
    """

    neighbor_dist: float = setting(10.0, unit="m", low=0.0, strict=True)
    max_neighbors: int = setting(10, low=1)
    time_horizon: float = setting(5.0, unit="s", low=0.0, strict=True)
    radius: float = setting(0.0, unit="m", low=0.0)
    safety_space: float = setting(0.0, unit="m", low=0.0)
    max_speed_ratio: float = setting(1.0, low=1.0)

    def __post_init__(self) -> None:
        check(self)
