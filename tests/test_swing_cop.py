"""scripts/swing_cop.py recovers the swing feed-forward's κ from a walk log."""

from __future__ import annotations

from types import ModuleType

import numpy as np
import pytest
from script_modules import load_script


def _script() -> ModuleType:
    return load_script("swing_cop")


def test_the_fit_recovers_the_cop_shift_of_a_synthetic_single_support() -> None:
    """The left sole carries the robot; the right one swings at 1 Hz in x and 0.5 Hz in y, and
    the contact CoP sits κ times its acceleration away from the pendulum CoP."""
    swing_cop = _script()
    kappa, omega, n = 0.004, 3.9, 400
    t = np.arange(n) * 0.01
    swing = np.stack([0.2 * np.sin(2 * np.pi * t), 0.05 * np.sin(np.pi * t)], axis=1)
    a = np.stack([-0.2 * (2 * np.pi) ** 2 * np.sin(2 * np.pi * t),
                  -0.05 * np.pi**2 * np.sin(np.pi * t)], axis=1)  # fmt: skip
    com = np.stack([0.01 * t, np.zeros(n), np.full(n, 0.64)], axis=1)  # steady: c̈ = 0
    feet = np.zeros((n, 2, 4))
    feet[:, 1, :2] = swing
    feet[:, 1, 2] = 0.05
    log = {
        "t": t,
        "com": com,
        "com_velocity": np.tile([0.01, 0.0], (n, 1)),
        "feet": feet,
        "sole_force": np.tile([300.0, 0.0], (n, 1)),
        "sole_cop": np.stack([com[:, :2] + kappa * a, np.full((n, 2), np.nan)], axis=1),
    }
    accelerations, excesses = swing_cop.single_support_samples(log, omega)
    assert len(accelerations) == n - 2 * swing_cop.SMOOTHING
    for axis in (0, 1):
        fitted, offset, r2 = swing_cop.fit(accelerations[:, axis], excesses[:, axis])
        assert fitted == pytest.approx(kappa, rel=0.03)
        assert abs(offset) < 1e-3 and r2 > 0.99
