"""The reduced model as a plant: the MPC's first jerk integrated exactly, every τ.

This is the paper's test bed (§V), run by the shared loop (:func:`steprot.loop.run`):
each period the MPC is solved from the true state and the executed plan's jerk is
integrated exactly; at a step boundary the plan's next footstep becomes the support foot.
When the executed plan is used up (the QPs stayed infeasible for a whole horizon), or the
reference asks it to stand (a script's ``stand``) and its capture point is in its support
foot, the robot stands on its last foot with the CoP held on its capture point ``ξ``, where the CoM
converges exactly as the linear inverted pendulum says: ``c(t) = ξ + (c₀ - ξ) e^{-ωt}``
(no jump of the CoM).

Every executed sample is checked against the *true* nonlinear constraints with the yaw the
robot actually stepped with: CoP in the rotated support foot (6), CoM in its rotated box
(10), and, at each landing, the leg-crossing half-plane (2). A violation by more than
``violation_tolerance`` is a non-previewed **failure**; the CoM coming closer than
``D - violation_tolerance`` to any pedestrian (in view or not) is a **collision**. The
tolerance keeps solver round-off (~1e-12 m: a pedestrian half-plane that is active puts the
CoM at ``D - 1e-16``) from counting as an event.

Coming to rest over the capture point the robot stands still on its last foot: the
kinematic box (10) bounds the CoM of a *walking* robot relative to its support foot and is
not imposed past the horizon by the paper's terminal constraint (16), so the capture point
may lie up to ``ŵ/2`` on the outer side of the foot centre where (10) wants ``[0, W]``. A
resting sample is therefore checked against (15) -- the CoP, held on the capture point, in
the real rotated foot -- instead of (6) and (10).

Pushes (``pushes=``, :class:`~steprot.loop.disturbances.Push`) are jumps of the CoM velocity
by ``Δv`` at their start time, the duration neglected (the MPC's own robustness, apart from
the whole body's); a robot resting over its capture point then rests over the new one. With
``push_forces=True`` a push is instead what the whole body feels: a constant external
acceleration ``Δv / duration_s`` of the CoM over ``[at_s, at_s + duration_s)``, integrated
exactly (the ground's reaction, and so the CoP, is the plan's; the push only adds to the
CoM's velocity and position), so that an MPC step during the push sees part of it.

What the MPC is told (``sensing=``, :class:`ComSensing`) may be worse than the truth, as
the whole body's ``[sensing]`` makes it: the state ``delay_ms`` old (exactly: the period
is integrated in pieces at that age), its CoM position and velocity with Gaussian noise
drawn afresh at each MPC step from a seeded stream; the acceleration is the executed plan's
own, which the controller commanded. The plant still executes and checks the true state.
"""

from __future__ import annotations

import itertools
import math
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import numpy.typing as npt

from steprot.config import check, setting
from steprot.crowd import Pedestrians, SteppedCrowd
from steprot.geometry.constraints import (
    Side,
    com_box_margin,
    leg_crossing_margin,
    rectangle_margin,
)
from steprot.geometry.footprints import landing_overlaps
from steprot.loop import Advance, Case, Command, Event, LoopResult, Reference, run
from steprot.loop.disturbances import Push
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.model import capture_point, cop, integrate
from steprot.mpc.plan import Footstep
from steprot.mpc.settings import MPCSettings
from steprot.navigation import Navigator
from steprot.plants.reduced.run import ReducedExtras, ReducedRun

VIOLATION_TOLERANCE = 1e-6
"""Default tolerance [m]: a true constraint violated by more than this is a failure, a CoM
closer than ``D`` minus this to a pedestrian is a collision (solver round-off is ~1e-12)."""

__all__ = ["VIOLATION_TOLERANCE", "ComSensing", "ReducedPlant", "simulate"]

_NOISE_TAG = 5301
"""Appended to ``noise_stream``: the sensing noise's own stream, not the crowd's."""

_REST_PIECE = 0.005
"""[s] longest step of a robot resting over its capture point while a push acts on it."""


@dataclass(frozen=True)
class ComSensing:
    """What the reduced model's MPC is told of its state (module docstring).

    Attributes:
        com_noise_m: Standard deviation of the noise on each CoM coordinate [m].
        com_velocity_noise_mps: Standard deviation of the noise on each CoM velocity [m/s].
        delay_ms: Age of the state the MPC is given [ms].
    """

    com_noise_m: float = setting(0.0, unit="m", low=0.0)
    com_velocity_noise_mps: float = setting(0.0, unit="m/s", low=0.0)
    delay_ms: float = setting(0.0, unit="ms", low=0.0)

    def __post_init__(self) -> None:
        check(self)

    @property
    def exact(self) -> bool:
        """Whether the MPC is told the true state now."""
        return not (self.com_noise_m or self.com_velocity_noise_mps or self.delay_ms)


class ReducedPlant:
    """The CoM triple integrator (per axis), the executed plan integrated exactly.

    It records every executed sample (time, state, CoP, support foot, resting, fallback):
    :meth:`extras` gives them as :class:`~steprot.plants.reduced.run.ReducedExtras`.

    Args:
        settings: The MPC's settings (robot, τ).
        initial_com: CoM position at rest at t = 0 [m].
        initial_support: Support foot at t = 0; defaults to a right foot with yaw 0 under
            the CoM (the robot starts at rest, balanced on it).
        violation_tolerance: Violation of a true constraint tolerated as round-off [m].
        crowd: Pedestrians whose positions are recorded beside the samples (the MPC sees
            the crowd through the loop, not through the plant), or ``None``.
        pushes: CoM velocity jumps (module docstring); none by default.
        push_forces: Each push a constant force over its duration instead of a jump
            (module docstring).
        sensing: What the MPC is told (:class:`ComSensing`); ``None``: the true state.
        noise_stream: Entropy of the sensing noise's stream (e.g. the crowd's seed and
            index), so that a rerun draws the same noise.
    """

    def __init__(
        self,
        settings: MPCSettings,
        *,
        initial_com: npt.ArrayLike = (0.0, 0.0),
        initial_support: Footstep | None = None,
        violation_tolerance: float = VIOLATION_TOLERANCE,
        crowd: Pedestrians | None = None,
        pushes: Sequence[Push] = (),
        push_forces: bool = False,
        sensing: ComSensing | None = None,
        noise_stream: Sequence[int] = (0,),
    ):
        self.settings, self.crowd = settings, crowd
        self.pushes = tuple(sorted(pushes, key=lambda p: p.at_s))
        self.push_forces = push_forces
        self.sensing = None if sensing is None or sensing.exact else sensing
        self.noise_stream = tuple(int(k) for k in noise_stream)
        self.initial_com = np.asarray(initial_com, dtype=float)
        self.initial_support = initial_support
        self.violation_tolerance = violation_tolerance

    def start(self) -> Footstep:
        """At rest over the initial support; the trajectory record starts."""
        self.x = np.zeros((2, 3))
        self.x[:, 0] = self.initial_com
        support = self.initial_support or Footstep(self.x[:, 0].copy(), 0.0, Side.RIGHT, (0.0, 0.0))
        yaw = float(support.yaw)
        self.steps = [
            Footstep(np.asarray(support.position, float), yaw, Side(support.side), (yaw, yaw))
        ]
        self.resting = False
        self.capture = np.zeros(2)
        robot = self.settings.robot
        self.cop = cop(self.x, robot.com_height, robot.gravity)
        self.max_violation = 0.0
        self._record = _Record()
        self._record.add(0.0, self, offset=0, fallback=False)
        self._sensed: deque[np.ndarray] = deque()
        self._rng = np.random.default_rng([*self.noise_stream, _NOISE_TAG])
        if self.sensing is not None:
            tau = self.settings.sampling_time
            delay = 1e-3 * self.sensing.delay_ms
            periods = int(math.floor(delay / tau + 1e-9))  # whole periods of the delay
            self._age = delay - periods * tau  # and the rest, within a period
            # Before the walk's start the robot stood at rest as it starts.
            self._sensed = deque([self.x.copy()] * (periods + 1), maxlen=periods + 1)
        return support

    def observe(self) -> np.ndarray:
        """The (2, 3) state the MPC is told: the true one, or as ``sensing`` makes it."""
        if self.sensing is None:
            return self.x
        x = self._sensed[0].copy()
        noise = self._rng.standard_normal((2, 2))
        x[:, 0] += self.sensing.com_noise_m * noise[:, 0]
        x[:, 1] += self.sensing.com_velocity_noise_mps * noise[:, 1]
        return x

    def com(self) -> np.ndarray:
        """(2,) the CoM [m]."""
        return self.x[:, 0]

    def advance(self, command: Command, start: float, end: float) -> Advance:
        """Integrate the command's jerk over τ (or rest), land at a boundary, check (6)/(10)/(2)."""
        st = self.settings
        r = st.robot
        if command.fresh and not command.stop:
            self.resting = False
        if command.stop and not self.resting and command.plan is not None:
            # Asked to stand: the MPC, given no velocity, slows down; the robot comes to rest
            # as soon as it can do so on its support foot (the capture point in it, (15)).
            xi = capture_point(self.x, r.com_height, r.gravity)
            foot = self.steps[-1]
            if rectangle_margin(xi, foot.position, foot.yaw, r.foot_length, r.foot_width) >= 0:
                self.capture, self.resting = xi, True
        if not self.resting and command.exhausted and command.plan is not None:
            # used up: rest over the capture point (module doc)
            self.capture = capture_point(self.x, r.com_height, r.gravity)
            self.resting = True
        moving = self.resting or not command.exhausted
        self._integrate(command, start, moving)
        t1 = end
        landed = None
        nxt = command.next_step
        if command.at_boundary and nxt is not None and not self.resting:
            landed = Footstep(nxt.position.copy(), nxt.yaw, nxt.side, (nxt.yaw, nxt.yaw), 0)
            self.steps.append(landed)
        self.cop = p = cop(self.x, r.com_height, r.gravity)
        viol, what = _true_violation(
            st, self.x, p, self.steps, landed=landed is not None, resting=self.resting
        )
        self.max_violation = max(self.max_violation, viol)
        event = None
        if viol > self.violation_tolerance:
            event = Event("failure", t1, f"t={t1:.1f} s: {what} violated by {viol:.3g} m")
        fallback = command.plan is None or command.offset > 0
        self._record.add(end, self, offset=command.offset, fallback=fallback)
        return Advance(landed=landed, event=event)

    def _integrate(self, command: Command, start: float, moving: bool) -> None:
        """The period from ``start``: the command's jerk (or the rest) and the pushes.

        In pieces between the pushes' jumps (``push_forces`` off) or their forces' starts
        and ends, and the instant the sensed state is as old as ``sensing`` says: the jerk
        integrated exactly over a piece, a force adding ``a s²/2`` and ``a s`` (the two
        superpose); resting over its capture point (which a push moves), in pieces of at
        most :data:`_REST_PIECE` while a force acts. Without a push or sensing, one piece of
        exactly τ (the paper's runs unchanged).
        """
        r, tau = self.settings.robot, self.settings.sampling_time
        jumps: list[tuple[float, Push]] = []
        inside: set[float] = set()
        for push in self.pushes:
            offset = push.at_s - start
            if not self.push_forces:
                if -1e-9 <= offset < tau - 1e-9:
                    jumps.append((max(0.0, offset), push))
                    if offset > 1e-9:
                        inside.add(offset)
                continue
            for t in (offset, offset + push.duration_s):
                if 1e-9 < t < tau - 1e-9:
                    inside.add(t)
        snapshot = None
        if self.sensing is not None:
            snapshot = tau - self._age if self._age > 1e-9 else tau
            if snapshot < tau - 1e-9:
                inside.add(snapshot)
        cuts = [0.0, *sorted(inside), tau]  # offsets into the period, the last exactly τ
        for t0, t1 in itertools.pairwise(cuts):
            for at, push in jumps:
                if abs(at - t0) <= 1e-9:
                    self.x = self.x.copy()  # the state observed at the period's start stays
                    self.x[:, 1] += np.asarray(push.dv)
                    if self.resting:
                        self.capture = capture_point(self.x, r.com_height, r.gravity)
            accel = np.zeros(2)
            if self.push_forces:
                mid = start + 0.5 * (t0 + t1)
                for push in self.pushes:
                    if push.at_s <= mid < push.at_s + push.duration_s:
                        accel += np.asarray(push.dv) / push.duration_s
            pushed = bool(np.any(accel))
            n = max(1, math.ceil((t1 - t0) / _REST_PIECE)) if pushed and self.resting else 1
            piece = (t1 - t0) / n
            for _ in range(n):
                if moving:
                    self._move(command, piece)
                if pushed:
                    self.x = self.x.copy()
                    self.x[:, 0] += 0.5 * accel * piece * piece
                    self.x[:, 1] += accel * piece
                    if self.resting:
                        self.capture = capture_point(self.x, r.com_height, r.gravity)
            if snapshot is not None and abs(t1 - snapshot) <= 1e-9:
                self._sensed.append(self.x.copy())

    def _move(self, command: Command, tau: float) -> None:
        """``tau`` [s] of the command's jerk, or of resting over the capture point."""
        if tau <= 0.0:
            return
        if self.resting:
            self.x = _come_to_rest(self.x, self.capture, self.settings.robot.omega, tau)
        else:
            self.x = integrate(self.x, command.jerk, tau)

    def extras(self, loop: LoopResult) -> ReducedExtras:
        """The executed samples, the largest true violation and the landings' overlaps."""
        record, r = self._record, self.settings.robot
        count, deepest = landing_overlaps(
            [(*s.position, s.yaw) for s in self.steps],
            length=r.foot_length,
            width=r.foot_width,
            tolerance=self.violation_tolerance,
        )
        times = np.array(record.times)
        if self.crowd is None:
            pedestrians = np.zeros((len(times), 0, 2))
        else:
            c = self.crowd
            if isinstance(c, SteppedCrowd):  # as it walked, period by period
                pedestrians = np.array([c.positions(float(t)) for t in times]).reshape(
                    len(times), c.size, 2
                )
            else:
                pedestrians = c.initial[None] + times[:, None, None] * c.velocities[None]
        return ReducedExtras(
            times=times,
            states=np.array(record.states),
            cop=np.array(record.cops),
            support=np.array(record.support_index),
            steps=tuple(self.steps),
            pedestrians=pedestrians,
            max_violation=self.max_violation,
            resting=np.array(record.resting, dtype=bool),
            fallback=np.array(record.fallback, dtype=bool),
            plan_offset=np.array(record.plan_offset, dtype=np.int64),
            footprint_overlaps=count,
            max_footprint_overlap=deepest,
        )


class _Record:
    """The executed samples of a reduced run, in order."""

    def __init__(self) -> None:
        self.times: list[float] = []
        self.states: list[np.ndarray] = []
        self.cops: list[np.ndarray] = []
        self.support_index: list[int] = []
        self.resting: list[bool] = []
        self.fallback: list[bool] = []
        self.plan_offset: list[int] = []

    def add(self, time_s: float, plant: ReducedPlant, *, offset: int, fallback: bool) -> None:
        """The plant's sample at ``time_s``, ``offset`` samples into its plan."""
        self.times.append(time_s)
        self.states.append(plant.x.copy())
        self.cops.append(plant.cop)
        self.support_index.append(len(plant.steps) - 1)
        self.resting.append(plant.resting)
        self.fallback.append(fallback)
        self.plan_offset.append(offset)


def simulate(
    mpc: WalkingMPC,
    *,
    duration: float = 20.0,
    reference_velocity: Reference | npt.ArrayLike = (0.5, 0.0),
    crowd: Pedestrians | None = None,
    initial_com: npt.ArrayLike = (0.0, 0.0),
    initial_support: Footstep | None = None,
    stop_on_event: bool = True,
    violation_tolerance: float = VIOLATION_TOLERANCE,
    navigator: Navigator | None = None,
    pushes: Sequence[Push] = (),
    sensing: ComSensing | None = None,
    noise_stream: Sequence[int] = (0,),
) -> ReducedRun:
    """Run the MPC in closed loop on the reduced model.

    Args:
        mpc: The controller (reset before the run).
        duration: Simulated time [s].
        reference_velocity: ``ċ_ref``: a :class:`~steprot.loop.Reference` (a
            :class:`~steprot.loop.Script` included: the run then ends once it is finished),
            a constant (2,) [m/s] or a function of time.
        crowd: Pedestrians, or ``None``.
        initial_com: CoM position at rest at t = 0 [m].
        initial_support: Support foot at t = 0; defaults to a right foot with yaw 0 under
            the CoM.
        stop_on_event: End the run at the first failure or collision.
        violation_tolerance: Violation of a true constraint, or intrusion into a
            pedestrian's safety distance, tolerated as round-off [m].
        navigator: Chooses the reference given to the MPC from the crowd
            (:mod:`steprot.navigation`); ``None`` gives it the reference itself.
        pushes: CoM velocity jumps (:class:`ReducedPlant`).
        sensing: What the MPC is told (:class:`ComSensing`); ``None``: the true state.
        noise_stream: Entropy of the sensing noise's stream.

    Returns:
        The :class:`ReducedRun`.
    """
    plant = ReducedPlant(
        mpc.settings,
        initial_com=initial_com,
        initial_support=initial_support,
        violation_tolerance=violation_tolerance,
        crowd=crowd,
        pushes=pushes,
        sensing=sensing,
        noise_stream=noise_stream,
    )
    case = Case(
        mpc.settings,
        duration,
        reference_velocity,
        crowd=crowd,
        navigator=navigator,
        stop_on_event=stop_on_event,
        collision_tolerance=violation_tolerance,
    )
    return run(case, plant, mpc=mpc)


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
    steps: list[Footstep],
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
