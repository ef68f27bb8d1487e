"""The walking MPC: closed-loop gait, turning, the SQP's violations, the QP's structure."""

import dataclasses
import math

import numpy as np
import pytest

from steprot.errors import ConfigError
from steprot.geometry.constraints import (
    Side,
    com_box_margin,
    leg_crossing_margin,
    rectangle_margin,
)
from steprot.loop import Outcome
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.layout import Iterate, Support
from steprot.mpc.plan import Footstep, Plan, QPStatus, Violations
from steprot.mpc.settings import MPCSettings
from steprot.mpc.solvers import solve
from steprot.plants.reduced import simulate

TOL = 1e-9  # [m] what counts as satisfying a constraint (solver round-off is ~1e-12)


def keep_qps(mpc: WalkingMPC) -> list:
    """Subscribe to the MPC's QPs: the list fills with (qp, solution or None) per QP."""
    qps: list = []
    mpc.qp_observers.append(lambda qp, result: qps.append((qp, result.x)))
    return qps


def reference_violations(mpc: WalkingMPC, state, support, iterate, phase) -> Violations:
    """The MPC's true-constraint violations computed point by point with steprot.geometry."""
    st = mpc.settings
    r = st.robot
    traj = mpc.builder.trajectory(state, iterate)
    positions = np.vstack([support.position, iterate.steps])  # (J + 1, 2)
    yaws = np.concatenate([[support.yaw], iterate.yaws])
    sides = support.side * (-1.0) ** np.arange(st.free_steps + 1)
    k = mpc.builder.step_of_sample(phase)
    cop = rectangle_margin(traj.cop, positions[k], yaws[k], r.foot_length, r.foot_width)
    com = com_box_margin(traj.com, positions[k], yaws[k], sides[k], r.stride_length, r.stride_width)
    cross = leg_crossing_margin(positions[1:], positions[:-1], yaws[:-1], sides[:-1], r.separation)
    cap = rectangle_margin(traj.capture, positions[-1], yaws[-1], r.foot_length, r.foot_width)
    return Violations(
        cop=float(max(0.0, -cop.min())),
        com=float(max(0.0, -com.min())),
        crossing=float(max(0.0, -cross.min())),
        capture=float(max(0.0, -float(cap))),
    )


def _turning_reference(t: float) -> np.ndarray:
    return np.array([0.5, 0.0]) if t < 3.0 else np.array([0.0, 0.5])


@pytest.mark.parametrize("dtheta_deg", [0.0, 30.0])
def test_straight_walk_settles_at_the_speed_the_com_box_allows(dtheta_deg):
    """10 s, no pedestrians, ċ_ref = (0.5, 0): a steady forward gait below the reference.

    On a foot the CoM is sampled S = 8 times over (S - 1) τ = 0.7 s and must stay within
    ±L/2 = ±0.15 m along it (10): it travels at most L = 0.3 m in 0.7 s, so the steady speed
    is about L / ((S - 1) τ) = 0.43 m/s at most, below the 0.5 m/s reference.
    """
    st = MPCSettings(method="safe", dtheta=math.radians(dtheta_deg))
    run = simulate(WalkingMPC(st), duration=10.0, reference_velocity=(0.5, 0.0))
    assert run.outcome is Outcome.COMPLETED
    assert run.extras.max_violation <= TOL  # CoP in the real foot, CoM in the real box, always
    assert run.n_infeasible == 0
    yaws = np.array([s.yaw for s in run.extras.steps])
    assert np.abs(np.degrees(yaws)).max() < 1.0
    # Within each stance the CoM moves at most L along the foot: exact, from (10).
    r = st.robot
    for k, step in enumerate(run.extras.steps[:-1]):
        on = run.extras.support == k
        along = run.extras.com[on] @ np.array([math.cos(step.yaw), math.sin(step.yaw)])
        assert along.max() - along.min() <= r.stride_length + TOL
    # Steady: the last four strides agree within 5 mm, and the speed is near the bound.
    x = np.array([s.position[0] for s in run.extras.steps])
    strides = np.diff(x)[-4:]
    assert strides.max() - strides.min() < 5e-3
    speed = (x[-1] - x[-5]) / (4 * st.step_duration)
    bound = r.stride_length / ((st.samples_per_step - 1) * st.sampling_time)
    assert 0.8 * bound < speed <= bound < 0.5
    # Walking straight: the feet stay within a lane.
    y = np.array([s.position[1] for s in run.extras.steps[-6:]])
    assert np.ptp(y[0::2]) < 0.02 and np.ptp(y[1::2]) < 0.02


def test_turn_of_the_reference_turns_the_feet():
    """ċ_ref turns by 90° after 3 s: the safe method turns the feet by ≤ Δθ/2 a step and
    every executed sample satisfies the nonlinear constraints; with Δθ = 0 no foot turns."""
    dtheta = math.radians(30.0)
    run = simulate(
        WalkingMPC(MPCSettings(method="safe", dtheta=dtheta)),
        duration=12.0,
        reference_velocity=_turning_reference,
    )
    assert run.outcome is Outcome.COMPLETED and run.extras.max_violation <= TOL
    yaws = np.array([s.yaw for s in run.extras.steps])
    assert np.abs(np.diff(yaws)).max() <= dtheta / 2 + TOL
    assert abs(math.degrees(yaws[-1]) - 90.0) < 5.0  # facing the new direction
    assert np.all(np.diff(yaws) >= -math.radians(1.0))  # turning one way
    fixed = simulate(
        WalkingMPC(MPCSettings(method="safe", dtheta=0.0)),
        duration=12.0,
        reference_velocity=_turning_reference,
    )
    assert fixed.outcome is Outcome.COMPLETED
    assert max(abs(s.yaw) for s in fixed.extras.steps) < 1e-12  # Δθ = 0: the interval is a point
    # It still goes the new way, sideways.
    com = fixed.extras.com
    assert com[-1, 1] - com[len(com) // 2, 1] > 0.5  # sideways, slowly


def test_sqp_with_one_iteration_violates_and_reports_it():
    """The SQP's plan after I = 1 violates the true constraints in the turn, and says so;
    the safe method's plans never do; more iterations shrink the SQP's violation."""
    worst = {}
    for method, iterations in (("sqp", 1), ("sqp", 5), ("safe", 1)):
        st = MPCSettings(method=method, dtheta=math.radians(40.0), iterations=iterations)
        run = simulate(
            WalkingMPC(st), duration=8.0, reference_velocity=_turning_reference, stop_on_event=False
        )
        worst[(method, iterations)] = np.nanmax(run.plan_violations)
    assert worst[("sqp", 1)] > 1e-2  # centimetres outside a foot or box
    assert worst[("sqp", 5)] < worst[("sqp", 1)] / 10
    assert worst[("safe", 1)] <= TOL


def _random_instance(rng, mpc):
    """A support foot, phase, state and crowd around a robot walking at ~0.4 m/s."""
    side = Side(rng.choice([1, -1]))
    yaw = rng.uniform(-0.3, 0.3)
    support = Footstep(np.array([0.0, 0.0]), yaw, side, (yaw, yaw))
    lateral = -side * np.array([-math.sin(yaw), math.cos(yaw)])
    state = np.zeros((2, 3))
    state[:, 0] = lateral * rng.uniform(0.02, 0.12) + rng.uniform(-0.05, 0.05, 2)
    state[:, 1] = np.array([0.35, 0.0]) + rng.normal(0, 0.05, 2)
    peds = np.column_stack([rng.uniform(1.5, 4.0, 6), rng.uniform(-3, 3, 6)])
    vels = np.column_stack([np.full(6, -0.5), rng.normal(0, 0.5, 6)])
    return state, support, int(rng.integers(0, 8)), peds, vels


@pytest.mark.parametrize("iterations", [1, 3])
def test_every_safe_iterate_satisfies_the_nonlinear_constraints(iterations):
    """The paper's central claim, on random states and crowds: each Newton iterate of the safe
    method satisfies (2), (6), (10) and (15) with its actual yaws."""
    rng = np.random.default_rng(7)
    mpc = WalkingMPC(MPCSettings(method="safe", dtheta=math.radians(45), iterations=iterations))
    solved = 0
    for _ in range(40):
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        mpc.reset()
        plan = mpc.step(
            state, support, phase, (0.5, 0.0), pedestrian_positions=peds, pedestrian_velocities=vels
        )
        for rep in plan.iterates:
            if rep.status is QPStatus.OPTIMAL:
                solved += 1
                assert rep.violations is not None and rep.max_violation <= TOL
    assert solved >= 20


def test_safe_footstep_rows_do_not_depend_on_the_yaw():
    """Safe QP: no footstep row has a yaw column; SQP: the linearised rows do."""
    rng = np.random.default_rng(3)
    for method, expect in (("safe", False), ("sqp", True)):
        mpc = WalkingMPC(MPCSettings(method=method))
        qps = keep_qps(mpc)
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        mpc.step(
            state, support, phase, (0.5, 0.0), pedestrian_positions=peds, pedestrian_velocities=vels
        )
        qp, _ = qps[0]
        yaw_cols = qp.A[:, mpc.layout.yaw]
        footstep = np.concatenate([qp.rows[k] for k in ("cop", "com", "capture", "crossing")])
        assert bool(np.any(yaw_cols[footstep] != 0)) is expect
        assert qp.n_variables == 42
        assert np.all(np.linalg.eigvalsh(qp.H) > 0)
        np.testing.assert_allclose(
            qp.hessian_factor.T @ qp.H @ qp.hessian_factor, np.eye(42), atol=1e-8
        )


@pytest.mark.parametrize("solver", ["piqp", "daqp"])
def test_other_solvers_agree_with_quadprog(solver):
    rng = np.random.default_rng(11)
    mpc = WalkingMPC(MPCSettings())
    qps = keep_qps(mpc)
    compared = 0
    for _ in range(10):
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        mpc.reset()
        qps.clear()
        mpc.step(
            state, support, phase, (0.5, 0.0), pedestrian_positions=peds, pedestrian_velocities=vels
        )
        qp, x = qps[0]
        other = solve(qp, solver)
        if x is None:
            assert other.status is not QPStatus.OPTIMAL
            continue
        assert other.status is QPStatus.OPTIMAL
        np.testing.assert_allclose(other.x, x, atol=1e-4)
        compared += 1
    assert compared >= 5


def test_screening_gives_the_full_solution_and_infeasible_is_a_status():
    rng = np.random.default_rng(5)
    mpc = WalkingMPC(MPCSettings())
    qps = keep_qps(mpc)
    full = None
    while full is None or full.x is None:  # a feasible instance
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        mpc.reset()
        qps.clear()
        mpc.step(
            state, support, phase, (0.5, 0.0), pedestrian_positions=peds, pedestrian_velocities=vels
        )
        qp, x = qps[0]
        full = solve(qp, "quadprog")
    # A warm start far from the optimum: screening must recover the same point.
    screened = solve(qp, "quadprog", warm_start=np.zeros(42), screening=0.01)
    np.testing.assert_allclose(screened.x, full.x, atol=1e-9)
    # A pedestrian standing on the robot for the whole horizon: no feasible plan.
    plan = mpc.step(
        state,
        support,
        (phase + 1) % 8,
        (0.5, 0.0),
        pedestrian_positions=state[:, 0][None, :],
        pedestrian_velocities=np.zeros((1, 2)),
    )
    assert not plan.feasible
    assert plan.iterates[-1].status is QPStatus.INFEASIBLE


def test_fast_violation_check_matches_the_geometry_oracle():
    """The MPC's row-based true-constraint check equals the point-by-point geometry check,
    on SQP iterates that do violate the constraints."""
    rng = np.random.default_rng(2)
    mpc = WalkingMPC(MPCSettings(method="sqp", dtheta=math.radians(45)))
    seen_violation = False
    for _ in range(30):
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        mpc.reset()
        plan = mpc.step(
            state, support, phase, (0.1, 0.4), pedestrian_positions=peds, pedestrian_velocities=vels
        )
        if not plan.feasible:
            continue
        from steprot.mpc.layout import Iterate, Support

        sup = Support(support.position, support.yaw, int(support.side))
        it = Iterate(
            plan.jerk,
            np.array([f.position for f in plan.footsteps[1:]]),
            np.array([f.yaw for f in plan.footsteps[1:]]),
        )
        fast = mpc.violations(state, sup, it, phase)
        ref = reference_violations(mpc, state, sup, it, phase)
        for name in ("cop", "com", "crossing", "capture"):
            assert getattr(fast, name) == pytest.approx(getattr(ref, name), abs=1e-12)
        seen_violation |= ref.max > 1e-3
    assert seen_violation


def test_pedestrian_rows_are_the_half_planes_tangent_at_the_guess():
    """Each pedestrian row of a built QP is (13) with the normal from the predicted pedestrian
    to the CoM guess: at any z its slack equals the geometric half-plane margin, which is the
    exact clearance |c - m| - D where c is the guess itself and never exceeds it elsewhere."""
    from steprot.geometry.constraints import pedestrian_margin
    from steprot.mpc.layout import Iterate, Support
    from steprot.mpc.pedestrians import pedestrians_in_view

    rng = np.random.default_rng(4)
    mpc = WalkingMPC(MPCSettings())
    st, b = mpc.settings, mpc.builder
    times = st.sampling_time * np.arange(1, st.horizon + 1)
    for _ in range(20):
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        sup = Support(support.position, support.yaw, int(support.side))
        predicted = pedestrians_in_view(state[:, 0], peds, vels, times, st.fov_radius)
        assert predicted.shape[0] > 0
        guess_it = Iterate(
            rng.normal(0, 2, (st.horizon, 2)), rng.normal(0, 0.3, (2, 2)), np.zeros(2)
        )
        guess = b.com(state, guess_it)
        intervals = np.array([[-0.2, 0.2], [-0.2, 0.2]])
        qp = b.build(
            phase, state, sup, (0.5, 0.0), intervals, guess_it, predicted, guess, (0.5, 0.0)
        )
        rows = qp.rows["pedestrians"]
        assert np.all(np.isneginf(qp.lower[rows]))
        normal = (guess[None] - predicted) / np.linalg.norm(guess[None] - predicted, axis=2)[
            ..., None
        ]
        for z_it in (
            guess_it,
            Iterate(rng.normal(0, 2, (st.horizon, 2)), np.zeros((2, 2)), np.zeros(2)),
        ):
            slack = (qp.upper[rows] - qp.A[rows] @ z_it.vector()).reshape(predicted.shape[:2])
            com = b.com(state, z_it)  # (N, 2)
            margin = pedestrian_margin(com[None], predicted, normal, st.safety_distance)
            np.testing.assert_allclose(slack, margin, atol=1e-9)
            clearance = np.linalg.norm(com[None] - predicted, axis=2) - st.safety_distance
            assert np.all(margin <= clearance + 1e-9)
            if z_it is guess_it:
                np.testing.assert_allclose(margin, clearance, atol=1e-9)


def _fresh_steps(mpcs, state, support, phase, peds, vels):
    """One step of each MPC from a reset, on the same state and crowd, at 0.5 m/s ahead."""
    plans = []
    for mpc in mpcs:
        mpc.reset()
        plans.append(
            mpc.step(
                state,
                support,
                phase,
                (0.5, 0.0),
                pedestrian_positions=peds,
                pedestrian_velocities=vels,
            )
        )
    return plans


def test_the_pedestrian_buffer_keeps_its_room_when_a_plan_can_and_gives_it_up_before_d():
    """With ``pedestrian_buffer`` b a step plans as if D were D + b when that has a plan, and
    otherwise as without the buffer: the same plan, the same reports, feasible exactly when
    the plain step is."""
    rng = np.random.default_rng(11)
    buffer = 0.3
    plain = WalkingMPC(MPCSettings())
    roomy = WalkingMPC(MPCSettings(pedestrian_buffer=buffer))
    wide = WalkingMPC(MPCSettings(safety_distance=plain.settings.safety_distance + buffer))
    kept = given_up = 0
    for _ in range(30):
        state, support, phase, peds, vels = _random_instance(rng, plain)
        peds = peds - np.array([0.6, 0.0])  # nearer: D + b binds in some of them
        p, r, w = _fresh_steps((plain, roomy, wide), state, support, phase, peds, vels)
        assert r.feasible == p.feasible
        same_as = w if w.feasible else p
        np.testing.assert_allclose(r.jerk, same_as.jerk, atol=1e-9)
        assert [i.status for i in r.iterates] == [i.status for i in same_as.iterates]
        kept += w.feasible
        given_up += p.feasible and not w.feasible
    assert kept and given_up


def test_a_soft_pedestrian_buffer_keeps_d_hard_and_gives_up_only_what_its_weight_lets_go():
    """With ``pedestrian_buffer_weight`` a step has a plan exactly when the plain step has one;
    its plan keeps D, and keeps at least as much of the buffer as the plain plan does, more
    as the weight grows."""
    from steprot.mpc.pedestrians import pedestrians_in_view

    rng = np.random.default_rng(11)
    buffer = 0.3
    plain = WalkingMPC(MPCSettings())
    light, heavy = (
        WalkingMPC(MPCSettings(pedestrian_buffer=buffer, pedestrian_buffer_weight=w))
        for w in (10.0, 1e4)
    )
    st = plain.settings
    times = st.sampling_time * np.arange(1, st.horizon + 1)
    gained = 0
    for _ in range(30):
        state, support, phase, peds, vels = _random_instance(rng, plain)
        peds = peds - np.array([0.6, 0.0])
        predicted = pedestrians_in_view(state[:, 0], peds, vels, times, st.fov_radius)
        p, lo, hi = _fresh_steps((plain, light, heavy), state, support, phase, peds, vels)
        assert lo.feasible == hi.feasible == p.feasible
        if not p.feasible or not predicted.shape[0]:
            continue
        gaps = [
            np.linalg.norm(plan.com[1:][None] - predicted, axis=2).min() for plan in (p, lo, hi)
        ]
        assert min(gaps) >= st.safety_distance - 1e-6  # D is kept hard by all three
        assert gaps[2] >= gaps[0] - 1e-6  # the heavy buffer never gives up more than none
        assert gaps[2] >= gaps[1] - 1e-6
        gained += gaps[2] > gaps[0] + 0.01
    assert gained


def test_the_pedestrian_margin_widens_every_distance_the_half_planes_keep():
    """With ``pedestrian_margin`` m the pedestrian rows are those of D + m, at the settings'
    D and at a fallback's lower distance alike; every other row is unchanged."""
    from steprot.mpc.layout import Iterate, Support
    from steprot.mpc.pedestrians import pedestrians_in_view

    rng = np.random.default_rng(7)
    plain = WalkingMPC(MPCSettings())
    margin = WalkingMPC(MPCSettings(pedestrian_margin=0.05))
    wider = WalkingMPC(MPCSettings(safety_distance=1.05))
    st = plain.settings
    times = st.sampling_time * np.arange(1, st.horizon + 1)
    for _ in range(5):
        state, support, phase, peds, vels = _random_instance(rng, plain)
        sup = Support(support.position, support.yaw, int(support.side))
        predicted = pedestrians_in_view(state[:, 0], peds, vels, times, st.fov_radius)
        it = Iterate(rng.normal(0, 2, (st.horizon, 2)), rng.normal(0, 0.3, (2, 2)), np.zeros(2))
        guess = plain.builder.com(state, it)
        intervals = np.array([[-0.2, 0.2], [-0.2, 0.2]])
        args = (phase, state, sup, (0.5, 0.0), intervals, it, predicted, guess, (0.5, 0.0))
        a, b, c = (m.builder.build(*args) for m in (margin, wider, plain))
        rows = a.rows["pedestrians"]
        np.testing.assert_allclose(a.upper, b.upper, atol=1e-12)
        np.testing.assert_allclose(a.A, b.A, atol=1e-12)
        assert np.all(a.upper[rows] < c.upper[rows])  # each half-plane 5 cm further out
        others = np.ones(len(c.upper), dtype=bool)
        others[rows] = False
        np.testing.assert_array_equal(a.upper[others], c.upper[others])
        low = margin.builder.build(*args, distance=0.8)
        np.testing.assert_allclose(low.upper, plain.builder.build(*args, distance=0.85).upper)


def _turning_step(settings: MPCSettings, *, phases: int, turn: float, speed: float) -> list:
    """Plans of one step's phases 0..phases-1 while the reference turns by ``turn`` [rad] a
    sample (closed loop on the reduced model, right foot down)."""
    from steprot.mpc.model import integrate

    mpc = WalkingMPC(settings)
    foot = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    x = np.zeros((2, 3))
    plans = []
    for phase in range(phases):
        heading = turn * phase
        plans.append(
            mpc.step(x, foot, phase, speed * np.array([math.cos(heading), math.sin(heading)]))
        )
        x = integrate(x, plans[-1].jerk[0], 0.1)
    return plans


def test_step_box_and_step_lock():
    """The step box bounds every executed step in the previous foot's frame (safe at any yaw
    of the interval), and a locked first step does not move in the last samples of a swing."""
    from steprot.mpc.settings import RobotParams

    robot = RobotParams(
        foot_length=0.221,
        foot_width=0.134,
        foot_separation=0.2,
        step_forward=0.25,
        step_backward=0.05,
        step_width=0.28,
    )
    st = MPCSettings(robot=robot, dtheta=math.radians(30), step_lock=2)
    mpc = WalkingMPC(st)
    run = simulate(mpc, duration=12.0, reference_velocity=_turning_reference)
    assert run.outcome is Outcome.COMPLETED and run.extras.max_violation <= TOL
    for a, b in zip(run.extras.steps[:-1], run.extras.steps[1:], strict=True):
        c, s = math.cos(a.yaw), math.sin(a.yaw)
        d = b.position - a.position
        along, lateral = c * d[0] + s * d[1], abs(-s * d[0] + c * d[1])
        assert -0.05 - TOL <= along <= 0.25 + TOL
        assert 0.2 - TOL <= lateral <= 0.28 + TOL
    # Unbounded, the same walk takes longer steps: the box is active.
    free = simulate(
        WalkingMPC(
            MPCSettings(
                robot=RobotParams(foot_length=0.221, foot_width=0.134, foot_separation=0.2),
                dtheta=math.radians(30),
            )
        ),
        duration=12.0,
        reference_velocity=_turning_reference,
    )
    pos = np.array([s.position for s in free.extras.steps])
    strides = np.linalg.norm(np.diff(pos, axis=0), axis=1)
    assert max(strides) > math.hypot(0.25, 0.28) + 0.01
    # Lock: from phase S - 2 on, the first free step is where the previous call put it,
    # however the reference turns; before that it follows the reference.
    plans = _turning_step(MPCSettings(step_lock=2), phases=8, turn=0.3, speed=0.4)
    moved = [
        np.linalg.norm(plans[k].footsteps[1].position - plans[k - 1].footsteps[1].position)
        for k in range(1, 8)
    ]
    assert min(moved[:5]) > 1e-3  # phases 1..5 replan the step
    assert max(moved[5:]) <= 3e-9  # phases 6, 7 keep it
    for k in (6, 7):
        assert abs(plans[k].footsteps[1].yaw - plans[5].footsteps[1].yaw) <= 3e-9


def test_step_retarget_bounds_how_far_the_swing_target_moves():
    """With step_retarget, each coordinate of a swinging foot's target moves at most that far
    per MPC step once the swing has started (phase >= 1), however the reference turns; without
    it the same turn moves the target further. The box counts as 4 more bounds of the QP."""

    def moves(settings: MPCSettings) -> list[float]:
        plans = _turning_step(settings, phases=6, turn=0.5, speed=0.5)
        assert all(p.feasible for p in plans)
        return [
            float(np.abs(plans[k].footsteps[1].position - plans[k - 1].footsteps[1].position).max())
            for k in range(1, 6)
        ]

    free = moves(MPCSettings())
    bounded = moves(MPCSettings(step_retarget=0.01))
    assert max(free) > 0.02
    assert max(bounded) <= 0.01 + 1e-9
    assert min(bounded) > 0.009  # the bound is what holds the target back
    counts = {}
    for retarget in (None, 0.01):
        mpc = WalkingMPC(MPCSettings(step_retarget=retarget))
        plans = _turning_step(mpc.settings, phases=2, turn=0.5, speed=0.5)
        counts[retarget] = [p.iterates[0].n_constraints for p in plans]
    assert counts[0.01][0] == counts[None][0]  # phase 0: no box
    assert counts[0.01][1] == counts[None][1] + 4  # x, y from both sides


def test_objective_is_the_weighted_residuals_of_17():
    """½ zᵀ H z + gᵀ z of a built QP equals, up to a constant, the objective (17) evaluated from
    the trajectory: velocity, CoP-to-foot, jerk and terminal terms per axis, plus the
    alignment residual linearised at the iterate's yaw and the yaw regularisation."""
    from steprot.mpc.layout import Iterate, Support

    rng = np.random.default_rng(9)
    st = MPCSettings()
    w, b = st.weights, WalkingMPC(st).builder
    state = rng.normal(0, 0.1, (2, 3))
    sup = Support(np.array([0.05, -0.1]), 0.1, -1)
    vref, heading = np.array([0.4, 0.1]), np.array([0.35, 0.05])
    lin = Iterate(np.zeros((18, 2)), np.zeros((2, 2)), np.array([0.2, -0.1]))
    for phase in (0, 5):
        qp = b.build(
            phase,
            state,
            sup,
            vref,
            np.array([[-1, 1], [-1, 1]]),
            lin,
            np.zeros((0, 18, 2)),
            np.zeros((18, 2)),
            heading,
        )
        on = b.step_of_sample(phase)  # (N,) footstep under each sample

        def f(z, on=on):
            it = Iterate.from_vector(z, b.layout)
            tr = b.trajectory(state, it)
            feet = np.vstack([sup.position, it.steps])[on]
            vx, vy = heading
            th, th0 = it.yaws, lin.yaws
            a = -(np.cos(th0) * vx + np.sin(th0) * vy)
            r = np.cos(th0) * vy - np.sin(th0) * vx + a * (th - th0)
            return 0.5 * (
                w.velocity * np.sum((tr.com_velocity - vref) ** 2)
                + w.cop * np.sum((tr.cop - feet) ** 2)
                + w.jerk * np.sum(it.jerk**2)
                + w.terminal * np.sum((tr.cop[-1] - tr.capture) ** 2)
                + w.alignment * st.samples_per_step * np.sum(r**2)
                + w.yaw_regularisation * np.sum((th - th0) ** 2)
            )

        zs = rng.normal(0, 0.5, (4, qp.n_variables))
        values = [qp.objective(z) - f(z) for z in zs]
        np.testing.assert_allclose(values, values[0], atol=1e-9 * max(abs(f(z)) for z in zs))


def test_a_pedestrian_on_the_guess_gets_the_half_plane_behind_it():
    """Degenerate linearisation point (the guess on the predicted pedestrian): the half-plane
    normal is -x, the crowd's direction of travel, and the row stays finite."""
    from steprot.mpc.layout import Iterate, Support

    b = WalkingMPC(MPCSettings()).builder
    state = np.zeros((2, 3))
    it = Iterate(np.zeros((18, 2)), np.array([[0.3, 0.1], [0.6, -0.1]]), np.zeros(2))
    guess = b.com(state, it)
    predicted = (guess + np.array([1.0, 0.0]))[None].copy()
    predicted[0, 4] = guess[4]  # sample 4 sits on the guess
    qp = b.build(
        3,
        state,
        Support(np.zeros(2), 0.0, -1),
        np.array([0.4, 0.0]),
        np.array([[-0.2, 0.2], [-0.2, 0.2]]),
        it,
        predicted,
        guess,
        np.array([0.4, 0.0]),
    )
    row = qp.rows["pedestrians"][4]
    assert np.all(np.isfinite(qp.A[row])) and np.isfinite(qp.upper[row])
    # -n = (1, 0): the row bounds +x of the CoM at sample 4 (c_x <= m_x - D).
    pos_jerk = b.pred.pos_jerk[4]
    np.testing.assert_allclose(qp.A[row, b.layout.jerk(0)], pos_jerk)
    np.testing.assert_allclose(qp.A[row, b.layout.jerk(1)], 0.0)


def test_capture_margin_keeps_the_terminal_capture_point_inside():
    """With a capture margin the plan's ξ_N stays that far inside the last foot's edges."""
    from steprot.geometry.constraints import rectangle_margin
    from steprot.mpc.model import capture_point
    from steprot.mpc.settings import RobotParams

    margins = {}
    for margin in (0.0, 0.03):
        st = MPCSettings(robot=RobotParams(capture_margin=margin), dtheta=0.0)
        mpc = WalkingMPC(st)
        foot = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
        plan = mpc.step(np.zeros((2, 3)), foot, 0, (0.5, 0.0))
        last = plan.footsteps[-1]
        xi = capture_point(plan.states[-1], st.robot.com_height, st.robot.gravity)
        margins[margin] = float(
            rectangle_margin(xi, last.position, last.yaw, st.robot.foot_length, st.robot.foot_width)
        )
    assert margins[0.03] >= 0.03 - TOL
    assert margins[0.0] < 0.03  # without it the plan does use the edge zone


def _head_on(ahead: float) -> tuple[np.ndarray, Footstep, dict[str, list[list[float]]]]:
    """A pedestrian walking at 0.5 m/s towards a robot ``ahead`` [m] in front of it, 5 cm
    beside its line: (state, support, crowd), checked to leave the paper's MPC no plan."""
    state = np.zeros((2, 3))
    state[1, 0] = 0.05
    support = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    crowd = {"pedestrian_positions": [[ahead, 0.1]], "pedestrian_velocities": [[-0.5, 0.0]]}
    paper = WalkingMPC(MPCSettings()).step(state, support, 0, (0.5, 0.0), **crowd)
    assert not paper.feasible and not paper.executable
    return state, support, crowd


def _balance_violation(mpc: WalkingMPC, plan, state: np.ndarray, support: Footstep) -> float:  # type: ignore[no-untyped-def]
    """Largest violation of the true balance and footstep constraints by a plan [m]."""
    it = Iterate(
        plan.jerk,
        np.array([f.position for f in plan.footsteps[1:]]),
        np.array([f.yaw for f in plan.footsteps[1:]]),
    )
    sup = Support(support.position, support.yaw, int(support.side))
    return mpc.violations(state, sup, it, 0).max


def test_soft_pedestrian_fallback_keeps_balance_first():
    """A pedestrian walking head-on 1.5 m ahead: every QP is infeasible; the fallback
    ``soft_pedestrians`` gives an executable plan that satisfies every true balance and
    footstep constraint and steps out of the pedestrian's line, where the paper's fallback
    has nothing new to execute."""
    state, support, crowd = _head_on(1.5)
    mpc = WalkingMPC(MPCSettings(fallback="soft_pedestrians"))
    soft = mpc.step(state, support, 0, (0.5, 0.0), **crowd)
    assert not soft.feasible and soft.relaxed and soft.executable
    assert soft.iterates[-1].status is QPStatus.INFEASIBLE  # the hard QP, as it was
    assert _balance_violation(mpc, soft, state, support) <= TOL  # balance and footsteps hold
    # Out of the pedestrian's line (y = 0.1): the CoM starts 5 cm from it.
    assert abs(soft.com[-1, 1] - 0.1) > 0.3
    with pytest.raises(
        ConfigError,
        match="MPCSettings.fallback = 'dodge' is invalid: it must be one of 'last_plan', ",
    ):
        MPCSettings(fallback="dodge")


def test_reduced_distance_fallback_plans_from_now_with_a_smaller_d():
    """A pedestrian head-on 1.8 m ahead: no plan keeps D = 1 m; the ``reduced_distance``
    fallback solves the same problem with D = 0.5 m, and its plan keeps that distance from the
    pedestrian's predicted path and every true balance and footstep constraint. The step still
    counts as infeasible (its QP is D's)."""
    state, support, crowd = _head_on(1.8)
    settings = MPCSettings(fallback="reduced_distance", fallback_distance=0.5)
    mpc = WalkingMPC(settings)
    closer = mpc.step(state, support, 0, (0.5, 0.0), **crowd)
    assert not closer.feasible and closer.relaxed and closer.executable
    assert closer.iterates[-1].status is QPStatus.INFEASIBLE  # the step's own QP, D = 1 m
    assert _balance_violation(mpc, closer, state, support) <= TOL
    t = settings.sampling_time * np.arange(1, settings.horizon + 1)
    path = np.array([1.8, 0.1]) + np.outer(t, [-0.5, 0.0])
    distance = np.linalg.norm(closer.com[1:] - path, axis=1)
    assert distance.min() >= 0.5 - TOL
    assert distance.min() < 1.0  # it does come closer than D
    # 0.8 m is not enough here: nothing new, as with the paper's fallback.
    still = WalkingMPC(MPCSettings(fallback="reduced_distance", fallback_distance=0.8))
    assert not still.step(state, support, 0, (0.5, 0.0), **crowd).executable
    with pytest.raises(ConfigError, match=r"fallback_distance = 1\.2 m must be below"):
        MPCSettings(fallback="reduced_distance", fallback_distance=1.2)
    with pytest.raises(ConfigError, match="fallback_distance"):
        MPCSettings(fallback_distance=0.0)


def test_reduced_distance_fallback_steps_down_to_the_most_room_with_a_plan():
    """A pedestrian head-on 1.8 m ahead: D = 1 m and 0.8 m have no plan, 0.3 m has. With a
    ``fallback_step`` the fallback tries D - 0.05, D - 0.1, ... down to 0.3 m and executes the
    first distance with a plan: the plan of that distance alone, which keeps more room from
    the pedestrian's predicted path than the plan at the floor."""
    state, support, crowd = _head_on(1.8)
    ladder = MPCSettings(fallback="reduced_distance", fallback_distance=0.3, fallback_step=0.05)
    distances = ladder.fallback_distances()
    np.testing.assert_allclose(distances, np.arange(0.95, 0.29, -0.05))
    plan = WalkingMPC(ladder).step(state, support, 0, (0.5, 0.0), **crowd)
    assert not plan.feasible and plan.relaxed and plan.executable
    assert plan.iterates[-1].status is QPStatus.INFEASIBLE  # the step's own QP, D = 1 m
    alone = {
        d: WalkingMPC(MPCSettings(fallback="reduced_distance", fallback_distance=d)).step(
            state, support, 0, (0.5, 0.0), **crowd
        )
        for d in distances
    }
    largest = next(d for d in distances if alone[d].executable)
    assert 0.3 < largest < 0.8  # between the floor and the old single distance
    np.testing.assert_allclose(plan.jerk, alone[largest].jerk, atol=1e-9)
    t = ladder.sampling_time * np.arange(1, ladder.horizon + 1)
    path = np.array([1.8, 0.1]) + np.outer(t, [-0.5, 0.0])

    def room(p: Plan) -> float:
        return float(np.linalg.norm(p.com[1:] - path, axis=1).min())

    assert room(plan) >= largest - TOL
    assert room(plan) > room(alone[0.3]) + 0.05
    # Without a step, or with one too long to fit between D and the floor: the floor alone.
    assert MPCSettings(fallback_distance=0.3).fallback_distances() == (0.3,)
    assert MPCSettings(fallback_distance=0.3, fallback_step=0.8).fallback_distances() == (0.3,)
    with pytest.raises(ConfigError, match="fallback_step"):
        MPCSettings(fallback_step=0.0)


def test_last_resort_walks_on_balanced_without_the_pedestrians():
    """A pedestrian head-on 1.8 m ahead, where not even D = 0.8 m can be kept: the paper's
    last resort has nothing new to execute; ``last_resort = "no_pedestrians"`` gives the
    plan of the same step without the pedestrian constraints (the plan of an MPC that sees
    no crowd), which keeps every true balance and footstep constraint and lets the
    pedestrian come inside 0.8 m. The step still counts as infeasible."""
    state, support, crowd = _head_on(1.8)
    settings = MPCSettings(
        fallback="reduced_distance", fallback_distance=0.8, last_resort="no_pedestrians"
    )
    mpc = WalkingMPC(settings)
    plan = mpc.step(state, support, 0, (0.5, 0.0), **crowd)
    assert not plan.feasible and plan.relaxed and plan.executable
    assert plan.without_pedestrians
    assert plan.iterates[-1].status is QPStatus.INFEASIBLE  # the step's own QP, D = 1 m
    assert _balance_violation(mpc, plan, state, support) <= TOL
    blind = WalkingMPC(settings).step(state, support, 0, (0.5, 0.0))
    assert blind.feasible and not blind.without_pedestrians
    np.testing.assert_allclose(plan.jerk, blind.jerk, atol=1e-9)
    t = settings.sampling_time * np.arange(1, settings.horizon + 1)
    path = np.array([1.8, 0.1]) + np.outer(t, [-0.5, 0.0])
    assert np.linalg.norm(plan.com[1:] - path, axis=1).min() < 0.8
    # The paper's last resort on the same step: nothing new.
    paper = WalkingMPC(dataclasses.replace(settings, last_resort="last_plan"))
    last = paper.step(state, support, 0, (0.5, 0.0), **crowd)
    assert not last.executable and not last.without_pedestrians
    with pytest.raises(
        ConfigError,
        match="MPCSettings.last_resort = 'pray' is invalid: it must be one of 'last_plan', ",
    ):
        MPCSettings(last_resort="pray")
    with pytest.raises(ConfigError, match="soft_pedestrians"):
        MPCSettings(fallback="soft_pedestrians", last_resort="no_pedestrians")


def test_step_region_rows_are_safe_and_bind():
    """With Talos' derived step region the safe iterates keep every next foot inside the true
    (rotated, mirrored) region for their actual yaws; a fast sideways reference drives the
    lateral step to the region's edge, past where the leg crossing alone would stop it."""
    from steprot.geometry.region import step_region_margin
    from steprot.plants.wholebody.profile import walk_mpc

    settings = walk_mpc()
    region = settings.robot.step_region
    assert region is not None
    rng = np.random.default_rng(17)
    mpc = WalkingMPC(settings)
    checked = 0
    for _ in range(40):
        state, support, phase, peds, vels = _random_instance(rng, mpc)
        mpc.reset()
        plan = mpc.step(
            state, support, phase, (0.4, 0.2), pedestrian_positions=peds, pedestrian_velocities=vels
        )
        if not plan.feasible:
            continue
        feet = plan.footsteps
        for prev, nxt in zip(feet[:-1], feet[1:], strict=True):
            margin = step_region_margin(
                nxt.position, prev.position, prev.yaw, int(prev.side), region
            )
            assert margin >= -TOL
        assert plan.iterates[-1].violations.step <= TOL
        checked += 1
    assert checked >= 10  # random cold starts: the effective sole makes many infeasible
    # Walking sideways to the left as fast as asked: the left steps reach the outer edge.
    support = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    state = np.zeros((2, 3))
    state[1, 0] = 0.05
    plan = WalkingMPC(settings).step(state, support, 0, (0.0, 2.0))
    left = plan.footsteps[1]  # from the fixed support: the exact region, not shrunk
    assert left.position[1] > 0.30  # beyond the old box's 0.30 m
    assert left.position[1] == pytest.approx(region.vertices[:, 1].max(), abs=1e-6)


def test_cop_tightening_keeps_later_cops_inside_and_checks_the_whole_foot():
    """With ``cop_tightening`` m, the CoP of sample i is planned ``insets[i]`` inside its foot
    (0 at the first sample, m from sample ``1 + cop_tightening_samples`` on); without it, the
    same plan uses that zone. The violations stay those of the whole foot (the tightening is a
    planning margin, not a constraint of the robot)."""
    from steprot.geometry.constraints import rectangle_margin

    foot = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    margins = {}
    for tightening in (0.0, 0.02):
        st = MPCSettings(cop_tightening=tightening)
        mpc = WalkingMPC(st)
        plan = mpc.step(np.zeros((2, 3)), foot, 0, (0.5, 0.0))
        assert plan.feasible
        r = st.robot
        on = [plan.footsteps[k] for k in plan.sample_step]
        margins[tightening] = np.array(
            [
                float(rectangle_margin(c, f.position, f.yaw, r.foot_length, r.foot_width))
                for c, f in zip(plan.cop[1:], on, strict=True)
            ]
        )
        insets = st.cop_insets
        assert insets[0] == 0.0 and insets[st.cop_tightening_samples] == tightening
        assert np.all(margins[tightening] >= insets - TOL)
        # The true margins are those of the whole foot, as the geometry computes them, sample
        # by sample (each sample's length and width rows; the smaller is its margin).
        it = Iterate(
            plan.jerk,
            np.array([f.position for f in plan.footsteps[1:]]),
            np.array([f.yaw for f in plan.footsteps[1:]]),
        )
        true = mpc.builder.true_margins(0, np.zeros((2, 3)), Support(np.zeros(2), 0.0, -1), it)
        per_sample = true["cop"].reshape(2, -1).min(axis=0)
        np.testing.assert_allclose(per_sample, margins[tightening], atol=1e-9)
    assert margins[0.0][3:].min() < 0.02  # the plan without it uses the zone it keeps free


def _pushed() -> tuple[np.ndarray, Footstep]:
    """A robot on its right foot early in the step (phase 2), its CoM thrown 0.5 m/s to the
    left as by a push: the paper's MPC has no plan (checked)."""
    state = np.zeros((2, 3))
    state[1, 0], state[0, 1], state[1, 1] = 0.05, 0.3, 0.5
    support = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
    paper = WalkingMPC(MPCSettings()).step(state, support, 2, (0.3, 0.0))
    assert not paper.feasible and not paper.executable
    return state, support


def test_soft_balance_plans_the_step_that_catches_a_pushed_com():
    """With ``soft_balance`` the step's QP is solved again with its balance rows soft: an
    executable plan from the pushed state whose next foot lands out towards the push, the
    leg crossing and the footsteps' own constraints kept hard and only balance violated."""
    state, support = _pushed()
    mpc = WalkingMPC(MPCSettings(soft_balance=0.02))
    plan = mpc.step(state, support, 2, (0.3, 0.0))
    assert not plan.feasible and plan.relaxed and plan.executable
    assert plan.iterates[-1].status is QPStatus.INFEASIBLE  # the hard QP, as it was
    it = Iterate(
        plan.jerk,
        np.array([f.position for f in plan.footsteps[1:]]),
        np.array([f.yaw for f in plan.footsteps[1:]]),
    )
    v = mpc.violations(state, Support(support.position, support.yaw, int(support.side)), it, 2)
    assert v.crossing <= TOL and v.step <= TOL  # hard
    assert max(v.cop, v.com, v.capture) > TOL  # it could not be balanced: the soft rows give
    assert plan.footsteps[1].position[1] > 0.5  # the left foot steps out under the CoM
    # A calm state is not touched: the same plan with and without the setting.
    calm = np.zeros((2, 3))
    calm[1, 0] = 0.05
    a = WalkingMPC(MPCSettings(soft_balance=0.02)).step(calm, support, 2, (0.3, 0.0))
    b = WalkingMPC(MPCSettings()).step(calm, support, 2, (0.3, 0.0))
    assert a.feasible and not a.relaxed
    np.testing.assert_array_equal(a.jerk, b.jerk)


def test_early_touchdown_cuts_the_step_where_a_quicker_step_catches_a_pushed_com():
    """With ``early_touchdown`` a step with no plan is solved again as if its touchdown came
    sooner: the pushed CoM of :func:`_pushed` (no plan at phase 2) has a plan at a later
    phase, every original constraint satisfied, the swing foot landing out towards the
    push; the smallest such cut, no sooner than ``early_touchdown`` samples from now; a calm
    state is not touched."""
    state, support = _pushed()
    mpc = WalkingMPC(MPCSettings(early_touchdown=2))
    plan = mpc.step(state, support, 2, (0.3, 0.0))
    assert plan.feasible and not plan.relaxed and plan.cut > 0
    assert plan.phase == 2 + plan.cut <= 8 - 2
    assert plan.iterates[-1].status is QPStatus.INFEASIBLE  # the step's own QP, as it was
    it = Iterate(
        plan.jerk,
        np.array([f.position for f in plan.footsteps[1:]]),
        np.array([f.yaw for f in plan.footsteps[1:]]),
    )
    sup = Support(support.position, support.yaw, int(support.side))
    assert mpc.violations(state, sup, it, plan.phase).max <= TOL
    assert plan.footsteps[1].start_sample == 8 - plan.phase  # it lands sooner
    assert plan.footsteps[1].position[1] > 0.3  # out towards the push
    # The smallest cut with a plan is taken; forbidding it (more samples left) leaves none.
    left = 8 - plan.phase + 1
    tight = WalkingMPC(MPCSettings(early_touchdown=left)).step(state, support, 2, (0.3, 0.0))
    assert tight.cut == 0 and not tight.executable
    calm = np.zeros((2, 3))
    calm[1, 0] = 0.05
    a = WalkingMPC(MPCSettings(early_touchdown=2)).step(calm, support, 2, (0.3, 0.0))
    b = WalkingMPC(MPCSettings()).step(calm, support, 2, (0.3, 0.0))
    assert a.feasible and a.cut == 0 and a.phase == 2
    np.testing.assert_array_equal(a.jerk, b.jerk)
    with pytest.raises(ConfigError, match="early_touchdown"):
        MPCSettings(early_touchdown=8)


def test_soften_turns_only_the_chosen_families_into_penalties():
    from steprot.mpc.relaxation import BALANCE, soften

    state, support = _pushed()
    mpc = WalkingMPC(MPCSettings())
    qps = keep_qps(mpc)
    mpc.step(state, support, 2, (0.3, 0.0))
    qp = qps[-1][0]
    assert solve(qp, "qpmad").status is QPStatus.INFEASIBLE
    soft, k = soften(qp, BALANCE)
    balance_rows = np.concatenate([qp.rows[f] for f in BALANCE if f in qp.rows])
    sides = np.isfinite(qp.upper[balance_rows]).sum() + np.isfinite(qp.lower[balance_rows]).sum()
    assert k == sides and soft.n_variables == qp.n_variables + k
    result = solve(soft, "qpmad")
    assert result.status is QPStatus.OPTIMAL
    z, s = result.x[: qp.n_variables], result.x[qp.n_variables :]
    assert s.min() >= -TOL and s.max() > TOL  # something is violated, by the slacks only
    others = np.setdiff1d(np.arange(qp.A.shape[0]), balance_rows)
    row = qp.A[others] @ z
    assert (row <= qp.upper[others] + 1e-7).all() and (row >= qp.lower[others] - 1e-7).all()
    unchanged, none = soften(qp, ())
    assert none == 0 and unchanged is qp
