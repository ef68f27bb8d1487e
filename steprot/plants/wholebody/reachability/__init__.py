"""Where Talos can put its next foot: a Placo reachability sweep and the polygon fitted to it.

**Setup.** The right (stance) sole centre at the origin, yaw 0; the left foot's target
``(x, y, Δψ)`` in that frame; the CoM at the height ``h`` of the reduced model; the trunk
upright at the feet's mean yaw (as the walker keeps it). One :class:`ReachProbe` check runs
Placo's IK (:class:`~steprot.plants.wholebody.ik.WholeBodyIK`: hard feet, soft CoM and trunk,
joint limits) from a nominal double-support pose to the target in stages, and accepts it
only if the IK really got there (:class:`ReachCriteria`): Placo does not raise on an
unreachable hard target, it returns a pose with drifted feet.

The derivation, one concept a module (their public names are re-exported here):

- ``settings``: when the IK counts as reaching (:class:`ReachCriteria`) and the sweep's
  conditions (:class:`SweepSettings`).
- ``probe``: the IK check of one foot pose with one CoM (:class:`ReachProbe`).
- ``touchdown``: the CoMs the MPC may command at touchdown (:func:`touchdown_coms`).
- ``step``: a step's checks at touchdown, along the swing and at the next lift-off
  (:func:`check_step`).
- ``search``: the rays stepped out until a step check fails (:func:`sweep`).
- ``reach``: the measured reach, saved and loaded (:class:`ReachSweep`), and the polygon
  fitted inside it (:func:`fit_region`).
"""

from steprot.plants.wholebody.reachability.probe import ReachCheck, ReachProbe
from steprot.plants.wholebody.reachability.reach import ReachRay, ReachSweep, fit_region
from steprot.plants.wholebody.reachability.search import sweep
from steprot.plants.wholebody.reachability.settings import ReachCriteria, SweepSettings
from steprot.plants.wholebody.reachability.step import check_step, swing_poses
from steprot.plants.wholebody.reachability.touchdown import touchdown_coms

__all__ = [
    "ReachCheck",
    "ReachCriteria",
    "ReachProbe",
    "ReachRay",
    "ReachSweep",
    "SweepSettings",
    "check_step",
    "fit_region",
    "swing_poses",
    "sweep",
    "touchdown_coms",
]
