"""What the last seconds of a walk log looked like: infeasible MPC steps, CoM speed, steps.

Example::

    steprot walk --seed 103 --crowd 10 --log run.npz
    python scripts/fall_stretch.py run.npz [more.npz ...] [--window 3.0]

For each log (``steprot walk --log``, fields in ``steprot/wholebody/log.py``), over the last
``--window`` seconds of its MPC steps: how many had no feasible QP; the CoM velocity the MPC
started from, in the support foot's frame (along the foot: its range; across: the largest
magnitude); and every step landed then, in the frame of the step landed before it (planned
forward, sideways [m] and turn [deg]) with its landing error [mm]. docs/wholebody.md
("Through the crowds") quotes it for the falls of the seeds that chose the defaults.
"""

from __future__ import annotations

import argparse
import math
import sys
from typing import NamedTuple

import numpy as np


class Stretch(NamedTuple):
    """The last ``window`` seconds of a log."""

    end: float  # [s] last MPC step
    steps: int  # MPC steps in the window
    infeasible: int  # of them without a feasible QP
    along: tuple[float, float]  # [m/s] range of the CoM velocity along the support foot
    across: float  # [m/s] largest |CoM velocity| across it
    landed: list[tuple[float, float, float, float]]  # (forward, sideways, turn [deg], error [mm])


def fall_stretch(path: str, window: float) -> Stretch:
    """Read one walk log."""
    log = np.load(path)
    t, feasible, state, feet = (
        log["mpc_t"],
        log["mpc_feasible"],
        log["mpc_state"],
        log["mpc_footsteps"],
    )
    end = float(t[-1])
    rows = np.flatnonzero(t >= end - window)
    yaw = feet[rows, 0, 2]  # the support foot of each MPC step
    v = state[rows, :, 1]  # (n, 2) CoM velocity fed to the MPC
    along = np.cos(yaw) * v[:, 0] + np.sin(yaw) * v[:, 1]
    across = -np.sin(yaw) * v[:, 0] + np.cos(yaw) * v[:, 1]
    landed = []
    step_t, planned, measured = log["step_t"], log["step_planned"], log["step_measured"]
    for k in range(1, len(step_t)):
        if step_t[k] < end - window:
            continue
        x0, y0, yaw0 = measured[k - 1]
        dx, dy = planned[k, 0] - x0, planned[k, 1] - y0
        c, s = math.cos(yaw0), math.sin(yaw0)
        error = math.hypot(*(measured[k, :2] - planned[k, :2]))
        landed.append(
            (
                float(c * dx + s * dy),
                float(-s * dx + c * dy),
                math.degrees(float(planned[k, 2] - yaw0)),
                1e3 * error,
            )
        )
    return Stretch(
        end,
        int(rows.size),
        int(np.count_nonzero(~feasible[rows].astype(bool))),
        (float(along.min()), float(along.max())),
        float(np.abs(across).max()),
        landed,
    )


def main(argv: list[str] | None = None) -> int:
    """Print one line per log, then its landed steps."""
    p = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    p.add_argument("logs", nargs="+", help="walk logs (.npz) of steprot walk --log")
    p.add_argument("--window", type=float, default=3.0, help="seconds before the log's end")
    a = p.parse_args(argv)
    for path in a.logs:
        s = fall_stretch(path, a.window)
        print(
            f"{path}: end {s.end:.1f} s, {s.infeasible} of {s.steps} MPC steps infeasible, "
            f"CoM along the foot {s.along[0]:+.2f}..{s.along[1]:+.2f} m/s, "
            f"across up to {s.across:.2f} m/s"
        )
        for forward, sideways, turn, error in s.landed:
            print(f"  step ({forward:+.2f}, {sideways:+.2f}) m, {turn:+.0f}°: {error:.0f} mm off")
    return 0


if __name__ == "__main__":
    sys.exit(main())
