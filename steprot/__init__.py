"""steprot: biped walking MPC with adaptive footstep rotation.

Implements Bohórquez & Wieber, "Adaptive step rotation in biped walking" (IROS 2018):
a reduced-model walking MPC that chooses footstep positions and orientations while every
Newton iterate satisfies the nonlinear constraints, through safe linear constraints.
"""

from importlib.metadata import PackageNotFoundError, version

try:
    __version__ = version("steprot")
except PackageNotFoundError:  # running from a source tree that was never installed
    __version__ = "0.0.0+unknown"

__all__ = ["__version__"]
