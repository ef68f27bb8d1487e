"""Infeasibility diagnosis: the families it names, their amounts, and what removing them does."""

import math

import numpy as np
import pytest

from steprot.crowd import crowd_for
from steprot.errors import ConfigError, SolverError
from steprot.geometry.constraints import Side
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.diagnosis import diagnose, total_relaxation
from steprot.mpc.layout import Iterate, Support
from steprot.mpc.plan import Footstep, QPStatus
from steprot.mpc.relaxation import YAW_LEVER, elastic_qp, families_of, relax, without
from steprot.mpc.settings import MPCSettings, RobotParams
from steprot.mpc.solvers import solve
from steprot.plants.reduced import simulate
from steprot.plants.wholebody.profile import walk_mpc
from steprot.scenario import load_scenario

RIGHT_FOOT = Footstep(np.zeros(2), 0.0, Side.RIGHT, (0.0, 0.0))
SOLVERS = ("qpmad", "quadprog")


def _walking(speed: float) -> np.ndarray:
    """(2, 3) state: CoM 5 cm inside a right foot at the origin, moving forward at ``speed``."""
    state = np.zeros((2, 3))
    state[0, 1] = speed
    state[1, 0] = 0.05
    return state


def _keep_qps(mpc: WalkingMPC) -> list:
    """Subscribe to the MPC's QPs: the list fills with (qp, solution or None) per QP."""
    qps: list = []
    mpc.qp_observers.append(lambda qp, result: qps.append((qp, result.x)))
    return qps


def _first_qp(mpc: WalkingMPC, state: np.ndarray, phase: int, **crowd):
    """The first QP of a cold MPC step from ``state`` on the right foot (ċ_ref: its speed)."""
    qps = _keep_qps(mpc)
    mpc.reset()
    mpc.step(state, RIGHT_FOOT, phase, state[:, 1], **crowd)
    return qps[0][0]


def _status(qp, solver: str = "qpmad") -> QPStatus:
    return solve(qp, solver).status


def _check_explains(qp, d) -> None:
    """What any diagnosis of an infeasible QP must satisfy, checked by independent solves."""
    assert d.status is QPStatus.INFEASIBLE and d.causes
    assert all(amount > 0 for amount in d.relaxed.values())
    for solver in SOLVERS:
        # Relaxing exactly the named families makes it feasible: removing their rows, or
        # moving their bounds by the amounts (units: m, rad for the intervals).
        assert _status(without(qp, d.causes), solver) is QPStatus.OPTIMAL
        enough = {name: amount + 1e-7 for name, amount in d.relaxed.items()}
        assert _status(relax(qp, enough), solver) is QPStatus.OPTIMAL
        # The amounts are least: 2 % less of every one has a smaller sum, so is infeasible
        # (qpmad calls bounds with lb > ub a failure, not infeasibility).
        short = {name: 0.98 * amount for name, amount in d.relaxed.items()}
        res = solve(relax(qp, short), solver)
        assert res.status is QPStatus.INFEASIBLE or "lb > ub" in res.message
    assert d.sufficient is not None
    for name in d.families:
        alone = _status(without(qp, [name]), "quadprog")
        assert (alone is QPStatus.OPTIMAL) is (name in d.sufficient), name


def test_a_pedestrian_on_the_path_is_named():
    """A pedestrian standing 0.5 m ahead of a walking CoM (D = 1 m): the half-planes cannot
    be met, and the pedestrians are the cause, alone sufficient; without them it is feasible."""
    mpc = WalkingMPC(MPCSettings())
    state = _walking(0.3)
    crowd = {"pedestrian_positions": [[0.5, 0.05]], "pedestrian_velocities": [[0.0, 0.0]]}
    qp = _first_qp(mpc, state, 3, **crowd)
    assert _status(qp) is QPStatus.INFEASIBLE
    d = diagnose(qp)
    assert d.causes[0] == "pedestrians"
    assert "pedestrians" in d.sufficient
    # The CoM cannot leave in 0.1 s the metre it lacks at the first sample.
    assert 0.3 < d.relaxed["pedestrians"] < 1.0
    _check_explains(qp, d)
    assert diagnose(_first_qp(mpc, state, 3)).causes == ()


def test_a_step_box_too_small_is_named():
    """Walking at 0.5 m/s mid-stance, a robot whose steps may go 5 cm forward cannot catch
    its capture point; without the step box the same QP is feasible."""
    state = _walking(0.5)
    free = _first_qp(WalkingMPC(MPCSettings()), state, 4)
    assert diagnose(free).status is QPStatus.OPTIMAL
    robot = RobotParams(step_forward=0.05, step_backward=0.1, step_width=0.3)
    qp = _first_qp(WalkingMPC(MPCSettings(robot=robot)), state, 4)
    d = diagnose(qp)
    assert "step" in d.families and "step" in d.sufficient
    _check_explains(qp, d)


def test_a_feasible_qp_has_no_cause():
    qp = _first_qp(WalkingMPC(MPCSettings()), _walking(0.3), 2)
    assert _status(qp) is QPStatus.OPTIMAL
    for sufficiency in (True, False):
        d = diagnose(qp, sufficiency=sufficiency)
        assert d.status is QPStatus.OPTIMAL
        assert d.causes == () and d.relaxed == {} and d.sufficient == ()
        assert "no cause" in str(d)
    assert diagnose(_first_qp(WalkingMPC(MPCSettings()), _walking(0.9), 2)).sufficient


def test_the_yaw_bounds_are_relaxed_in_their_units():
    """The first step's yaw locked 0.5 rad, outside its ±15° interval: only the two bound
    sources conflict, and their relaxations close the gap, the lock's in metres at the lever."""
    mpc = WalkingMPC(MPCSettings(dtheta=math.radians(30)))
    b = mpc.builder
    sup = Support(np.zeros(2), 0.0, -1)
    state = _walking(0.0)
    it = Iterate(np.zeros((18, 2)), np.array([[0.0, 0.2], [0.0, 0.0]]), np.zeros(2))
    half = math.radians(15)
    intervals = np.array([[-half, half], [-half, half]])
    lock = 0.5
    box = ([-np.inf, -np.inf, lock - 1e-9], [np.inf, np.inf, lock + 1e-9])
    still, nobody, guess = np.zeros(2), np.zeros((0, 18, 2)), np.zeros((18, 2))
    qp = b.build(0, state, sup, still, intervals, it, nobody, guess, still, first_step=box)
    gap = lock - 1e-9 - half  # [rad]
    for lever in (YAW_LEVER, 0.3):
        d = diagnose(qp, yaw_lever=lever)
        assert set(d.causes) == {"intervals", "first_step"}
        assert d.relaxed["intervals"] + d.relaxed["first_step"] / lever == pytest.approx(gap)
        assert set(d.sufficient) == {"intervals", "first_step"}
        assert "rad" in str(d)
    _check_explains(qp, diagnose(qp))


def test_qp_bounds_name_their_sources():
    """``QP.bounds``: the yaw intervals and the first step's box, whose intersection is
    ``lb, ub``; without a box only the intervals."""
    mpc = WalkingMPC(MPCSettings(step_retarget=0.01))
    qps = _keep_qps(mpc)
    mpc.step(_walking(0.3), RIGHT_FOOT, 0, (0.3, 0.0))
    [(cold, _)] = qps
    assert set(cold.bounds) == {"intervals"}
    qps.clear()
    mpc.step(_walking(0.3), RIGHT_FOOT, 1, (0.3, 0.0))
    [(qp, _)] = qps
    assert set(qp.bounds) == {"intervals", "first_step"}
    lay = mpc.layout
    np.testing.assert_array_equal(qp.bounds["intervals"].columns, np.arange(40, 42))
    first = qp.bounds["first_step"]
    assert first.columns.tolist() == [lay.step(0).start, lay.step(1).start, lay.yaw.start]
    np.testing.assert_allclose(first.upper[:2] - first.lower[:2], 0.02)
    lb, ub = np.full(42, -np.inf), np.full(42, np.inf)
    for src in qp.bounds.values():
        lb[src.columns] = np.maximum(lb[src.columns], src.lower)
        ub[src.columns] = np.minimum(ub[src.columns], src.upper)
    np.testing.assert_array_equal(lb, qp.lb)
    np.testing.assert_array_equal(ub, qp.ub)
    assert families_of(qp)[-2:] == ("intervals", "first_step")
    # Locked (the last 2 samples of a swing): the yaw is in both sources, each keeps its own.
    mpc = WalkingMPC(MPCSettings(step_lock=2))
    qps = _keep_qps(mpc)
    for phase in range(7):
        qps.clear()
        plan = mpc.step(_walking(0.3), RIGHT_FOOT, phase, (0.3, 0.0))
    [(qp, _)] = qps
    intervals = qp.bounds["intervals"]
    assert (intervals.lower[0], intervals.upper[0]) == plan.footsteps[1].interval
    assert qp.bounds["first_step"].upper[2] - qp.bounds["first_step"].lower[2] < 1e-8


def test_the_elastic_problem_is_well_formed():
    qp = _first_qp(WalkingMPC(MPCSettings()), _walking(0.9), 4)
    elastic, names = elastic_qp(qp)
    assert names == families_of(qp)
    n = qp.n_variables + len(names)
    assert elastic.n_variables == n
    np.testing.assert_allclose(
        elastic.hessian_factor.T @ elastic.H @ elastic.hessian_factor, np.eye(n), atol=1e-9
    )
    rows = np.sort(np.concatenate(list(elastic.rows.values())))
    np.testing.assert_array_equal(rows, np.arange(elastic.A.shape[0]))
    # One slack per family, entering only that family's rows.
    for i, name in enumerate(names):
        others = np.setdiff1d(rows, elastic.rows[name])
        assert np.all(elastic.A[others, qp.n_variables + i] == 0)
        assert np.all(elastic.A[elastic.rows[name], qp.n_variables + i] != 0)


def test_every_infeasible_qp_of_a_talos_crowd_walk_is_explained():
    """The reduced closed loop with the Talos profile through crowd 0 of scenario A: every
    QP the MPC found infeasible has a diagnosis that explains it."""

    scenario = load_scenario("scenario_a")
    mpc = WalkingMPC(walk_mpc())
    seen: list = []
    mpc.qp_observers.append(lambda qp, result: seen.append(qp) if result.x is None else None)
    crowd = crowd_for(scenario.crowd, scenario.seed, 0)
    simulate(mpc, duration=8.0, crowd=crowd, stop_on_event=False)
    assert len(seen) > 10
    for k, qp in enumerate(seen):
        d = diagnose(qp)
        assert d.status is QPStatus.INFEASIBLE
        assert _status(without(qp, d.causes)) is QPStatus.OPTIMAL
        if k % 10 == 0:
            _check_explains(qp, d)


def test_an_elastic_failure_is_reported_not_raised(monkeypatch):
    """A solver failure on the elastic problem (numerical: it always has a solution) says
    that nothing is known, with the solver's message."""
    import steprot.mpc.diagnosis as diagnosis
    from steprot.mpc.solvers import QPResult

    qp = _first_qp(WalkingMPC(MPCSettings()), _walking(0.9), 4)
    failed = QPResult(QPStatus.FAILED, None, 0.0, "qpmad returned 2")
    monkeypatch.setattr(diagnosis, "solve", lambda *args, **kwargs: failed)
    d = diagnose(qp)
    assert d.status is QPStatus.FAILED and d.causes == () and d.sufficient is None
    assert str(d) == "no cause (failed: qpmad returned 2)"


def test_bad_arguments_raise():
    qp = _first_qp(WalkingMPC(MPCSettings()), _walking(0.9), 4)
    with pytest.raises(ConfigError, match="unknown constraint family 'feet'; valid: cop"):
        without(qp, ["feet"])
    with pytest.raises(ConfigError, match="relaxation of 'cop' = -0.1 must be >= 0"):
        relax(qp, {"cop": -0.1})
    with pytest.raises(ConfigError, match="yaw_lever = 0.0 is invalid"):
        diagnose(qp, yaw_lever=0.0)
    with pytest.raises(SolverError, match="not available"):
        diagnose(qp, solver="no-such-solver")


def test_the_mpc_reports_why_a_step_is_infeasible():
    """With a pedestrian on the CoM the step's report names the pedestrian half-planes and
    says by how much; the diagnosis is off when asked, and a feasible step has no cause."""
    state = _walking(0.3)
    blocking = {"pedestrian_positions": [[0.0, 0.05]], "pedestrian_velocities": [[0.0, 0.0]]}
    plan = WalkingMPC(MPCSettings()).step(state, RIGHT_FOOT, 0, (0.3, 0.0), **blocking)
    mpc = WalkingMPC(MPCSettings())
    qps = _keep_qps(mpc)
    plan = mpc.step(state, RIGHT_FOOT, 0, (0.3, 0.0), **blocking)
    assert not plan.feasible
    assert "pedestrians" in plan.causes and plan.iterates[-1].diagnosis_time > 0.0
    # How far from feasible: the amounts of the causes, which relaxed make the QP feasible
    # and any less do not.
    amounts = plan.relaxation
    assert tuple(amounts) == plan.causes and all(v > 0.0 for v in amounts.values())
    assert total_relaxation(amounts) == pytest.approx(sum(amounts.values()))
    qp = qps[-1][0]  # the step's one QP (I = 1, the paper's fallback: no other QP)
    assert _status(relax(qp, {k: v * (1 + 1e-4) + 1e-7 for k, v in amounts.items()})) is (
        QPStatus.OPTIMAL
    )
    assert _status(relax(qp, {k: 0.9 * v for k, v in amounts.items()})) is QPStatus.INFEASIBLE
    quiet = WalkingMPC(MPCSettings(diagnose=False)).step(
        state, RIGHT_FOOT, 0, (0.3, 0.0), **blocking
    )
    assert not quiet.feasible and quiet.causes == () and quiet.relaxation == {}
    free = WalkingMPC(MPCSettings()).step(state, RIGHT_FOOT, 0, (0.3, 0.0))
    assert free.causes == () and free.relaxation == {}
