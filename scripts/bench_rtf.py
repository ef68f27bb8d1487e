"""Benchmark: CPU real-time factor of a 20 s scenario-A walk (crowd 17), median of 3 runs.

Example::

    python scripts/bench_rtf.py [--ik-rate HZ] --repeat 5 [--profile]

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


def main(argv: list[str] | None = None) -> int:
    """Run the benchmark."""
    from steprot.scenario import load_scenario
    from steprot.wholebody.session import WalkRunner, case_from_scenario

    p = argparse.ArgumentParser()
    p.add_argument("--crowd", type=int, default=17)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument(
        "--ik-rate", type=float, default=None, help="IK rate [Hz] (default: the scenario's)"
    )
    p.add_argument("--repeat", type=int, default=3)
    p.add_argument("--profile", action="store_true")
    a = p.parse_args(argv)
    case = case_from_scenario(load_scenario("scenario_a"), crowd_id=a.crowd)
    case = dataclasses.replace(case, duration=a.duration)
    if a.ik_rate is not None:
        tracking = dataclasses.replace(case.walk.tracking, ik_rate=a.ik_rate)
        case = dataclasses.replace(case, walk=dataclasses.replace(case.walk, tracking=tracking))
    runner = WalkRunner()
    runner.run(dataclasses.replace(case, duration=0.8))  # compile the world, warm the caches
    if a.profile:
        prof = cProfile.Profile()
        prof.enable()
        runner.run(case)
        prof.disable()
        pstats.Stats(prof).sort_stats("tottime").print_stats(25)
        return 0
    rtf = []
    for _ in range(a.repeat):
        c0 = time.process_time()
        result = runner.run(case)
        rtf.append((result.duration + 2.0) / (time.process_time() - c0))
        print(
            f"{result.outcome.value} {len(result.steps)} steps, CPU RTF {rtf[-1]:.2f}, "
            f"wall RTF {result.realtime_factor:.2f}, "
            f"max step error {1e3 * result.max_step_position_error:.1f} mm"
        )
    ik_rate = case.walk.tracking.ik_rate
    print(f"median CPU RTF {statistics.median(rtf):.2f} at {ik_rate:g} Hz IK")
    return 0


if __name__ == "__main__":
    sys.exit(main())
