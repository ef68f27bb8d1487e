"""Saved runs as sequences of :class:`~steprot.viewer.frames.SceneFrame` (no viser here).

Two formats are read:

- a whole-body log of ``steprot walk --log`` (:mod:`steprot.plants.wholebody.log`): Talos' qpos
  at the IK rate, the MPC's plan (support, two steps, CoM preview) every 0.1 s. Sizes, Δθ,
  D, R and the intervals of the planned steps are read from the log; so are the pushes and
  the CoM the controller acted on (format ``steprot-walk/2``; a log without ``format`` is
  version 1: it records no push, and its estimate is judged from the data,
  :func:`acted_on_estimate`);
- a reduced run of ``steprot experiment --save-runs`` (:mod:`steprot.campaign.trajectory`,
  ``format = "steprot-run/1"``): the robot is its CoM point, with its footsteps.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from steprot.errors import ConfigError
from steprot.geometry.constraints import reduced_sizes
from steprot.resources import DEFAULT_ROBOT
from steprot.viewer.frames import (
    FootView,
    RobotPose,
    SceneFrame,
    SceneGeometry,
    fallback_words,
    pushes_shown,
)

REDUCED_FORMAT = "steprot-run/1"
WALK_FORMAT = "steprot-walk/"
"""Prefix of a walk log's ``format``; :data:`WALK_VERSION` the newest version read."""
WALK_VERSION = 2
WALK_KEYS = ("t", "qpos", "com", "mpc_t", "mpc_footsteps", "mpc_com", "pedestrians")
SETTINGS_KEYS = (
    "method",
    "dtheta",
    "safety_distance",
    "fov_radius",
    "foot_size",
    "reduced_foot_size",
    "stride_size",
    "com_height",
)


def _foot(row: np.ndarray, interval: np.ndarray | None = None) -> FootView:
    span = None if interval is None else (float(interval[0]), float(interval[1]))
    return FootView(float(row[0]), float(row[1]), float(row[2]), int(round(float(row[3]))), span)


@dataclass(frozen=True)
class Recording:
    """A saved run, frame by frame.

    Attributes:
        kind: ``"walk"`` (whole body) or ``"reduced"``.
        geometry: Sizes to draw with.
        times: Time of each sample [s], shape (T,).
        arrays: The file's arrays.
        source: File it was read from.
        has_estimate: Whether the controller acted on an estimated CoM (not the
            simulator's truth): the frames carry it (:func:`acted_on_estimate`).
    """

    kind: str
    geometry: SceneGeometry
    times: np.ndarray
    arrays: dict[str, np.ndarray]
    source: Path | None = None
    has_estimate: bool = False

    @property
    def has_pushes(self) -> bool:
        """Whether the run records its pushes (none applied counts; a log of version 1 not)."""
        return "push_t" in self.arrays

    @property
    def push_count(self) -> int:
        """How many pushes the run received (0 when it does not record them)."""
        return len(self.arrays["push_t"]) if self.has_pushes else 0

    @property
    def robot_goal(self) -> np.ndarray | None:
        """The walk's goal (x, y) [m], ``None`` when it has none or the log predates goals."""
        goal = self.arrays.get("robot_goal")
        if goal is None or not np.all(np.isfinite(goal)):
            return None
        return np.asarray(goal, dtype=float)

    @property
    def pedestrian_goals(self) -> np.ndarray:
        """(K, 2) the pedestrians' goals [m] ((0, 2): none, or not logged)."""
        goals = self.arrays.get("pedestrian_goals")
        return np.zeros((0, 2)) if goals is None else np.asarray(goals, dtype=float).reshape(-1, 2)

    @property
    def social(self) -> dict[str, float]:
        """The walk's social-navigation figures (``social_<key>`` of the log; docs/crowds.md)."""
        return {
            k.removeprefix("social_"): float(v)
            for k, v in self.arrays.items()
            if k.startswith("social_")
        }

    @property
    def full_robot(self) -> bool:
        """Whether the frames carry Talos' full pose."""
        return self.kind == "walk"

    @property
    def duration(self) -> float:
        """Last sample time minus the first [s]."""
        return float(self.times[-1] - self.times[0]) if len(self.times) else 0.0

    def index_at(self, time_s: float) -> int:
        """Index of the last sample at or before a time (clamped to the run)."""
        i = int(np.searchsorted(self.times, time_s, side="right")) - 1
        return min(max(i, 0), len(self.times) - 1)

    def frame_at(self, time_s: float) -> SceneFrame:
        """The frame shown at a time [s]."""
        return self.frame(self.index_at(time_s))

    def frame(self, i: int) -> SceneFrame:
        """Frame of sample ``i``."""
        return _walk_frame(self, i) if self.kind == "walk" else _reduced_frame(self, i)


def _walk_frame(rec: Recording, i: int) -> SceneFrame:
    a, t = rec.arrays, float(rec.times[i])
    m = min(max(int(np.searchsorted(a["mpc_t"], t, side="right")) - 1, 0), len(a["mpc_t"]) - 1)
    feet = a["mpc_footsteps"][m]  # (3, 4): support, step 1, step 2
    spans = a["mpc_intervals"][m] if "mpc_intervals" in a else [None] * len(feet)  # (3, 2)
    peds = a["pedestrians"][m]
    if m + 1 < len(a["mpc_t"]):  # pedestrians walk straight: interpolate between MPC steps
        w = (t - a["mpc_t"][m]) / (a["mpc_t"][m + 1] - a["mpc_t"][m])
        peds = peds + min(max(w, 0.0), 1.0) * (a["pedestrians"][m + 1] - peds)
    executed = [_foot(a["mpc_footsteps"][0, 0])]
    done = a["step_t"] <= t + 1e-9
    executed += [
        _foot(np.array([*row, side]))
        for row, side in zip(a["step_measured"][done], a["step_side"][done], strict=True)
    ]
    trail = a["mpc_state"][: m + 1, :, 0] if "mpc_state" in a else None
    pushes = (
        pushes_shown(t, a["push_t"], a["push_duration"], a["push_dv"]) if rec.has_pushes else ()
    )
    return SceneFrame(
        time=t,
        com=a["com"][i],
        robot=RobotPose(a["qpos"][i]),
        pedestrians=peds,
        support=_foot(feet[0]),
        planned=tuple(_foot(f, s) for f, s in zip(feet[1:], spans[1:], strict=True)),
        executed=tuple(executed),
        com_preview=a["mpc_com"][m],
        com_trail=trail,
        infeasible_causes=tuple(str(a["mpc_causes"][m]).split()) if "mpc_causes" in a else (),
        infeasible_by=float(a["mpc_relaxation"][m]) if "mpc_relaxation" in a else 0.0,
        fallback=_fallback(a, m),
        pushes=pushes,
        com_estimated=a["com_sensed"][i, 0] if rec.has_estimate else None,
    )


def acted_on_estimate(a: dict[str, np.ndarray]) -> bool:
    """Whether a walk log's controller acted on an estimated CoM (``com_sensed``).

    Version 2 logs say so (``sensing_truth``). Older ones are judged from the data: the
    estimate differs from the measured CoM somewhere (a delay alone, with the simulator's
    estimate, is not seen that way); logs without ``com_sensed`` have none.
    """
    if "com_sensed" not in a:
        return False
    if "sensing_truth" in a:
        return not bool(a["sensing_truth"])
    if "com_estimated" not in a:
        return False
    return not np.array_equal(a["com_estimated"][:, 0], a["com"][:, :2])


def check_walk_version(text: str, path: Path) -> int:
    """The version of a walk log's ``format`` (``steprot-walk/N``).

    Raises:
        ConfigError: Not a version number, or newer than this steprot reads.
    """
    version = text.removeprefix(WALK_FORMAT)
    if not version.isdigit() or int(version) > WALK_VERSION:
        raise ConfigError(
            f"walk log {path} has format {text!r}, which this steprot does not read (it "
            f"reads {WALK_FORMAT}1 to {WALK_FORMAT}{WALK_VERSION}); update steprot to view it",
            field="run",
            value=str(path),
        )
    return int(version)


def _fallback(a: dict[str, np.ndarray], m: int) -> str:
    """What MPC step ``m`` of a walk log executed when infeasible (older logs: ``""``)."""
    if "mpc_relaxed" not in a:
        return ""
    return fallback_words(
        bool(a["mpc_feasible"][m]),
        bool(a["mpc_relaxed"][m]),
        bool(a["mpc_without_pedestrians"][m]),
    )


def _reduced_frame(rec: Recording, i: int) -> SceneFrame:
    """The CoM, the feet stood on so far and, with its rotation interval, the next one."""
    a, g = rec.arrays, rec.geometry
    support = int(a["support"][i])
    spans = a["step_intervals"] if "step_intervals" in a else [None] * len(a["footsteps"])
    steps = [_foot(row, span) for row, span in zip(a["footsteps"], spans, strict=True)]
    com = np.array([*a["com"][i], g.com_height])
    return SceneFrame(
        time=float(rec.times[i]),
        com=com,
        pedestrians=a["pedestrians"][i],
        support=steps[support] if steps else None,
        planned=tuple(steps[support + 1 : support + 2]),
        executed=tuple(steps[: support + 1]),
        cop_preview=a["cop"][max(0, i - 8) : i + 1],
        com_trail=a["com"][: i + 1],
    )


def _reduced_geometry(a: dict[str, np.ndarray]) -> SceneGeometry:
    L, W = (float(v) for v in a["stride_size"])
    box = (L, W)
    if str(a["method"]) == "safe":
        box = reduced_sizes(float(a["dtheta"]), L, W)
    return SceneGeometry(
        foot=tuple(float(v) for v in a["foot_size"]),  # type: ignore[arg-type]
        reduced_foot=tuple(float(v) for v in a["reduced_foot_size"]),  # type: ignore[arg-type]
        com_box=box,
        com_height=float(a["com_height"]),
        safety_distance=float(a["safety_distance"]),
        fov_radius=float(a["fov_radius"]),
    )


def _walk_geometry(a: dict[str, np.ndarray], path: Path) -> SceneGeometry:
    """The sizes a walk log carries (the same keys as a reduced run), and its robot."""
    missing = [k for k in SETTINGS_KEYS if k not in a]
    if missing:
        raise ConfigError(
            f"walk log {path} has no {', '.join(missing)}: it predates logs that carry their "
            "settings; record it again with `steprot walk --log RUN.npz`",
            field="run",
            value=str(path),
        )
    robot = str(a["robot"]) if "robot" in a else DEFAULT_ROBOT  # older logs: Talos's
    return dataclasses.replace(_reduced_geometry(a), robot=robot)


def load_recording(path: str | Path, *, geometry: SceneGeometry | None = None) -> Recording:
    """Read a saved run of either format.

    Args:
        path: A ``.npz`` from ``steprot walk --log`` or ``steprot experiment --save-runs``.
        geometry: Sizes to draw with instead of the file's (or the defaults, for a walk log).

    Returns:
        The :class:`Recording`.

    Raises:
        ConfigError: The file is missing, not an ``.npz``, or neither format.
    """
    path = Path(path)
    if not path.is_file():
        raise ConfigError(
            f"run file {path} does not exist; record one with `steprot walk "
            "--log RUN.npz` or `steprot experiment --save-runs`",
            field="run",
            value=str(path),
        )
    try:
        with np.load(path, allow_pickle=False) as data:
            arrays: dict[str, Any] = {k: data[k] for k in data.files}
    except (OSError, ValueError) as e:
        raise ConfigError(
            f"cannot read {path} as an .npz file: {e}", field="run", value=str(path)
        ) from e
    kind = str(arrays["format"]) if "format" in arrays else ""
    if kind.startswith(WALK_FORMAT):  # checked first: a newer log may have other keys
        check_walk_version(kind, path)
    if kind == REDUCED_FORMAT:
        rec = Recording(
            "reduced",
            geometry or _reduced_geometry(arrays),
            np.asarray(arrays["times"], float),
            arrays,
            path,
        )
    elif all(k in arrays for k in WALK_KEYS):
        if len(arrays["mpc_t"]) == 0:
            raise ConfigError(f"walk log {path} holds no MPC step", field="run", value=str(path))
        rec = Recording(
            "walk",
            geometry or _walk_geometry(arrays, path),
            np.asarray(arrays["t"], float),
            arrays,
            path,
            acted_on_estimate(arrays),
        )
    else:
        raise ConfigError(
            f"{path} is neither a whole-body log (keys {', '.join(WALK_KEYS)}) nor a reduced "
            f"run (format = {REDUCED_FORMAT!r}); it has keys {', '.join(sorted(arrays))}",
            field="run",
            value=str(path),
        )
    if len(rec.times) == 0:
        raise ConfigError(f"run file {path} holds no sample", field="run", value=str(path))
    return rec


def frame_times(rec: Recording, fps: float) -> np.ndarray:
    """Times [s] of a playback at ``fps`` frames per second over the run."""
    n = max(1, int(math.floor(rec.duration * fps)) + 1)
    return rec.times[0] + np.arange(n) / fps


__all__ = ["Recording", "acted_on_estimate", "frame_times", "load_recording"]
