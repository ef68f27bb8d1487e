"""The crowd a run walks among, from its drawn crowd and the ``[crowd] model``.

The drawn :class:`~steprot.crowd.model.Crowd` itself (``constant_velocity``), or a
:class:`~steprot.crowd.stepped.SteppedCrowd` whose preferred velocities are the drawn ones.
"""

from __future__ import annotations

import numpy.typing as npt

from steprot.crowd.model import Crowd, CrowdSpec
from steprot.crowd.stepped import Motion, SteppedCrowd


def crowd_model(
    crowd: Crowd,
    spec: CrowdSpec,
    *,
    period: float,
    robot_radius: float,
    goals: npt.ArrayLike | None = None,
) -> Crowd | SteppedCrowd:
    """The crowd of ``spec.model`` starting as ``crowd``.

    Args:
        crowd: The drawn crowd (positions at t = 0, velocities: the preferred ones).
        spec: The ``[crowd]`` table (its ``model``, ``robot_visible`` and model tables).
        period: The loop's period [s].
        robot_radius: The robot's body radius as the pedestrians see it [m].
        goals: (K, 2) goals [m]; by default the crowd's own (``None``: each walks its
            drawn velocity on).
    """
    if spec.model == "constant_velocity":
        return crowd
    motion: Motion
    if spec.model == "orca":
        from steprot.crowd.orca import OrcaMotion  # pyrvo only when a run asks for ORCA

        motion = OrcaMotion(spec.orca, spec.radius, _speeds(crowd))
    else:
        from steprot.crowd.social_force import SocialForceMotion  # likewise JuPedSim

        motion = SocialForceMotion(spec.social_force, spec.radius)
    return SteppedCrowd(
        crowd.initial,
        crowd.velocities,
        motion,
        period=period,
        goals=crowd.goals if goals is None else goals,
        robot_visible=spec.robot_visible,
        robot_radius=robot_radius,
        radius=spec.radius,
        name=spec.model,
    )


def _speeds(crowd: Crowd) -> npt.NDArray:
    v = crowd.velocities
    return (v[:, 0] ** 2 + v[:, 1] ** 2) ** 0.5


Pedestrians = Crowd | SteppedCrowd
"""What a run walks among: a drawn crowd or a stepped one (they share the interface the loop,
the plants and the viewer read; a stepped one also has ``reset`` and ``advance``)."""
