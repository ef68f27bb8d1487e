"""scripts/stance_slip.py reads a walk log's stance-sole yaw slip (docs/wholebody.md)."""

from __future__ import annotations

import importlib.util
import math
from pathlib import Path

import numpy as np
import pytest

SCRIPT = Path(__file__).resolve().parents[1] / "scripts" / "stance_slip.py"


def _script():  # type: ignore[no-untyped-def]
    spec = importlib.util.spec_from_file_location("stance_slip", SCRIPT)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_slip_counts_the_stance_sole_in_single_support_only(tmp_path: Path) -> None:
    t = np.arange(0.0, 3.0, 0.01)
    feet_ref = np.zeros((t.size, 2, 4))
    feet = np.zeros_like(feet_ref)
    swing = (t >= 1.0) & (t < 2.0)
    feet_ref[swing, 0, 2] = 0.05  # the left foot swings from 1 to 2 s: the right one stands
    # The right sole turns by up to 12° while it stands alone, ...
    feet[swing, 1, 3] = np.radians(12.0) * np.sin(np.pi * (t[swing] - 1.0))
    # ... the swinging left one by 40° (not a slip), and both by 30° in double support.
    feet[swing, 0, 3] = np.radians(40.0)
    feet[t >= 2.5, :, 3] = np.radians(30.0)
    path = tmp_path / "run.npz"
    np.savez(path, t=t, feet=feet, feet_ref=feet_ref)
    largest, first, end = _script().stance_slip(str(path), before_end=0.6)
    assert largest == pytest.approx(12.0, abs=0.1)
    assert first == pytest.approx(1.0 + math.asin(5.0 / 12.0) / math.pi, abs=0.011)
    assert end == pytest.approx(2.99)
    # A window that ends before the swing sees no single support.
    assert _script().stance_slip(str(path), before_end=2.5)[0] == 0.0
