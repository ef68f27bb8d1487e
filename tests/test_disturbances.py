"""Pushes and model errors: what they do to the simulated robot, and the inputs rejected."""

from __future__ import annotations

import copy
import dataclasses
import json
import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np
import pytest
from robot_fixtures import TALOS

from steprot.campaign.pushes import (
    MAP_ANGLES,
    MAP_SHARES,
    PUSH_STEP,
    PushTask,
    _walk,
    map_points,
    measure_point,
    tasks_for,
)
from steprot.cli import main
from steprot.errors import ConfigError
from steprot.loop import Observer, Outcome, Stand, Walk
from steprot.loop.disturbances import (
    Disturbances,
    Push,
    RandomPushes,
    disturbances_from_table,
    push_stream,
)
from steprot.mpc.settings import MPCSettings
from steprot.plants.mujoco import robot as robot_model
from steprot.plants.mujoco.model_error import ModelError, model_error_applied
from steprot.plants.reduced import ReducedPlant
from steprot.plants.wholebody.result import WalkSummary
from steprot.plants.wholebody.session import WalkCase, WalkRunner, case_from_scenario
from steprot.plants.wholebody.stepping import BasePushes
from steprot.scenario import load_scenario


def _base_case(duration: float) -> WalkCase:
    case = case_from_scenario(load_scenario("scenario_a"), crowd_id=None)
    return dataclasses.replace(case, duration=duration, navigation={})


@pytest.mark.parametrize("payload", [0.0, 10.0])
@pytest.mark.parametrize("dv", [(0.0, 0.5), (-0.3, 0.2)])
def test_a_push_changes_the_com_velocity_by_dv(
    talos_world_model: mujoco.MjModel, dv: tuple[float, float], payload: float
) -> None:
    """Talos in the air, without gravity, its servos holding the stand pose: the push (and
    nothing else) changes its CoM velocity by Δv, a payload included in its mass."""
    model = copy.deepcopy(talos_world_model)
    model.opt.gravity[:] = 0.0
    data = mujoco.MjData(model)
    base = model.body(TALOS.names.base_body).id
    with model_error_applied(model, ModelError(payload_kg=payload), TALOS) as mass:
        mujoco.mj_resetDataKeyframe(model, data, TALOS.stand_keyframe(model))
        data.qpos[2] += 1.0  # no contact
        mujoco.mj_forward(model, data)
        push = BasePushes((Push(0.01, dv, 0.05),), mass)
        mujoco.mj_subtreeVel(model, data)
        before = data.subtree_linvel[base, :2].copy()
        dt = model.opt.timestep
        for k in range(50):
            push(data, (k + 1) * dt)
            mujoco.mj_step(model, data)
        mujoco.mj_subtreeVel(model, data)
        change = data.subtree_linvel[base, :2] - before
    assert mass == pytest.approx(90.272 + payload, abs=0.01)
    assert len(push.applied) == 1
    assert np.linalg.norm(change - np.asarray(dv)) <= 0.1 * math.hypot(*dv), change
    assert change == pytest.approx(dv, abs=1e-3)  # in fact to the mm/s


class _CoMVelocity(Observer):
    """The robot's CoM velocity [m/s] at every IK step, by time."""

    def __init__(self) -> None:
        self.at: dict[float, np.ndarray] = {}

    def on_frame(self, frame) -> None:  # type: ignore[no-untyped-def]
        data = frame.data
        mujoco.mj_subtreeVel(data.model, data)
        base = data.model.body(TALOS.names.base_body).id
        self.at[round(frame.time, 4)] = data.subtree_linvel[base, :2].copy()


@pytest.mark.parametrize(
    ("standing", "dv", "low"),
    [(True, (0.0, 0.5), 0.6), (False, (0.5, 0.0), 0.6)],
    ids=["standing-left", "walking-forward"],
)
def test_on_its_feet_the_ground_takes_a_share_of_a_push(
    walk_runner: WalkRunner, standing: bool, dv: tuple[float, float], low: float
) -> None:
    """On the floor the feet's friction resists a 20 ms push: the CoM velocity changes by
    0.6 to 1 times Δv, in its direction (measured: 0.77 standing left, resting midway between
    the soles, 0.85 walking forward)."""
    at, length = 3.0, 0.02
    case = _base_case(3.3)
    if standing:
        case = dataclasses.replace(case, script=(Stand(5.0),))
    else:
        case = dataclasses.replace(case, speed=0.3)
    probe = _CoMVelocity()
    pushed = dataclasses.replace(case, disturbances=Disturbances((Push(at, dv, length),)))
    result = walk_runner.run(pushed, observers=[probe])
    assert result.extras.disturbances["pushes"][0]["at_s"] == at
    change = probe.at[round(at + length, 4)] - probe.at[at]
    along = float(change @ np.asarray(dv)) / math.hypot(*dv) ** 2
    assert low <= along <= 1.0, change


def test_the_echo_gives_the_pushes_applied_and_their_impulse(walk_runner: WalkRunner) -> None:
    pushes = (Push(1.0, (0.2, 0.0)), Push(30.0, (0.0, 0.2)))  # the second after the walk
    result = walk_runner.run(
        dataclasses.replace(_base_case(2.0), disturbances=Disturbances(pushes))
    )
    echo = result.extras.disturbances
    assert [p["at_s"] for p in echo["pushes"]] == [1.0]
    mass = echo["mass_kg"]
    assert mass == pytest.approx(90.27, abs=0.01)
    assert echo["pushes"][0]["impulse_ns"] == pytest.approx([0.2 * mass, 0.0], abs=1e-3)
    assert echo["model_error"]["payload_kg"] == 0.0


def test_random_pushes_follow_the_seed() -> None:
    d = Disturbances(random_pushes=RandomPushes(0.3))
    a = d.schedule(200.0, push_stream(2018, 3))
    assert a == d.schedule(200.0, push_stream(2018, 3))
    assert a != d.schedule(200.0, push_stream(2018, 4))
    assert a != d.schedule(200.0, push_stream(2019, 3))
    assert 5 <= len(a) <= 40  # 0.1 Hz over 198 s: 19.8 expected
    assert all(p.at_s >= 2.0 and p.speed == pytest.approx(0.3) for p in a)
    assert all(p.duration_s == 0.1 for p in a)
    # A shorter walk keeps the same first pushes.
    short = d.schedule(50.0, push_stream(2018, 3))
    assert short == tuple(p for p in a if p.at_s < 50.0)
    # Each crowd's case carries its own stream.
    scenario = load_scenario("scenario_a")
    cases = [case_from_scenario(scenario, crowd_id=i) for i in (0, 1, 0)]
    streams = [c.push_stream for c in cases]
    assert streams[0] == streams[2] != streams[1]


def test_the_payload_changes_mujoco_not_the_ik(walk_runner: WalkRunner) -> None:
    """+3 kg on the chest: MuJoCo's robot weighs 3 kg more during the walk, the IK's (Placo)
    does not, and the cached world is as before after it."""
    case = _base_case(0.5)
    model = walk_runner.world(case).model
    base = model.body(TALOS.names.base_body).id
    before = {n: getattr(model, n).copy() for n in ("body_subtreemass", "body_mass", "body_ipos")}
    seen: list[float] = []

    class Mass(Observer):
        def on_frame(self, frame) -> None:  # type: ignore[no-untyped-def]
            seen.append(float(frame.data.model.body_subtreemass[base]))

    loaded = dataclasses.replace(case, model_error=ModelError(payload_kg=3.0))
    result = walk_runner.run(loaded, observers=[Mass()])
    assert min(seen) == max(seen) == pytest.approx(before["body_subtreemass"][base] + 3.0)
    assert result.extras.disturbances["mass_kg"] == pytest.approx(seen[0], abs=1e-3)
    ik = walk_runner.ik(case, walk_runner.world(case))
    assert ik.robot.total_mass() == pytest.approx(before["body_subtreemass"][base], abs=1e-3)
    for name, value in before.items():
        np.testing.assert_array_equal(getattr(model, name), value, err_msg=name)


class _Standing(Observer):
    """The robot's CoM height [m] and the legs' largest share of their force limit, by time."""

    def __init__(self) -> None:
        self.com_z: dict[float, float] = {}
        self.load: dict[float, float] = {}

    def on_frame(self, frame) -> None:  # type: ignore[no-untyped-def]
        data = frame.data
        model = data.model
        base = model.body(TALOS.names.base_body).id
        legs = [model.actuator(robot_model.actuator_name(j)).id for j in TALOS.leg_joints]
        share = np.abs(data.actuator_force[legs]) / model.actuator_forcerange[legs, 1]
        self.com_z[round(frame.time, 4)] = float(data.subtree_com[base, 2])
        self.load[round(frame.time, 4)] = float(share.max())


def test_an_unknown_payload_does_not_throw_talos_up_while_it_settles(
    walk_runner: WalkRunner,
) -> None:
    """+10 kg on the chest: the settle starts from the IK's own CoM, not the heavier robot's
    (2.1 cm higher), so the first servo targets hold the keyframe's pose: no leg actuator
    at its force limit, the CoM never above where it starts (it was thrown 6 cm up)."""
    probe = _Standing()
    case = dataclasses.replace(_base_case(0.1), model_error=ModelError(payload_kg=10.0))
    walk_runner.run(case, observers=[probe])
    first = [t for t in probe.com_z if t <= -1.9]  # the first 0.1 s of the 2 s settle
    assert max(probe.load[t] for t in first) < 0.5
    assert max(probe.com_z[t] for t in first) <= probe.com_z[first[0]] + 1e-3


def test_with_10_kg_it_does_not_know_talos_stands_and_walks_straight(
    walk_runner: WalkRunner,
) -> None:
    """+10 kg on the chest, unknown to the MPC and the IK: Talos stands 3 s, its CoM within
    3 cm of h (0.80 m; measured 0.819: the payload lifts it), then walks 6 steps straight,
    each landing within the walk's tolerances."""
    loaded = ModelError(payload_kg=10.0)
    probe = _Standing()
    stand = dataclasses.replace(_base_case(3.0), script=(Stand(3.0),), model_error=loaded)
    h = stand.mpc.robot.com_height
    result = walk_runner.run(stand, observers=[probe])
    assert result.outcome is Outcome.COMPLETED, result.event
    standing = [z for t, z in probe.com_z.items() if t >= 0.0]
    assert max(abs(z - h) for z in standing) < 0.03
    walk = dataclasses.replace(_base_case(4.8), speed=0.3, model_error=loaded)
    result = walk_runner.run(walk, observers=[probe])
    assert result.outcome is Outcome.COMPLETED, result.event
    assert len(result.landings) >= 6
    summary = WalkSummary.of(result)
    assert summary.max_step_position_error_m <= summary.step_position_tolerance
    assert summary.max_step_yaw_error_deg <= summary.step_yaw_tolerance_deg
    assert summary.foot_crossings == 0


def test_the_reduced_plant_takes_a_push_as_a_velocity_jump() -> None:
    from steprot.loop import Case, run

    settings = MPCSettings()
    calm = run(Case(settings, 2.0, (0.3, 0.0)), ReducedPlant(settings))
    push = Push(1.05, (0.0, 0.2))
    pushed = run(Case(settings, 2.0, (0.3, 0.0)), ReducedPlant(settings, pushes=(push,)))
    a, b = calm.extras.states, pushed.extras.states
    np.testing.assert_array_equal(a[:11], b[:11])  # identical up to t = 1.0 s
    # Over the period of the push (the same jerk, it was planned before): Δv exactly.
    assert b[11, 1, 1] - a[11, 1, 1] == pytest.approx(0.2, abs=1e-9)


def test_the_reduced_plant_takes_a_push_as_a_force_over_its_duration() -> None:
    """``push_forces``: a 0.1 s push of 0.2 m/s from 1.05 s is a constant 2 m/s² on the CoM
    over 1.05–1.15 s. At 1.1 s (the jerk of that period planned at 1.0 s, before the push)
    it has added half its Δv and ``a t²/2`` of position; a jump would have added all of it."""
    from steprot.loop import Case, run

    settings = MPCSettings()
    calm = run(Case(settings, 2.0, (0.3, 0.0)), ReducedPlant(settings))
    push = Push(1.05, (0.0, 0.2), 0.1)
    plant = ReducedPlant(settings, pushes=(push,), push_forces=True)
    pushed = run(Case(settings, 2.0, (0.3, 0.0)), plant)
    a, b = calm.extras.states, pushed.extras.states
    np.testing.assert_array_equal(a[:11], b[:11])  # identical up to t = 1.0 s
    assert b[11, 1, 1] - a[11, 1, 1] == pytest.approx(0.1, abs=1e-9)
    assert b[11, 1, 0] - a[11, 1, 0] == pytest.approx(0.5 * 2.0 * 0.05**2, abs=1e-9)
    assert b[11, 1, 2] == pytest.approx(a[11, 1, 2], abs=1e-12)  # the plan's acceleration


class _Given(Observer):
    """The states the MPC was given and the jerks executed, period by period."""

    def __init__(self) -> None:
        self.states: list[np.ndarray] = []
        self.jerks: list[np.ndarray] = []

    def on_tick(self, tick: Any) -> None:
        self.states.append(np.array(tick.state))
        self.jerks.append(np.array(tick.command.jerk))


@pytest.mark.parametrize("delay_ms", [50.0, 100.0, 150.0])
def test_the_reduced_plants_mpc_is_told_the_state_as_old_as_the_delay(delay_ms: float) -> None:
    """``ComSensing(delay_ms=d)``: the state given at t is the true state at t − d, exactly
    (the true states at the periods' ends, integrated on by the jerk executed after them)."""
    from steprot.loop import Case, run
    from steprot.mpc.model import integrate
    from steprot.plants.reduced import ComSensing

    settings = MPCSettings()
    given = _Given()
    plant = ReducedPlant(settings, sensing=ComSensing(delay_ms=delay_ms))
    result = run(Case(settings, 3.0, (0.3, 0.0)), plant, observers=[given])
    true = result.extras.states  # at 0, 0.1, 0.2, ... s
    tau, d = settings.sampling_time, 1e-3 * delay_ms
    periods = int(round(d // tau))
    rest = d - periods * tau
    checked = 0
    for k in range(len(given.states)):
        j = k - periods - (1 if rest > 1e-9 else 0)  # the period the delayed instant is in
        if j < 0:
            np.testing.assert_allclose(given.states[k], true[0], atol=1e-12)
            continue
        expected = integrate(true[j], given.jerks[j], tau - rest) if rest > 1e-9 else true[j]
        np.testing.assert_allclose(given.states[k], expected, atol=1e-12)
        checked += 1
    assert checked > 20


def test_the_reduced_plants_noise_follows_its_stream_and_size() -> None:
    """``ComSensing`` noise: drawn from ``noise_stream`` (a rerun draws the same), of the
    set standard deviations on the position and the velocity, the acceleration exact."""
    from steprot.loop import Case, run
    from steprot.plants.reduced import ComSensing

    settings = MPCSettings()
    sensing = ComSensing(com_noise_m=0.005, com_velocity_noise_mps=0.02)

    def walk(stream: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
        given = _Given()
        plant = ReducedPlant(settings, sensing=sensing, noise_stream=stream)
        result = run(Case(settings, 10.0, (0.3, 0.0)), plant, observers=[given])
        n = len(given.states)
        return np.array(given.states), result.extras.states[:n]

    a, true = walk((7, 3))
    b, _ = walk((7, 3))
    c, _ = walk((7, 4))
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    error = a - true
    assert np.std(error[:, :, 0]) == pytest.approx(0.005, rel=0.2)
    assert np.std(error[:, :, 1]) == pytest.approx(0.02, rel=0.2)
    np.testing.assert_allclose(error[:, :, 2], 0.0, atol=1e-12)


def test_a_reduced_campaign_takes_the_scenarios_pushes_and_sensing() -> None:
    """``steprot experiment`` runs: ``[disturbances]`` pushes and ``[sensing]`` noise and
    delay reach the reduced plant; a bad sensing value is refused, naming its key."""
    from steprot.campaign.execute import reduced_sensing, simulate_run
    from steprot.campaign.records import RunKey

    base = load_scenario("scenario_a")
    key = RunKey("safe", 30.0, 1, 0)
    calm = simulate_run(base, key)
    pushed = dataclasses.replace(
        base, extras={**base.extras, "disturbances": {"pushes": [{"at_s": 5.0, "dv": [0, 0.3]}]}}
    )
    run_pushed = simulate_run(pushed, key)
    k = int(round(5.0 / base.mpc.sampling_time))
    np.testing.assert_array_equal(calm.extras.states[: k + 1], run_pushed.extras.states[: k + 1])
    assert not np.array_equal(calm.extras.states[k + 1], run_pushed.extras.states[k + 1])
    sensed = dataclasses.replace(base, extras={**base.extras, "sensing": {"delay_ms": 10}})
    assert not np.array_equal(simulate_run(sensed, key).extras.states, calm.extras.states)
    assert reduced_sensing({"estimator": "kinematic"}) is None  # the whole body's key only
    with pytest.raises(ConfigError, match=r"sensing\.delay_ms"):
        reduced_sensing({"delay_ms": -1})
    with pytest.raises(ConfigError, match=r"sensing\.com_noise_m"):
        reduced_sensing({"com_noise_m": "x"})
    with pytest.raises(ConfigError, match=r"sensing.*com_nois_m.*com_noise_m"):
        reduced_sensing({"com_nois_m": 0.01})  # misspelt: refused, the valid keys listed
    with pytest.raises(ConfigError, match=r"sensing\.estimator"):
        reduced_sensing({"estimator": "kalman"})


def test_the_reduced_plant_walks_out_of_a_push_with_a_step_cut_short() -> None:
    """Pushed forward by 0.5 m/s at 1.05 s (the second step, 0.8–1.6 s): at the step's own
    time the MPC has no plan and the CoP leaves the foot; with ``early_touchdown`` the loop
    lands the step 0.2 s sooner, takes the cut plan's phase, and the later steps keep their
    0.8 s, every constraint held."""
    from steprot.loop import Case, run

    push = Push(1.05, (0.5, 0.0))
    fixed = MPCSettings()
    result = run(Case(fixed, 4.0, (0.3, 0.0)), ReducedPlant(fixed, pushes=(push,)))
    assert result.loop.event is not None and "CoP" in result.loop.event.message
    cut = MPCSettings(early_touchdown=2)
    result = run(Case(cut, 4.0, (0.3, 0.0)), ReducedPlant(cut, pushes=(push,)))
    assert result.loop.event is None
    assert result.loop.early_touchdowns == 1
    times = [landing.time for landing in result.loop.landings]
    np.testing.assert_allclose(times, [0.8, 1.4, 2.2, 3.0, 3.8], atol=1e-9)


def test_a_push_of_0_3_at_45_percent_of_a_single_support_is_walked_out_of(
    walk_runner: WalkRunner,
) -> None:
    for task in (_cell("45%", "inward"), _cell("45%", "outward")):
        walk = _walk(task, 0.3, walk_runner)
        assert walk["passed"], (task.direction, walk)


def test_an_early_outward_push_is_caught_by_the_soft_balance_plan(
    walk_runner: WalkRunner,
) -> None:
    """Outward at 20 % of a single support, 0.25 m/s, the step timing fixed: with
    ``soft_balance`` the steps that have no plan step out to catch the CoM; with the last
    plan executed instead the sway grows from step to step and Talos falls
    (docs/disturbances.md)."""
    fixed = _with_mpc(_cell("20%", "outward"), early_touchdown=None)
    walk = _walk(fixed, 0.25, walk_runner)
    assert walk["passed"], walk
    walk = _walk(_with_mpc(fixed, soft_balance=None), 0.25, walk_runner)
    assert walk["outcome"] == "fell", walk


def test_an_early_outward_push_of_0_4_is_caught_by_a_step_cut_short(
    walk_runner: WalkRunner,
) -> None:
    """Outward at 20 % of a single support, 0.4 m/s: with ``early_touchdown`` the swing foot
    lands sooner, where it catches the CoM, and Talos walks on; at the step's own time, the
    soft-balance plan still there, it falls (docs/disturbances.md)."""
    task = _cell("20%", "outward")
    walk = _walk(task, 0.4, walk_runner)
    assert walk["passed"], walk
    walk = _walk(_with_mpc(task, early_touchdown=None), 0.4, walk_runner)
    assert walk["outcome"] == "fell", walk


def test_a_standing_talos_pushed_off_its_feet_steps_and_stays_up(
    walk_runner: WalkRunner,
) -> None:
    """Standing, pushed forward by 0.6 m/s: with ``step_out`` the robot, asked to stand,
    takes the MPC's step once its capture point is 3 cm beyond its feet, and stands again;
    holding both feet down it falls (docs/disturbances.md)."""
    task = _cell("standing", "forward")
    walk = _walk(task, 0.6, walk_runner)
    assert walk["passed"] and walk["steps_after"] >= 1, walk
    stop = dataclasses.replace(task.walk.walk.stop, step_out=None)
    held = dataclasses.replace(task.walk, walk=dataclasses.replace(task.walk.walk, stop=stop))
    walk = _walk(dataclasses.replace(task, walk=held), 0.6, walk_runner)
    assert walk["outcome"] == "fell", walk


def test_the_push_map_covers_the_step_in_the_tables_frame() -> None:
    """Every tenth of the pushed step in eight directions, named as the table names them."""
    points = map_points(0.4)
    assert len(points) == len(MAP_SHARES) * len(MAP_ANGLES) == 88
    walk = points[0].task.walk
    period = walk.mpc.step_duration
    by = {(p.share, p.angle_deg): p for p in points}
    assert by[(0.0, 0)].task.at_s == pytest.approx(PUSH_STEP * period)
    assert by[(1.0, 0)].task.at_s == pytest.approx((PUSH_STEP + 1) * period)
    # The plan's double supports at the step's ends, its single support between.
    assert [by[(s, 0)].support for s in MAP_SHARES] == ["double"] + ["single"] * 9 + ["double"]
    # 90°: the table's outward push, 270°: its inward one, 0°: forward.
    table = {t.direction: t.unit for t in tasks_for(0.5) if t.phase == "45%"}
    for angle, name in ((0, "forward"), (90, "outward"), (180, "backward"), (270, "inward")):
        np.testing.assert_allclose(by[(0.5, angle)].task.unit, table[name], atol=1e-12)
    with pytest.raises(ConfigError, match=r"--map 0.0 is invalid"):
        map_points(0.0)


def test_a_point_of_the_map_is_one_walk_judged_as_a_cell() -> None:
    """A 0.3 m/s forward push mid-step is walked out of; 1.5 m/s outward is not."""
    points = {(p.share, p.angle_deg): p for p in map_points(0.3)}
    entry = measure_point(points[(0.5, 0)])
    assert entry["passed"] and entry["steps_after"] >= 6, entry
    assert (entry["share"], entry["angle_deg"], entry["support"]) == (0.5, 0, "single")
    strong = dataclasses.replace(points[(0.5, 90)], dv=1.5)
    entry = measure_point(strong)
    assert not entry["passed"], entry


def test_the_map_refuses_a_plot(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["pushes", "--map", "0.3", "--plot", "map.png"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1 and "--plot draws the table" in err[0], err


def test_the_reduced_table_pushes_the_walks_mpc_alone_on_its_real_sole() -> None:
    """``--model reduced``: the walking cells only, on the whole-body walk's own MPC, the push
    a force over its 0.1 s. Outward at 20 % 0.3 m/s is walked out of, and 0.4 m/s is too as
    a velocity jump the next MPC step sees whole, but not as a force (the plan made during
    the push carries the CoP over the sole's edge); inward, where the swing foot cannot step
    across the stance foot, the MPC has no plan and the CoP it then needs leaves the real
    0.221 x 0.134 m sole (the MPC plans on the effective 0.18 x 0.10 m one)."""
    from steprot.campaign.pushes import _reduced_run
    from steprot.loop import Case, run

    tasks = tasks_for(0.5, model="reduced")
    assert {t.phase for t in tasks} == {"20%", "45%", "70%"} and len(tasks) == 12
    assert tasks[0].walk.walking_mpc == tasks_for(0.5)[0].walk.walking_mpc
    cells = {(t.phase, t.direction): t for t in tasks}
    task = cells[("20%", "outward")]
    outward = _walk(task, 0.3)
    assert outward["passed"] and outward["steps_after"] >= 6, outward
    assert not _walk(task, 0.4)["passed"]
    push = Push(task.at_s, (0.0, 0.4), 0.1)
    settings = task.walk.walking_mpc
    jump = run(
        Case(settings, task.walk.duration, task.walk.reference(), stop_on_event=True),
        ReducedPlant(settings, pushes=(push,)),
    )
    assert jump.outcome is Outcome.COMPLETED, jump.event
    task = cells[("20%", "inward")]
    inward = _walk(task, 0.4)
    assert not inward["passed"] and inward["outcome"] == "failure", inward
    result = _reduced_run(task.walk, (Push(task.at_s, (0.0, -0.4), 0.1),))
    assert "CoP in the support foot" in result.event
    assert settings.robot.foot_width == pytest.approx(0.10)
    with pytest.raises(ConfigError, match=r"--model 'body' is unknown"):
        tasks_for(0.5, model="body")


def test_the_reduced_table_command_says_its_model(capsys: pytest.CaptureFixture[str]) -> None:
    assert main(["pushes", "--model", "reduced", "--map", "1.5", "--json", "--quiet"]) == 0
    data = json.loads(capsys.readouterr().out)
    assert data["model"] == "reduced" and len(data["map"]) == 88
    # 1.5 m/s outward at mid-step is beyond any step the MPC can take.
    by = {(e["share"], e["angle_deg"]): e for e in data["map"]}
    assert not by[(0.5, 90)]["passed"]


def _cell(phase: str, direction: str) -> PushTask:
    """The 0.5 m/s push table's cell of that phase and direction."""
    (task,) = [t for t in tasks_for(0.5) if t.phase == phase and t.direction == direction]
    return task


def _with_mpc(task: PushTask, **changes: Any) -> PushTask:
    """A push cell whose walk's MPC settings are changed."""
    mpc = dataclasses.replace(task.walk.mpc, **changes)
    return dataclasses.replace(task, walk=dataclasses.replace(task.walk, mpc=mpc))


def test_tables_are_read_and_checked() -> None:
    d = disturbances_from_table(
        {"pushes": [{"at_s": 4, "dv": [0, 0.3]}], "random_pushes": {"dv_max": 0.2}}
    )
    assert d.pushes == (Push(4.0, (0.0, 0.3), 0.1),)
    assert d.random_pushes == RandomPushes(0.2, 0.1)
    with pytest.raises(ConfigError, match=r"disturbances\.pushes\[0\]\.duration_s = -1"):
        disturbances_from_table({"pushes": [{"at_s": 4, "dv": [0, 0.3], "duration_s": -1}]})
    with pytest.raises(ConfigError, match=r"disturbances\.random_pushes\.dv_max = -0.1"):
        disturbances_from_table({"random_pushes": {"dv_max": -0.1}})
    with pytest.raises(ConfigError, match=r"unknown key 'disturbances\.push'"):
        disturbances_from_table({"push": []})


def _scenario(tmp_path: Path, text: str) -> str:
    path = tmp_path / "s.toml"
    path.write_text("duration = 1.0\n" + text)
    return str(path)


BAD = [
    (["--push", "1:2"], "argument --push: '1:2' is invalid: expected AT:DVX:DVY[:DURATION]"),
    (["--push", "a:0:0"], "argument --push: 'a:0:0' is invalid"),
    (["--push", "1:0:0.3:-0.1"], "the DURATION > 0 s"),
    (["--push", "-1:0:0.3"], "the time AT must be >= 0 s"),
    (["--random-pushes", "-0.3"], "argument --random-pushes: -0.3 is invalid"),
    (["--friction", "0"], "argument --friction: 0 is invalid: expected a number > 0"),
    (["--friction", "-1"], "argument --friction: -1 is invalid"),
    (["--payload", "-20"], "--payload: model_error.payload_kg = -20 is invalid: torso_2_link"),
]


@pytest.mark.parametrize(("argv", "message"), BAD, ids=[" ".join(a) for a, _ in BAD])
def test_bad_flags_are_one_line_and_nothing_runs(
    argv: list[str], message: str, walk_error: Callable[[list[str]], str]
) -> None:
    line = walk_error(argv)
    assert line.startswith("steprot walk: error: ") and message in line, line


@pytest.mark.parametrize(
    ("table", "message"),
    [
        ("[model_error]\nfriction = 0.0\n", "model_error.friction = 0.0 is invalid"),
        ("[model_error]\npayload_kg = -18.0\n", "model_error.payload_kg = -18 is invalid"),
        ("[model_error]\nmass_scale = 0\n", "model_error.mass_scale = 0 is invalid"),
        (
            "[disturbances]\npushes = [{at_s = 1.0, dv = [0.1]}]\n",
            "disturbances.pushes[0].dv = [0.1] is invalid",
        ),
        ("[disturbances]\nrandom_pushes = {dv_max = -1}\n", "random_pushes.dv_max = -1"),
    ],
)
def test_bad_tables_are_one_line_and_nothing_runs(
    table: str, message: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    status = main(["walk", _scenario(tmp_path, table), "--crowd", "none"])
    err = capsys.readouterr()
    assert status == 2
    (line,) = [line for line in err.err.splitlines() if line.strip()]
    assert message in line, line
    assert err.out == ""


def test_the_push_table_pushes_inside_a_single_support_towards_the_stance_foot(
    walk_runner: WalkRunner,
) -> None:
    """16 cells; 45 % of step 4's single support is t = 3.565 s (0.8 s steps, 0.1 s double
    support); during that step Talos stands on its right foot, so inward is -y."""
    from steprot.campaign.pushes import PUSH_STEP, single_support, tasks_for
    from steprot.geometry.constraints import Side

    tasks = tasks_for(0.5)
    assert len(tasks) == 16
    by = {(t.phase, t.direction): t for t in tasks}
    assert by[("45%", "inward")].at_s == pytest.approx(3.565, abs=1e-9)
    assert by[("20%", "forward")].at_s == pytest.approx(3.25 + 0.2 * 0.7, abs=1e-9)
    assert by[("45%", "inward")].unit == (0.0, -1.0)
    assert by[("45%", "outward")].unit == (0.0, 1.0)
    assert {t.direction for t in tasks if t.phase == "standing"} == {
        "left",
        "right",
        "forward",
        "backward",
    }
    walk = by[("45%", "inward")].walk
    start, end = single_support(walk, PUSH_STEP)
    result = walk_runner.run(dataclasses.replace(walk, duration=end + 0.1))
    stance = [g for g in result.landings if g.time <= start][-1]
    assert stance.landed.side == Side.RIGHT
    assert stance.time == pytest.approx(start - 0.05, abs=1e-9)


def test_a_reduced_push_at_a_period_start_leaves_the_observed_state_alone() -> None:
    from steprot.loop import Case, run

    class States(Observer):
        def __init__(self) -> None:
            self.states: list[np.ndarray] = []

        def on_tick(self, tick) -> None:  # type: ignore[no-untyped-def]
            self.states.append(tick.state.copy())  # told after the period: pushed or not

    settings = MPCSettings()
    seen = States()
    plant = ReducedPlant(settings, pushes=(Push(1.0, (0.2, 0.0)),))
    result = run(Case(settings, 1.1, (0.3, 0.0)), plant, observers=[seen])
    # The last period (t = 1.0 s) started from the state recorded at its start, unpushed.
    np.testing.assert_array_equal(seen.states[-1], result.extras.states[-2])
    assert result.extras.states[-1, 0, 1] - seen.states[-1][0, 1] > 0.15


# -- standing: where a stand rests, and a push to either side --------------------------------
def _standing(rest: str, script: tuple[Any, ...], duration: float) -> WalkCase:
    case = _base_case(duration)
    stop = dataclasses.replace(case.walk.stop, stand_rest=rest)
    return dataclasses.replace(case, script=script, walk=dataclasses.replace(case.walk, stop=stop))


def _soles_and_com(runner: WalkRunner, case: WalkCase) -> tuple[Any, dict[str, np.ndarray]]:
    from steprot.plants.wholebody.log import WalkLog

    log = WalkLog()
    result = runner.run(case, observers=[log])
    return result, log.arrays(result)


@pytest.mark.parametrize("rest", ["centre", "support"])
def test_a_stand_rests_midway_between_the_soles_or_over_the_support(
    walk_runner: WalkRunner, rest: str
) -> None:
    """A 5 s stand from the start (the walk settles over the right sole): ``"centre"``
    ends with the CoM within 1 cm of the soles' midpoint, ``"support"`` within 1 cm of the
    point 2 cm inside the right sole (``start_offset``), as a stop of an empty plan."""
    result, a = _soles_and_com(walk_runner, _standing(rest, (Stand(5.0),), 4.5))
    assert result.outcome is Outcome.COMPLETED
    soles = a["feet"][-1, :, :2]  # (left, right) sole centres at the end
    left, right = soles[0], soles[1]
    assert left[1] > right[1] + 0.1  # the left sole is the one on the left
    goal = (
        0.5 * (left + right)
        if rest == "centre"
        else right + 0.02 * (left - right) / (np.linalg.norm(left - right))
    )
    assert np.linalg.norm(a["com"][-1, :2] - goal) < 0.01


def test_a_stand_glides_back_over_the_support_sole_before_the_walk_goes_on(
    walk_runner: WalkRunner,
) -> None:
    """A 5 s stand, then 2.4 s of walking: centred, the CoM is back within 1 cm of the
    support sole's stand point when the stand ends, and the walk lands as many steps, as
    far, as one resting over that sole all along (nothing of the walk is spent gliding)."""
    script = (Stand(5.0), Walk(2.4, (0.3, 0.0)))
    walked = {}
    for rest in ("centre", "support"):
        result, a = _soles_and_com(walk_runner, _standing(rest, script, 7.4))
        assert result.outcome is Outcome.COMPLETED
        walked[rest] = (len(result.landings), float(a["com"][-1, 0]))
        if rest == "centre":
            at = int(np.searchsorted(a["t"], 5.0))
            left, right = a["feet"][at, 0, :2], a["feet"][at, 1, :2]
            goal = right + 0.02 * (left - right) / np.linalg.norm(left - right)
            assert np.linalg.norm(a["com"][at, :2] - goal) < 0.01
    assert walked["centre"][0] == walked["support"][0]
    assert walked["centre"][1] == pytest.approx(walked["support"][1], abs=0.03)


def test_a_centred_stand_takes_a_push_of_half_a_metre_per_second_to_the_side(
    walk_runner: WalkRunner,
) -> None:
    """Standing, pushed 0.5 m/s to the right (towards the sole it settled over) at 3 s:
    resting midway between the soles, Talos stays up 5 s (the push table's standing cell);
    resting over the right sole, the same push throws it (that cell was 0.35 m/s)."""
    push = Disturbances((Push(3.0, (0.0, -0.5)),))
    case = _standing("centre", (Stand(9.0),), 8.0)
    result = walk_runner.run(dataclasses.replace(case, disturbances=push))
    assert result.outcome is Outcome.COMPLETED, result.event
    assert not result.extras.fell
    over_the_sole = _standing("support", (Stand(9.0),), 8.0)
    assert walk_runner.run(dataclasses.replace(over_the_sole, disturbances=push)).extras.fell
