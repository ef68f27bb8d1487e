"""Scenario files (scenes/*.toml) loaded into typed, validated configs.

A scenario holds every parameter of a crowd experiment (paper §V, Tables I–III)::

    name = "scenario_b"           # label (defaults to the file stem)
    description = "..."           # optional free text
    seed = 2018                   # campaign seed: crowd i is drawn from rng([seed, i])
    duration = 20.0               # simulated time per run [s]
    reference_velocity = [0.5, 0.0]  # ċ_ref [m/s]
    violation_tolerance = 1e-6    # true-constraint violation counted as round-off [m]

    [robot]                       # "paper" = Table I; other names: robots/<name>/profile.toml
    profile = "paper"
    # any RobotParams field overrides the profile: com_height, gravity, foot_length,
    # foot_width, stride_length, stride_width, foot_separation [m, m/s^2]

    [mpc]                         # MPCSettings fields; angles in degrees at this edge
    method = "safe"               # "safe" | "sqp"
    dtheta_deg = 30.0             # Δθ [deg]
    iterations = 1                # Newton iterations I
    sampling_time = 0.1           # τ [s]
    horizon = 18                  # N
    samples_per_step = 8
    free_steps = 2                # J
    solver = "qpmad"
    safety_distance = 1.0         # D [m]
    fov_radius = 4.0              # R [m]
    screening = false             # or a slack [m]: solve near-active rows first (quadprog gains)
    diagnose = true               # say which constraint families make an infeasible QP so
    fallback = "last_plan"        # or "soft_pedestrians": balance-first relaxed plan, or
                                  # "reduced_distance": the QP again with D = fallback_distance
    fallback_distance = 0.8       # [m] D of the reduced_distance fallback (< safety_distance)
    fallback_step = false         # or [m]: try D - step, D - 2 step, ... down to fallback_distance
    last_resort = "last_plan"     # when the fallback has no plan either; or "no_pedestrians":
                                  # the QP again without the pedestrian half-planes
    step_lock = 0                 # samples before touchdown the swing target is frozen
    step_retarget = false         # or [m]: largest move of the swing target per MPC step

    [mpc.weights]                 # Weights fields (objective (17))

    [crowd]                       # CrowdSpec fields, plus the number of stored crowds
    size = 16                     # M
    velocity_x = -0.5             # ṁx [m/s]
    velocity_y_std = 0.5          # σ of ṁy ~ N(0, σ) [m/s]
    area_x = [2.0, 12.0]          # initial positions, uniform [m]
    area_y = [-4.0, 4.0]
    radius = 0.25                 # drawing / MuJoCo cylinders [m]
    height = 1.7
    count = 25                    # stored crowds

    [grid]                        # campaign grid; absent = the single point of [mpc]
    methods = ["safe", "sqp"]
    dtheta_deg = [0, 15, 30, 45]
    iterations = [1, 3, 5]

Every key is optional except none: omitted keys take the paper's defaults. The keys of
each table are the fields of its settings class (:func:`scenario_schema`, derived by
:mod:`steprot.config`), so a new field is a new key. Unknown keys
and tables are rejected with a :class:`~steprot.errors.ConfigError` naming the key (as
``table.key``) and listing the valid ones; so are bad values, with the key that held them.
Tables named in :data:`PASSTHROUGH_TABLES` (``walk``, the whole-body walk; ``navigation``;
``[[script]]``, a scripted walk, :mod:`steprot.loop.script`) are handed over raw in
:attr:`Scenario.extras` for the layer that uses them; ``navigation`` and ``script`` are
checked when the scenario is made.
"""

from steprot.scenario.config import Grid, Scenario
from steprot.scenario.loader import (
    ROBOTS_DIR,
    SCENES_DIR,
    available_scenarios,
    load_robot_profile,
    load_scenario,
    resolve_scenario_path,
    robot_profiles,
    robot_values,
    scenario_from_mapping,
)
from steprot.scenario.schema import PASSTHROUGH_TABLES, scenario_schema

__all__ = [
    "PASSTHROUGH_TABLES",
    "ROBOTS_DIR",
    "SCENES_DIR",
    "Grid",
    "Scenario",
    "available_scenarios",
    "load_robot_profile",
    "load_scenario",
    "resolve_scenario_path",
    "robot_profiles",
    "robot_values",
    "scenario_from_mapping",
    "scenario_schema",
]
