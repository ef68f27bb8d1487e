"""Benchmark: CPU real-time factor of a 20 s scenario-A walk (crowd 17), median of 3 runs per robot.

Example::

    python scripts/bench_rtf.py [--ik-rate HZ] [--upper-body free] [--pyramidal] --repeat 5
    python scripts/bench_rtf.py --profile   # and the walk's cost in units of its mj_step calls
    python scripts/bench_rtf.py --robot talos g1 --repeat 5   # one row per robot, interleaved

Real-time factor = simulated time (settle + walk) / ``time.process_time()`` of the walk.
"""

from __future__ import annotations

import argparse
import cProfile
import dataclasses
import pstats
import statistics
import sys
import time

import mujoco

from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.result import WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.scenario import load_scenario


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark."""

    p = argparse.ArgumentParser()
    p.add_argument("--crowd", type=int, default=17)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument(
        "--ik-rate", type=float, default=None, help="IK rate [Hz] (default: the scenario's)"
    )
    p.add_argument(
        "--upper-body",
        choices=("locked", "free"),
        default=None,
        help="the IK's upper body (default: the scenario's, locked)",
    )
    p.add_argument(
        "--pyramidal",
        action="store_true",
        help="MuJoCo's default pyramidal friction cone instead of the robot's elliptic one",
    )
    p.add_argument(
        "--robot", nargs="+", default=["talos"], help="robots to time, interleaved (default: talos)"
    )
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--profile", action="store_true")
    a = p.parse_args(argv)
    runner = WalkRunner()
    cases = {name: _case(a, name) for name in a.robot}
    for case in cases.values():
        if a.pyramidal:
            model = runner.world(case).model
            model.opt.cone = mujoco.mjtCone.mjCONE_PYRAMIDAL
            model.opt.impratio = 1.0
        runner.run(dataclasses.replace(case, duration=0.8))  # compile the world, warm caches
    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        runner.run(next(iter(cases.values())))
        prof.disable()
        stats = pstats.Stats(prof)
        stats.sort_stats("tottime").print_stats(25)
        # the built-in's entry: ("~", 0, "<built-in method mujoco._functions.mj_step>")
        physics = sum(v[2] for k, v in stats.stats.items() if k[2].endswith(".mj_step>"))  # type: ignore[attr-defined]
        print(f"walk CPU time per mj_step CPU time: {stats.total_tt / physics:.2f}")  # type: ignore[attr-defined]
        return 0
    rtf: dict[str, list[float]] = {name: [] for name in cases}
    for _ in range(a.repeat):
        for name, case in cases.items():  # interleaved: the shared host's speed drifts
            c0 = time.process_time()
            result = runner.run(case)
            rtf[name].append((result.duration + 2.0) / (time.process_time() - c0))
            print(
                f"{name}: {result.outcome.value} {len(result.landings)} steps, CPU RTF "
                f"{rtf[name][-1]:.2f}, wall RTF {WalkSummary.of(result).realtime_factor:.2f}, "
                f"max step error {1e3 * result.max_step_position_error:.1f} mm"
            )
    print("| robot | median CPU RTF | runs | IK rate [Hz] | host check [µs per mj_step] |")
    print("| --- | --- | --- | --- | --- |")
    for name, case in cases.items():
        ik_rate = case.walk.tracking.ik_rate
        host = host_check_us(runner.world(case))
        median = statistics.median(rtf[name])
        print(f"| {name} | {median:.2f} | {a.repeat} | {ik_rate:g} | {host:.1f} |")
    return 0


def _case(a: argparse.Namespace, robot: str) -> WalkCase:
    """Scenario A's crowd ``a.crowd`` walked by ``robot``, with the options applied."""
    case = case_from_scenario(load_scenario("scenario_a"), crowd_id=a.crowd, robot=robot)
    case = dataclasses.replace(case, duration=a.duration)
    tracking = case.walk.tracking
    if a.ik_rate is not None:
        tracking = dataclasses.replace(tracking, ik_rate=a.ik_rate)
    if a.upper_body is not None:
        tracking = dataclasses.replace(tracking, upper_body=a.upper_body)
    return dataclasses.replace(case, walk=dataclasses.replace(case.walk, tracking=tracking))


def host_check_us(world: World, steps: int = 3000) -> float:
    """CPU time of one ``mj_step`` of the robot standing at its keyframe [µs].

    The shared host's speed varies within a day (this read 44-81 µs in one afternoon, and
    the loop's RTF moved with it); it is a partial indicator only, so compare variants by
    interleaved runs.
    """
    model, data = world.model, world.data
    world.reset()
    for _ in range(200):
        mujoco.mj_step(model, data)
    c0 = time.process_time()
    for _ in range(steps):
        mujoco.mj_step(model, data)
    return 1e6 * (time.process_time() - c0) / steps


if __name__ == "__main__":
    sys.exit(main())
