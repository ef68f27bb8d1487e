"""Crowd model of the paper's experiments (§V): pedestrians at constant velocity."""

from steprot.crowd.model import Crowd, CrowdSpec, crowd_for, generate, stored_crowds

__all__ = ["Crowd", "CrowdSpec", "crowd_for", "generate", "stored_crowds"]
