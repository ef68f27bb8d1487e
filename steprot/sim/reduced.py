"""Closed-loop simulation of the reduced model: the MPC every τ, its first jerk executed exactly.

This is the paper's test bed (§V). Each tick the MPC is solved from the true state; the first
jerk of the plan is integrated exactly; at a step boundary the first free footstep of the
plan that is being executed becomes the support foot. When a QP is infeasible the robot keeps
executing the last feasible plan (its capturable end stops the robot) until a QP is feasible
again; once that plan is used up the robot stands on its last foot with the CoP held on its
capture point ``ξ``, where the CoM converges exactly as the linear inverted pendulum says:
``c(t) = ξ + (c₀ - ξ) e^{-ωt}`` (no jump of the CoM).

Every executed sample is checked against the *true* nonlinear constraints with the yaw the
robot actually stepped with: CoP in the rotated support foot (6), CoM in its rotated box
(10), and, at each landing, the leg-crossing half-plane (2). A violation by more than
``violation_tolerance`` ends the run as a non-previewed **failure**; the CoM coming closer
than ``D - violation_tolerance`` to any pedestrian (in view or not) ends it as a
**collision**. The tolerance keeps solver round-off (~1e-12 m: a pedestrian half-plane
that is active puts the CoM at ``D - 1e-16``) from counting as an event.

Coming to rest over the capture point the robot stands still on its last foot: the
kinematic box (10) bounds the CoM of a *walking* robot relative to its support foot and is
not imposed past the horizon by the paper's terminal constraint (16), so the capture point
may lie up to ``ŵ/2`` on the outer side of the foot centre where (10) wants ``[0, W]``. A
resting sample is therefore checked against (15) -- the CoP, held on the capture point, in
the real rotated foot -- instead of (6) and (10).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import numpy as np
import numpy.typing as npt

from steprot.geometry.constraints import (
    Side,
    com_box_margin,
    leg_crossing_margin,
    rectangle_margin,
)
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.model import capture_point, cop, integrate
from steprot.mpc.plan import Footstep, Plan, QPStatus
from steprot.mpc.settings import MPCSettings
from steprot.sim.run import Crowd, ExecutedStep, Outcome, ReducedRun

VIOLATION_TOLERANCE = 1e-6
"""Default tolerance [m]: a true constraint violated by more than this is a failure, a CoM
closer than ``D`` minus this to a pedestrian is a collision (solver round-off is ~1e-12)."""

Reference = Callable[[float], npt.ArrayLike]

__all__ = ["Crowd", "ExecutedStep", "Outcome", "ReducedRun", "VIOLATION_TOLERANCE", "simulate"]


@dataclass
class _Fallback:
    plan: Plan | None = None
    offset: int = 0
    resting: bool = field(default=False)
    capture: np.ndarray = field(default_factory=lambda: np.zeros(2))


def simulate(
    mpc: WalkingMPC,
    *,
    duration: float = 20.0,
    reference_velocity: npt.ArrayLike | Reference = (0.5, 0.0),
    crowd: Crowd | None = None,
    initial_com: npt.ArrayLike = (0.0, 0.0),
    initial_support: Footstep | None = None,
    stop_on_event: bool = True,
    violation_tolerance: float = VIOLATION_TOLERANCE,
) -> ReducedRun:
    """Run the MPC in closed loop on the reduced model.

    Args:
        mpc: The controller (reset before the run).
        duration: Simulated time [s].
        reference_velocity: ``ċ_ref`` [m/s], a constant (2,) or a function of time.
        crowd: Pedestrians, or ``None``.
        initial_com: CoM position at rest at t = 0 [m].
        initial_support: Support foot at t = 0; defaults to a right foot with yaw 0 under
            the CoM (the robot starts at rest, balanced on it).
        stop_on_event: End the run at the first failure or collision.
        violation_tolerance: Violation of a true constraint, or intrusion into a
            pedestrian's safety distance, tolerated as round-off [m].

    Returns:
        The :class:`ReducedRun`.
    """
    st = mpc.settings
    r = st.robot
    tau, s_per = st.sampling_time, st.samples_per_step
    mpc.reset()
    ref_fn: Reference
    if callable(reference_velocity):
        ref_fn = reference_velocity
    else:
        const = np.asarray(reference_velocity, dtype=float)

        def ref_fn(_t: float) -> np.ndarray:
            return const

    x = np.zeros((2, 3))
    x[:, 0] = np.asarray(initial_com, dtype=float)
    support = initial_support or Footstep(x[:, 0].copy(), 0.0, Side.RIGHT, (0.0, 0.0))
    steps = [
        ExecutedStep(
            np.asarray(support.position, float), float(support.yaw), Side(support.side), 0.0
        )
    ]
    phase = 0
    n_ticks = int(round(duration / tau))
    k_ped = 0 if crowd is None else crowd.velocities.shape[0]
    # Every sample's pedestrian positions at once (T + 1, K, 2): no allocation per tick.
    sample_times = np.round(tau * np.arange(n_ticks + 1), 9)
    if crowd is None:
        ped_track = np.zeros((n_ticks + 1, 0, 2))
        ped_velocities = None
    else:
        ped_velocities = np.asarray(crowd.velocities, dtype=float)
        ped_track = np.asarray(crowd.positions(0.0), dtype=float)[None] + (
            sample_times[:, None, None] * ped_velocities[None]
        )
    times = [0.0]
    states = [x.copy()]
    cops = [cop(x, r.com_height, r.gravity)]
    support_idx = [0]
    n_qps = n_inf = 0
    iter_times: list[float] = []
    plan_viol: list[float] = []
    max_viol = 0.0
    min_dist = math.inf
    outcome, event = Outcome.COMPLETED, ""
    fallback = _Fallback()

    for k in range(n_ticks):
        # Rounded so that times are exact decimals in every table (no 3.9000000000000004).
        t = round(k * tau, 9)
        plan = mpc.step(
            x,
            support,
            phase,
            np.asarray(ref_fn(t), dtype=float),
            pedestrian_positions=ped_track[k],
            pedestrian_velocities=ped_velocities,
            time_s=t,
        )
        n_qps += len(plan.iterates)
        n_inf += sum(rep.status is not QPStatus.OPTIMAL for rep in plan.iterates)
        iter_times.extend(rep.build_time + rep.solve_time for rep in plan.iterates)
        plan_viol.append(plan.max_violation if plan.feasible else math.nan)
        if plan.feasible:
            fallback = _Fallback(plan, 0)
        else:
            fallback.offset += 1
        # The jerk to execute and the footstep that takes over at a boundary.
        active = fallback.plan
        if active is not None and fallback.offset < st.horizon:
            jerk = active.jerk[fallback.offset]
            x = integrate(x, jerk, tau)
            # A new foot lands only where the plan's footstep index increases: past its last
            # free step a plan holds that foot to the end of the horizon (no new landing).
            next_foot_index = active.sample_step[fallback.offset]
            prev_index = active.sample_step[fallback.offset - 1] if fallback.offset else 0
            nxt = active.footsteps[next_foot_index] if next_foot_index > prev_index else None
        else:
            # The fallback plan is used up: coming to rest over its capture point, which
            # stays put with the CoP held on it (see module doc).
            if active is not None:
                if not fallback.resting:
                    fallback.capture = capture_point(x, r.com_height, r.gravity)
                    fallback.resting = True
                x = _come_to_rest(x, fallback.capture, r.omega, tau)
            nxt = None
        phase += 1
        landed = False
        if phase == s_per:
            phase = 0
            if nxt is not None:  # (resting, the robot stays on its foot)
                support = Footstep(nxt.position.copy(), nxt.yaw, nxt.side, (nxt.yaw, nxt.yaw), 0)
                steps.append(
                    ExecutedStep(support.position, support.yaw, support.side, (k + 1) * tau)
                )
                landed = True
        t1 = round((k + 1) * tau, 9)
        p = cop(x, r.com_height, r.gravity)
        times.append(t1)
        states.append(x.copy())
        cops.append(p)
        support_idx.append(len(steps) - 1)

        viol, what = _true_violation(st, x, p, steps, landed=landed, resting=fallback.resting)
        max_viol = max(max_viol, viol)
        if k_ped:
            d = ped_track[k + 1] - x[:, 0]
            dist = math.sqrt(float(np.min(d[:, 0] * d[:, 0] + d[:, 1] * d[:, 1])))
            min_dist = min(min_dist, dist)
        if outcome is Outcome.COMPLETED:
            if viol > violation_tolerance:
                outcome, event = Outcome.FAILURE, f"t={t1:.1f} s: {what} violated by {viol:.3g} m"
            elif k_ped and dist < st.safety_distance - violation_tolerance:
                outcome, event = (
                    Outcome.COLLISION,
                    f"t={t1:.1f} s: CoM {dist:.3f} m from a pedestrian",
                )
        if outcome is not Outcome.COMPLETED and stop_on_event:
            break

    return ReducedRun(
        outcome=outcome,
        end_time=times[-1],
        times=np.array(times),
        states=np.array(states),
        cop=np.array(cops),
        support=np.array(support_idx),
        steps=tuple(steps),
        pedestrians=ped_track[: len(times)].copy(),
        n_qps=n_qps,
        n_infeasible=n_inf,
        max_violation=max_viol,
        min_pedestrian_distance=min_dist,
        iteration_times=np.array(iter_times),
        plan_violations=np.array(plan_viol),
        event=event,
        fallback_at_end=fallback.plan is not None and (fallback.offset > 0 or fallback.resting),
    )


def _come_to_rest(x: np.ndarray, capture: np.ndarray, omega: float, tau: float) -> np.ndarray:
    """State ``τ`` later with the CoP held on the capture point (LIPM, exact).

    Args:
        x: (2, 3) CoM state whose capture point is ``capture``.
        capture: (2,) capture point ``ξ`` [m].
        omega: ``sqrt(g/h)`` [1/s].
        tau: Time step [s].

    Returns:
        (2, 3) state with ``c = ξ + (c₀ - ξ) e^{-ωτ}``, ``ċ = ω (ξ - c)``, ``c̈ = ω² (c - ξ)``.
    """
    offset = (x[:, 0] - capture) * math.exp(-omega * tau)
    out = np.empty((2, 3))
    out[:, 0] = capture + offset
    out[:, 1] = -omega * offset
    out[:, 2] = omega * omega * offset
    return out


def _true_violation(
    settings: MPCSettings,
    x: np.ndarray,
    p: np.ndarray,
    steps: list[ExecutedStep],
    *,
    landed: bool,
    resting: bool = False,
) -> tuple[float, str]:
    """Largest violation of (6), (10) and, at a landing, (2), by an executed sample [m].

    A resting sample (the CoP held on the capture point) is checked against (15) instead.
    """
    r = settings.robot
    foot = steps[-1]
    if resting:
        margin = rectangle_margin(p, foot.position, foot.yaw, r.foot_length, r.foot_width)
        return max(0.0, -float(margin)), "capture point in the last foot (15)"
    checks = {
        "CoP in the support foot (6)": -float(
            rectangle_margin(p, foot.position, foot.yaw, r.foot_length, r.foot_width)
        ),
        "CoM in the kinematic box (10)": -float(
            com_box_margin(
                x[:, 0], foot.position, foot.yaw, int(foot.side), r.stride_length, r.stride_width
            )
        ),
    }
    if landed:
        prev = steps[-2]
        checks["leg crossing (2)"] = -float(
            leg_crossing_margin(
                foot.position, prev.position, prev.yaw, int(prev.side), r.separation
            )
        )
    what = max(checks, key=lambda name: checks[name])
    return max(0.0, checks[what]), what
