"""Goal-directed crowd layouts for the social-navigation benchmarks.

The robot starts at the origin facing +x, its goal ``G = (goal_distance, 0)`` (CrowdNav's
(0, -4) to (0, 4), turned and shifted). Each pedestrian has a goal and walks to it at the
layout's ``speed``; its drawn velocity points at the goal (the preferred velocity the first
period walks, and the constant-velocity model's for ever):

- ``circle_crossing`` (CrowdNav): each starts on the circle of radius ``circle_radius``
  about the midpoint of the robot's start and goal, at a uniform angle, each coordinate
  off it by a uniform ``±noise``, and walks to the antipode of its start.
- ``crossing_flows``: two perpendicular streams crossing the robot's path at the midpoint,
  one walking +y (from the robot's right), one -x (towards the robot).
- ``head_on_flow``: one stream walking -x, towards the robot, along its path.

A draw is rejected and drawn again when a start or goal is within ``clearance`` of the
robot's start or goal, or a start within two radii plus ``clearance`` of another's
(CrowdNav's rule), so that the crowd is reproducible from its stream alone.
"""

from __future__ import annotations

import numpy as np

from steprot.crowd.params import Layout

_TRIES = 10_000
"""Draws per pedestrian before the layout is called too crowded."""


def goal_layout(
    name: str, size: int, layout: Layout, radius: float, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``size`` pedestrians of layout ``name``: (K, 2) starts, velocities and goals.

    Raises:
        ValueError: ``name`` is not a goal layout, or ``size`` pedestrians do not fit.
    """
    goal = np.array([layout.goal_distance, 0.0])
    robot = (np.zeros(2), goal)
    starts: list[np.ndarray] = []
    goals: list[np.ndarray] = []
    flows = ("crossing_flows", "head_on_flow")
    for k in range(size):
        for _ in range(_TRIES):
            if name == "circle_crossing":
                start, end = _on_circle(layout, goal / 2.0, rng)
            elif name in flows:
                stream = k % 2 if name == "crossing_flows" else 1
                start, end = _in_stream(stream, layout, goal / 2.0, rng)
            else:
                raise ValueError(f"{name!r} is not a goal layout")
            if _fits(start, end, starts, robot, radius, layout.clearance):
                starts.append(start)
                goals.append(end)
                break
        else:
            raise ValueError(
                f"{size} pedestrians do not fit the {name} layout (pedestrian {k} found no "
                f"place in {_TRIES} draws): fewer pedestrians, or a smaller clearance"
            )
    p = np.array(starts).reshape(size, 2)
    g = np.array(goals).reshape(size, 2)
    to_goal = g - p
    dist = np.linalg.norm(to_goal, axis=1, keepdims=True)
    velocities = layout.speed * to_goal / np.maximum(dist, 1e-9)
    return p, velocities, g


def _on_circle(
    layout: Layout, centre: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    angle = rng.uniform(0.0, 2.0 * np.pi)
    noise = rng.uniform(-layout.noise, layout.noise, size=2)
    start = centre + layout.circle_radius * np.array([np.cos(angle), np.sin(angle)]) + noise
    return start, 2.0 * centre - start


def _in_stream(
    stream: int, layout: Layout, centre: np.ndarray, rng: np.random.Generator
) -> tuple[np.ndarray, np.ndarray]:
    """A start and goal in stream 0 (walking +y, across) or 1 (walking -x, head-on).

    Both streams pass through the midpoint of the robot's start and goal; a pedestrian
    starts up to ``stream_length`` back, its goal as far past.
    """
    back = rng.uniform(0.0, layout.stream_length)
    across = rng.uniform(-layout.stream_width / 2.0, layout.stream_width / 2.0)
    direction = np.array([0.0, 1.0]) if stream == 0 else np.array([-1.0, 0.0])
    normal = np.array([-direction[1], direction[0]])
    start = centre - (back + layout.circle_radius / 2.0) * direction + across * normal
    end = centre + (layout.stream_length + layout.circle_radius / 2.0) * direction + across * normal
    return start, end


def _fits(
    start: np.ndarray,
    end: np.ndarray,
    starts: list[np.ndarray],
    robot: tuple[np.ndarray, np.ndarray],
    radius: float,
    clearance: float,
) -> bool:
    for point in robot:
        if np.linalg.norm(start - point) < clearance or np.linalg.norm(end - point) < clearance:
            return False
    gap = 2.0 * radius + clearance
    return all(np.linalg.norm(start - other) >= gap for other in starts)
