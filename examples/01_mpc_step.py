"""One MPC step: the plan from rest on the right foot, with a pedestrian ahead.

python examples/01_mpc_step.py
"""

from __future__ import annotations

import math

import numpy as np

from steprot.geometry import Side
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.plan import Footstep
from steprot.mpc.settings import MPCSettings


def main() -> None:
    mpc = WalkingMPC(MPCSettings(method="safe", dtheta=math.radians(30), iterations=1))
    state = np.zeros((2, 3))  # per axis: CoM position, velocity, acceleration
    state[1, 0] = 0.05  # 5 cm inside the right foot, towards the left one
    support = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    plan = mpc.step(
        state,
        support,
        phase=0,
        reference_velocity=(0.5, 0.0),
        pedestrian_positions=[[2.0, 0.2]],
        pedestrian_velocities=[[-0.5, 0.0]],
    )
    report = plan.iterates[-1]
    ms = 1e3 * (report.build_time + report.solve_time)
    print(
        f"QP {report.status.value}: {mpc.settings.n_variables} variables, "
        f"{report.n_constraints} constraints, {ms:.2f} ms"
    )
    for foot in plan.footsteps:
        lo, hi = (math.degrees(a) for a in foot.interval)
        print(
            f"  {foot.side.label:5s} foot at ({foot.position[0]:+.3f}, {foot.position[1]:+.3f}) m, "
            f"yaw {math.degrees(foot.yaw):+5.1f}° in [{lo:+.1f}, {hi:+.1f}]°, "
            f"from sample {foot.start_sample}"
        )
    print(
        f"  CoM after 1.8 s: ({plan.com[-1, 0]:.3f}, {plan.com[-1, 1]:.3f}) m; "
        f"largest true-constraint violation {plan.max_violation:.1e} m"
    )


if __name__ == "__main__":
    main()
