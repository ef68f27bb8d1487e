"""Crowds stepped with the robot: the interface the loop reads, ORCA, what the controller sees."""

from __future__ import annotations

import math
import pickle

import numpy as np
import pytest

from steprot.crowd import CrowdSpec, SteppedCrowd, crowd_for, crowd_model
from steprot.crowd.orca import OrcaMotion
from steprot.crowd.params import OrcaParams
from steprot.errors import ConfigError
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.settings import MPCSettings
from steprot.plants.reduced import simulate


class Preferred:
    """A motion that walks the preferred velocity (the paper's crowd, stepped)."""

    def reset(self, positions: np.ndarray, velocities: np.ndarray) -> None:
        self.steps = 0

    def step(self, positions, velocities, preferred, robot, dt):
        self.steps += 1
        return preferred, preferred


class TurnsBackAfter(Preferred):
    """Walks its preferred velocity until ``at_s``, then the opposite one."""

    def __init__(self, at_s: float):
        self.at_s, self.time = at_s, 0.0

    def step(self, positions, velocities, preferred, robot, dt):
        self.time += dt
        v = -preferred if self.time > self.at_s + 1e-9 else preferred
        return v, v


def _head_on(visible: bool, offset: float = 0.05) -> SteppedCrowd:
    """One ORCA pedestrian 4 m ahead of a standing robot, walking at it at 1 m/s."""
    motion = OrcaMotion(OrcaParams(), 0.3, np.array([1.0]))
    return SteppedCrowd([[4.0, offset]], [[-1.0, 0.0]], motion, period=0.1, robot_visible=visible)


def _walk_past_a_standing_robot(crowd: SteppedCrowd, seconds: float = 8.0) -> np.ndarray:
    for k in range(int(round(seconds / 0.1))):
        crowd.advance(round(0.1 * k, 9), [0.0, 0.0], [0.0, 0.0])
    return crowd.track()[1][:, 0]


def test_constant_velocity_is_the_drawn_crowd_itself() -> None:
    spec = CrowdSpec(size=5)
    crowd = crowd_for(spec, 7, 3)
    assert crowd_model(crowd, spec, period=0.1, robot_radius=0.3) is crowd


def test_a_stepped_crowd_walking_its_preferred_velocity_is_the_papers_crowd() -> None:
    drawn = crowd_for(CrowdSpec(size=8), 2018, 0)
    stepped = SteppedCrowd(drawn.initial, drawn.velocities, Preferred(), period=0.1)
    for k in range(50):
        t = round(0.1 * k, 9)
        stepped.advance(t, [0.0, 0.0], [0.0, 0.0])
        for s in (t, t + 0.03, t + 0.1):  # at a period start, within it, at its end
            np.testing.assert_allclose(stepped.positions(s), drawn.positions(s), atol=1e-12)
        np.testing.assert_array_equal(stepped.velocities, drawn.velocities)
    # A past time replays what was walked.
    np.testing.assert_allclose(stepped.positions(1.25), drawn.positions(1.25), atol=1e-12)


def test_an_orca_pedestrian_avoids_a_visible_robot_and_walks_through_an_invisible_one() -> None:
    seen = _walk_past_a_standing_robot(_head_on(visible=True))
    unseen = _walk_past_a_standing_robot(_head_on(visible=False))
    # Visible: it steps aside to pass at the sum of the radii (0.3 + 0.3 m) and CrowdNav's
    # 1 cm added to each, then walks on.
    assert np.hypot(seen[:, 0], seen[:, 1]).min() == pytest.approx(0.62, abs=0.005)
    assert np.abs(seen[:, 1]).max() > 0.5 and seen[-1, 0] < -2.5
    # Invisible: straight through, on its line.
    assert np.abs(unseen[:, 1] - 0.05).max() < 1e-6
    assert np.hypot(unseen[:, 0], unseen[:, 1]).min() < 0.06


def test_orca_walks_towards_goals_and_stops_there() -> None:
    motion = OrcaMotion(OrcaParams(), 0.3, np.array([1.0, 1.0]))
    crowd = SteppedCrowd(
        [[-3.0, 0.1], [3.0, -0.1]],
        [[1.0, 0.0], [-1.0, 0.0]],
        motion,
        period=0.1,
        goals=[[3.0, 0.1], [-3.0, -0.1]],
        robot_visible=False,
    )
    path = _walk_past_a_standing_robot(crowd, 15.0)
    end = crowd.positions(15.0)
    np.testing.assert_allclose(end, [[3.0, 0.1], [-3.0, -0.1]], atol=0.05)
    _, positions, _ = crowd.track()
    gap = np.linalg.norm(positions[:, 0] - positions[:, 1], axis=1)
    assert gap.min() > 0.62 - 1e-3  # they passed each other 2 cm apart, not touching
    assert path.shape == (150, 2)


def test_a_rerun_and_a_pickled_crowd_walk_the_same() -> None:
    first = _walk_past_a_standing_robot(_head_on(visible=True))
    crowd = _head_on(visible=True)
    _walk_past_a_standing_robot(crowd, 3.0)
    crowd.reset()
    again = _walk_past_a_standing_robot(crowd)
    copy = pickle.loads(pickle.dumps(_head_on(visible=True)))
    copy.reset()
    np.testing.assert_array_equal(first, again)
    np.testing.assert_array_equal(first, _walk_past_a_standing_robot(copy))


def test_a_crowd_steps_forward_only() -> None:
    crowd = _head_on(visible=True)
    crowd.advance(1.0, [0.0, 0.0], [0.0, 0.0])
    with pytest.raises(ValueError, match="forward only"):
        crowd.advance(0.5, [0.0, 0.0], [0.0, 0.0])


def test_the_controller_sees_no_future_pedestrian_state() -> None:
    """Two crowds that agree up to 3 s and then differ give the same plans up to 3 s."""
    settings = MPCSettings(dtheta=math.radians(30), iterations=1)
    mpc = WalkingMPC(settings)
    start = np.array([[4.0, 0.4], [6.0, -1.0]])
    preferred = np.array([[-0.5, 0.0], [-0.5, 0.3]])
    runs = []
    for motion in (Preferred(), TurnsBackAfter(3.0)):
        crowd = SteppedCrowd(start, preferred, motion, period=0.1)
        runs.append(simulate(mpc, duration=6.0, crowd=crowd, stop_on_event=False))
    a, b = (r.extras for r in runs)
    upto = a.times <= 3.0 + 1e-9
    np.testing.assert_array_equal(a.states[upto], b.states[upto])
    np.testing.assert_array_equal(a.pedestrians[upto], b.pedestrians[upto])
    # After it the pedestrians differ, and so does the robot's plan.
    assert not np.array_equal(a.states, b.states)


def test_a_stepped_reduced_walk_runs_among_orca_pedestrians() -> None:
    spec = CrowdSpec(size=20, model="orca")
    crowd = crowd_model(crowd_for(spec, 2018, 0), spec, period=0.1, robot_radius=0.3)
    assert isinstance(crowd, SteppedCrowd)
    run = simulate(WalkingMPC(MPCSettings()), duration=8.0, crowd=crowd)
    drawn = crowd_for(spec, 2018, 0)
    # The pedestrians left their drawn straight lines (they met each other and the robot).
    assert np.abs(run.extras.pedestrians[-1] - drawn.positions(run.extras.times[-1])).max() > 0.1
    assert run.extras.max_violation <= 1e-6


def test_bad_crowd_models_are_config_errors() -> None:
    with pytest.raises(ConfigError, match=r"crowd.model = 'rvo' is not a crowd model; valid"):
        CrowdSpec(model="rvo")
    with pytest.raises(ConfigError, match="time_horizon"):
        OrcaParams(time_horizon=0.0)
    with pytest.raises(ConfigError, match="goals"):
        SteppedCrowd([[0.0, 0.0]], [[1.0, 0.0]], Preferred(), period=0.1, goals=[[1.0, 2.0, 3.0]])


def _circle(size: int = 10, **placement: float) -> CrowdSpec:
    from steprot.crowd.params import Layout

    return CrowdSpec(
        size=size,
        radius=0.3,
        model="orca",
        layout="circle_crossing",
        placement=Layout(**placement),
    )


def test_circle_crossing_starts_on_the_circle_and_heads_for_the_antipode() -> None:
    spec = _circle()
    crowds = [crowd_for(spec, 5, i) for i in range(20)]
    centre = np.array([4.0, 0.0])
    for c in crowds:
        assert c.goals is not None
        off = np.abs(np.linalg.norm(c.initial - centre, axis=1) - 4.0)
        assert off.max() <= 0.5 * math.sqrt(2) + 1e-9
        np.testing.assert_allclose(c.goals, 2 * centre - c.initial, atol=1e-12)
        np.testing.assert_allclose(np.linalg.norm(c.velocities, axis=1), 1.0)
        for point in (np.zeros(2), np.array([8.0, 0.0])):
            assert np.linalg.norm(c.initial - point, axis=1).min() >= 1.0
            assert np.linalg.norm(c.goals - point, axis=1).min() >= 1.0
        gaps = np.linalg.norm(c.initial[:, None] - c.initial[None], axis=2)
        assert gaps[np.triu_indices(10, 1)].min() >= 2 * 0.3 + 1.0
    np.testing.assert_array_equal(crowd_for(spec, 5, 3).initial, crowds[3].initial)


def test_a_layout_too_crowded_to_draw_is_a_config_error() -> None:
    with pytest.raises(ConfigError, match="do not fit the circle_crossing layout"):
        crowd_for(_circle(size=40, circle_radius=1.5, noise=0.0), 0, 0)
    with pytest.raises(ConfigError, match="crowd.layout = 'ring' is not a crowd layout"):
        CrowdSpec(layout="ring")


def test_a_circle_crossing_with_five_pedestrians_reaches_its_goal() -> None:
    """The reduced model (Talos profile), ORCA pedestrians who see it, a goto 8 m ahead."""
    from steprot.loop import Case, run
    from steprot.loop.script import GoTo, Script
    from steprot.plants.reduced import ReducedPlant
    from steprot.scenario import load_scenario

    scenario = load_scenario("circle_crossing")
    settings = scenario.mpc
    spec = _circle(size=5)
    reached, gaps = [], []
    for i in range(3):
        crowd = crowd_model(crowd_for(spec, 11, i), spec, period=0.1, robot_radius=0.6)
        script = Script([GoTo((8.0, 0.0), speed=0.5)])
        navigator = scenario.navigator("sampling", settings)
        case = Case(settings, duration=40.0, reference=script, crowd=crowd, navigator=navigator)
        result = run(case, ReducedPlant(settings, crowd=crowd))
        reached.append(result.time_to_goal_s)
        gaps.append(result.loop.social.min_body_gap_m)
    assert all(t is not None and t < 40.0 for t in reached), reached
    assert all(np.isfinite(gaps)) and max(gaps) < 5.0  # it met the pedestrians on its way


def _social_head_on(visible: bool) -> SteppedCrowd:
    from steprot.crowd.params import SocialForceParams
    from steprot.crowd.social_force import SocialForceMotion

    motion = SocialForceMotion(SocialForceParams(), 0.3)
    return SteppedCrowd([[4.0, 0.05]], [[-1.0, 0.0]], motion, period=0.1, robot_visible=visible)


def test_a_social_force_pedestrian_is_pushed_aside_by_a_visible_robot_only() -> None:
    seen = _walk_past_a_standing_robot(_social_head_on(visible=True))
    unseen = _walk_past_a_standing_robot(_social_head_on(visible=False))
    assert np.abs(seen[:, 1]).max() > 0.5  # it went round
    assert np.hypot(seen[:, 0], seen[:, 1]).min() > 0.55  # without touching (0.6 apart)
    assert np.abs(unseen[:, 1] - 0.05).max() < 1e-6 and unseen[-1, 0] < -3.0
    # The crowd's positions are JuPedSim's: its velocity over a period is its displacement.
    crowd = _social_head_on(visible=True)
    _walk_past_a_standing_robot(crowd, 2.0)
    _, positions, walked = crowd.track()
    np.testing.assert_allclose(np.diff(positions[:, 0], axis=0), 0.1 * walked[:-1, 0], atol=1e-9)


def test_a_goal_scene_without_a_goal_is_one_line(tmp_path) -> None:
    from steprot.scenario import load_scenario

    scene = tmp_path / "lost.toml"
    scene.write_text('[crowd]\nlayout = "circle_crossing"\nsize = 4\n')
    with pytest.raises(ConfigError, match=r"crowd.layout = 'circle_crossing' is a goal-dir"):
        load_scenario(scene)


@pytest.mark.parametrize("name", ["circle_crossing", "crossing_flows", "head_on_flow"])
def test_the_goal_scenes_draw_their_crowds_with_goals(name: str) -> None:
    from steprot.scenario import load_scenario

    scenario = load_scenario(name)
    assert scenario.script is not None and scenario.crowd.layout == name
    crowd = crowd_for(scenario.crowd, scenario.seed, 0)
    assert crowd.size == 10 and crowd.goals is not None
    # Every pedestrian's path crosses the robot's 8 m way within 2 m of it.
    for start, goal in zip(crowd.initial, crowd.goals, strict=True):
        t = np.linspace(0.0, 1.0, 400)[:, None]
        path = start + t * (goal - start)
        on_the_way = np.abs(path[(path[:, 0] > 0) & (path[:, 0] < 8), 1])
        assert on_the_way.size and on_the_way.min() < 2.0


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ('[crowd]\nmodel = "rvo"\n', r"crowd.model = 'rvo' is not a crowd model; valid models: "),
        (
            "[crowd.orca]\nhorizon = 3.0\n",
            r"unknown key 'crowd.orca.horizon'; valid keys of \[crowd.orca\]",
        ),
        ("[crowd.orca]\ntime_horizon = -1.0\n", r"crowd.orca.time_horizon"),
        ("[crowd.social_force]\nmass = 0.0\n", r"crowd.social_force.mass"),
    ],
)
def test_a_bad_crowd_table_is_one_line_naming_its_key(tmp_path, table: str, message: str) -> None:
    from steprot.scenario import load_scenario

    scene = tmp_path / "bad.toml"
    scene.write_text(table)
    with pytest.raises(ConfigError, match=message) as raised:
        load_scenario(scene)
    assert "\n" not in str(raised.value)


def test_the_orca_point_robot_goes_round_a_pedestrian_seen_or_not() -> None:
    """CrowdNav's reference: a pedestrian walking head-on at it at 1 m/s, 5 cm off its line."""
    from steprot.crowd.baseline import point_robot

    for visible in (True, False):
        ped = SteppedCrowd(
            [[8.0, 0.05]],
            [[-1.0, 0.0]],
            OrcaMotion(OrcaParams(), 0.3, np.array([1.0])),
            period=0.1,
            goals=[[-4.0, 0.05]],
            robot_visible=visible,
            radius=0.3,
        )
        episode = point_robot(
            ped,
            (8.0, 0.0),
            speed=0.5,
            radius=0.3,
            tolerance=0.15,
            duration=40.0,
            period=0.1,
            orca=OrcaParams(),
        )
        assert episode.success and not episode.contact, (visible, episode)
        assert -1e-3 < episode.min_body_gap_m < 0.05  # they passed touching, as ORCA does
        assert episode.time_to_goal_s is not None and 15.9 <= episode.time_to_goal_s < 17.0
        off_line = np.abs(ped.track()[1][:, 0, 1] - 0.05).max()
        # Seen, the pedestrian takes its half of the avoidance; unseen, the robot all of it.
        assert (off_line > 0.1) if visible else (off_line < 1e-9), (visible, off_line)
