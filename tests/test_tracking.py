"""Talos walks the velocity it is asked: the reduced model and the whole body, from rest.

Each walk lasts 12 s from rest; what it achieved is its CoM's mean velocity over the last
6 s. A cell passes when the error is within 10 % of the asked speed + 0.02 m/s. Cells Talos
does not yet walk would be strict xfails with the measured figures (docs/decisions.md, "What
Talos walks when it is told", says what binds); none is left.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from steprot.errors import ConfigError
from steprot.loop import Constant, Script, Walk
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.qp import QPBuilder
from steprot.mpc.settings import MPCSettings, Weights
from steprot.plants.reduced import simulate
from steprot.plants.wholebody.profile import walk_mpc
from steprot.plants.wholebody.session import WalkCase
from steprot.plants.wholebody.settings import walk_settings
from steprot.scenario import load_scenario

DURATION = 12.0  # [s] a walk from rest
STEADY = 6.0  # [s] achieved = the mean velocity after this


def _walk_mpc():  # type: ignore[no-untyped-def]
    scenario = load_scenario("scenario_a")
    return walk_mpc(scenario.mpc, scenario.walk.get("mpc"))


def _steady_velocity(com_path: np.ndarray, sampling_time: float) -> np.ndarray:
    """(2,) mean CoM velocity from ``STEADY`` to the end of the walk [m/s]."""
    k = int(round(STEADY / sampling_time))
    return (com_path[-1] - com_path[k]) / ((len(com_path) - 1 - k) * sampling_time)


def _within(asked: tuple[float, float], achieved: np.ndarray) -> bool:
    error = float(np.hypot(*(np.asarray(asked) - achieved)))
    return error <= 0.1 * math.hypot(*asked) + 0.02


def _script(velocity: tuple[float, float]) -> Script:
    """A walk at ``velocity`` in the heading frame, the feet facing forward all along."""
    return Script([Walk(duration=DURATION, velocity=velocity)])


def test_talos_walk_compensates_the_reference_not_the_weights() -> None:
    # A velocity weight of 2-3 tracks 0.3 m/s but costs the walk its balance margin
    # (docs/decisions.md): the weights stay the scenario's, the reference is scaled.
    scenario = load_scenario("scenario_a")
    assert scenario.mpc.reference_gain == 1.0  # the paper's scenario tracks its reference
    mpc = _walk_mpc()
    assert mpc.weights == Weights()
    assert mpc.reference_gain == pytest.approx(1.33)


@pytest.mark.parametrize("velocity", [(0.3, 0.0), (-0.3, 0.0)])
def test_reduced_talos_tracks_forward_and_backward(velocity: tuple[float, float]) -> None:
    mpc = _walk_mpc()
    run = simulate(WalkingMPC(mpc), reference_velocity=_script(velocity), duration=DURATION)
    achieved = _steady_velocity(run.loop.com_path, mpc.sampling_time)
    assert _within(velocity, achieved), achieved


def _heading_frame_velocity(result, sampling_time: float) -> np.ndarray:  # type: ignore[no-untyped-def]
    """(2,) mean CoM velocity after ``STEADY`` in the heading frame (forward, left) [m/s].

    The heading of a period is the mean yaw of the last two landed feet at its start.
    """
    landings = result.loop.landings
    path = result.loop.com_path
    k0 = int(round(STEADY / sampling_time))
    out = []
    for k in range(k0, len(path) - 1):
        yaws = [0.0, 0.0] + [g.landed.yaw for g in landings if g.time <= k * sampling_time]
        psi = math.atan2(
            math.sin(yaws[-1]) + math.sin(yaws[-2]), math.cos(yaws[-1]) + math.cos(yaws[-2])
        )
        d = (path[k + 1] - path[k]) / sampling_time
        c, s = math.cos(psi), math.sin(psi)
        out.append([c * d[0] + s * d[1], -s * d[0] + c * d[1]])
    return np.mean(out, axis=0)


@pytest.mark.parametrize(
    ("velocity", "turn_rate_deg"),
    [((-0.3, 0.0), 0.0), ((0.3, 0.0), 15.0), ((0.0, 0.0), 20.0)],
)
def test_whole_body_tracks_backward_turning_and_turning_on_the_spot(
    walk_runner,  # type: ignore[no-untyped-def]
    velocity: tuple[float, float],
    turn_rate_deg: float,
) -> None:
    mpc = _walk_mpc()
    case = WalkCase(mpc=mpc, walk=walk_settings(), duration=DURATION)
    rate = math.radians(turn_rate_deg)
    script = Script([Walk(duration=DURATION, velocity=velocity, turn_rate=rate)])
    result = walk_runner.run(case, reference=script)
    assert not result.extras.fell
    landings = result.loop.landings
    assert max(g.position_error for g in landings) < 0.02
    assert max(g.yaw_error for g in landings) < math.radians(2.0)
    assert _within(velocity, _heading_frame_velocity(result, mpc.sampling_time))
    yaws = np.unwrap([g.landed.yaw for g in landings if g.time >= STEADY])
    span = landings[-1].time - next(g.time for g in landings if g.time >= STEADY)
    achieved_rate = (yaws[-1] - yaws[0]) / span
    assert abs(achieved_rate - rate) <= 0.1 * abs(rate) + math.radians(2.0)


def test_reduced_talos_side_steps_with_the_feet_forward() -> None:
    mpc = _walk_mpc()
    run = simulate(WalkingMPC(mpc), reference_velocity=_script((0.0, 0.1)), duration=10.0)
    assert run.loop.com_path[-1][1] - run.loop.com_path[0][1] >= 0.8


def test_reduced_talos_constant_sideways_reference_holding_the_heading() -> None:
    mpc = _walk_mpc()
    sideways = Constant(np.array([0.0, 0.1]), heading=0.0)
    run = simulate(WalkingMPC(mpc), reference_velocity=sideways, duration=10.0)
    assert run.loop.com_path[-1][1] - run.loop.com_path[0][1] >= 0.8
    assert max(abs(g.landed.yaw) for g in run.loop.landings) < math.radians(5.0)


def test_whole_body_constant_sideways_reference_holding_the_heading(walk_runner) -> None:  # type: ignore[no-untyped-def]
    case = WalkCase(mpc=_walk_mpc(), walk=walk_settings(), duration=10.0)
    result = walk_runner.run(case, reference=Constant(np.array([0.0, 0.1]), heading=0.0))
    assert not result.extras.fell
    assert result.loop.com_path[-1][1] - result.loop.com_path[0][1] >= 0.8


def test_a_constant_reference_without_a_heading_turns_the_feet_to_the_motion() -> None:
    """The paper's alignment term: a sideways velocity turns the robot, which walks forward."""
    mpc = _walk_mpc()
    run = simulate(WalkingMPC(mpc), reference_velocity=(0.0, 0.1), duration=10.0)
    assert abs(run.loop.landings[-1].landed.yaw) > math.radians(60.0)


@pytest.mark.parametrize("heading", [math.nan, math.inf])
def test_a_constant_reference_heading_must_be_finite(heading: float) -> None:
    with pytest.raises(ConfigError, match="a reference heading is a finite yaw"):
        Constant(np.array([0.0, 0.1]), heading=heading)


@pytest.mark.parametrize("left", [0.1, -0.1])
def test_whole_body_side_steps(walk_runner, left: float) -> None:  # type: ignore[no-untyped-def]
    # To the right the first swing foot (the left one) steps narrow first: 0.85 m, not 1.0.
    mpc = _walk_mpc()
    case = WalkCase(mpc=mpc, walk=walk_settings(), duration=10.0)
    result = walk_runner.run(case, reference=Script([Walk(duration=10.0, velocity=(0.0, left))]))
    assert not result.extras.fell
    moved = result.loop.com_path[-1][1] - result.loop.com_path[0][1]
    assert math.copysign(1.0, left) * moved >= 0.8


@pytest.mark.parametrize("plant", ["reduced", "whole body"])
def test_a_scripted_diagonal_keeps_both_components_within_ten_percent(  # type: ignore[no-untyped-def]
    walk_runner, plant: str
) -> None:
    # (0.3, 0.1) with the feet facing forward: before the footstep reference the lateral
    # part was dropped (0.22, -0.01 m/s).
    mpc = _walk_mpc()
    script = Script([Walk(duration=10.0, velocity=(0.3, 0.1))])
    if plant == "reduced":
        path = simulate(WalkingMPC(mpc), reference_velocity=script, duration=10.0).loop.com_path
    else:
        case = WalkCase(mpc=mpc, walk=walk_settings(), duration=10.0)
        result = walk_runner.run(case, reference=script)
        assert not result.extras.fell
        path = result.loop.com_path
    moved = path[-1] - path[0]
    assert np.all(np.abs(moved - np.array([3.0, 1.0])) <= 0.1 * np.array([3.0, 1.0])), moved


def _footstep_targets(settings, velocity: tuple[float, float]) -> np.ndarray:  # type: ignore[no-untyped-def]
    """(J, 2) where the footstep reference draws the free steps, the heading along x [m]."""
    builder = QPBuilder(settings)
    objective = builder.objectives[0]
    state = np.zeros((2, 3))
    support = np.zeros(2)
    yaws = np.zeros(settings.free_steps)
    heading = np.array([0.3, 0.0])
    args = (state, support, np.asarray(velocity, dtype=float), yaws, heading, 1)
    _, without, _ = objective.build(*args, footsteps=None)
    _, with_steps, _ = objective.build(*args, footsteps=0.0)
    layout = builder.layout
    pull = without - with_steps  # w_s times the targets on the step columns, 0 elsewhere
    return np.stack([pull[layout.step(a)] for a in range(2)], axis=1) / settings.footstep_weight


def test_a_negative_footstep_cap_is_refused() -> None:
    with pytest.raises(ConfigError, match="footstep_lateral"):
        MPCSettings(footstep_lateral=-0.1)


def test_the_footstep_reference_asks_no_stride_beyond_its_caps() -> None:
    # Uncapped, 0.6-1.0 m/s forward and 0.5 backward asked strides the CoM box cannot follow
    # and Talos fell (docs/decisions.md): the strides are made of the capped reference.
    mpc = _walk_mpc()
    assert mpc.footstep_weight > 0.0
    caps = {"forward": mpc.footstep_forward, "backward": mpc.footstep_backward}
    assert caps == {"forward": pytest.approx(0.5), "backward": pytest.approx(0.4)}
    step = mpc.samples_per_step * mpc.sampling_time
    gain = mpc.reference_gain  # the MPC hands the objective the scaled reference
    fast = _footstep_targets(mpc, (1.0 * gain, 0.0))
    at_cap = _footstep_targets(mpc, (0.5 * gain, 0.0))
    assert fast == pytest.approx(at_cap)
    assert np.diff(fast[:, 0], prepend=0.0) == pytest.approx([0.5 * step] * mpc.free_steps)
    slow = _footstep_targets(mpc, (0.3 * gain, 0.0))
    assert np.diff(slow[:, 0], prepend=0.0) == pytest.approx([0.3 * step] * mpc.free_steps)
    back = _footstep_targets(mpc, (-0.5 * gain, 0.0))
    assert np.diff(back[:, 0], prepend=0.0) == pytest.approx([-0.4 * step] * mpc.free_steps)
    # Beyond the lateral cap a diagonal keeps its direction: both parts scaled alike.
    diagonal = _footstep_targets(mpc, (0.3 * gain, 0.3 * gain))
    stride = diagonal[0] - np.array([0.0, -2.0 * mpc.footstep_offset])  # from a left support
    assert stride == pytest.approx([mpc.footstep_lateral * step] * 2)


def test_reduced_talos_diagonal_keeps_both_components() -> None:
    # A constant reference: the feet turn towards the motion (18°) and walk it.
    mpc = _walk_mpc()
    run = simulate(WalkingMPC(mpc), reference_velocity=(0.3, 0.1), duration=10.0)
    moved = run.loop.com_path[-1] - run.loop.com_path[0]
    assert np.all(np.abs(moved - np.array([3.0, 1.0])) <= 0.1 * np.array([3.0, 1.0]))
