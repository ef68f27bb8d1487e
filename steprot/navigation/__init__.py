"""Navigation above the walking MPC: the reference velocity to walk at, given the crowd.

The MPC sees pedestrians within ``R = 4 m`` over 1.8 s and keeps ``D = 1 m`` from them by
hard half-planes. Pedestrians closing in at up to ≈ 1.5 m/s give it about 2 s of warning,
less than its horizon plus one step, and its feet turn only through the alignment term, at
most ``Δθ/2`` per 0.8 s step: by the time a conflict is in the QP it is often too late to
turn away, the QP becomes infeasible, the fallback stops the robot and the pedestrians,
who do not avoid it, walk into it. A navigator looks further and earlier and changes only
the reference velocity ``ċ_ref``, every MPC step (0.1 s); it never touches the QP.

Method (:class:`SamplingNavigator`, registry name ``"sampling"``) — dynamic-window style
sampling with a time-to-collision cost:

1. Pedestrians within ``sensing_radius`` (6 m by default; the MPC's own R = 4 m works
   nearly as well on the Table I robot and the Talos profiles without their step box, see
   below) are predicted at constant velocity over ``horizon = 5 s``.
2. If the desired velocity, rolled out through the robot model, keeps ``D +
   clearance_margin`` from all of them over the horizon, it is returned unchanged.
3. Otherwise 24 headings (every 15° around the desired direction, backwards included) ×
   4 speeds (0, ½, 1, 1½ × the desired speed) are rolled out, each held for the horizon,
   through :class:`MotionModel`: a unicycle with a reverse gear whose feet turn towards
   the MPC's own heading velocity ``(1 − β) v̄ + β ċ_ref`` (or its opposite, whichever is
   nearer: ``sin²`` alignment cannot tell forwards from backwards) at most at
   ``turn_rate``, and whose speed in the feet's frame is a share of the reference clipped
   to forward / backward / lateral limits, with first-order lags. Its numbers were fitted
   to the MPC's closed loop without a crowd (a reference turned by 0–180° at 0.25–0.75 m/s
   after a straight walk; mean error of the 5 s CoM path 7–10 cm on Table I and the three
   Talos variants): sideways steps are slow (0.05–0.1 m/s at 0.3–0.5 m/s lateral
   reference with the feet held), so getting out of the way means turning the feet or
   walking backwards, which the Table I robot does as fast as forwards.
4. Cost per candidate: ``collision_weight · (1 − t_D/T)`` for the first predicted time
   ``t_D`` within ``D`` (earlier is worse), ``intrusion_weight ·`` the mean squared
   intrusion into ``D + clearance_margin`` (relative to the margin), ``progress_weight ·``
   the shortfall of the displacement along the desired direction relative to the desired
   displacement, and ``switch_weight`` per radian away from the previous reference's
   direction.
5. Hysteresis: the previous choice is kept unless the best candidate costs
   ``switch_threshold`` less; once deviating, the desired velocity is given back only when
   it keeps ``release_margin`` more clearance than it needed to be taken.

Why the defaults (measured in closed loop on the reduced model, scenario A, safe
constraints, Δθ = 30°, I = 1, crowd seeds 2018 and 1, 25 crowds each, on Table I and the
Talos profile without a step box and with a large one; collided runs of 50 / median CoM
progress along x in 20 s):

- ``speed_shares`` up to 1.5: a faster reference saturates the MPC's speed (0.40–0.42 m/s
  instead of 0.36–0.38) and, through ``β``, turns its feet sooner; with shares (0, ½, 1)
  progress was 4.3 / 3.7 / 3.8 m against 4.9 / 4.4 / 4.2 m, with as few collisions.
- ``clearance_margin`` 0.15 m: 0.3 m kept the robot further from the crowd and cost
  progress (4.1 / 3.1 / 3.1 m) for no fewer collisions; 0.05 m gave more collisions.
- ``collision_weight`` 4 with a linear time weight: 8 or 10 retreated more; an exponent
  favouring early over late intrusions (2 or 3) gave back no progress and more collisions.
- ``horizon`` 5 s: 3.5 or 4 s saw the conflicts too late (9–18 collisions of 50, less
  progress); 7 s was as safe and walked less far.
- ``sensing_radius`` 6 m: like R = 4 m on Table I and Talos without a box (3 / 3 / 6
  collisions, 4.9 / 4.3 / 3.9 m) and better with Talos's current step box (26 against 37
  collisions of 50); 8 m changed nothing at a 5 s horizon.
- ``switch_weight`` 0.1, ``switch_threshold`` 0.05: without them the reference jumps by
  more than 45° in one call half as often again (2.6 against 1.8 times a run); 0.3 or
  0.5 kept the robot on detours (progress −0.4 to −3 m).

Rejected (measured, removed): candidates that return to the desired velocity after 1.6–
2.4 s (no gain, twice the work); a cost on passing on the other side than the previous
choice (no gain over the heading hysteresis); a cost on the final feet yaw away from the
desired direction, meant to prefer backing up to turning round (0.3: no change, 1–2:
progress 2.0–2.5 m); intrusions weighted by decaying time (more collisions).
"""

from steprot.navigation.motion import MotionModel, Rollout
from steprot.navigation.registry import (
    NAVIGATORS,
    Navigator,
    PassThrough,
    make_navigator,
    navigator_from_table,
)
from steprot.navigation.sampling import SamplingNavigator
from steprot.navigation.settings import SamplingSettings

__all__ = [
    "NAVIGATORS",
    "MotionModel",
    "Navigator",
    "PassThrough",
    "Rollout",
    "SamplingNavigator",
    "SamplingSettings",
    "make_navigator",
    "navigator_from_table",
]
