"""Fixed step timing: which footstep supports the robot at each sample of the horizon.

Convention (as in Herdt et al.; docs/design.md, "Step timing"): the sample at a switching
instant belongs to the **new** foot. With ``S`` samples per step and the current step entered
``phase`` samples ago (``0 <= phase < S``), sample ``i`` of the horizon (``i = 1..N``, the
state after ``i`` jerks) lies on footstep ``floor((phase + i) / S)``: footstep 0 is the
current, fixed support foot and footsteps ``1..J`` are free. Samples past the ``J``-th free
step stay on it (the last free step is held to the end of the horizon, which keeps the decision
vector at ``J`` steps).
"""

from __future__ import annotations

import numpy as np


def step_of_sample(phase: int, horizon: int, samples_per_step: int, free_steps: int) -> np.ndarray:
    """Footstep index under each horizon sample.

    Args:
        phase: Samples elapsed since the current support foot was entered, ``0..S-1``.
        horizon: ``N``.
        samples_per_step: ``S``.
        free_steps: ``J``.

    Returns:
        ``(N,)`` integer array, entry ``i - 1`` for sample ``i``; 0 is the fixed support foot.

    Raises:
        ValueError: ``phase`` is outside ``0..S-1``.
    """
    if not 0 <= phase < samples_per_step:
        raise ValueError(f"phase = {phase} is outside 0..{samples_per_step - 1}")
    samples = np.arange(1, horizon + 1)
    return np.minimum((phase + samples) // samples_per_step, free_steps)


def step_start_sample(phase: int, samples_per_step: int, step: int) -> int:
    """Horizon sample at which footstep ``step`` starts (``<= 0`` for the current one)."""
    return step * samples_per_step - phase
