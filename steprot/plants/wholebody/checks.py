"""Checks run during every whole-body walk: falls, foot crossing, joint limits, saturation.

A :class:`Monitor` is fed the MuJoCo state after every physics step (contacts) and every IK
step (planar footprints, joint margins, actuator forces). Nothing here raises on a failed
check: failures are counted and turned into the outcome of the walk.

Foot crossing is any of:

- a contact between the two sole boxes (MuJoCo),
- the sole rectangles overlapping in the ground plane (MuJoCo misses an overlap when the
  lifted sole passes over the other),
- a foot on the wrong side of the other, i.e. the left sole centre not to the left of the
  right foot in the right foot's frame, or vice versa.

Each is counted as events (rising edges), so a crossing that lasts 0.2 s counts once.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from steprot.geometry.constraints import Side
from steprot.geometry.footprints import rectangle_gap
from steprot.plants.mujoco.robot import (
    SIDES,
    RobotModel,
    actuated_joint_names,
    joint_qpos_indices,
)
from steprot.plants.mujoco.world import FLOOR_GEOM
from steprot.plants.wholebody.settings import CheckThresholds

# A joint whose stand pose lies this close to a position limit rests against its stop on purpose
# (Talos's grippers, closed at 0 rad, the top of their range): its margin says nothing about how
# hard the walk drives the robot, so ``Monitor.tightest_joint`` leaves it out.
AT_LIMIT_RAD = math.radians(0.5)


def site_pose(data: mujoco.MjData, site_id: int) -> np.ndarray:
    """Planar pose (x, y, yaw) of a site [m, m, rad], shape (3,)."""
    xmat = data.site_xmat[site_id]
    return np.array(
        [data.site_xpos[site_id, 0], data.site_xpos[site_id, 1], np.arctan2(xmat[3], xmat[0])]
    )


def _unit(c: float, s: float) -> tuple[float, float]:
    n = math.hypot(c, s)
    return c / n, s / n


class _Edge:
    """Counts rising edges of a boolean signal."""

    def __init__(self) -> None:
        self.count = 0
        self._last = False

    def update(self, value: bool) -> None:
        if value and not self._last:
            self.count += 1
        self._last = value


class Monitor:
    """Accumulates the checks of one walk.

    Args:
        model: The world model (floor, the robot, pedestrians).
        checks: What counts as a crossing, a fall and saturation.
        robot: The robot in it (its soles, feet, base and legs).
    """

    def __init__(self, model: mujoco.MjModel, checks: CheckThresholds | None, robot: RobotModel):
        checks = CheckThresholds() if checks is None else checks
        crossing_gap, fall_height = checks.crossing_gap, checks.fall_height
        saturation_margin = checks.saturation_margin
        self.model = model
        self.floor = model.geom(FLOOR_GEOM).id
        soles = robot.sole_geom_ids(model)
        self.soles = np.array([soles[Side.LEFT], soles[Side.RIGHT]])
        self.sites = [model.site(robot.foot_frames[s]).id for s in SIDES]
        self.base = model.body(robot.names.base_body).id
        names = actuated_joint_names(model)
        self.joint_names, self.leg_joints = names, robot.leg_joints
        self.qpos_idx = joint_qpos_indices(model, names)
        self.sole = robot.sole
        jids = [model.joint(n).id for n in names]
        self.q_lo, self.q_hi = model.jnt_range[jids, 0], model.jnt_range[jids, 1]
        stand = model.key_qpos[robot.stand_keyframe(model)][self.qpos_idx]
        self.rests_at_limit = np.minimum(stand - self.q_lo, self.q_hi - stand) < AT_LIMIT_RAD
        self.f_max = np.abs(model.actuator_forcerange[:, 1])
        self._f_saturated = (1.0 - saturation_margin) * self.f_max
        self.crossing_gap = crossing_gap
        self._diagonal = float(np.hypot(robot.sole.length, robot.sole.width)) + crossing_gap
        self.fall_height = fall_height
        self.saturation_margin = saturation_margin
        self.sole_contact = _Edge()
        self.overlap = _Edge()
        self.wrong_side = _Edge()
        self.crossing = _Edge()
        self.fell = False
        self.fall_reason = ""
        self.min_gap = np.inf
        self.min_joint_margin = np.full(len(names), np.inf)
        self.saturated_samples = np.zeros(model.nu, dtype=int)
        self.samples = 0
        self._contact_now = False
        # Contact pairs that are no event (a sole on the floor), and the sole-sole pairs,
        # both orders: the per-physics-step scan is a set lookup per contact.
        floor, left, right = self.floor, int(soles[Side.LEFT]), int(soles[Side.RIGHT])
        self._sole_floor = {(floor, left), (left, floor), (floor, right), (right, floor)}
        self._sole_sole = {(left, right), (right, left)}

    # -- every physics step --------------------------------------------------------------------
    def after_physics(self, data: mujoco.MjData, time_s: float) -> None:
        """Inspect the contacts of the latest physics step."""
        if data.ncon:
            # A handful of contacts at 500 Hz: Python set lookups on the pair list are
            # cheaper than numpy on such small arrays.
            for pair in data.contact.geom.tolist():
                key = (pair[0], pair[1])
                if key in self._sole_floor:
                    continue
                if key in self._sole_sole:
                    self._contact_now = True
                elif self.floor in key and not self.fell:
                    self._floor_contact(key, time_s)
        com_z = data.subtree_com[self.base, 2]
        if com_z < self.fall_height and not self.fell:
            self._fall(time_s, f"CoM height {com_z:.2f} m")

    def _floor_contact(self, pair: tuple[int, int], time_s: float) -> None:
        """A geom other than a sole touches the floor: a fall."""
        other = pair[1] if pair[0] == self.floor else pair[0]
        name = self.model.geom(other).name or f"#{other} of body " + str(
            self.model.body(self.model.geom_bodyid[other]).name
        )
        self._fall(time_s, f"geom {name!r} touched the floor")

    def _fall(self, time_s: float, why: str) -> None:
        self.fell = True
        self.fall_reason = f"t={time_s:.2f} s: {why}"

    # -- every IK step -------------------------------------------------------------------------
    def after_ik(self, data: mujoco.MjData) -> None:
        """Footprints, wrong side, joint margins and actuator saturation."""
        xpos, xmat = data.site_xpos, data.site_xmat
        (lx, ly), (rx, ry) = xpos[self.sites[0], :2].tolist(), xpos[self.sites[1], :2].tolist()
        ml, mr = xmat[self.sites[0]].tolist(), xmat[self.sites[1]].tolist()
        # Sole x axes in the plane (cos yaw, sin yaw), from the site rotation's first column.
        lc, ls = _unit(ml[0], ml[3])
        rc, rs = _unit(mr[0], mr[3])
        dx, dy = lx - rx, ly - ry
        overlap = False
        if math.hypot(dx, dy) < self._diagonal:  # else they cannot touch
            gap = rectangle_gap(
                (lx, ly, math.atan2(ls, lc)),
                (rx, ry, math.atan2(rs, rc)),
                length=self.sole.length,
                width=self.sole.width,
            )
            self.min_gap = min(self.min_gap, gap)
            overlap = gap < self.crossing_gap
        # Left centre to the left of the right foot, right centre to the right of the left
        # one, each in the other foot's frame: y = -sin(yaw) dx + cos(yaw) dy.
        wrong = (-rs * dx + rc * dy) <= 0.0 or (ls * dx - lc * dy) >= 0.0
        self.sole_contact.update(self._contact_now)
        self.overlap.update(overlap)
        self.wrong_side.update(wrong)
        self.crossing.update(self._contact_now or overlap or wrong)
        self._contact_now = False
        q = data.qpos[self.qpos_idx]
        np.minimum(
            self.min_joint_margin,
            np.minimum(q - self.q_lo, self.q_hi - q),
            out=self.min_joint_margin,
        )
        self.saturated_samples += np.abs(data.actuator_force) >= self._f_saturated
        self.samples += 1

    # -- summary -------------------------------------------------------------------------------
    @property
    def foot_crossings(self) -> int:
        """Crossing events (any of the three criteria)."""
        return self.crossing.count

    def tightest_joint(self) -> tuple[str, float]:
        """Joint closest to a limit over the walk and its margin [rad].

        Joints whose stand pose rests at a limit (``rests_at_limit``, within ``AT_LIMIT_RAD``)
        are left out, unless every joint does.
        """
        margins = self.min_joint_margin
        if not self.rests_at_limit.all():
            margins = np.where(self.rests_at_limit, np.inf, margins)
        i = int(np.argmin(margins))
        return self.joint_names[i], float(margins[i])

    def leg_margins(self) -> dict[str, float]:
        """Smallest position-limit margin of every leg joint over the walk [rad]."""
        return {
            n: float(m)
            for n, m in zip(self.joint_names, self.min_joint_margin, strict=True)
            if n in self.leg_joints
        }

    def saturation(self) -> dict[str, float]:
        """Share of IK steps each saturating actuator spent at its force limit."""
        share = self.saturated_samples / max(self.samples, 1)
        return {self.model.actuator(i).name: float(share[i]) for i in np.flatnonzero(share)}
