"""Pedestrians walking at constant velocity, ignoring the robot and each other (paper §V).

Tables II–III: ``ṁx = -0.5 m/s`` for everybody, ``ṁy ~ N(0, σ)`` drawn per pedestrian, initial
positions uniform over a 10 × 8 m area ahead of the robot. We read N(0, 0.5) as a standard
deviation of 0.5 m/s and take the area as x ∈ [2, 12] m, y ∈ [-4, 4] m (the robot starts at
the origin walking along +x, so nobody starts within the safety distance D = 1 m and the whole
crowd is met within the 20 s of a run); both are settings. The field of view R and the
prediction over the horizon are applied by the MPC (pedestrians beyond R are ignored, those
within are predicted at constant velocity, which is exact for this crowd): see
:meth:`Crowd.predict`.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from steprot.config import check, setting
from steprot.crowd.layouts import goal_layout
from steprot.crowd.params import LAYOUTS, MODELS, Layout, OrcaParams, SocialForceParams
from steprot.errors import ConfigError
from steprot.geometry import field_of_view as fov  # the MPC's rule (compiled there)


@dataclass(frozen=True)
class CrowdSpec:
    """How a crowd is drawn.

    Attributes:
        size: Number of pedestrians ``M``.
        velocity_x: Common x velocity ``ṁx`` [m/s].
        velocity_y_std: Standard deviation of the y velocities [m/s].
        area_x: Range of initial x positions [m].
        area_y: Range of initial y positions [m].
        radius: Pedestrian body radius, for drawing and the MuJoCo cylinders [m].
        height: Pedestrian height, for the MuJoCo cylinders [m].
        model: How the pedestrians move (one of :data:`~steprot.crowd.params.MODELS`):
            ``constant_velocity`` (the paper's: at their drawn velocity, ignoring the
            robot and each other) or a model stepped with the robot, the drawn velocity
            their preferred one (:mod:`steprot.crowd.stepped`).
        robot_visible: Whether a stepped model's pedestrians react to the robot.
        orca: The ORCA model's settings (``[crowd.orca]``).
        social_force: The social force model's settings (``[crowd.social_force]``).
        layout: Where the pedestrians start and where they go (one of
            :data:`~steprot.crowd.params.LAYOUTS`): ``ahead`` (the paper's area ahead of
            the robot, no goals: ``size``, ``velocity_*`` and ``area_*`` apply) or a
            goal-directed layout (:mod:`steprot.crowd.layouts`; ``size`` and
            ``[crowd.placement]`` apply).
        placement: The goal-directed layouts' settings (``[crowd.placement]``).
    """

    size: int = setting(20, low=0)
    velocity_x: float = setting(-0.5, unit="m/s")
    velocity_y_std: float = setting(0.5, unit="m/s", low=0.0)
    area_x: tuple[float, float] = setting((2.0, 12.0), unit="m")
    area_y: tuple[float, float] = setting((-4.0, 4.0), unit="m")
    radius: float = setting(0.25, unit="m", low=0.0)
    height: float = setting(1.7, unit="m", low=0.0)
    model: str = setting("constant_velocity")
    robot_visible: bool = setting(True)
    orca: OrcaParams = setting(default_factory=OrcaParams)
    social_force: SocialForceParams = setting(default_factory=SocialForceParams)
    layout: str = setting("ahead")
    placement: Layout = setting(default_factory=Layout)

    def __post_init__(self) -> None:
        check(self)
        for name, valid in (("model", MODELS), ("layout", LAYOUTS)):
            value = getattr(self, name)
            if value not in valid:
                raise ConfigError(
                    f"crowd.{name} = {value!r} is not a crowd {name}; valid {name}s: "
                    f"{', '.join(valid)}",
                    field=name,
                    value=value,
                )
        for name in ("area_x", "area_y"):
            lo, hi = getattr(self, name)
            if not lo < hi:
                raise ConfigError(
                    f"CrowdSpec.{name} = {(lo, hi)!r} is invalid: it must be a range "
                    f"(low, high) with low < high",
                    field=name,
                    value=(lo, hi),
                )


@dataclass(frozen=True)
class Crowd:
    """A crowd: initial positions and constant velocities.

    Attributes:
        initial: (K, 2) positions at t = 0 [m].
        velocities: (K, 2) velocities [m/s].
        radius: Body radius [m] (body contacts are measured against it).
        goals: (K, 2) where each walks to [m] (a model stepped with the robot heads
            there), or ``None``: each walks its velocity on.
    """

    initial: np.ndarray
    velocities: np.ndarray
    radius: float = 0.25
    goals: np.ndarray | None = None

    def __post_init__(self) -> None:
        shape = np.shape(self.initial)
        if len(shape) != 2 or shape[1] != 2 or np.shape(self.velocities) != shape:
            raise ConfigError(
                f"Crowd needs initial positions and velocities of the same shape (K, 2); got "
                f"{shape} and {np.shape(self.velocities)}",
                field="initial",
                value=shape,
            )

    @property
    def size(self) -> int:
        """Number of pedestrians."""
        return int(self.initial.shape[0])

    def positions(self, time_s: float) -> np.ndarray:
        """(K, 2) positions at a time [m]."""
        return self.initial + time_s * self.velocities

    def in_view(self, time_s: float, centre: npt.ArrayLike, radius: float) -> np.ndarray:
        """(K,) mask of pedestrians within the field of view at a time.

        Args:
            time_s: Time [s].
            centre: (2,) centre of the field of view, the robot's CoM [m].
            radius: Field-of-view radius ``R`` [m].
        """
        return fov.in_view(self.positions(time_s), np.asarray(centre, dtype=float), radius)

    def predict(
        self, time_s: float, offsets: npt.ArrayLike, *, mask: npt.ArrayLike | None = None
    ) -> np.ndarray:
        """Constant-velocity prediction over a horizon, as the MPC sees it.

        Args:
            time_s: Time of the observation [s].
            offsets: (N,) look-ahead times, e.g. ``τ · (1..N)`` [s].
            mask: (K,) boolean selection (e.g. :meth:`in_view`); all pedestrians if omitted.

        Returns:
            (K', N, 2) predicted positions [m]. The crowd walks at constant velocity, so the
            prediction is exact.
        """
        pos, vel = self.positions(time_s), self.velocities
        if mask is not None:
            sel = np.asarray(mask, dtype=bool)
            pos, vel = pos[sel], vel[sel]
        return fov.predict(pos, vel, np.asarray(offsets, dtype=float))


def generate(spec: CrowdSpec, rng: np.random.Generator) -> Crowd:
    """Draw a crowd.

    Positions first (x then y), then the y velocities: the draw order is part of the
    reproducibility contract of :func:`crowd_for`.

    Args:
        spec: Distribution.
        rng: Random generator (the only source of randomness).

    Returns:
        The :class:`Crowd`.
    """
    m = spec.size
    if spec.layout != "ahead":
        try:
            start, velocity, goals = goal_layout(spec.layout, m, spec.placement, spec.radius, rng)
        except ValueError as e:
            raise ConfigError(f"crowd.layout: {e}", field="layout", value=spec.layout) from e
        return Crowd(start, velocity, radius=spec.radius, goals=goals)
    x = rng.uniform(spec.area_x[0], spec.area_x[1], size=m)
    y = rng.uniform(spec.area_y[0], spec.area_y[1], size=m)
    vy = rng.normal(0.0, spec.velocity_y_std, size=m)
    return Crowd(
        initial=np.column_stack([x, y]),
        velocities=np.column_stack([np.full(m, spec.velocity_x), vy]),
        radius=spec.radius,
    )


def crowd_for(spec: CrowdSpec, seed: int, crowd_id: int) -> Crowd:
    """Stored crowd ``crowd_id`` of a campaign seeded with ``seed``.

    Drawn from its own stream ``numpy.random.default_rng([seed, crowd_id])`` (a
    ``SeedSequence`` of the pair): the same crowd whatever the number of crowds, the worker
    or the order in which runs execute.

    Args:
        spec: Distribution.
        seed: Campaign seed (>= 0).
        crowd_id: Index of the crowd (>= 0).

    Returns:
        The :class:`Crowd`.

    Raises:
        ConfigError: A negative seed or crowd id.
    """
    for name, value in (("seed", seed), ("crowd_id", crowd_id)):
        if not isinstance(value, (int, np.integer)) or isinstance(value, bool) or value < 0:
            raise ConfigError(
                f"{name} = {value!r} is invalid: it must be an integer >= 0",
                field=name,
                value=value,
            )
    return generate(spec, np.random.default_rng([int(seed), int(crowd_id)]))


def stored_crowds(spec: CrowdSpec, seed: int, count: int = 25) -> list[Crowd]:
    """The ``count`` crowds of a campaign, reproducible from one seed (see :func:`crowd_for`)."""
    return [crowd_for(spec, seed, i) for i in range(count)]
