"""scripts/contact_approach.py reads a walk log's closest approach to a pedestrian."""

from __future__ import annotations

from types import ModuleType

import numpy as np
import pytest
from script_modules import load_script


def _script() -> ModuleType:
    return load_script("contact_approach")


def test_a_pedestrian_that_stops_as_the_com_steps_towards_it() -> None:
    """A pedestrian walks at 1 m/s along x towards a CoM resting at the origin and stops at
    1.1 m in the last period, while the CoM steps 0.15 m towards it: every figure is known."""
    script = _script()
    ticks = np.round(0.1 * np.arange(11), 9)
    ped_x = np.maximum(2.0 - 0.1 * np.arange(11), 2.0 - 0.1 * 9)  # stops at tick 9
    peds = np.zeros((11, 1, 2))
    peds[:, 0, 0] = ped_x
    com = np.zeros((11, 3))
    com[10, 0] = 0.15
    plans = np.zeros((11, 19, 2))  # every plan holds the CoM at the origin...
    plans[9, 1] = (0.14, 0.0)  # ...but the last one, whose first sample is 1 cm short
    log = {
        "t": ticks,
        "mpc_t": ticks,
        "com": com,
        "pedestrians": peds,
        "mpc_com": plans,
        "mpc_relaxed": np.arange(11) == 9,
        "mpc_without_pedestrians": np.zeros(11, dtype=bool),
        "mpc_reference": np.tile([-0.3, 0.0], (11, 1)),
    }
    r = script.approach(log, 0.9)
    assert r["gap"] == pytest.approx(0.05)  # 0.95 m from the CoM
    assert (r["fallback"], r["alone"], r["stopped"], r["ref_away"]) == (1.0, 0.0, 1.0, 1.0)
    assert r["approach"] == pytest.approx(1.0)
    # The plan of 0.3 s before predicts it on at 1 m/s: 0.8 m at its fifth sample.
    assert r["plan_min"] == pytest.approx(0.8)
    assert r["com_toward"] == pytest.approx(1.5)
    assert r["plan_next"] == pytest.approx(0.96)
    assert r["tracking"] == pytest.approx(0.01)
