"""The MPC alone told a wrong state: a robot's walk MPC on the reduced model, noisy and late.

Walks the robot's whole-body walk MPC (scenario A's, no crowd) straight at ``--speed`` for
``--duration`` seconds on the reduced model, the MPC given the state as
:class:`~steprot.plants.reduced.ComSensing` makes it, ``--streams`` noise streams per case,
and prints how many walks stay within their constraints: every executed CoP in the robot's
real sole (``--sole real``, as the push table's reduced model checks) or in the MPC's own
effective sole (``--sole mpc``, as the paper's campaigns check), the CoM in its box.

Example::

    python scripts/reduced_sensing.py                      # Talos, the cases of docs/sensing.md
    python scripts/reduced_sensing.py --sole mpc --streams 3
"""

from __future__ import annotations

import argparse
import sys

from steprot.campaign.pushes import on_real_sole
from steprot.loop import Case, Outcome, run
from steprot.mpc.controller import WalkingMPC
from steprot.plants.reduced import ComSensing, ReducedPlant
from steprot.plants.wholebody.session import case_from_scenario
from steprot.scenario import load_scenario

CASES: tuple[tuple[float, float, float], ...] = (
    (0.0, 0.0, 10.0),
    (0.0, 0.0, 20.0),
    (0.0, 0.0, 50.0),
    (0.005, 0.02, 0.0),
    (0.005, 0.02, 10.0),
    (0.01, 0.05, 0.0),
)
"""(com_noise_m, com_velocity_noise_mps, delay_ms) of each row."""


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--robot", default="talos", help="robot folder (default: talos)")
    parser.add_argument("--speed", type=float, default=0.5, help="walking speed [m/s]")
    parser.add_argument("--duration", type=float, default=20.0, help="walk length [s]")
    parser.add_argument("--streams", type=int, default=10, help="noise streams per case")
    parser.add_argument("--sole", choices=("real", "mpc"), default="real")
    args = parser.parse_args(argv)
    scenario = load_scenario("scenario_a")
    settings = case_from_scenario(scenario, crowd_id=None, robot=args.robot).walking_mpc
    checked = on_real_sole(settings, args.robot) if args.sole == "real" else settings
    mpc = WalkingMPC(settings)  # one controller, reset by each run
    print(
        f"{args.robot}'s walk MPC, reduced model, {args.speed:g} m/s for {args.duration:g} s, "
        f"CoP checked against the {args.sole} sole"
    )
    print("| CoM noise [m] | velocity noise [m/s] | delay [ms] | walks within | first failure |")
    print("| --- | --- | --- | --- | --- |")
    for noise, velocity_noise, delay in CASES:
        sensing = ComSensing(noise, velocity_noise, delay)
        passed, first = 0, ""
        for stream in range(args.streams):
            plant = ReducedPlant(checked, sensing=sensing, noise_stream=(stream,))
            case = Case(settings, args.duration, (args.speed, 0.0), stop_on_event=True)
            result = run(case, plant, mpc=mpc)
            if result.outcome is Outcome.COMPLETED:
                passed += 1
            elif not first:
                first = result.event
        print(f"| {noise:g} | {velocity_noise:g} | {delay:g} | {passed}/{args.streams} | {first} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
