"""Talos in MuJoCo walking a reference of your own: forward, then curving to the left.

Any :class:`steprot.loop.Reference` works: it is asked once per MPC step for the velocity.

    python examples/03_talos_custom_reference.py [DURATION_S]
"""

from __future__ import annotations

import math
import os
import sys

import numpy as np

os.environ.setdefault("MUJOCO_GL", "egl")  # headless rendering, should anything render

from steprot.loop import Reference  # noqa: E402
from steprot.plants.wholebody.profile import walk_mpc  # noqa: E402
from steprot.plants.wholebody.result import WalkSummary  # noqa: E402
from steprot.plants.wholebody.session import WalkCase, WalkRunner  # noqa: E402
from steprot.plants.wholebody.settings import WalkSettings  # noqa: E402


class Curve(Reference):
    """0.3 m/s forward; after 1.6 s the heading turns left at 10°/s."""

    def velocity(self, time_s: float, p_world_com: np.ndarray, heading: float) -> np.ndarray:
        heading = math.radians(10.0) * max(0.0, time_s - 1.6)
        return 0.3 * np.array([math.cos(heading), math.sin(heading)])


def main(duration: float) -> None:
    case = WalkCase(mpc=walk_mpc(), walk=WalkSettings(), duration=duration)
    result = WalkRunner().run(case, reference=Curve())
    turned = math.degrees(result.landings[-1].landed_pose[2]) if result.landings else 0.0
    print(
        f"{result.outcome.value}: {len(result.landings)} steps, {result.distance_m:.2f} m, "
        f"feet turned {turned:.1f}°, worst landing {1e3 * result.max_step_position_error:.1f} mm "
        f"/ {math.degrees(result.max_step_yaw_error):.2f}°; checks "
        f"{'passed' if WalkSummary.of(result).passed else 'FAILED'}"
    )


if __name__ == "__main__":
    main(float(sys.argv[1]) if len(sys.argv) > 1 else 6.4)
