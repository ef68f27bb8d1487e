"""What a walk log says about how a walk went, above all in its last seconds.

What ``steprot inspect`` prints, from the arrays of a log (``steprot walk --log``):

- :func:`fall_stretch`: over the last ``window`` seconds of the MPC steps, how many had no
  feasible QP; the CoM velocity the MPC started from, in the support foot's frame (along the
  foot: its range; across: the largest magnitude); every step landed then, in the frame of the
  step landed before it, with its landing error; and, in logs with ``mpc_relaxation``, how far
  the window's infeasible QPs were from feasible (the sum of each one's least relaxation,
  :mod:`steprot.mpc.diagnosis`).
- :func:`tracking`: how the whole body followed its targets around that window (the CoM's
  distance to the IK's target, the stance CoP's time at the sole's edge).
- :func:`stance_slip`: how far the stance sole turned on the floor during single support.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass

import numpy as np

from steprot.geometry.rotation import wrap_angle

LIFTED = 1e-4  # [m] a sole target above the floor by more than this is a swing
SLIP_THRESHOLD_DEG = 5.0  # [deg] the stance slip whose first excess is reported


@dataclass(frozen=True)
class Stretch:
    """The last ``window`` seconds of a log."""

    end: float  # [s] last MPC step
    steps: int  # MPC steps in the window
    infeasible: int  # of them without a feasible QP
    along: tuple[float, float]  # [m/s] range of the CoM velocity along the support foot
    across: float  # [m/s] largest |CoM velocity| across it
    landed: list[tuple[float, float, float, float]]  # (forward, sideways, turn [deg], error [mm])
    # (time [s], amount [mm]) of the window's first infeasible QP's least relaxation, and the
    # largest amount [mm] in the window; None without an infeasible step or mpc_relaxation
    relaxation: tuple[float, float, float] | None = None


def fall_stretch(log: Mapping[str, np.ndarray], window: float) -> Stretch:
    """The last ``window`` [s] of a walk log's MPC steps and landed steps.

    Args:
        log: The log's arrays (:class:`~steprot.analysis.inputs.WalkLogFile`).
        window: Seconds before the last MPC step [s].

    Returns:
        The stretch; each landed step as (forward [m], sideways [m], turn [deg]) planned from
        the step landed before it, and its landing error [mm].
    """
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
    relaxation = None
    bad = rows[~feasible[rows].astype(bool)]
    if "mpc_relaxation" in log and bad.size:
        amounts = 1e3 * log["mpc_relaxation"][bad]
        relaxation = (float(t[bad[0]]), float(amounts[0]), float(amounts.max()))
    return Stretch(
        end,
        int(rows.size),
        int(np.count_nonzero(~feasible[rows].astype(bool))),
        (float(along.min()), float(along.max())),
        float(np.abs(across).max()),
        landed,
        relaxation,
    )


@dataclass(frozen=True)
class Tracking:
    """How the whole body followed its targets, around the window of :class:`Stretch`."""

    rms_before: float  # [mm] |CoM - IK target|, rms over the log before the window
    largest: float  # [mm] its largest value in the window
    first_off: float | None  # [s] first time in the window it exceeds ``off``
    feasible_then: bool | None  # whether the MPC step at that time had a feasible QP
    edge_share: float | None  # single support with the stance CoP within ``edge`` of the edge


def tracking(
    log: Mapping[str, np.ndarray], window: float, off: float = 0.02, edge: float = 0.005
) -> Tracking | None:
    """The CoM tracking and sole CoP of a walk log, around its last ``window`` [s].

    Args:
        log: The log's arrays (:class:`~steprot.analysis.inputs.WalkLogFile`).
        window: Seconds before the last MPC step [s].
        off: CoM-to-target distance whose first excess is reported [m].
        edge: CoP-to-sole-edge distance counted as at the edge [m].

    Returns:
        ``None`` for a log without ``com_ref``; ``edge_share`` is ``None`` without
        ``sole_cop`` or without single support in the window.
    """
    if "com_ref" not in log:
        return None
    t, mpc_t = log["t"], log["mpc_t"]
    gap = np.linalg.norm(log["com"][:, :2] - log["com_ref"][:, :2], axis=1)
    inside = t >= mpc_t[-1] - window
    before = gap[~inside]
    rms = float(np.sqrt(np.mean(before**2))) if before.size else math.nan
    over = np.flatnonzero(inside & (gap > off))
    first = feasible = None
    if over.size:
        first = float(t[over[0]])
        m = max(int(np.searchsorted(mpc_t, first, side="right")) - 1, 0)
        feasible = bool(log["mpc_feasible"][m])
    share = None
    if "sole_cop" in log:
        from steprot.plants.mujoco.robot import log_sole  # the real sole's size; loads MuJoCo

        lifted = log["feet_ref"][:, :, 2] > LIFTED  # (T, 2) the swing sole's target is up
        single = inside & (lifted.sum(axis=1) == 1)
        if single.any():
            stance = np.argmin(lifted[single], axis=1)
            cop = log["sole_cop"][single][np.arange(stance.size), stance]  # (n, 2)
            half = log_sole(log) / 2
            margin = np.min(half - np.abs(cop), axis=1)  # NaN (unloaded) counts as not
            share = float(np.mean(margin <= edge))
    return Tracking(1e3 * rms, 1e3 * float(gap[inside].max(initial=0.0)), first, feasible, share)


@dataclass(frozen=True)
class Slip:
    """The stance sole's turn on the floor over a log."""

    largest: float  # [deg] largest slip in single support (0 without single support)
    first: float  # [s] first time above SLIP_THRESHOLD_DEG, NaN if never
    end: float  # [s] end of the log


def stance_slip(log: Mapping[str, np.ndarray], before_end: float) -> Slip:
    """The stance sole's largest slip in single support, ``before_end`` [s] left out at the end.

    The slip is |measured yaw − target yaw| of the sole on the floor while the other is lifted;
    the last ``before_end`` seconds are left out so that a fall's own collapse is not counted.

    Args:
        log: The log's arrays (:class:`~steprot.analysis.inputs.WalkLogFile`).
        before_end: Seconds left out before the log's end [s].
    """
    t, feet, targets = log["t"], log["feet"], log["feet_ref"]
    down = targets[:, :, 2] <= LIFTED  # (T, 2): target on the floor, by side
    single = (down.sum(axis=1) == 1) & (t < t[-1] - before_end)
    stance = np.argmax(down, axis=1)  # the side on the floor where exactly one is
    rows = np.flatnonzero(single)
    slip = np.degrees(
        np.abs(wrap_angle(feet[rows, stance[rows], 3] - targets[rows, stance[rows], 3]))
    )
    over = rows[slip > SLIP_THRESHOLD_DEG]
    first = float(t[over[0]]) if over.size else math.nan
    return Slip(float(slip.max()) if slip.size else 0.0, first, float(t[-1]))
