"""The push-recovery table: the largest push Talos walks out of, by direction and phase.

After IHMC's walking push-recovery tests: Talos walks straight at a given speed from rest
(scenario A's settings, no crowd, no navigator) and is pushed once during the single support
of step :data:`PUSH_STEP` (the plan's fixed timing: step ``k`` lasts
``[k T, (k + 1) T)``, ``T`` the step duration, its single support ``[k T + d/2,
(k + 1) T − d/2]``, ``d`` the walk's double support), at 20 %, 45 % or 70 % of that single
support, *inward* (towards the stance foot's side), *outward* (towards the swing foot's),
*forward* or *backward*. The push is a velocity change ``Δv`` of the whole robot over
:data:`PUSH_DURATION` (:class:`~steprot.loop.disturbances.Push`). A walk passes when Talos
lands at least :data:`STEPS_AFTER` more steps after the push with no fall and no foot
crossing. *Standing* cells push a robot that stands on both feet (a script's ``stand``; it
may step if its controller does) at :data:`STAND_PUSH` s to its left, right, front or back;
they pass when it stays up :data:`STAND_AFTER` s.

The *reduced* table and map (``model = "reduced"``, ``steprot pushes --model reduced``) push
the MPC alone: the same walk's MPC settings on the reduced model
(:class:`~steprot.plants.reduced.ReducedPlant`), the push a constant force on the CoM over its
duration (``push_forces``: the CoM's velocity changes by ``Δv`` over the 0.1 s, as the whole
body's is pushed). A walk passes when it lands :data:`STEPS_AFTER` more steps with every executed
sample's CoP in the robot's real sole (the MPC plans on a smaller, effective one), its CoM in
the kinematic box and no leg crossing (no ``failure`` event of the reduced plant). Where
the whole body's cell is below the reduced one, the body loses what the plan has. The reduced
model has no standing cells: resting on one foot over its capture point, it never steps out
of a stand.

The *map* (:func:`map_points`, ``steprot pushes --map DV``) asks where one push size fails:
the same walk pushed by ``DV`` at every tenth of the pushed step's period (its double
supports included) in :data:`MAP_ANGLES` directions, one walk per point, judged as a walking
cell.

A cell's ``max_dv`` is the largest ``Δv`` on the grid ``0, 0.05, …, 1.5 m/s`` that passes,
found by bisection (which assumes that a push that fails is not followed by a larger one
that passes; the walks tried are listed). Every cell is a pure function of its task, so the
worker count never changes a result.
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable, Sequence
from dataclasses import dataclass
from typing import Any

from steprot.campaign.execute import check_model, controller_for
from steprot.errors import ConfigError
from steprot.loop import Case, Outcome, RunResult, Stand, run
from steprot.loop.disturbances import Disturbances, Push
from steprot.mpc.settings import MPCSettings
from steprot.plants.reduced import ReducedPlant
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.scenario import load_robot_profile, load_scenario

WALKING_DIRECTIONS: tuple[str, ...] = ("inward", "outward", "forward", "backward")
STANDING_DIRECTIONS: tuple[str, ...] = ("left", "right", "forward", "backward")
PHASES: tuple[float, ...] = (0.20, 0.45, 0.70)
"""Shares of the single support at which a walking robot is pushed."""
PUSH_STEP = 4
"""The step pushed (0: the first; even steps stand on the right foot, the initial support)."""
PUSH_DURATION = 0.1
"""Length of a push [s]."""
STEPS_AFTER = 6
"""Steps a walking robot must land after the push."""
STAND_PUSH, STAND_AFTER = 3.0, 5.0  # [s] a standing robot is pushed at 3 s, stays up 5 s
DV_STEP, DV_MAX = 0.05, 1.5  # [m/s] the grid of Δv bisected
MAP_SHARES: tuple[float, ...] = tuple(round(0.1 * k, 1) for k in range(11))
"""Shares of the pushed step's period at which the map pushes (0: the step's start, the
touchdown ending the step before; its single support spans ``d/2T`` to ``1 − d/2T``)."""
MAP_ANGLES: tuple[int, ...] = tuple(range(0, 360, 45))
"""The map's push directions [deg] from the walking direction, turning towards the swing
foot's side: 0 forward, 90 outward, 180 backward, 270 inward."""


@dataclass(frozen=True)
class PushTask:
    """One cell: a direction and a phase.

    Attributes:
        speed: Walking speed [m/s] (0 for a standing cell).
        direction: One of :data:`WALKING_DIRECTIONS` or :data:`STANDING_DIRECTIONS`.
        phase: ``"20%"``, ``"45%"``, ``"70%"`` or ``"standing"``.
        at_s: When the push starts [s].
        unit: (x, y) direction of the push in the world frame.
        walk: The walk (its pushes replaced by each tried one).
        model: ``"wholebody"`` or ``"reduced"`` (:data:`~steprot.campaign.execute.MODELS`:
            the whole body in MuJoCo, or the MPC alone on the reduced model).
    """

    speed: float
    direction: str
    phase: str
    at_s: float
    unit: tuple[float, float]
    walk: WalkCase
    model: str = "wholebody"


def single_support(walk: WalkCase, step: int) -> tuple[float, float]:
    """Start and end [s] of the single support of step ``step``: the plan's timing.

    In the gait the walk takes (:attr:`~steprot.plants.wholebody.session.WalkCase.walking_mpc`).
    """
    period, half = walk.walking_mpc.step_duration, 0.5 * walk.walk.tracking.double_support
    return step * period + half, (step + 1) * period - half


OUTWARD_Y = 1.0 if PUSH_STEP % 2 == 0 else -1.0
"""The swing foot's side (+y: left) during step :data:`PUSH_STEP`, the stance foot's the other:
even steps stand on the right foot."""


def _base_case(robot: str | None) -> WalkCase:
    """Scenario A's walk without a crowd, navigator, disturbance or script."""
    base = case_from_scenario(load_scenario("scenario_a"), crowd_id=None, robot=robot)
    return dataclasses.replace(base, navigation={}, disturbances=Disturbances(), script=())


def _pushed_walk(base: WalkCase, speed: float) -> WalkCase:
    """The straight walk at ``speed`` that is pushed in step :data:`PUSH_STEP`.

    It lasts until :data:`STEPS_AFTER` steps have landed after that step.

    Raises:
        ConfigError: A speed that is negative or not finite.
    """
    if not (math.isfinite(speed) and speed >= 0.0):
        raise ConfigError(
            f"--speed {speed!r} is invalid: expected a number >= 0 [m/s]", field="speed"
        )
    last_step = (PUSH_STEP + 1 + STEPS_AFTER) * base.mpc.step_duration
    return dataclasses.replace(base, speed=speed, turn=0.0, duration=last_step + 0.2)


def tasks_for(
    speed: float = 0.5, *, robot: str | None = None, model: str = "wholebody"
) -> list[PushTask]:
    """The cells: 4 directions × 3 phases walking at ``speed``, and 4 standing directions.

    ``robot`` walks them (default: :data:`~steprot.resources.DEFAULT_ROBOT`); on the reduced
    ``model`` its walk's MPC does, and there are no standing cells (module docstring).

    Raises:
        ConfigError: A speed that is negative or not finite, an unknown model.
    """
    check_model(model)
    base = _base_case(robot)
    walk = _pushed_walk(base, speed)
    start, end = single_support(base, PUSH_STEP)
    walking = {
        "inward": (0.0, -OUTWARD_Y),
        "outward": (0.0, OUTWARD_Y),
        "forward": (1.0, 0.0),
        "backward": (-1.0, 0.0),
    }
    tasks = []
    for share in PHASES:
        at = round(start + share * (end - start), 6)
        for name in WALKING_DIRECTIONS:
            tasks.append(
                PushTask(speed, name, f"{round(100 * share)}%", at, walking[name], walk, model)
            )
    if model == "reduced":
        return tasks
    standing = {
        "left": (0.0, 1.0),
        "right": (0.0, -1.0),
        "forward": (1.0, 0.0),
        "backward": (-1.0, 0.0),
    }
    stand = dataclasses.replace(
        base,
        script=(Stand(STAND_PUSH + STAND_AFTER + 1.0),),
        duration=STAND_PUSH + STAND_AFTER,
    )
    for name in STANDING_DIRECTIONS:
        tasks.append(PushTask(0.0, name, "standing", STAND_PUSH, standing[name], stand))
    return tasks


def _walk(task: PushTask, dv: float, runner: WalkRunner | None = None) -> dict[str, Any]:
    """One walk of a cell pushed by ``dv`` [m/s]: whether it passed, and why not.

    A whole-body walk runs on ``runner`` (default: this thread's).
    """
    push = Push(task.at_s, (dv * task.unit[0], dv * task.unit[1]), PUSH_DURATION)
    pushes = (push,) if dv > 0.0 else ()
    result: RunResult[Any]
    if task.model == "reduced":
        result = _reduced_run(task.walk, pushes)
        fell = result.outcome is not Outcome.COMPLETED
        crossings = 0  # a leg crossing is a violation of (2): a failure, counted in ``fell``
    else:
        walker = _runner() if runner is None else runner
        result = walker.run(dataclasses.replace(task.walk, disturbances=Disturbances(pushes)))
        fell = result.extras.fell or result.outcome is not Outcome.COMPLETED
        crossings = int(result.extras.foot_crossings)
    after = sum(landing.time > task.at_s for landing in result.landings)
    lasted = result.end_time >= task.walk.duration - 1e-6
    if task.phase == "standing":
        passed = lasted and not fell and crossings == 0
    else:
        passed = after >= STEPS_AFTER and not fell and crossings == 0
    return {
        "dv": round(dv, 4),
        "passed": bool(passed),
        "outcome": result.outcome.value,
        "steps_after": int(after),
        "foot_crossings": crossings,
        "walked_s": round(result.end_time, 3),
        "event": result.event,
    }


def _reduced_run(walk: WalkCase, pushes: tuple[Push, ...]) -> RunResult[Any]:
    """The walk's MPC on the reduced model, pushed; it ends at the first failure.

    The MPC plans on the walk's effective sole; the plant checks the executed CoP against
    the robot's real sole (its ``profile.toml``): a CoP the real sole cannot hold tips the
    robot, one between the two soles does not. A push acts as the whole body feels it, a
    constant force over its duration (``push_forces``), so that the MPC step during it sees
    part of it. The MPC is this thread's for the settings (its QP set-up kept between walks).
    """
    settings = walk.walking_mpc
    case = Case(settings, walk.duration, walk.reference(), stop_on_event=True)
    plant = ReducedPlant(on_real_sole(settings, walk.robot), pushes=pushes, push_forces=True)
    return run(case, plant, mpc=controller_for(settings))


def on_real_sole(settings: MPCSettings, robot: str) -> MPCSettings:
    """``settings`` with the robot's real sole (its ``profile.toml``) for the MPC's effective one.

    What a reduced plant checks the executed CoP against when it stands for the whole body.
    """
    profile = load_robot_profile(robot)
    sole = dataclasses.replace(
        settings.robot,
        foot_length=float(profile["foot_length"]),
        foot_width=float(profile["foot_width"]),
    )
    return dataclasses.replace(settings, robot=sole)


# One whole-body runner (compiled world, Placo robot) per worker thread, as for the crowds.
_runners = threading.local()


def _runner() -> WalkRunner:
    """This thread's whole-body runner."""
    runner = getattr(_runners, "runner", None)
    if runner is None:
        runner = _runners.runner = WalkRunner()
    return runner


def measure_cell(task: PushTask) -> dict[str, Any]:
    """Bisect a cell's largest passing ``Δv`` (module docstring); its JSON entry."""
    levels = int(round(DV_MAX / DV_STEP))
    lo, hi = 0, levels + 1  # Δv = lo * DV_STEP passes (assumed for 0, checked below); hi fails
    walks: list[dict[str, Any]] = []
    while hi - lo > 1:
        mid = (lo + hi) // 2
        walks.append(_walk(task, mid * DV_STEP))
        lo, hi = (mid, hi) if walks[-1]["passed"] else (lo, mid)
    if lo == 0:  # every push tried failed: does the walk pass without one?
        walks.append(_walk(task, 0.0))
    unpushed_fails = lo == 0 and not walks[-1]["passed"]
    return {
        "speed": task.speed,
        "direction": task.direction,
        "phase": task.phase,
        "max_dv": None if unpushed_fails else round(lo * DV_STEP, 4),
        "at_s": task.at_s,
        "push_direction": [round(task.unit[0], 6), round(task.unit[1], 6)],
        "capped": lo == levels,
        "walks": sorted(walks, key=lambda w: w["dv"]),
    }


def measure_all(
    tasks: Sequence[PushTask | MapPoint],
    *,
    workers: int = 1,
    scheduler: Any = None,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Measure every cell or map point (on the campaign's executors), in the tasks' order.

    Raises:
        ConfigError: Dask missing or unreachable.
    """
    from steprot.campaign.executors import run_in_order

    return run_in_order(_measure, tasks, workers=workers, scheduler=scheduler, on_result=on_result)


def _measure(task: PushTask | MapPoint) -> dict[str, Any]:
    """A cell's or a map point's JSON entry."""
    return measure_point(task) if isinstance(task, MapPoint) else measure_cell(task)


@dataclass(frozen=True)
class MapPoint:
    """One point of the map: a push of ``dv`` at ``share`` of the step, ``angle_deg`` from ahead.

    Attributes:
        share: Share of the pushed step's period (one of :data:`MAP_SHARES`).
        angle_deg: Direction (one of :data:`MAP_ANGLES`).
        support: ``"single"`` or ``"double"``: the plan's support when the push starts.
        dv: The push [m/s].
        task: The walk and push (its ``phase`` and ``direction`` naming the point).
    """

    share: float
    angle_deg: int
    support: str
    dv: float
    task: PushTask


def map_points(
    dv: float, speed: float = 0.5, *, robot: str | None = None, model: str = "wholebody"
) -> list[MapPoint]:
    """The map's points: a push of ``dv`` [m/s] at each share of the step in each direction.

    Raises:
        ConfigError: ``dv`` outside ``(0, DV_MAX]``, a bad speed or an unknown model.
    """
    check_model(model)
    if not (math.isfinite(dv) and 0.0 < dv <= DV_MAX):
        raise ConfigError(
            f"--map {dv!r} is invalid: expected a push in (0, {DV_MAX:g}] m/s", field="map"
        )
    walk = _pushed_walk(_base_case(robot), speed)
    period = walk.mpc.step_duration
    start, end = single_support(walk, PUSH_STEP)
    step_start = PUSH_STEP * period
    points = []
    for share in MAP_SHARES:
        at = round(step_start + share * period, 6)
        support = "single" if start - 1e-9 <= at <= end + 1e-9 else "double"
        for angle in MAP_ANGLES:
            a = math.radians(angle)
            unit = (round(math.cos(a), 12), round(OUTWARD_Y * math.sin(a), 12))
            task = PushTask(
                speed, f"{angle}°", f"{round(100 * share)}% of the step", at, unit, walk, model
            )
            points.append(MapPoint(share, angle, support, dv, task))
    return points


def measure_point(point: MapPoint) -> dict[str, Any]:
    """One walk of the map; its JSON entry."""
    walk = _walk(point.task, point.dv)
    return {
        "share": point.share,
        "angle_deg": point.angle_deg,
        "support": point.support,
        "at_s": point.task.at_s,
        "push_direction": list(point.task.unit),
        **walk,
    }
