"""The navigation layer: the sampling navigator's choices, its robot model and its settings."""

import dataclasses
import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from steprot.errors import ConfigError
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.navigation import (
    NAVIGATORS,
    PassThrough,
    SamplingNavigator,
    SamplingSettings,
    make_navigator,
    navigator_from_table,
)

DESIRED = np.array([0.5, 0.0])
WALKING = np.array([0.38, 0.0])  # the Table I robot's speed at a 0.5 m/s reference


def _call(nav, time_s, pedestrians, velocities, *, p=(0.0, 0.0), v=WALKING, heading=0.0):
    return nav.reference(
        time_s,
        np.asarray(p, dtype=float),
        np.asarray(v, dtype=float),
        heading,
        np.asarray(pedestrians, dtype=float).reshape(-1, 2),
        np.asarray(velocities, dtype=float).reshape(-1, 2),
        DESIRED,
    )


def _closest_approach(nav, reference, pedestrian, velocity):
    """Smallest predicted distance [m] to one pedestrian under a constant reference."""
    roll = nav.motion.rollout(np.zeros(2), WALKING, 0.0, np.asarray(reference)[None], nav.times)
    future = np.asarray(pedestrian) + nav.times[:, None] * np.asarray(velocity)
    return float(np.min(np.linalg.norm(roll.positions[0] - future, axis=1)))


def test_turns_away_from_a_head_on_pedestrian():
    nav = SamplingNavigator()
    ped, vel = np.array([3.5, 0.0]), np.array([-0.5, 0.0])
    ref = _call(nav, 0.0, ped, vel)
    assert nav.engaged
    assert abs(math.atan2(ref[1], ref[0])) > math.radians(15)
    d = nav.settings.safety_distance
    assert _closest_approach(nav, DESIRED, ped, vel) < d  # walking on would collide
    assert _closest_approach(nav, ref, ped, vel) > d  # the chosen reference does not


@pytest.mark.parametrize(
    ("pedestrians", "velocities"),
    [
        (np.zeros((0, 2)), np.zeros((0, 2))),  # nobody
        ([[8.0, 0.0]], [[-0.5, 0.0]]),  # head-on but beyond the sensing radius
        ([[3.0, 3.0], [-2.0, -2.0]], [[0.0, 0.5], [-0.5, 0.0]]),  # seen, moving away
        ([[4.0, -2.5]], [[-0.5, 0.0]]),  # passing 2.5 m aside
    ],
)
def test_a_clear_path_keeps_the_desired_velocity(pedestrians, velocities):
    nav = SamplingNavigator()
    for k in range(20):
        t = 0.1 * k
        peds = np.asarray(pedestrians, dtype=float).reshape(-1, 2)
        vels = np.asarray(velocities, dtype=float).reshape(-1, 2)
        ref = _call(nav, t, peds + t * vels, vels, p=(0.038 * k, 0.0))
        assert np.array_equal(ref, DESIRED)
        assert not nav.engaged


def _symmetric_choices(nav, calls=16):
    """Lateral components chosen facing a pedestrian whose side alternates by ±2 cm."""
    lateral = []
    for k in range(calls):
        ped = [[3.5 - 0.09 * k, 0.02 * (-1) ** k]]
        lateral.append(_call(nav, 0.1 * k, ped, [[-0.5, 0.0]])[1])
    return np.sign(lateral)


def test_hysteresis_keeps_one_of_two_symmetric_choices():
    signs = _symmetric_choices(SamplingNavigator())
    assert np.all(signs == signs[0]) and signs[0] != 0


def test_without_hysteresis_the_symmetric_choice_flip_flops():
    # The property above is the hysteresis' doing: without it the same calls flip sides.
    nav = SamplingNavigator(SamplingSettings(switch_weight=0.0, switch_threshold=0.0))
    signs = _symmetric_choices(nav)
    assert np.count_nonzero(np.diff(signs)) >= 4


def test_the_desired_velocity_is_given_back_once_the_pedestrian_has_passed():
    nav = SamplingNavigator()
    _call(nav, 0.0, [[3.5, 0.0]], [[-0.5, 0.0]])
    assert nav.engaged
    ref = _call(nav, 8.0, [[-0.5, 0.0]], [[-0.5, 0.0]], p=(0.0, 1.5))
    assert np.array_equal(ref, DESIRED)
    assert not nav.engaged


@settings(max_examples=40, deadline=None)
@given(
    pedestrians=st.lists(
        st.tuples(st.floats(-5, 5), st.floats(-5, 5), st.floats(-1.5, 1.5), st.floats(-1.5, 1.5)),
        min_size=1,
        max_size=8,
    ),
    heading=st.floats(-math.pi, math.pi),
)
def test_references_respect_the_speed_limits(pedestrians, heading):
    nav = SamplingNavigator()
    data = np.array(pedestrians, dtype=float)
    ref = _call(nav, 0.0, data[:, :2], data[:, 2:], heading=heading)
    largest = max(nav.settings.speed_shares) * float(np.hypot(*DESIRED))
    assert np.hypot(*ref) <= largest + 1e-12
    # What the model predicts for it stays within the attainable speeds: the velocity lags
    # the feet's turn, so a vector reached in an older frame may lean onto the lateral axis.
    roll = nav.motion.rollout(np.zeros(2), WALKING, heading, ref[None], nav.times)
    vel = np.diff(np.vstack([np.zeros(2), roll.positions[0]]), axis=0) / nav.settings.time_step
    m = nav.motion
    bound = math.hypot(max(m.forward_speed, m.backward_speed, WALKING[0]), m.lateral_speed)
    assert np.all(np.hypot(vel[:, 0], vel[:, 1]) <= bound + 1e-9)


def test_the_model_turns_the_feet_at_most_at_the_turn_rate():
    nav = SamplingNavigator()
    refs = nav.candidates(DESIRED)
    roll = nav.motion.rollout(np.zeros(2), WALKING, 0.0, refs, nav.times)
    yaws = np.hstack([np.zeros((refs.shape[0], 1)), roll.yaws])
    steps = np.abs(np.diff(yaws, axis=1))
    assert steps.max() <= nav.settings.turn_rate * nav.settings.time_step + 1e-12
    assert steps.max() > 0.5 * nav.settings.turn_rate * nav.settings.time_step  # it does turn


def test_feet_that_cannot_turn_are_modelled_as_such():
    # An MPC with Δθ = 0 (the paper's base case, the executability sweep) keeps its yaws: the
    # navigator's model then walks without turning, and the navigator still chooses.
    fixed = MPCSettings(dtheta=0.0)
    nav = make_navigator("sampling", mpc=fixed)
    assert nav.settings.turn_rate == 0.0
    refs = nav.candidates(DESIRED)
    roll = nav.motion.rollout(np.zeros(2), WALKING, 0.3, refs, nav.times)
    assert np.all(roll.yaws == 0.3)
    ahead = np.array([[2.0, 0.0]])
    ref = _call(nav, 0.0, ahead, np.array([[-0.5, 0.0]]))
    assert np.all(np.isfinite(ref)) and not np.allclose(ref, DESIRED)


def test_reached_velocity_is_anisotropic():
    m = SamplingSettings().motion
    fast = np.array([[2.0, 0.0], [-2.0, 0.0], [0.0, 2.0]])
    v = m.reached_velocity(np.zeros(3), fast)
    assert v[0, 0] == pytest.approx(m.forward_speed)
    assert v[1, 0] == pytest.approx(-m.backward_speed)
    assert v[2, 1] == pytest.approx(m.lateral_speed)
    assert m.lateral_speed < m.backward_speed <= m.forward_speed


def test_same_inputs_give_the_same_outputs():
    rng = np.random.default_rng(7)
    peds = rng.uniform(-4, 4, size=(20, 2))
    vels = rng.normal(0.0, 0.5, size=(20, 2))

    def run():
        nav = SamplingNavigator()
        return np.array(
            [_call(nav, 0.1 * k, peds + 0.1 * k * vels, vels, p=(0.03 * k, 0.0)) for k in range(30)]
        )

    first = run()
    assert np.array_equal(first, run())
    nav = SamplingNavigator()
    again = [_call(nav, 0.1 * k, peds + 0.1 * k * vels, vels, p=(0.03 * k, 0.0)) for k in range(3)]
    nav.reset()
    after_reset = [
        _call(nav, 0.1 * k, peds + 0.1 * k * vels, vels, p=(0.03 * k, 0.0)) for k in range(30)
    ]
    assert np.array_equal(np.array(after_reset), first)
    assert np.array_equal(np.array(again), first[:3])


def test_pass_through_and_the_registry():
    assert set(NAVIGATORS) >= {"none", "sampling"}
    none = make_navigator("none")
    assert isinstance(none, PassThrough)
    assert np.array_equal(_call(none, 0.0, [[1.0, 0.0]], [[-0.5, 0.0]]), DESIRED)
    nav = navigator_from_table({"name": "sampling", "horizon": 4.0, "speed_shares": [0.0, 1.0]})
    assert isinstance(nav, SamplingNavigator)
    assert nav.settings.horizon == 4.0 and nav.settings.speed_shares == (0.0, 1.0)
    assert isinstance(navigator_from_table(None), PassThrough)


def test_settings_follow_the_mpc():
    box = RobotParams(foot_separation=0.20, step_forward=0.35, step_backward=0.10, step_width=0.30)
    mpc = MPCSettings(robot=box, safety_distance=1.2)
    s = SamplingSettings.for_mpc(mpc, horizon=6.0)
    assert s.backward_speed == pytest.approx(0.10 / 0.8)
    assert s.forward_speed == SamplingSettings().forward_speed  # 0.35 / 0.8 is more
    assert s.lateral_speed == pytest.approx((0.30 - 0.20) / 1.6)
    assert s.safety_distance == 1.2 and s.horizon == 6.0
    slow_turn = dataclasses.replace(mpc, dtheta=math.radians(15))
    assert SamplingSettings.for_mpc(slow_turn).turn_rate == pytest.approx(math.radians(7.5) / 0.8)
    nav = make_navigator("sampling", mpc=mpc)
    assert isinstance(nav, SamplingNavigator) and nav.settings.safety_distance == 1.2


def test_a_robots_own_navigator_settings_replace_the_matched_ones_and_a_scenario_replaces_them():
    robot = RobotParams(navigation=(("forward_speed", 0.25), ("horizon", 7.0)))
    mpc = MPCSettings(robot=robot)
    s = SamplingSettings.for_mpc(mpc)
    assert s.forward_speed == 0.25 and s.horizon == 7.0
    assert s.sensing_radius == SamplingSettings().sensing_radius  # not set: the default
    nav = navigator_from_table({"name": "sampling", "horizon": 4.0}, mpc=mpc)
    assert isinstance(nav, SamplingNavigator)
    assert nav.settings.horizon == 4.0 and nav.settings.forward_speed == 0.25


@pytest.mark.parametrize(
    ("kwargs", "pattern"),
    [
        ({"horizon": 0.0}, r"SamplingSettings\.horizon = 0\.0 is invalid: .* > 0"),
        ({"sensing_radius": -1.0}, r"sensing_radius = -1\.0 is invalid"),
        ({"collision_weight": -1.0}, r"collision_weight = -1\.0 is invalid: .* >= 0"),
        ({"switch_threshold": math.inf}, r"switch_threshold = inf is invalid"),
        ({"headings": 3}, r"headings = 3 is invalid: it must be an integer in 4\.\.360"),
        ({"headings": 12.5}, r"headings = 12\.5 is invalid"),
        ({"speed_shares": ()}, r"speed_shares = \(\) is invalid"),
        (
            {"speed_shares": (0.5, 3.0)},
            r"speed_shares = \(0\.5, 3\.0\) is invalid at item 1 \(3\.0\): .* in \[0, 2\]",
        ),
        ({"heading_reference": 1.5}, r"heading_reference = 1\.5 is invalid: .* in \[0, 1\]"),
        ({"heading_reference": "a"}, r"heading_reference = 'a' is invalid: .* number in \[0, 1\]"),
        ({"speed_shares": (0.5, True)}, r"speed_shares = \(0\.5, True\) is invalid"),
        ({"horizon": "5"}, r"horizon = '5' is invalid"),
        ({"time_step": 6.0}, r"time_step = 6\.0 exceeds horizon = 5\.0"),
    ],
)
def test_settings_errors(kwargs, pattern):
    with pytest.raises(ConfigError, match=pattern) as info:
        SamplingSettings(**kwargs)
    assert info.value.field == next(iter(kwargs))


def test_unknown_navigator_and_setting():
    with pytest.raises(ConfigError, match=r"unknown navigator 'astar'; valid navigators: none"):
        make_navigator("astar")
    with pytest.raises(ConfigError, match=r"unknown setting 'horizn' .* valid settings: .*horizon"):
        make_navigator("sampling", horizn=4.0)
    with pytest.raises(ConfigError, match=r"navigator 'none' takes no settings; got horizon"):
        navigator_from_table({"horizon": 4.0})
    with pytest.raises(ConfigError, match=r"navigation\.name = 3 is invalid"):
        navigator_from_table({"name": 3})
    with pytest.raises(
        ConfigError, match=r"speed_shares = 1\.0 is invalid: it must be a .*list"
    ) as e:
        navigator_from_table({"name": "sampling", "speed_shares": 1.0})
    assert e.value.field.endswith("speed_shares")


def test_the_model_averages_over_the_mpcs_gait_cycle():
    slow = MPCSettings(samples_per_step=10)  # 1.0 s steps
    assert SamplingSettings.for_mpc(slow).cycle == pytest.approx(2.0)
