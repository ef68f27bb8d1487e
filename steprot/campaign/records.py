"""What one campaign run is (its key) and what it left (its record).

A run is identified by ``(method, Δθ, I, crowd id)``; its crowd is drawn from
``rng([seed, crowd id])`` only, so a record depends on nothing but the scenario and its key,
never on the worker, the scheduler or the order of execution. Records split into the
*results* (deterministic: byte-identical across machines, workers and schedulers) and the
*timings* (measurements of the machine that ran them).
"""

from __future__ import annotations

import json
import math
from dataclasses import asdict, dataclass, fields
from typing import Any

from steprot.errors import ConfigError

KEY_COLUMNS: tuple[str, ...] = ("method", "dtheta_deg", "iterations", "crowd_id", "navigation")
RESULT_COLUMNS: tuple[str, ...] = (
    *KEY_COLUMNS,
    "seed",
    "outcome",
    "end_time_s",
    "n_qps",
    "n_infeasible",
    "infeasible_causes",
    "max_violation_m",
    "max_plan_violation_m",
    "n_violating_plans",
    "min_pedestrian_distance_m",
    "n_steps",
    "max_abs_yaw_deg",
    "footprint_overlaps",
    "max_footprint_overlap_m",
    "fallback_at_end",
    "event",
)
SOCIAL_COLUMNS: tuple[str, ...] = (
    *KEY_COLUMNS,
    "success",
    "contact",
    "min_body_gap_m",
    "personal_space_s",
    "prediction_error_median_m",
    "prediction_error_p95_m",
    "pedestrian_detour_m",
    "time_to_goal_s",
)
"""The columns of ``social.csv``: the social-navigation figures of each run (kept out of
``runs.csv``, whose columns are the paper's label and stay as they were)."""
TIMING_COLUMNS: tuple[str, ...] = (
    *KEY_COLUMNS,
    "median_iteration_ms",
    "max_iteration_ms",
    "run_wall_s",
)


@dataclass(frozen=True)
class RunKey:
    """One point of the campaign: a grid point on one stored crowd.

    :meth:`order` is the canonical row order of every table: the paper's runs (no
    navigation) by (method, Δθ, I, crowd), then those of each navigator likewise.

    Attributes:
        method: ``"safe"`` or ``"sqp"``.
        dtheta_deg: Rotation interval Δθ [deg].
        iterations: Newton iterations I.
        crowd_id: Index of the stored crowd.
        navigation: The navigator choosing the reference (``"none"``: the paper's runs).
    """

    method: str
    dtheta_deg: float
    iterations: int
    crowd_id: int
    navigation: str = "none"

    def order(self) -> tuple[Any, ...]:
        """Sort key of the canonical row order."""
        return (
            self.navigation != "none",
            self.navigation,
            self.method,
            self.dtheta_deg,
            self.iterations,
            self.crowd_id,
        )

    @property
    def name(self) -> str:
        """File-name-safe identifier, e.g. ``sqp-dtheta15-I3-crowd07``.

        A navigator's run has its name appended (``...-crowd07-sampling``).
        """
        base = (
            f"{self.method}-dtheta{self.dtheta_deg:g}-I{self.iterations}-crowd{self.crowd_id:02d}"
        )
        return base if self.navigation == "none" else f"{base}-{self.navigation}"


@dataclass(frozen=True)
class RunRecord:
    """The outcome of a run: the per-run table row.

    Attributes:
        key: Which run.
        seed: Campaign seed (the crowd is ``rng([seed, crowd_id])``).
        outcome: ``completed``, ``collision`` or ``failure``.
        end_time_s: Time of the last executed sample [s].
        n_qps: QPs solved (every Newton iteration).
        n_infeasible: Infeasible QPs.
        infeasible_causes: Why they were infeasible: ``family:count`` pairs separated by
            spaces, most frequent first (each infeasible QP counts once for every constraint
            family its least relaxation relaxes, :mod:`steprot.mpc.diagnosis`); empty when
            every QP was feasible.
        max_violation_m: Largest true nonlinear-constraint violation executed [m].
        max_plan_violation_m: Largest true-constraint violation of any MPC plan over its
            whole horizon [m]: what the linearisation leaves behind, executed or not.
        n_violating_plans: MPC steps whose plan violates a true constraint by more than the
            scenario's tolerance.
        min_pedestrian_distance_m: Smallest CoM-to-pedestrian distance [m] (inf: no crowd).
        n_steps: Footsteps stood on, the initial one included.
        footprint_overlaps: Landings whose real (rotated) sole intersects the previous foot's
            by more than the scenario's violation tolerance (not part of the paper's label).
        max_footprint_overlap_m: The deepest such intersection [m].
        max_abs_yaw_deg: Largest |yaw| of a landed foot relative to the initial one [deg]:
            how much the feet turned.
        fallback_at_end: Executing a fallback plan (or resting) at the end: a collision then
            was previewed.
        event: What ended the run early, empty when completed.
        median_iteration_ms: Median build + solve time of one QP [ms] (a measurement).
        max_iteration_ms: Largest one [ms] (a measurement).
        run_wall_s: Wall time of the whole run [s] (a measurement).
        success: Completed without a body contact, the goal reached if the run has one
            (CrowdNav's success; :mod:`steprot.crowd.metrics` for the figures below).
        contact: Some pedestrian's body overlapped the robot's by more than 1 mm.
        min_body_gap_m: Smallest robot-body to pedestrian-body distance [m].
        personal_space_s: Time a pedestrian's body was within 0.5 m of the robot's [s].
        prediction_error_median_m: The 1 s constant-velocity prediction's median error [m].
        prediction_error_p95_m: Its 95th percentile [m].
        pedestrian_detour_m: The pedestrians' mean extra path for the robot [m].
        time_to_goal_s: When the goal was reached [s] (``nan``: no goal, or not reached).

    The last eight columns are absent from records written before they were measured; such
    a record reads them as their defaults.
    """

    key: RunKey
    seed: int
    outcome: str
    end_time_s: float
    n_qps: int
    n_infeasible: int
    infeasible_causes: str
    max_violation_m: float
    max_plan_violation_m: float
    n_violating_plans: int
    min_pedestrian_distance_m: float
    n_steps: int
    max_abs_yaw_deg: float
    footprint_overlaps: int
    max_footprint_overlap_m: float
    fallback_at_end: bool
    event: str
    median_iteration_ms: float
    max_iteration_ms: float
    run_wall_s: float
    success: bool = False
    contact: bool = False
    min_body_gap_m: float = math.inf
    personal_space_s: float = 0.0
    prediction_error_median_m: float = math.nan
    prediction_error_p95_m: float = math.nan
    pedestrian_detour_m: float = 0.0
    time_to_goal_s: float = math.nan

    def row(self) -> dict[str, Any]:
        """Every column by name, the key's flattened in."""
        d = {f.name: getattr(self, f.name) for f in fields(self) if f.name != "key"}
        return {**asdict(self.key), **d}

    def to_json(self) -> str:
        """One-line JSON (floats round-trip exactly; ``inf`` as the string ``"inf"``)."""
        row = self.row()
        return json.dumps({k: _encode(v) for k, v in row.items()}, sort_keys=True)

    @classmethod
    def from_json(cls, text: str) -> RunRecord:
        """Inverse of :meth:`to_json`.

        Raises:
            ConfigError: Not a record (missing or extra fields).
        """
        try:
            row = {k: _decode(v) for k, v in json.loads(text).items()}
            key = RunKey(**{k: row.pop(k) for k in KEY_COLUMNS})
            return cls(key=key, **row)
        except (ValueError, TypeError, KeyError) as e:
            raise ConfigError(f"not a run record: {e}", field="record", value=text[:80]) from e


def _encode(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return repr(value)  # "inf" / "nan": JSON has no infinities
    return value


def _decode(value: Any) -> Any:
    if value in ("inf", "-inf", "nan"):
        return float(value)
    return value


def format_value(value: Any) -> str:
    """A CSV cell: shortest round-trip repr for floats, ``true``/``false`` for booleans."""
    if isinstance(value, bool):
        return "true" if value else "false"
    if isinstance(value, float):
        return repr(value)
    return str(value)


def format_causes(causes: dict[str, int]) -> str:
    """``{"pedestrians": 12, "crossing": 3}`` as ``"pedestrians:12 crossing:3"``."""
    return " ".join(f"{name}:{count}" for name, count in causes.items())
