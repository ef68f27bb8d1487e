"""Crowd model of the paper's experiments (§V): pedestrians at constant velocity."""

from steprot.crowd.model import Crowd, CrowdSpec, generate, stored_crowds

__all__ = ["Crowd", "CrowdSpec", "generate", "stored_crowds"]
