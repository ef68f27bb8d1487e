"""Probe: scenario-A crowd walks of Talos with robot / MPC / walk overrides (issue 4 tuning).

Example::

    python scripts/probe_crowds.py --speed 0.5 --crowds 0-24 --jobs 2 \
        --robot '{"step_width": 0.3}' --mpc '{"step_lock": 2}'

Prints one line per crowd and a pass count; ``--json`` writes every summary.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path
from typing import Any


def _ids(text: str) -> list[int]:
    out: list[int] = []
    for part in text.split(","):
        if "-" in part:
            a, b = part.split("-")
            out += list(range(int(a), int(b) + 1))
        elif part == "none":
            out.append(-1)
        else:
            out.append(int(part))
    return out


def _one(job: tuple[int, dict[str, Any]]) -> dict[str, Any]:
    from steprot.scenario import load_scenario
    from steprot.wholebody.session import WalkRunner, case_from_scenario

    crowd_id, opts = job
    scenario = load_scenario("scenario_a")
    case = case_from_scenario(scenario, crowd_id=None if crowd_id < 0 else crowd_id)
    mpc = dataclasses.replace(
        case.mpc, robot=dataclasses.replace(case.mpc.robot, **opts["robot"]), **opts["mpc"]
    )
    walk = dataclasses.replace(case.walk, **opts["walk"])
    case = dataclasses.replace(
        case,
        mpc=mpc,
        walk=walk,
        speed=opts["speed"],
        duration=opts["duration"],
        turn=math.radians(opts["turn"]),
        turn_rate=math.radians(opts["turn_rate"]) / 0.8,
    )
    c0 = time.process_time()
    result = WalkRunner().run(case)
    summary = {"crowd": crowd_id, **result.summary(), "cpu_s": time.process_time() - c0}
    return summary


def main(argv: list[str] | None = None) -> int:
    """Run the probe."""
    p = argparse.ArgumentParser()
    p.add_argument("--speed", type=float, default=0.5)
    p.add_argument("--duration", type=float, default=20.0)
    p.add_argument("--crowds", default="0-24")
    p.add_argument("--turn", type=float, default=0.0)
    p.add_argument("--turn-rate", type=float, default=15.0)
    p.add_argument("--robot", default="{}")
    p.add_argument("--mpc", default="{}")
    p.add_argument("--walk", default="{}")
    p.add_argument("--jobs", type=int, default=2)
    p.add_argument("--json", type=Path)
    a = p.parse_args(argv)
    opts = {
        "robot": json.loads(a.robot),
        "mpc": json.loads(a.mpc),
        "walk": json.loads(a.walk),
        "speed": a.speed,
        "duration": a.duration,
        "turn": a.turn,
        "turn_rate": a.turn_rate,
    }
    jobs = [(i, opts) for i in _ids(a.crowds)]
    with ProcessPoolExecutor(a.jobs) as pool:
        results = list(pool.map(_one, jobs))
    passed = 0
    for s in results:
        passed += bool(s["passed"])
        print(
            f"crowd {s['crowd']:2d} {'PASS' if s['passed'] else 'fail'} {s['outcome']:9s} "
            f"t={s['duration']:5.1f} steps={s['steps']:2d} cross={s['foot_crossings']} "
            f"pos={1e3 * s['max_step_position_error_m']:6.1f}mm "
            f"yaw={s['max_step_yaw_error_deg']:5.2f}deg inf={s['infeasible_qps']:3d} "
            f"ped={s['pedestrian_collisions']} marg={s['joint_margin_deg']:6.1f} "
            f"{s['tightest_joint']} rtf={s['realtime_factor']:.1f} {s['event']}"
        )
    print(f"passed {passed} of {len(results)}  opts={json.dumps(opts)}")
    if a.json:
        a.json.write_text(json.dumps(results, default=float))
    return 0


if __name__ == "__main__":
    sys.exit(main())
