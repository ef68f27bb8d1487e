"""The waist turned against the legs' yaw momentum, so that the stance sole does not spin.

At every IK step the IK moves the legs (the upper body locked). Their motion carries a yaw
angular momentum ``L_z`` about the CoM that only the stance sole's friction can supply: the
free moment on the sole is ``dL_z/dt`` plus the moment of the CoM's acceleration about the
foot. When it exceeds what the friction holds (``μ N r``, less on an edge or at μ = 0.5),
the sole spins, and the landings after it are off (docs/disturbances.md, "What binds").

:class:`CounterYaw` turns the waist yaw joint (Talos: ``torso_1_joint``, the chest over the
pelvis) against the part of the step's momentum that is not the robot turning slowly:

- ``L`` = the IK step's ``L_z`` (the centroidal momentum map's yaw row times ``Δq``, the waist
  excluded) [kg·m²·rad per step];
- ``L_slow`` = ``L`` low-passed with :attr:`CounterYawSettings.highpass`: a turn, the whole
  robot rotating, is not cancelled (the waist would wind up against it);
- the waist's angle ``q ← q (1 − dt/T) − gain (L − L_slow) / A_waist``, ``A_waist`` the
  momentum of a unit turn of the waist (the upper body's yaw inertia about the CoM, ≈ 1.9
  kg·m² on Talos), ``T`` = :attr:`CounterYawSettings.return_time` bringing it back to the
  joint's zero (Talos stands with its waist at 5·10⁻⁵ rad), clipped to ``±limit``.

The IK then holds that angle (the joint is locked in its QP; its CoM task sees the turned
chest). The settings are a robot's ``wholebody.toml`` ``[counter_yaw]`` table
(:func:`steprot.plants.wholebody.profile.counter_yaw_settings`); ``gain = 0`` (the default,
and any robot without the table) leaves the walk as it was. With ``upper_body = "free"`` the
IK moves the waist itself and the counter-rotation is off.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steprot.config import check, setting
from steprot.errors import ConfigError

_YAW_ROW = 5  # the centroidal momentum map's rows: linear x, y, z, angular x, y, z


@dataclass(frozen=True)
class CounterYawSettings:
    """The waist's counter-rotation (module docstring), a ``wholebody.toml`` table.

    Attributes:
        gain: Share of the legs' fast yaw momentum the waist cancels (dimensionless); 0
            disables it.
        joint: The waist yaw joint (Placo name); required when ``gain`` > 0.
        highpass: Time constant of the low-pass taken out of the momentum: slower motion, a
            turn, is left to the sole [s].
        return_time: Time constant of the waist's return to the joint's zero [s].
        limit: Largest waist angle, either way from the joint's zero [rad].
    """

    gain: float = setting(0.0, low=0.0, high=3.0)
    joint: str = ""
    highpass: float = setting(0.2, unit="s", low=0.0, strict=True)
    return_time: float = setting(1.0, unit="s", low=0.0, strict=True)
    limit: float = setting(0.35, unit="rad", low=0.0, high=1.5)

    def __post_init__(self) -> None:
        check(self)
        if self.gain > 0.0 and not self.joint:
            raise ConfigError(
                "counter_yaw.gain > 0 needs counter_yaw.joint, the waist yaw joint (Talos: "
                '"torso_1_joint")',
                field="counter_yaw.joint",
            )


class CounterYaw:
    """One walk's counter-rotation state (module docstring).

    Made by :meth:`steprot.plants.wholebody.ik.WholeBodyIK.counter_yaw`, which checks the
    joint.

    Args:
        settings: The settings; ``gain`` > 0.
        v_offset: Index of the joint in the IK's velocity vector.
    """

    def __init__(self, settings: CounterYawSettings, v_offset: int):
        self.settings, self.index = settings, v_offset
        self.slow = 0.0  # the low-passed momentum of an IK step [kg·m²·rad]

    @staticmethod
    def yaw_row(centroidal_map: np.ndarray) -> np.ndarray:
        """The yaw angular momentum row of a (6, nv) centroidal momentum map."""
        return np.array(centroidal_map[_YAW_ROW], dtype=float)

    def angle(self, row: np.ndarray, dq: np.ndarray, dt: float, current: float) -> float:
        """The waist angle after an IK step ``dq`` of ``dt`` [s] from angle ``current`` [rad].

        Args:
            row: The yaw momentum row before the step (:meth:`yaw_row`), (nv,).
            dq: The IK step, (nv,).
            dt: The IK period [s].
            current: The waist angle before the step [rad].
        """
        s, j = self.settings, self.index
        total = float(row @ dq)  # the waist is locked in the IK's QP: dq[j] = 0
        self.slow += dt / (s.highpass + dt) * (total - self.slow)
        q = current * (1.0 - dt / s.return_time) - s.gain * (total - self.slow) / row[j]
        return max(-s.limit, min(s.limit, q))
