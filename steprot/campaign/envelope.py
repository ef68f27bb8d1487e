"""The commanded-motion envelope: what a robot achieves when asked a constant motion.

A *cell* walks 12 s from rest on a script of one :class:`~steprot.loop.segments.Walk`
segment, ``velocity = (forward, left)`` in the heading frame and a ``turn_rate`` (a user's
script takes the same path); no crowd, no navigator. What it *achieved* is the mean over its
last 6 s, in the robot's heading frame: the CoM's displacement of each MPC period rotated
into the heading of that period, summed, over 6 s, and the heading's change over 6 s. The
heading is the mean yaw of the two soles on the ground, taken at every landing and
interpolated in time between landings (a uniform turn gives a straight line).

A cell is ``within`` when it completed without a fall, its planar velocity error is at most
10 % of the asked planar speed + 0.02 m/s, its turn-rate error at most 10 % of the asked
rate + 2°/s, and (the whole body) every landing is within 2 cm and 2° of its plan. The
:func:`envelope_of` the cells is a polygon in the heading frame: along each direction of
the grid, the largest asked speed below which every cell is within (0 when the slowest is
not); and the largest turn rate on the spot within both ways. Every cell is a pure function
of its task, so the worker count never changes a result.

That is the *script* gait's envelope (``--gait script``). The walks that are not scripted
(a navigator's, a constant or turning reference: the *navigated* gait, ``--gait navigated``)
walk another gait and face their motion, so a reference's direction is a turn for them, not
a side step: their cells walk straight ahead at a constant reference (forward 0.05 … 1.0
m/s), and :func:`navigated_of` gives two speeds, the largest asked below which every cell
is within (*tracked*) and the largest below which no cell falls (*walked*).
"""

from __future__ import annotations

import dataclasses
import math
import threading
from collections.abc import Callable, Iterable, Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from steprot.campaign.execute import check_model
from steprot.errors import ConfigError
from steprot.geometry.rotation import wrap_angle
from steprot.loop import Case, Constant, Envelope, Outcome, Reference, RunResult, Script, Walk, run
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.plants.reduced import ReducedPlant
from steprot.plants.wholebody.profile import script_mpc
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.resources import robot_names
from steprot.scenario import load_robot_profile, load_scenario

GAITS: tuple[str, ...] = ("script", "navigated")

DURATION = 12.0
"""Walking time of a cell [s]."""
WINDOW = 6.0
"""The last seconds of a cell its achieved motion is the mean of [s]."""
SPEED_SHARE, SPEED_FLOOR = 0.10, 0.02  # velocity tolerance: 10 % of the asked + 0.02 m/s
RATE_SHARE, RATE_FLOOR = 0.10, 2.0  # turn-rate tolerance: 10 % of the asked + 2°/s
STEP_POSITION, STEP_YAW = 0.02, 2.0  # landings of the whole body within 2 cm and 2°


def default_grid() -> tuple[tuple[float, float, float], ...]:
    """The asked cells ``(forward [m/s], left [m/s], turn rate [deg/s])``.

    Forward 0.1 … 1.0, backward −0.1 … −0.5, left and right ±0.05 … ±0.3, the four
    diagonals (0.05 … 0.2 on each axis), turning on the spot at ±10, ±20, ±30°/s and walking
    0.3 m/s forward turning at ±15°/s.
    """
    cells: list[tuple[float, float, float]] = []
    cells += [(round(0.1 * k, 2), 0.0, 0.0) for k in range(1, 11)]
    cells += [(round(-0.1 * k, 2), 0.0, 0.0) for k in range(1, 6)]
    sideways = (0.05, 0.1, 0.15, 0.2, 0.3)
    cells += [(0.0, side * s, 0.0) for side in (1.0, -1.0) for s in sideways]
    diagonal = (0.05, 0.1, 0.15, 0.2)
    cells += [(fx * a, fy * a, 0.0) for fx in (1.0, -1.0) for fy in (1.0, -1.0) for a in diagonal]
    cells += [(0.0, 0.0, side * rate) for side in (1.0, -1.0) for rate in (10.0, 20.0, 30.0)]
    cells += [(0.3, 0.0, 15.0), (0.3, 0.0, -15.0)]
    return tuple(cells)


def navigated_grid() -> tuple[tuple[float, float, float], ...]:
    """The navigated gait's cells: straight ahead at 0.05 … 1.0 m/s."""
    return tuple((round(0.05 * k, 2), 0.0, 0.0) for k in range(1, 21))


@dataclass(frozen=True)
class EnvelopeTask:
    """One cell to walk.

    Attributes:
        asked: ``(forward [m/s], left [m/s], turn rate [deg/s])``.
        model: ``"wholebody"`` or ``"reduced"``.
        mpc: The reduced model's MPC settings (``None`` for the whole body).
        walk: The whole body's walk (its script replaced by the cell's), or ``None``.
        gait: ``"script"`` (a script's walk segment) or ``"navigated"`` (a constant
            reference, the feet facing the motion).
    """

    asked: tuple[float, float, float]
    model: str
    mpc: MPCSettings | None = None
    walk: WalkCase | None = None
    gait: str = "script"


def tasks_for(
    model: str,
    *,
    robot_profile: str = "talos",
    grid: Iterable[tuple[float, float, float]] | None = None,
    gait: str = "script",
) -> list[EnvelopeTask]:
    """The cells of a model, profile and gait, on scenario A's MPC settings without its crowd.

    The script gait's cells are scripted walks, so the whole body walks the robot's script
    gait (``wholebody.toml`` ``[script]``,
    :func:`~steprot.plants.wholebody.profile.script_mpc`); the navigated gait's walk a
    constant reference on the walk's own settings. The reduced model with a robot's profile
    runs the same MPC as the whole body (the reference gain, the footstep reference, the
    gait), so that its envelope is the controller's own and the whole body's tells what the
    body adds.

    Args:
        model: ``"wholebody"`` or ``"reduced"``.
        robot_profile: The robot (a folder of ``robots/``), or ``"paper"`` for Table I on
            the reduced model.
        grid: The asked cells (default: :func:`default_grid`, or :func:`navigated_grid`).
        gait: ``"script"`` or ``"navigated"`` (module docstring).

    Raises:
        ConfigError: An unknown model or gait, or a profile the model cannot walk.
    """
    check_model(model)
    if gait not in GAITS:
        raise ConfigError(
            f"--gait {gait!r} is unknown; valid: {', '.join(GAITS)}", field="gait", value=gait
        )
    scenario = load_scenario("scenario_a")
    default = default_grid() if gait == "script" else navigated_grid()
    cells = tuple(default if grid is None else grid)
    if model == "wholebody":
        base = case_from_scenario(scenario, crowd_id=None, robot=robot_profile)
        walk = dataclasses.replace(base, navigation={}, duration=DURATION, limited=False)
        return [EnvelopeTask(_asked(a), model, walk=walk, gait=gait) for a in cells]
    if robot_profile in robot_names():  # the whole-body walk's MPC, reduced
        mpc = case_from_scenario(scenario, crowd_id=None, robot=robot_profile).mpc
        if gait == "script":
            mpc = script_mpc(mpc, robot=robot_profile)
    else:
        robot = RobotParams(**load_robot_profile(robot_profile))
        mpc = dataclasses.replace(scenario.mpc, robot=robot)
    return [EnvelopeTask(_asked(a), model, mpc=mpc, gait=gait) for a in cells]


def _asked(cell: Sequence[float]) -> tuple[float, float, float]:
    vx, vy, wz = cell
    return float(vx), float(vy), float(wz)


def _segment(asked: tuple[float, float, float]) -> Walk:
    vx, vy, wz = asked
    return Walk(DURATION, velocity=(vx, vy), turn_rate=math.radians(wz))


# One whole-body runner (compiled world, Placo robot) per worker thread, as for the crowds.
_runners = threading.local()


def measure_cell(task: EnvelopeTask) -> dict[str, Any]:
    """Walk one cell; its JSON entry (:func:`cell_entry`)."""
    if task.gait == "navigated" and task.asked[2] != 0.0:
        raise ConfigError(
            f"a navigated cell walks straight ahead: {task.asked!r} asks a turn",
            field="cells",
            value=task.asked,
        )
    segment = _segment(task.asked)
    # The navigated gait walks a constant world velocity, the feet facing the motion.
    constant = Constant(np.array(task.asked[:2])) if task.gait == "navigated" else None
    if task.walk is not None:
        runner = getattr(_runners, "runner", None)
        if runner is None:
            runner = _runners.runner = WalkRunner()
        if constant is not None:
            result: RunResult[Any] = runner.run(task.walk, reference=constant)
        else:  # the walk's own script: the runner gives it the script gait
            result = runner.run(dataclasses.replace(task.walk, script=(segment,)))
        return cell_entry(task.asked, result, whole_body=True)
    assert task.mpc is not None
    reference: Reference = Script((segment,)) if constant is None else constant
    case = Case(task.mpc, DURATION, reference)
    return cell_entry(task.asked, run(case, ReducedPlant(task.mpc)), whole_body=False)


def heading_track(result: RunResult[Any]) -> tuple[np.ndarray, np.ndarray]:
    """The heading over a run: ``(times [s], yaw [rad])``, unwrapped.

    The mean yaw of the two soles on the ground, at the start (both on the initial support's
    yaw) and after every landing (the foot that landed and the one before it).
    """
    start = result.loop.initial_support
    yaw0 = 0.0 if start is None else float(start.yaw)
    times, feet = [0.0], [yaw0]
    for landing in result.landings:
        times.append(float(landing.time))
        feet.append(feet[-1] + float(wrap_angle(landing.landed.yaw - feet[-1])))
    feet_yaw = np.asarray(feet)
    mean = feet_yaw.copy()
    mean[1:] = 0.5 * (feet_yaw[1:] + feet_yaw[:-1])
    return np.asarray(times), mean


def achieved(result: RunResult[Any], *, window: float = WINDOW) -> tuple[float, float, float]:
    """The mean motion over the last ``window`` seconds walked, in the heading frame.

    Returns:
        ``(forward [m/s], left [m/s], turn rate [deg/s])``.
    """
    path = np.asarray(result.com_path)  # (ticks + 1, 2)
    ticks = len(path) - 1
    if ticks < 1:
        return math.nan, math.nan, math.nan
    tau = result.loop.end_time / ticks
    first = max(0, ticks - int(round(window / tau)))
    span = (ticks - first) * tau
    times, yaw = heading_track(result)
    mids = (np.arange(first, ticks) + 0.5) * tau
    psi = np.interp(mids, times, yaw)
    d = np.diff(path[first:], axis=0)  # (n, 2)
    c, s = np.cos(psi), np.sin(psi)
    forward = float(np.sum(c * d[:, 0] + s * d[:, 1])) / span
    left = float(np.sum(-s * d[:, 0] + c * d[:, 1])) / span
    turned = float(np.interp(ticks * tau, times, yaw) - np.interp(first * tau, times, yaw))
    return forward, left, math.degrees(turned) / span


def cell_entry(
    asked: tuple[float, float, float], result: RunResult[Any], *, whole_body: bool
) -> dict[str, Any]:
    """A cell's JSON entry: asked, achieved, the errors, the fall and ``within``."""
    vx, vy, wz = achieved(result)
    velocity_error = math.hypot(vx - asked[0], vy - asked[1])
    rate_error = abs(wz - asked[2])
    speed = math.hypot(asked[0], asked[1])
    fell = result.outcome in (Outcome.FELL, Outcome.IK_FAILED)
    completed = result.outcome is Outcome.COMPLETED and result.end_time >= DURATION - 1e-6
    within = (
        completed
        and velocity_error <= SPEED_SHARE * speed + SPEED_FLOOR
        and rate_error <= RATE_SHARE * abs(asked[2]) + RATE_FLOOR
    )
    entry: dict[str, Any] = {
        "asked": [asked[0], asked[1], asked[2]],
        "achieved": [round(vx, 4), round(vy, 4), round(wz, 3)],
        "velocity_error_mps": round(velocity_error, 4),
        "turn_rate_error_dps": round(rate_error, 3),
        "fell": fell,
        "outcome": result.outcome.value,
        "steps": len(result.landings),
    }
    if whole_body:
        position = result.max_step_position_error
        yaw = math.degrees(result.max_step_yaw_error)
        entry["max_step_position_error_m"] = round(position, 4)
        entry["max_step_yaw_error_deg"] = round(yaw, 3)
        within = within and position <= STEP_POSITION and yaw <= STEP_YAW
    entry["within"] = bool(within)
    return entry


def measure_all(
    tasks: Sequence[EnvelopeTask],
    *,
    workers: int = 1,
    scheduler: Any = None,
    on_result: Callable[[dict[str, Any]], None] | None = None,
) -> list[dict[str, Any]]:
    """Walk every cell (on the campaign's executors); the entries in the tasks' order.

    Args:
        tasks: The cells.
        workers: Processes (or LocalCluster workers); 1 walks in this process.
        scheduler: ``None`` for the local pool, ``"local"`` or an address for Dask.
        on_result: Called with each entry as it arrives (a progress bar).

    Raises:
        ConfigError: ``workers`` below 1, or Dask missing or unreachable.
    """
    from steprot.campaign.executors import run_in_order

    if workers < 1:
        raise ConfigError(
            f"--workers {workers} is invalid: expected an integer >= 1",
            field="workers",
            value=workers,
        )
    return run_in_order(
        measure_cell, tasks, workers=workers, scheduler=scheduler, on_result=on_result
    )


def envelope_of(cells: Sequence[Mapping[str, Any]], *, source: str = "the cells") -> Envelope:
    """The envelope of measured cells (module docstring).

    Args:
        cells: Entries with ``asked`` and ``within`` (:func:`cell_entry`, or a saved
            ``steprot envelope --json``'s ``cells``).
        source: How a notice names the envelope.

    Raises:
        ConfigError: Fewer than three planar directions, or no turn on the spot within
            both ways.
    """
    rays: dict[float, list[tuple[float, bool]]] = {}
    turns: dict[float, list[tuple[float, bool]]] = {1.0: [], -1.0: []}
    for cell in cells:
        vx, vy, wz = (float(a) for a in cell["asked"])
        speed = math.hypot(vx, vy)
        within = bool(cell["within"])
        if wz == 0.0 and speed > 0.0:
            angle = round(math.degrees(math.atan2(vy, vx)), 1)
            rays.setdefault(-180.0 if angle == 180.0 else angle, []).append((speed, within))
        elif speed == 0.0 and wz != 0.0:
            turns[math.copysign(1.0, wz)].append((abs(wz), within))
    if len(rays) < 3:
        raise ConfigError(
            f"the cells walk {len(rays)} planar directions: an envelope needs 3 or more",
            field="cells",
        )
    rate = min(_reach(turns[1.0]), _reach(turns[-1.0]))
    if rate <= 0.0:
        raise ConfigError(
            "no turn on the spot is within tolerance both ways: the envelope has no turn rate",
            field="cells",
        )
    angles = sorted(rays, key=lambda a: math.radians(a) if a != -180.0 else math.pi)
    directions = tuple(math.pi if a == -180.0 else math.radians(a) for a in angles)
    reach = tuple(_reach(rays[a]) for a in angles)
    return Envelope(directions, reach, turn_rate=math.radians(rate), source=source)


def _reach(ray: Sequence[tuple[float, bool]]) -> float:
    """The largest asked size below which every cell of a ray is within (0: the first is not)."""
    best = 0.0
    for size, within in sorted(ray):
        if not within:
            break
        best = size
    return best


def navigated_of(cells: Sequence[Mapping[str, Any]]) -> tuple[float, float]:
    """The navigated gait's ``(tracked, walked)`` speeds of its cells [m/s].

    *tracked*: the largest asked forward speed below which every cell is within; *walked*:
    the largest below which no cell falls or stops short.

    Raises:
        ConfigError: No cell walks straight ahead, or the slowest is not within.
    """
    ray = sorted(
        (float(c["asked"][0]), bool(c["within"]), bool(c["fell"]) or c["outcome"] != "completed")
        for c in cells
        if float(c["asked"][0]) > 0.0
        and float(c["asked"][1]) == 0.0
        and float(c["asked"][2]) == 0.0
    )
    tracked = _reach([(speed, within) for speed, within, _ in ray])
    walked = _reach([(speed, not failed) for speed, _, failed in ray])
    if tracked <= 0.0:
        raise ConfigError(
            "no navigated cell straight ahead is within tolerance: the gait tracks nothing",
            field="cells",
        )
    return tracked, walked


def envelope_json(envelope: Envelope) -> dict[str, Any]:
    """The ``envelope`` object of ``steprot envelope --json``."""
    return {
        "shape": "polygon",
        "directions_deg": [round(math.degrees(a), 1) for a in envelope.directions],
        "reach_mps": [round(r, 3) for r in envelope.reach],
        "turn_rate_dps": round(math.degrees(envelope.turn_rate), 1),
        "forward_mps": round(envelope.boundary(0.0), 3),
        "backward_mps": round(envelope.boundary(math.pi), 3),
        "left_mps": round(envelope.boundary(0.5 * math.pi), 3),
        "right_mps": round(envelope.boundary(-0.5 * math.pi), 3),
    }
