"""The feet of the whole-body plant: the swing, its retargeting, the stance slip, the landing.

- :meth:`Feet.swing`: the swing to the plan's next footstep, made at the step's start from
  the landed pose and retargeted (never jumping) when the plan moves the footstep;
- :meth:`Feet.plan_moves`: the current and the next swing as the swing feed-forward sees
  them;
- :meth:`Feet.targets`: the landed poses of the feet on the ground, a landing error blended
  in over the period after the landing;
- :meth:`Feet.slip`: the swing target moved by the stance sole's slip
  (:func:`slip_correction`), so that the foot lands where the plan put it;
- :meth:`Feet.land`: at a step boundary the swing sole's measured pose becomes the support.
"""

from __future__ import annotations

import math

import numpy as np

from steprot.geometry.constraints import Side
from steprot.geometry.rotation import wrap_angle
from steprot.loop import Command
from steprot.mpc.plan import Footstep
from steprot.mpc.settings import MPCSettings
from steprot.plants.mujoco.world import World
from steprot.plants.wholebody.checks import site_pose
from steprot.plants.wholebody.compensation import FootMove
from steprot.plants.wholebody.settings import WalkSettings
from steprot.plants.wholebody.state import WalkState
from steprot.plants.wholebody.swing import Retimed, Swing, SwingTrajectory, pose_matrix, swing_to

_SLIP_LIMIT = math.radians(5.0)  # [rad] largest stance-sole yaw slip compensated
_SHIFT_LIMIT = 0.05  # [m] largest stance-sole planar shift compensated


def slip_correction(
    landed: np.ndarray,
    measured: np.ndarray,
    yaw_limit: float = _SLIP_LIMIT,
    shift_limit: float = _SHIFT_LIMIT,
) -> np.ndarray:
    """(4, 4) planar transform taking world targets into the IK's world, ``L M⁻¹``.

    The IK holds the stance sole at its landed pose ``L`` (x, y, yaw) while the real sole
    is at ``M``: the robot stands, as a rigid body on its stance foot, ``M L⁻¹`` away from
    the IK's solution. A target ``W`` given to the IK as ``L M⁻¹ W`` is reached at ``W``.
    The slip ``M`` relative to ``L`` is limited to ``yaw_limit`` [rad] and its shift of the
    sole centre to ``shift_limit`` [m].
    """
    x, y, yaw = (float(v) for v in landed[:3])
    slip = max(-yaw_limit, min(yaw_limit, float(wrap_angle(measured[2] - yaw))))
    dx, dy = float(measured[0]) - x, float(measured[1]) - y
    shift = math.hypot(dx, dy)
    if shift > shift_limit:
        dx, dy = dx * shift_limit / shift, dy * shift_limit / shift
    T_landed = pose_matrix(x, y, 0.0, yaw)
    T_measured = pose_matrix(x + dx, y + dy, 0.0, yaw + slip)
    return T_landed @ np.linalg.inv(T_measured)


class Feet:
    """The feet side of the whole-body plant (module docstring).

    Args:
        world: The MuJoCo world.
        mpc_settings: The MPC's settings (τ, step duration).
        settings: Whole-body settings.
        sites: The sole sites' ids, by side.
    """

    def __init__(
        self,
        world: World,
        mpc_settings: MPCSettings,
        settings: WalkSettings,
        sites: dict[Side, int],
    ):
        self.world, self.mpc_settings, self.settings, self.sites = (
            world,
            mpc_settings,
            settings,
            sites,
        )
        self.swing_time = mpc_settings.step_duration - settings.tracking.double_support

    def swing(
        self, state: WalkState, nxt: Footstep | None, phase: int, cut: int = 0
    ) -> tuple[Side, Swing] | None:
        """The swing to the plan's next footstep this period.

        Made from the landed pose at the step's start; when the plan moves the footstep
        later, the swing so far is retargeted from the time it is at, so the foot's target
        never jumps (:class:`~steprot.plants.wholebody.swing.Retargeted`). When the plan
        cut the step short by ``cut`` samples (its phase is that much ahead of the step's
        clock), the rest of the swing is played in the time left
        (:class:`~steprot.plants.wholebody.swing.Retimed`).
        """
        if nxt is None:
            state.current_swing = None
            return None
        tau = self.mpc_settings.sampling_time
        end = np.array([*nxt.position, nxt.yaw])
        now = phase * tau - 0.5 * self.settings.tracking.double_support
        current = state.current_swing
        if current is None or current[0] is not nxt.side or now <= 0.0:
            current = swing_to(
                nxt, state.landed, self.swing_time, self.settings, self.world.robot.sole
            )
        swing = current[1]
        was = max(now - cut * tau, 0.0)  # the swing's time before the cut
        if cut and was < now < self.swing_time:
            swing = Retimed(swing, was, now)
        if np.abs(swing.end - end).max() > 1e-12:
            swing = swing.retarget(end, now)
        state.current_swing = current if swing is current[1] else (nxt.side, swing)
        return state.current_swing

    def plan_moves(
        self,
        state: WalkState,
        command: Command,
        swing: tuple[Side, Swing] | None,
        start: float,
    ) -> None:
        """The feet's moves the swing feed-forward sees: the current swing, the next one.

        The next one is the stance foot's swing to the plan's footstep after the next, from
        where it stands, a step duration after the current lift-off (no bow).
        """
        if self.settings.tracking.swing_compensation <= 0.0:
            return
        half_ds = 0.5 * self.settings.tracking.double_support
        previous, state.next_move = state.next_move, None
        if swing is None:
            state.current_move = None
            return
        lift_off = start - (command.phase * self.mpc_settings.sampling_time - half_ds)
        if state.current_move is None or state.current_move[1].swing is not swing[1]:
            state.current_move = (swing[0], FootMove.of(lift_off, swing[1]))
        plan = command.plan
        if plan is None:
            return
        index = next((i for i, f in enumerate(plan.footsteps) if f is command.next_step), None)
        if index is None or index + 1 >= len(plan.footsteps):
            return
        if int(np.max(plan.sample_step)) < index + 1:  # the plan lands no such step
            return
        after = plan.footsteps[index + 1]
        start_pose = state.landed[after.side]
        end_pose = np.array([*after.position, after.yaw])
        lift_off += self.mpc_settings.step_duration
        if previous is not None and previous[0] is after.side:
            old = previous[1]
            # The same prediction as last period (the usual case): kept, not re-sampled.
            if (
                isinstance(old.swing, SwingTrajectory)
                and abs(old.lift_off - lift_off) < 1e-9
                and np.array_equal(old.swing.start, start_pose)
                and np.array_equal(old.swing.end, end_pose)
            ):
                state.next_move = previous
                return
        tracking = self.settings.tracking
        trajectory = SwingTrajectory(
            start_pose,
            end_pose,
            self.swing_time,
            tracking.lift_height,
            hold=tracking.touchdown_hold,
        )
        state.next_move = (after.side, FootMove.of(lift_off, trajectory))

    def swing_target(
        self, swing: tuple[Side, Swing], phase: int, tl: float
    ) -> tuple[Side, np.ndarray]:
        """The swing foot's (4, 4) target: lift-off ``double_support/2`` after the boundary."""
        half_ds = 0.5 * self.settings.tracking.double_support
        t_swing = phase * self.mpc_settings.sampling_time + tl - half_ds
        return swing[0], swing[1].T_world_swing(min(max(t_swing, 0.0), self.swing_time))

    def targets(
        self, state: WalkState, T_landed: dict[Side, np.ndarray], tl: float
    ) -> tuple[dict[Side, np.ndarray], dict[Side, np.ndarray]]:
        """Sole targets (x, y, yaw) and frames of the feet on the ground, ``tl`` in.

        A landing error (measured minus planned pose) is blended into the new support's
        target over the first period after the landing.
        """
        if not state.blend:  # the landed poses are frozen during the period
            return state.landed, T_landed
        w = min(1.0, tl / self.mpc_settings.sampling_time)
        targets = {
            side: pose - (1.0 - w) * state.blend[side] if side in state.blend else pose
            for side, pose in state.landed.items()
        }
        return targets, {s: pose_matrix(p[0], p[1], 0.0, p[2]) for s, p in targets.items()}

    def slip(self, state: WalkState, stance: Side) -> np.ndarray | None:
        """Where the IK's world is, seen from the stance sole that slipped since it landed.

        The IK keeps the stance foot at its landed pose (a hard task) while the real sole
        may turn and slide on the floor under the swing leg's reaction (3° in a 30° swing,
        measured; 5° and 14–26 mm before landings 2–3 cm off); the IK's solution then puts
        the swing foot off its world target by as much. The swing target is moved by
        :func:`slip_correction` (the sole's measured planar pose against its landed one), so
        that it lands where the plan put it. Only a flat sole counts (a sole rolling on an
        edge moves its frame without slipping).
        """
        data, site = self.world.data, self.sites[stance]
        if data.site_xpos[site, 2] > 0.003 or data.site_xmat[site, 8] < math.cos(math.radians(2.0)):
            return None
        measured, landed = site_pose(data, site), state.landed[stance]
        if abs(float(wrap_angle(measured[2] - landed[2]))) < 1e-4 and (
            math.hypot(measured[0] - landed[0], measured[1] - landed[1]) < 1e-4
        ):
            return None
        return slip_correction(landed, measured)

    def land(self, state: WalkState, nxt: Footstep) -> Footstep:
        """The swing sole's measured pose becomes the support; its error is blended in."""
        measured = site_pose(self.world.data, self.sites[nxt.side])
        planned = np.array([*nxt.position, nxt.yaw])
        # The measured yaw within π of the plan's: the MPC's yaws are continuous (a walk that
        # turns past ±180° keeps counting), MuJoCo's are wrapped; a 2π jump would spin the
        # blended target once around and shift the rotation intervals.
        measured[2] = planned[2] + float(wrap_angle(measured[2] - planned[2]))
        state.blend[nxt.side] = measured - planned
        state.landed[nxt.side] = measured
        state.current_swing = None
        if state.current_move is not None:
            history = state.moves[nxt.side]
            history.append(state.current_move[1])
            del history[:-2]
            state.current_move = None
        state.support = Footstep(
            measured[:2].copy(), float(measured[2]), nxt.side, (float(measured[2]),) * 2
        )
        return state.support
