"""``steprot walk``: a humanoid (Talos by default) walking the MPC in MuJoCo, headless.

``walk`` runs one scenario (default ``scenario_a``) on the full robot and prints a summary
(``--json``: one JSON object); ``--check`` makes the exit status non-zero when a check fails
(fall, foot crossing, IK failure, landed step beyond tolerance, a script's ``goto`` not
reached), for CI gates. ``--script FILE`` walks a script of segments
(:mod:`steprot.loop.script`).
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import os
import sys
from typing import TYPE_CHECKING, Any, Literal

from steprot.errors import ConfigError
from steprot.options import add_parallel_arguments, integer, number, output_file
from steprot.scenario.flags import crowd_model_arguments, robot_argument, with_crowd_model

if TYPE_CHECKING:
    from steprot.apps.crowds import WalkTask

# The offscreen GL backend is chosen when mujoco is imported: pick one that works headless.
os.environ.setdefault("MUJOCO_GL", "egl")

SUMMARY_KEYS = (
    "outcome",
    "event",
    "duration",
    "distance_m",
    "steps",
    "max_yaw_change_deg",
    "fell",
    "foot_crossings",
    "foot_contacts",
    "planar_overlaps",
    "footprint_overlaps",
    "max_footprint_overlap_m",
    "wrong_side",
    "min_foot_gap_m",
    "pedestrian_collisions",
    "min_pedestrian_distance_m",
    "max_step_position_error_m",
    "max_step_yaw_error_deg",
    "tightest_joint",
    "joint_margin_deg",
    "saturation",
    "infeasible_qps",
    "qps",
    "mpc_iteration_ms",
    "ik_solve_ms",
    "realtime_factor",
    "cpu_realtime_factor",
    "passed",
)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """Options of ``steprot walk``."""
    _case_arguments(parser)
    _reference_arguments(parser)
    _mpc_arguments(parser)
    _disturbance_arguments(parser)
    _output_arguments(parser)


def _case_arguments(parser: argparse.ArgumentParser) -> None:
    """Which scenario, crowd and duration."""
    parser.add_argument(
        "scenario",
        nargs="?",
        default="scenario_a",
        help="scenario name in scenes/ or a .toml path (default: scenario_a)",
    )
    parser.add_argument(
        "--duration",
        type=number(low=0.0, strict=True, unit="s"),
        help="walking time [s] (default: scenario)",
    )
    parser.add_argument("--seed", type=integer(low=0), help="crowd seed (default: the scenario's)")
    parser.add_argument(
        "--crowd",
        default="0",
        help="stored crowd index, 'all' for every stored crowd, 'none' for no "
        "pedestrians (default: 0)",
    )


def _reference_arguments(parser: argparse.ArgumentParser) -> None:
    """What the robot is asked to walk: speed, turn, script, navigator."""
    parser.add_argument(
        "--speed",
        type=number(low=0.0, unit="m/s"),
        help="reference speed [m/s] (default: scenario)",
    )
    parser.add_argument(
        "--turn",
        type=number(),
        default=0.0,
        help="heading change of the reference [deg] (default: 0)",
    )
    parser.add_argument(
        "--turn-rate",
        type=number(low=0.0, strict=True, unit="deg per step"),
        default=15.0,
        help="heading change per step (0.8 s in scenario A) while turning [deg] (default: 15)",
    )
    parser.add_argument(
        "--script",
        metavar="FILE",
        help="walk a script: a TOML file of [[script]] segments (walk, turn, goto, stand; "
        "see docs/scripts.md), replacing the scenario's reference; the walk ends once it "
        "has run (default duration: long enough for it)",
    )
    crowd_model_arguments(parser)
    parser.add_argument(
        "--navigation",
        metavar="NAME",
        help="navigator choosing the MPC's reference from the crowd: none, sampling "
        "(default: the scenario's [navigation] table, else none)",
    )


def _mpc_arguments(parser: argparse.ArgumentParser) -> None:
    """The robot, and the MPC's method, Δθ, I and robot profile."""
    robot_argument(
        parser, default="the scenario's [robot] profile when it is a robot folder, else talos"
    )
    parser.add_argument("--method", choices=("safe", "sqp"), help="MPC constraints")
    parser.add_argument(
        "--dtheta", type=number(low=0.0, unit="deg"), help="rotation interval Δθ [deg]"
    )
    parser.add_argument("--iterations", type=integer(low=1), help="Newton iterations I")
    parser.add_argument(
        "--robot-profile",
        metavar="NAME",
        help="reduced-model profile of the MPC: the walking robot's (default), a robot name "
        "(the same as --robot NAME), or 'scenario' to keep the scenario's",
    )


def _robot(args: argparse.Namespace) -> tuple[str | None, Literal["walking", "scenario"]]:
    """The robot of ``--robot`` / ``--robot-profile`` and whose profile the MPC plans with.

    Raises:
        ConfigError: The two options name different robots.
    """
    profile = args.robot_profile
    if profile == "scenario":
        return args.robot, "scenario"
    if profile is not None and args.robot is not None and profile != args.robot:
        raise ConfigError(
            f"--robot {args.robot} and --robot-profile {profile} name different robots; the "
            "MPC plans with the walking robot's profile (or --robot-profile scenario)",
            field="robot_profile",
            value=profile,
        )
    return (args.robot if profile is None else profile), "walking"


def push_option(text: str) -> tuple[float, float, float, float]:
    """A ``--push AT:DVX:DVY[:DURATION]`` value: ``(at [s], dv x, dv y [m/s], duration [s])``."""
    parts = text.split(":")
    try:
        values = [float(p) for p in parts]
    except ValueError:
        values = []
    if len(values) not in (3, 4) or not all(math.isfinite(v) for v in values):
        raise argparse.ArgumentTypeError(
            f"{text!r} is invalid: expected AT:DVX:DVY[:DURATION], numbers in s, m/s, m/s, s "
            "(e.g. 4:0:0.3 or 4:0:0.3:0.1)"
        )
    at, dvx, dvy = values[:3]
    duration = values[3] if len(values) == 4 else 0.1
    if at < 0.0 or duration <= 0.0:
        raise argparse.ArgumentTypeError(
            f"{text!r} is invalid: the time AT must be >= 0 s and the DURATION > 0 s"
        )
    return at, dvx, dvy, duration


def _disturbance_arguments(parser: argparse.ArgumentParser) -> None:
    """Pushes and a simulated robot that differs from the controller's (docs/disturbances.md)."""
    parser.add_argument(
        "--push",
        type=push_option,
        action="append",
        metavar="AT:DVX:DVY[:DURATION]",
        help="push the robot at AT [s] by a velocity change (DVX, DVY) [m/s] in the world "
        "frame over DURATION [s] (default 0.1), added to the scenario's; repeatable",
    )
    parser.add_argument(
        "--random-pushes",
        type=number(low=0.0, unit="m/s"),
        metavar="DV_MAX",
        help="random pushes of DV_MAX [m/s] from t = 2 s, a Poisson process (rate: the "
        "scenario's [disturbances] random_pushes.rate_hz, else 0.1 Hz), seeded by the crowd",
    )
    parser.add_argument(
        "--payload",
        type=number(unit="kg"),
        metavar="KG",
        help="mass added to the robot's payload body (robot.toml [model] payload_body, Talos's "
        "chest) that the MPC and "
        "IK do not know [kg]",
    )
    parser.add_argument(
        "--friction",
        type=number(low=0.0, strict=True),
        metavar="MU",
        help="sliding friction of the floor and soles (default: the model's, 1)",
    )
    parser.add_argument(
        "--estimator",
        metavar="NAME",
        help="what the controller's CoM comes from (the scenario's [sensing] estimator, "
        "default simulator: the simulator's truth)",
    )
    parser.add_argument(
        "--noise",
        type=noise_option,
        metavar="SIGMA_P,SIGMA_V",
        help="Gaussian noise on the controller's CoM [m] and CoM velocity [m/s], seeded by "
        "the crowd",
    )
    parser.add_argument(
        "--delay",
        type=number(unit="ms", low=0.0),
        metavar="MS",
        help="age of the CoM state the controller acts on [ms] (whole IK periods)",
    )


def noise_option(text: str) -> tuple[float, float]:
    """A ``--noise SIGMA_P,SIGMA_V`` value: ``(σ position [m], σ velocity [m/s])``."""
    parts = text.split(",")
    try:
        sigmas = tuple(float(p) for p in parts)
    except ValueError:
        sigmas = ()
    if len(parts) != 2 or len(sigmas) != 2 or not all(0.0 <= s < math.inf for s in sigmas):
        raise argparse.ArgumentTypeError(
            f"{text!r} is not SIGMA_P,SIGMA_V: two standard deviations >= 0 [m, m/s]"
        )
    return sigmas[0], sigmas[1]


def _with_disturbances(args: argparse.Namespace, case: Any) -> Any:
    """The case with ``--push``, ``--random-pushes``, ``--payload`` and ``--friction``."""
    from steprot.loop.disturbances import Push, RandomPushes
    from steprot.plants.wholebody.session import model_error_from_table

    disturbances = case.disturbances
    if args.push:
        pushes = tuple(Push(at, (dvx, dvy), duration) for at, dvx, dvy, duration in args.push)
        disturbances = dataclasses.replace(disturbances, pushes=disturbances.pushes + pushes)
    if args.random_pushes is not None:
        rate = 0.1 if disturbances.random_pushes is None else disturbances.random_pushes.rate_hz
        disturbances = dataclasses.replace(
            disturbances, random_pushes=RandomPushes(args.random_pushes, rate)
        )
    error = case.model_error
    if args.payload is not None or args.friction is not None:
        table = {
            "payload_kg": args.payload if args.payload is not None else error.payload_kg,
            "payload_offset_m": list(error.payload_offset_m),
            "mass_scale": error.mass_scale,
            "friction": args.friction if args.friction is not None else error.friction or False,
        }
        try:
            error = model_error_from_table(table)
        except ConfigError as e:
            option = "--payload" if "payload" in str(e.field) else "--friction"
            raise ConfigError(f"{option}: {e}", field=e.field, value=e.value) from e
    return dataclasses.replace(
        case, disturbances=disturbances, model_error=error, sensing=_sensing(args, case.sensing)
    )


def _sensing(args: argparse.Namespace, sensing: Any) -> Any:
    """The case's ``[sensing]`` with ``--estimator``, ``--noise`` and ``--delay``."""
    from steprot.plants.wholebody.estimator import sensing_from_table

    table = sensing.to_json()
    if args.estimator is not None:
        table["estimator"] = args.estimator
    if args.noise is not None:
        table["com_noise_m"], table["com_velocity_noise_mps"] = args.noise
    if args.delay is not None:
        table["delay_ms"] = args.delay
    try:
        return sensing_from_table(table)
    except ConfigError as e:
        name = str(e.field).rsplit(".", 1)[-1]
        option = {"estimator": "--estimator", "delay_ms": "--delay"}.get(name, "--noise")
        raise ConfigError(f"{option}: {e}", field=e.field, value=e.value) from e


def _output_arguments(parser: argparse.ArgumentParser) -> None:
    """What is written or served, batches, and the exit status."""
    parser.add_argument(
        "--video", type=output_file, metavar="OUT.mp4", help="record an offscreen video"
    )
    parser.add_argument(
        "--snapshot", type=output_file, metavar="OUT.png", help="save the last video frame"
    )
    parser.add_argument(
        "--log",
        type=output_file,
        metavar="RUN.npz",
        help="save the time series (steprot view and steprot inspect read it)",
    )
    parser.add_argument(
        "--json",
        action="store_true",
        help="print one JSON object (several crowds: {runs, passed, total, summary})",
    )
    add_parallel_arguments(parser, what="the walks of several crowds")
    parser.add_argument(
        "--check",
        action="store_true",
        help="exit 1 when a check fails (fall, crossing, landed-step error, goto not reached)",
    )
    parser.add_argument(
        "--viewer",
        action="store_true",
        help="serve the walk live in the browser (viser) with controls; "
        'needs `pip install "steprot[viewer]"`',
    )
    parser.add_argument(
        "--port",
        type=integer(low=1, high=65535),
        default=8080,
        help="port of the --viewer page on 127.0.0.1 (default: 8080)",
    )


def _cases(args: argparse.Namespace) -> list[WalkTask]:
    """One walk per asked crowd, the command line's changes applied."""
    from steprot.apps.crowds import WalkTask
    from steprot.loop.script_file import load_script
    from steprot.plants.wholebody.session import case_from_scenario
    from steprot.scenario import load_scenario

    scenario = with_crowd_model(args, load_scenario(args.scenario))
    if args.seed is not None:
        scenario = dataclasses.replace(scenario, seed=args.seed)
    mpc_changes: dict[str, Any] = {}
    if args.method:
        mpc_changes["method"] = args.method
    if args.dtheta is not None:
        mpc_changes["dtheta"] = math.radians(args.dtheta)
    if args.iterations is not None:
        mpc_changes["iterations"] = args.iterations
    if mpc_changes:
        try:
            scenario = dataclasses.replace(
                scenario, mpc=dataclasses.replace(scenario.mpc, **mpc_changes)
            )
        except ConfigError as e:
            option = {"dtheta": "--dtheta", "iterations": "--iterations"}.get(e.field or "")
            raise ConfigError(f"{option or '--' + str(e.field)}: {e}", field=e.field) from e
    robot, mpc_robot = _robot(args)
    ids = _crowd_ids(args.crowd, scenario.crowd_count, scenario.name)
    script = None if args.script is None else load_script(args.script)
    cases = []
    for i in ids:
        case = case_from_scenario(scenario, crowd_id=i, robot=robot, mpc_robot=mpc_robot)
        changes: dict[str, Any] = {
            "turn": math.radians(args.turn),
            "turn_rate": math.radians(args.turn_rate) / case.mpc.step_duration,
        }
        if script is not None:
            changes["script"] = script.segments
            changes["duration"] = script.expected_duration()
        if (script is not None or case.script) and (args.speed is not None or args.turn):
            raise ConfigError(
                "--speed and --turn do not apply to a scripted walk: "
                "write the speeds and turns in the script's segments",
                field="script",
            )
        if args.duration is not None:
            changes["duration"] = args.duration
        if args.speed is not None:
            changes["speed"] = args.speed
        if args.navigation is not None:
            changes["navigation"] = _navigation(args.navigation, case.navigation, case.mpc)
        label = f"crowd {i}" if i is not None else "no crowd"
        case = _with_disturbances(args, dataclasses.replace(case, **changes))
        cases.append(WalkTask(label, i, case))
    return cases


def _navigation(name: str, table: Any, mpc: Any) -> dict[str, Any]:
    """The ``[navigation]`` table ``--navigation NAME`` asks for.

    The scenario's settings are kept when it names the same navigator.

    Raises:
        ConfigError: An unknown navigator (the valid ones are listed).
    """
    from steprot.navigation import NAVIGATORS, navigator_from_table

    if name not in NAVIGATORS:
        raise ConfigError(
            f"--navigation {name!r} is unknown; valid: {', '.join(NAVIGATORS)}",
            field="navigation",
            value=name,
        )
    chosen = dict(table) if table.get("name") == name else {"name": name}
    navigator_from_table(chosen, mpc=mpc)
    return chosen


def _crowd_ids(option: str, count: int, scenario: str) -> list[int | None]:
    """The crowds ``--crowd`` names: an index, ``all`` or ``none``.

    Raises:
        ConfigError: Neither, or an index out of the scenario's range.
    """
    if option == "all":
        return list(range(count))
    if option == "none":
        return [None]
    if not option.isdigit() or int(option) >= count:
        raise ConfigError(
            f"--crowd {option!r} is invalid: expected a stored crowd 0..{count - 1} of "
            f"{scenario}, 'all' or 'none'",
            field="crowd",
            value=option,
        )
    return [int(option)]


def _print_details(summary: dict[str, Any]) -> None:
    for key in SUMMARY_KEYS[2:]:
        value = summary[key]
        if isinstance(value, float):
            value = f"{value:.4g}"
        elif isinstance(value, list):
            value = ", ".join(f"{v:.3g}" for v in value)
        elif isinstance(value, dict):
            value = ", ".join(f"{k} {v:.1%}" for k, v in value.items()) or "none"
        print(f"  {key:28s} {value}")


def run(args: argparse.Namespace) -> int:
    """Run ``steprot walk``; returns the exit status."""
    cases = _cases(args)
    if args.viewer:
        from steprot.viewer.cli import run_live

        return run_live(args, cases[0].case)
    if len(cases) == 1:
        summaries = [_walk_one(args, cases[0])]
    else:
        summaries = _walk_many(args, cases)
    safety = cases[0].case.mpc.safety_distance
    if args.json:
        out: Any = summaries[0]
        if len(summaries) > 1:
            from steprot.apps.crowds import crowd_summary

            out = {
                "runs": summaries,
                "passed": sum(bool(s["passed"]) for s in summaries),
                "total": len(summaries),
                "summary": crowd_summary(summaries),
            }
        print(json.dumps(out, default=float))
    elif len(summaries) == 1:
        from steprot.apps.crowds import describe_walk

        print(describe_walk(summaries[0], safety_distance=safety))
        _print_details(summaries[0])
    else:
        from steprot.apps.crowds import crowd_summary, describe_batch

        for s in summaries:
            verdict = "passed" if s["passed"] else f"FAILED ({s['event'] or 'checks'})"
            print(
                f"{s['case']:>9}: {s['steps']:2d} steps, {s['distance_m']:5.2f} m, feet "
                f"{s['max_abs_yaw_deg']:3.0f}°, {s['infeasible_qps']:3d}/{s['qps']} infeasible, "
                f"{s['pedestrian_collisions']} within D, {s['standing_s']:4.1f} s standing: "
                f"{verdict}"
            )
        print(describe_batch(crowd_summary(summaries)))
    return 1 if args.check and not all(bool(s["passed"]) for s in summaries) else 0


def _walk_one(args: argparse.Namespace, task: WalkTask) -> dict[str, Any]:
    """One walk in this process, with its log and video when asked."""
    from steprot.plants.wholebody.log import WalkLog
    from steprot.plants.wholebody.result import WalkSummary
    from steprot.plants.wholebody.session import WalkRunner
    from steprot.plants.wholebody.video import VideoRecorder

    case = task.case
    runner = WalkRunner()
    log = WalkLog() if args.log else None
    video = VideoRecorder(runner.world(case).model, args.video) if args.video else None
    try:
        result = runner.run(case, observers=[o for o in (log, video) if o is not None])
    finally:
        if video is not None:
            if args.snapshot:
                video.snapshot(args.snapshot)
            video.close()
    if log is not None:
        log.save(args.log, result)
    return {"case": task.label, "crowd": task.crowd, **WalkSummary.of(result).to_json()}


def _walk_many(args: argparse.Namespace, tasks: list[WalkTask]) -> list[dict[str, Any]]:
    """Several walks on a process pool (or Dask), with a progress bar on stderr."""
    from tqdm import tqdm

    from steprot.apps.crowds import walk_all

    if args.log or args.video:
        raise ConfigError(
            "--log and --video record one walk: choose one crowd with --crowd N",
            field="crowd",
            value=args.crowd,
        )
    workers = args.workers if args.workers is not None else (os.cpu_count() or 1)
    with tqdm(total=len(tasks), unit="walk", disable=args.quiet, dynamic_ncols=True) as bar:
        return walk_all(
            tasks, workers=workers, scheduler=args.scheduler, on_result=lambda _: bar.update()
        )


if __name__ == "__main__":  # pragma: no cover
    parser = argparse.ArgumentParser(prog="steprot walk")
    add_arguments(parser)
    sys.exit(run(parser.parse_args()))
