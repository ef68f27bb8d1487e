"""The crowd model of the paper's §V (Tables II–III)."""

from __future__ import annotations

import numpy as np
import pytest

from steprot.crowd import Crowd, CrowdSpec, crowd_for, generate, stored_crowds
from steprot.errors import ConfigError


def test_stored_crowds_reproducible_and_independent_of_count():
    spec = CrowdSpec(size=16)
    five = stored_crowds(spec, 2018, 5)
    again = stored_crowds(spec, 2018, 25)
    for a, b in zip(five, again[:5], strict=True):
        np.testing.assert_array_equal(a.initial, b.initial)
        np.testing.assert_array_equal(a.velocities, b.velocities)
    np.testing.assert_array_equal(crowd_for(spec, 2018, 3).initial, five[3].initial)
    assert not np.array_equal(five[0].initial, five[1].initial)
    assert not np.array_equal(crowd_for(spec, 2019, 0).initial, five[0].initial)


def test_generated_crowd_follows_the_tables():
    spec = CrowdSpec(size=4000)
    crowd = generate(spec, np.random.default_rng(7))
    assert crowd.size == 4000
    assert np.all(crowd.velocities[:, 0] == -0.5)
    x, y = crowd.initial.T
    assert x.min() >= 2.0 and x.max() <= 12.0 and y.min() >= -4.0 and y.max() <= 4.0
    # Uniform over the 10 x 8 m area, ṁy ~ N(0, 0.5): moments within ~5 standard errors.
    assert abs(x.mean() - 7.0) < 5 * 10 / np.sqrt(12 * 4000)
    assert abs(np.std(crowd.velocities[:, 1]) - 0.5) < 0.03
    assert abs(np.mean(crowd.velocities[:, 1])) < 5 * 0.5 / np.sqrt(4000)


def test_constant_velocity_prediction_matches_the_future_positions():
    crowd = crowd_for(CrowdSpec(size=6), 0, 0)
    offsets = 0.1 * np.arange(1, 19)
    predicted = crowd.predict(2.0, offsets)
    assert predicted.shape == (6, 18, 2)
    for i, dt in enumerate(offsets):
        np.testing.assert_allclose(predicted[:, i], crowd.positions(2.0 + dt), atol=1e-12)
    mask = crowd.in_view(2.0, (0.0, 0.0), 4.0)
    np.testing.assert_array_equal(mask, np.linalg.norm(crowd.positions(2.0), axis=1) <= 4.0)
    assert crowd.predict(2.0, offsets, mask=mask).shape == (int(mask.sum()), 18, 2)


def test_the_mpc_sees_the_crowds_field_of_view():
    """The MPC's compiled field-of-view pass selects and predicts exactly as the crowd does,
    boundary included."""
    from steprot.mpc.pedestrians import pedestrians_in_view

    crowd = crowd_for(CrowdSpec(size=40), 1, 0)
    offsets = 0.1 * np.arange(1, 19)
    for t in (0.0, 3.0, 9.0):
        centre = np.array([0.5 * t, 0.2])
        # A pedestrian exactly on the circle counts as in view in both.
        radius = float(np.linalg.norm(crowd.positions(t)[7] - centre))
        mask = crowd.in_view(t, centre, radius)
        seen = pedestrians_in_view(centre, crowd.positions(t), crowd.velocities, offsets, radius)
        assert mask[7] and 0 < mask.sum() < 40
        np.testing.assert_allclose(seen, crowd.predict(t, offsets, mask=mask), atol=1e-12)
    assert pedestrians_in_view(centre, np.zeros((0, 2)), np.zeros((0, 2)), offsets, 4.0).shape == (
        0,
        18,
        2,
    )


def test_empty_crowd():
    crowd = crowd_for(CrowdSpec(size=0), 0, 0)
    assert crowd.size == 0
    assert crowd.positions(3.0).shape == (0, 2)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"size": -1}, "size"),
        ({"size": 2.5}, "size"),
        ({"area_x": (12.0, 2.0)}, "area_x"),
        ({"velocity_y_std": -0.1}, "velocity_y_std"),
        ({"velocity_x": float("nan")}, "velocity_x"),
    ],
)
def test_bad_crowd_spec_names_the_field(kwargs, field):
    with pytest.raises(ConfigError, match=field) as info:
        CrowdSpec(**kwargs)
    assert info.value.field == field


def test_negative_seed_or_crowd_id_rejected():
    with pytest.raises(ConfigError, match="seed = -1"):
        crowd_for(CrowdSpec(), -1, 0)
    with pytest.raises(ConfigError, match="crowd_id = -2"):
        crowd_for(CrowdSpec(), 0, -2)


def test_crowd_shapes_checked():
    with pytest.raises(ConfigError, match=r"same shape \(K, 2\)"):
        Crowd(np.zeros((3, 2)), np.zeros((2, 2)))
