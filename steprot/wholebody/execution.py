"""What the walker executes between two MPC steps: the plan's CoM, the next swing, a stop.

When the MPC is infeasible the robot keeps executing the last feasible plan, ``offset``
samples into it (as :mod:`steprot.sim.reduced` does); when that plan has no step left it
stops on both feet (:mod:`steprot.wholebody.stand`).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steprot.geometry.constraints import Side
from steprot.mpc.model import integrate
from steprot.mpc.plan import Footstep, Plan
from steprot.mpc.settings import MPCSettings
from steprot.sim import talos
from steprot.wholebody.settings import WalkSettings
from steprot.wholebody.stand import StopTrajectory, clip_to_polygon, stand_point, support_polygon
from steprot.wholebody.swing import SwingTrajectory, outward_bow

SIDE_NAME = {Side.LEFT: "left", Side.RIGHT: "right"}


@dataclass
class Execution:
    """The plan being executed and how far into it the robot is (infeasible MPC steps)."""

    plan: Plan | None = None
    offset: int = 0

    def command(
        self, x_meas: np.ndarray, phase: int, settings: MPCSettings
    ) -> tuple[np.ndarray, np.ndarray, Footstep | None]:
        """State to integrate from, jerk for this MPC step and the footstep landing next.

        Args:
            x_meas: (2, 3) CoM state the MPC started from (used when the plan is fresh).
            phase: Samples elapsed in the current support phase.
            settings: The MPC's settings.

        Returns:
            ``(x_start (2, 3), jerk (2,), next footstep or None)``; ``None`` when the plan
            lands no further foot.
        """
        st = settings
        plan, offset = self.plan, self.offset
        if plan is None or offset >= st.horizon:  # nothing left to execute: stand
            return (x_meas if plan is None else plan.states[-1]), np.zeros(2), None
        x_start = x_meas if offset == 0 else plan.states[offset]
        boundary = offset + st.samples_per_step - phase  # horizon sample of the next switch
        if boundary > st.horizon:  # the plan ends before the next switch: no more steps
            return x_start, plan.jerk[offset], None
        index = int(plan.sample_step[boundary - 1])
        current = int(plan.sample_step[boundary - 2]) if boundary >= 2 else 0
        # index == current: the plan holds its last foot to the end of the horizon.
        nxt = plan.footsteps[index] if index > current else None
        return x_start, plan.jerk[offset], nxt


def stop_on_both_feet(
    x_start: np.ndarray,
    landed: dict[str, np.ndarray],
    support: Footstep,
    omega: float,
    settings: WalkSettings,
) -> StopTrajectory:
    """Stop on both feet from ``x_start``: capture, then rest over the last foot.

    Args:
        x_start: (2, 3) CoM state the stop starts from.
        landed: Landed sole poses ``(x, y, yaw)`` by side name.
        support: The last support foot.
        omega: Pendulum frequency ``sqrt(g/h)`` [1/s].
        settings: Whole-body settings (stop margin, capture and glide times).
    """
    ws = settings
    side, other = SIDE_NAME[support.side], SIDE_NAME[support.side.other]
    polygon = support_polygon(
        [landed[side], landed[other]],
        length=talos.SOLE.length,
        width=talos.SOLE.width,
        margin=ws.stop_margin,
    )
    xi = x_start[:, 0] + x_start[:, 1] / omega
    goal = stand_point(landed[side], landed[other], ws.start_offset)
    return StopTrajectory(
        x_start,
        clip_to_polygon(xi, polygon),
        goal,
        omega=omega,
        capture_time=ws.capture_time,
        glide_time=ws.stand_time,
        convergence=ws.stop_convergence,
    )


def swing_to(
    nxt: Footstep, landed: dict[str, np.ndarray], duration: float, settings: WalkSettings
) -> tuple[str, SwingTrajectory]:
    """The swing of the foot that lands on ``nxt``, from its landed pose: ``(side, swing)``.

    It bows outwards when the straight path would pass closer than ``swing_clearance`` to
    the stance sole.
    """
    swing_side, stance_side = SIDE_NAME[nxt.side], SIDE_NAME[nxt.side.other]
    end = np.array([*nxt.position, nxt.yaw])
    start = landed[swing_side]
    bow = outward_bow(
        start,
        end,
        landed[stance_side],
        length=talos.SOLE.length,
        width=talos.SOLE.width,
        clearance=settings.swing_clearance,
        samples=25,
    )
    return swing_side, SwingTrajectory(start, end, duration, settings.lift_height, bow)


def reference(
    x_start: np.ndarray, jerk: np.ndarray, stand: StopTrajectory | None, t_stand: float, t: float
) -> np.ndarray:
    """(2, 3) CoM reference ``t`` [s] into this MPC step: the plan's jerk, or the stop's."""
    if stand is not None:
        return stand.state(t_stand + t)
    return integrate(x_start, jerk, t)
