"""Ankle torques held to what the sole can transmit: the feet stay flat.

A position servo at the ankle applies whatever torque its error asks for. The floor can
only react to it while the sole's centre of pressure stays inside the sole: a torque of
more than ``F_z`` times the distance from the ankle to a sole edge tips the foot onto that
edge. Measured in crowd walks (docs/wholebody.md, "Balance"): a stance sole that tips 5 mm
up also turns by up to 10° on its edge (one corner cannot resist a yaw moment), the swing
foot then lands centimetres and degrees off, and a sole that keeps tipping is a fall.

This limiter clamps each loaded ankle's pitch and roll actuators, at every physics step, to
the torque range that keeps the foot's CoP ``margin`` inside its sole under the contact
force of the previous physics step. For the foot at rest on the floor (its own inertia
neglected), with the ground's force ``F`` (foot frame) acting at the CoP ``(x, y)`` below
the ankle at depth ``d``, the ankle torques on the foot are

    τ_pitch = x F_z + d F_x,        τ_roll = −y F_z − d F_y,

so a CoP range ``[x_lo, x_hi] × [y_lo, y_hi]`` is a torque range. A servo that asks for
more saturates there: the ankle yields and the body leans over a flat foot instead of the
foot rolling under the body; the MPC, re-planned from the measured state every period,
then steps to recover. This is the torque limit a torque-controlled ankle (Talos has
torque sensing) would apply; in MuJoCo it is the actuators' ``forcerange``, which the
limiter narrows for the ankle actuators of the walk's own model (the world's
:meth:`~steprot.sim.world.World.reset` restores them). The load fades the limit in: below
``full_load`` newtons of normal force the range is blended towards the actuators' own limits
(a swinging foot keeps them).
"""

from __future__ import annotations

import mujoco
import numpy as np

from steprot.errors import ConfigError
from steprot.geometry.constraints import Side
from steprot.sim import talos
from steprot.sim.world import World

_ANKLE_PITCH = {Side.LEFT: "leg_left_5", Side.RIGHT: "leg_right_5"}
_ANKLE_ROLL = {Side.LEFT: "leg_left_6", Side.RIGHT: "leg_right_6"}
_HALF_WIDTH = 0.067
"""Half the width of Talos's sole box [m] (robots/talos/talos.xml)."""
MAX_MARGIN = 0.05
"""Largest CoP inset [m]: beyond it the sole's width leaves no roll torque to speak of."""


class AnkleTorqueLimit:
    """Clamps the loaded ankles' torques to the CoP range of their soles (module docstring).

    Args:
        world: The walk's world; its model's ankle actuators' ``forcerange`` is written, its
            :attr:`~steprot.sim.world.World.forcerange` gives the actuators' own limits.
        margin: Inset of the CoP range from the sole's edges [m], in [0, 0.05].
        full_load: Normal force above which the CoP range applies in full [N], > 0.

    Raises:
        ConfigError: A margin or load out of range.
    """

    def __init__(self, world: World, margin: float, full_load: float = 150.0):
        if not 0.0 <= margin <= MAX_MARGIN:
            raise ConfigError(
                f"ankle_cop_margin must be in [0, {MAX_MARGIN}] m (the sole is "
                f"{2 * _HALF_WIDTH:.3f} m wide), got {margin!r}",
                field="ankle_cop_margin",
                value=margin,
            )
        if not full_load > 0.0:
            raise ConfigError(f"full_load must be > 0 N, got {full_load!r}")
        model = world.model
        self.model, self.margin, self.full_load = model, float(margin), float(full_load)
        soles = talos.sole_geom_ids(model)
        sides = tuple(talos.SIDES)
        self._bodies = np.array([model.geom_bodyid[soles[s]] for s in sides])
        pitch = [model.actuator(_ANKLE_PITCH[s]).id for s in sides]
        roll = [model.actuator(_ANKLE_ROLL[s]).id for s in sides]
        self._ids = np.array(pitch + roll)  # rows: pitch of each side, then roll of each
        self._default: list[list[float]] = world.forcerange[self._ids].tolist()
        self._limits = [tuple(row) for row in self._default]
        # The sole box in its body's frame; the ankle's pitch and roll axes meet at the body
        # origin (robots/talos/talos.xml), the box is axis-aligned there.
        g = soles[sides[0]]
        centre, half = model.geom_pos[g], model.geom_size[g]
        self._x = (centre[0] - half[0] + margin, centre[0] + half[0] - margin)
        self._y = (centre[1] - half[1] + margin, centre[1] + half[1] - margin)
        self._depth = float(half[2] - centre[2])  # ankle height above the sole's bottom [m]

    def update(self, data: mujoco.MjData) -> None:
        """Set the ankle limits from the contact forces of the latest physics step.

        The floor's force on each foot is the force part of its external wrench
        (``cfrc_ext``, world frame); nothing else touches a foot (pedestrians do not
        collide), and a sole-sole contact is a crossing that ends the walk's pass anyway.
        """
        mujoco.mj_rnePostConstraint(self.model, data)
        forces = data.cfrc_ext[self._bodies, 3:].tolist()
        frames = data.xmat[self._bodies].tolist()
        (x_lo, x_hi), (y_lo, y_hi), depth = self._x, self._y, self._depth
        limits, n = self._limits, len(forces)
        for k, ((wx, wy, wz), R) in enumerate(zip(forces, frames, strict=True)):
            # The force in the foot's frame: Rᵀ f (R row-major).
            fx = R[0] * wx + R[3] * wy + R[6] * wz
            fy = R[1] * wx + R[4] * wy + R[7] * wz
            fz = R[2] * wx + R[5] * wy + R[8] * wz
            w = min(1.0, max(0.0, fz / self.full_load))
            pitch = (x_lo * fz + depth * fx, x_hi * fz + depth * fx)
            roll = (-y_hi * fz - depth * fy, -y_lo * fz - depth * fy)
            for row, (lo, hi) in ((k, pitch), (k + n, roll)):
                lo_d, hi_d = self._default[row]
                lo = w * max(lo, lo_d) + (1.0 - w) * lo_d
                hi = w * min(hi, hi_d) + (1.0 - w) * hi_d
                # A range that closes (a torque the sole cannot take either way) is its middle.
                limits[row] = (lo, hi) if lo <= hi else (0.5 * (lo + hi),) * 2
        self.model.actuator_forcerange[self._ids] = limits
