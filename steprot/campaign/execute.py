"""Executing one campaign run: the function every worker (process, Dask or in-process) calls.

``execute_run`` is a pure function of its :class:`RunTask`: the crowd comes from
``rng([seed, crowd_id])``, the controller is reset before the run, and nothing is read from
or written to disk, so a local pool, a Dask cluster and a plain loop give identical records.
Trajectories are returned to the caller, which alone writes files.
"""

from __future__ import annotations

import dataclasses
import math
import threading
import time
from dataclasses import dataclass
from typing import Any

import numpy as np

from steprot.campaign.records import RunKey, RunRecord, format_causes
from steprot.campaign.trajectory import Trajectory, trajectory_of
from steprot.config import load
from steprot.crowd import crowd_for, crowd_model
from steprot.errors import ConfigError
from steprot.loop.disturbances import disturbances_from_table, push_stream
from steprot.mpc.controller import WalkingMPC
from steprot.mpc.settings import MPCSettings
from steprot.plants.reduced import ComSensing, ReducedRun, simulate
from steprot.scenario import Scenario


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run.

    Attributes:
        scenario: The campaign's scenario.
        key: Which run.
        keep_trajectory: Return the executed trajectory too (``--save-runs``).
    """

    scenario: Scenario
    key: RunKey
    keep_trajectory: bool = False


@dataclass(frozen=True)
class RunOutput:
    """What a worker sends back.

    Attributes:
        record: The per-run table row.
        trajectory: The executed trajectory, when asked for.
    """

    record: RunRecord
    trajectory: Trajectory | None


# Building a WalkingMPC costs milliseconds (prediction matrices, templates): keep one per
# settings in each worker thread. Thread-local because an in-process Dask cluster runs
# several workers as threads of one process, and a controller holds its warm start.
_controllers = threading.local()


MODELS: tuple[str, ...] = ("wholebody", "reduced")
"""What walks a campaign's cells (``--model``): the whole body in MuJoCo, or the MPC alone on
the reduced model."""


def check_model(model: str) -> str:
    """``model`` if it is one of :data:`MODELS`.

    Raises:
        ConfigError: An unknown model, the valid ones listed.
    """
    if model not in MODELS:
        raise ConfigError(
            f"--model {model!r} is unknown; valid: {', '.join(MODELS)}", field="model", value=model
        )
    return model


def controller_for(settings: MPCSettings) -> WalkingMPC:
    """This thread's controller for some settings (built on first use)."""
    cache: dict[MPCSettings, WalkingMPC] = _controllers.__dict__.setdefault("cache", {})
    mpc = cache.get(settings)
    if mpc is None:
        mpc = cache[settings] = WalkingMPC(settings)
    return mpc


def simulate_run(scenario: Scenario, key: RunKey) -> ReducedRun:
    """The closed-loop reduced simulation of one run.

    Args:
        scenario: Scenario (robot, MPC, crowd distribution, seed, duration).
        key: Grid point and crowd.

    Returns:
        The :class:`~steprot.plants.reduced.ReducedRun`.
    """
    settings = scenario.settings_for(key.method, key.dtheta_deg, key.iterations)
    crowd = crowd_model(
        crowd_for(scenario.crowd, scenario.seed, key.crowd_id),
        scenario.crowd,
        period=settings.sampling_time,
        robot_radius=settings.robot.body_radius,
    )
    disturbances = disturbances_from_table(scenario.extras.get("disturbances"))
    return simulate(
        controller_for(settings),
        duration=scenario.duration,
        reference_velocity=scenario.script or scenario.reference_velocity,
        crowd=crowd,
        violation_tolerance=scenario.violation_tolerance,
        navigator=scenario.navigator(key.navigation, settings),
        pushes=disturbances.schedule(scenario.duration, push_stream(scenario.seed, key.crowd_id)),
        sensing=reduced_sensing(scenario.extras.get("sensing")),
        noise_stream=(scenario.seed, key.crowd_id),
    )


REDUCED_SENSING = tuple(f.name for f in dataclasses.fields(ComSensing))
"""The ``[sensing]`` keys the reduced model takes (:class:`ComSensing`'s fields); the others
are the whole body's."""


def reduced_sensing(table: Any) -> ComSensing | None:
    """What a reduced run's MPC is told, from a scenario's ``[sensing]`` (``None``: the truth).

    Only :data:`REDUCED_SENSING` apply (the estimator's keys describe the whole body's
    sensors); a table with other keys is checked as the whole body's walk checks it, so that
    a misspelt key is refused here too.

    Raises:
        ConfigError: An unknown key (the valid ones listed) or a bad value, naming
            ``sensing.<key>``.
    """
    if not table:
        return None
    if any(k not in REDUCED_SENSING for k in table):
        from steprot.plants.wholebody.estimator import Sensing  # the whole body's keys

        load(Sensing, table, key="sensing")
    mine = {k: v for k, v in table.items() if k in REDUCED_SENSING}
    sensing = load(ComSensing, mine, key="sensing")
    return None if sensing.exact else sensing


def _social_columns(run: ReducedRun) -> dict[str, Any]:
    """The social-navigation columns of a run (:class:`RunRecord`)."""
    social = run.loop.social
    reached = run.time_to_goal_s
    return {
        "success": run.success,
        "contact": social.contact,
        "min_body_gap_m": float(social.min_body_gap_m),
        "personal_space_s": float(social.personal_space_s),
        "prediction_error_median_m": float(social.prediction_error_median_m),
        "prediction_error_p95_m": float(social.prediction_error_p95_m),
        "pedestrian_detour_m": float(social.pedestrian_detour_m),
        "time_to_goal_s": math.nan if reached is None else float(reached),
    }


def execute_run(task: RunTask) -> RunOutput:
    """Run one simulation and summarise it.

    Args:
        task: The run.

    Returns:
        Its :class:`RunOutput`.
    """
    t0 = time.perf_counter()
    run = simulate_run(task.scenario, task.key)
    wall = time.perf_counter() - t0
    times_ms = 1e3 * run.iteration_times
    plan_viol = run.plan_violations[np.isfinite(run.plan_violations)]  # NaN: infeasible
    record = RunRecord(
        key=task.key,
        seed=task.scenario.seed,
        outcome=run.outcome.value,
        end_time_s=float(run.end_time),
        n_qps=int(run.n_qps),
        n_infeasible=int(run.n_infeasible),
        infeasible_causes=format_causes(run.infeasible_causes),
        max_violation_m=float(run.extras.max_violation),
        max_plan_violation_m=float(np.max(plan_viol)) if plan_viol.size else 0.0,
        n_violating_plans=int(np.sum(plan_viol > task.scenario.violation_tolerance)),
        min_pedestrian_distance_m=float(run.min_pedestrian_distance),
        n_steps=len(run.extras.steps),
        max_abs_yaw_deg=math.degrees(run.max_abs_yaw),
        footprint_overlaps=int(run.extras.footprint_overlaps),
        max_footprint_overlap_m=float(run.extras.max_footprint_overlap),
        fallback_at_end=bool(run.fallback_at_end),
        event=run.event,
        median_iteration_ms=float(np.median(times_ms)) if times_ms.size else 0.0,
        max_iteration_ms=float(times_ms.max()) if times_ms.size else 0.0,
        run_wall_s=wall,
        **_social_columns(run),
    )
    trajectory = None
    if task.keep_trajectory:
        settings = task.scenario.settings_for(
            task.key.method, task.key.dtheta_deg, task.key.iterations
        )
        crowd = crowd_for(task.scenario.crowd, task.scenario.seed, task.key.crowd_id)
        trajectory = trajectory_of(
            run, settings, crowd.velocities, violation_tolerance=task.scenario.violation_tolerance
        )
    return RunOutput(record, trajectory)
