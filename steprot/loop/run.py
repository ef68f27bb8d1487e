"""One run of any plant: ``run(case, plant)``.

A :class:`Case` says what the run is asked (the MPC's settings, how long, the reference, the
crowd, the navigator); a plant (:class:`~steprot.loop.plant.Plant`) is the robot it is asked
of. :func:`run` drives the plant with the walking MPC through :func:`~steprot.loop.loop.run_loop`
and returns one :class:`~steprot.loop.result.RunResult`: the loop's tallies and the plant's
own figures (:meth:`Plant.extras`).

    from steprot.loop import Case, run
    from steprot.plants.reduced import ReducedPlant

    result = run(Case(settings, duration=20.0, reference=(0.5, 0.0)), ReducedPlant(settings))
"""

from __future__ import annotations

import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import TypeVar

import numpy.typing as npt

from steprot.crowd import Pedestrians
from steprot.loop.loop import run_loop
from steprot.loop.observers import Observer
from steprot.loop.plant import Plant
from steprot.loop.reference import Limited, Reference, SpeedLimits, as_reference
from steprot.loop.result import RunResult, outcome_of
from steprot.loop.script import Script, SegmentReport
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.settings import MPCSettings
from steprot.navigation import Navigator

ExtrasT = TypeVar("ExtrasT")


@dataclass(frozen=True)
class Case:
    """What one run is asked.

    Attributes:
        mpc: The MPC's settings (robot, horizon, method).
        duration: Time to run [s] (whole MPC periods, at least one).
        reference: What to walk: a :class:`~steprot.loop.reference.Reference` (a script
            included: the run then ends once it is finished), a constant (2,) velocity
            [m/s] or a function of time (:func:`~steprot.loop.reference.as_reference`).
        crowd: Pedestrians, or ``None``.
        navigator: Chooses the MPC's reference from the crowd (reset at the start);
            ``None`` gives the MPC the reference itself.
        speed_limits: The robot's speeds by direction; a navigator's choice is cut to them.
        stop_on_event: End at the first event of any kind (a failure, a collision).
        collision_tolerance: A CoM closer than ``D`` minus this to a pedestrian is a
            collision event [m].
        events_are_outcomes: The first event is the run's outcome even when the run goes
            on (the reduced model's failures and collisions); otherwise only the event that
            ends it is (a whole-body walk's fall or IK failure).
    """

    mpc: MPCSettings
    duration: float
    reference: Reference | Callable[[float], npt.ArrayLike] | npt.ArrayLike = (0.5, 0.0)
    crowd: Pedestrians | None = None
    navigator: Navigator | None = None
    speed_limits: SpeedLimits | None = None
    stop_on_event: bool = False
    collision_tolerance: float = 0.0
    events_are_outcomes: bool = True


def run(
    case: Case,
    plant: Plant[ExtrasT],
    *,
    mpc: WalkingMPC | None = None,
    observers: Sequence[Observer] = (),
) -> RunResult[ExtrasT]:
    """Run a case on a plant (module docstring).

    Args:
        case: What the run is asked.
        plant: The robot (started here).
        mpc: The controller to use (reset here); by default one is built from
            ``case.mpc``. Reusing one saves its set-up (the QP layouts per phase) between runs.
        observers: Told of the start, every MPC period and the end (and, by a plant that
            has them, of its steps within a period).

    Returns:
        The :class:`~steprot.loop.result.RunResult`, the plant's extras in it.

    Raises:
        ConfigError: ``case.duration`` is not at least one MPC period.
    """
    controller = WalkingMPC(case.mpc) if mpc is None else mpc
    reference = as_reference(case.reference)
    cpu0, wall0 = time.process_time(), time.perf_counter()
    loop = run_loop(
        controller,
        plant,
        duration=case.duration,
        reference=reference,
        crowd=case.crowd,
        navigator=case.navigator,
        speed_limits=case.speed_limits,
        observers=observers,
        stop_on_event=case.stop_on_event,
        collision_tolerance=case.collision_tolerance,
    )
    cpu, wall = time.process_time() - cpu0, time.perf_counter() - wall0
    outcome, event = outcome_of(loop, events_are_outcomes=case.events_are_outcomes)
    script = _script_of(reference)
    return RunResult(
        outcome=outcome,
        event=event,
        loop=loop,
        extras=plant.extras(loop),
        script=script,
        wall_time=wall,
        cpu_time=cpu,
    )


def _script_of(reference: Reference) -> tuple[SegmentReport, ...]:
    """How each segment went, when the reference is a script (or a limited one)."""
    inner = reference.reference if isinstance(reference, Limited) else reference
    return tuple(inner.report()) if isinstance(inner, Script) else ()
