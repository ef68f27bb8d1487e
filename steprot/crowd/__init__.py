"""Pedestrians: the paper's crowds at constant velocity (§V), and crowds stepped with the robot."""

from steprot.crowd.model import Crowd, CrowdSpec, crowd_for, generate, stored_crowds
from steprot.crowd.models import Pedestrians, crowd_model
from steprot.crowd.stepped import SteppedCrowd

__all__ = [
    "Crowd",
    "CrowdSpec",
    "Pedestrians",
    "SteppedCrowd",
    "crowd_for",
    "crowd_model",
    "generate",
    "stored_crowds",
]
