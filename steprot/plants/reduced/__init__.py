"""The reduced model as a plant: the paper's closed-loop test bed (§V)."""

from steprot.plants.reduced.plant import VIOLATION_TOLERANCE, ComSensing, ReducedPlant, simulate
from steprot.plants.reduced.run import ReducedExtras, ReducedRun

__all__ = [
    "VIOLATION_TOLERANCE",
    "ComSensing",
    "ReducedExtras",
    "ReducedPlant",
    "ReducedRun",
    "simulate",
]
