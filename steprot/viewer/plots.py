"""What the viewer plots over time, as plain data (no viser here).

Five charts, from the arrays of a saved run (:func:`walk_plots` for a whole-body log of
``steprot walk --log``, also fed live from a :class:`~steprot.plants.wholebody.log.WalkLog`;
:func:`reduced_plots` for a run of ``steprot experiment --save-runs``):

- ``speed``: the measured CoM speed ``‖ċ‖``, the MPC's reference ``‖ċ_ref‖`` and the desired
  speed (the user's; a navigator may choose another reference) [m/s]; with a log's pushes, a
  marker ``‖Δv‖`` at the MPC step each push started in;
- ``infeasible``: the MPC steps whose QP was infeasible (level 0) and, on levels 1, 2, …, the
  constraint families that made it so (:mod:`steprot.mpc.diagnosis`, :data:`FAMILIES`);
- ``foot_yaw``: each foot's yaw and its target [deg];
- ``pedestrian``: the distance from the CoM to the closest pedestrian, with ``D`` [m];
- ``cop_margin``: how far the support sole's contact CoP is inside the real sole's edge,
  ``min(l/2 - |x|, w/2 - |y|)`` in the sole's frame [mm] (negative: outside), with the edge
  of the MPC's smaller sole.

Series that an older file does not carry are left out (a log without ``mpc_reference``
plots the measured speed alone). Values that do not exist at a sample are NaN (an unloaded
sole, no pedestrian, a feasible QP).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from steprot.plants.mujoco.robot import log_sole
from steprot.viewer.recording import Recording

FAMILIES = (
    "cop",
    "com",
    "capture",
    "crossing",
    "step",
    "pedestrians",
    "intervals",
    "first_step",
)
"""Constraint families of :mod:`steprot.mpc.diagnosis`, as levels 1, 2, … of ``infeasible``."""

CHARTS = ("speed", "infeasible", "foot_yaw", "pedestrian", "cop_margin")


@dataclass(frozen=True)
class Line:
    """One series of a chart.

    Attributes:
        label: Legend text.
        values: One value per chart time, shape (n,); NaN where there is none.
        color: CSS colour.
        dash: Dashed (references, targets, limits).
        points: Markers only, no line (events).
    """

    label: str
    values: np.ndarray
    color: str
    dash: bool = False
    points: bool = False


@dataclass(frozen=True)
class Chart:
    """A chart: lines over a common time axis.

    Attributes:
        key: One of :data:`CHARTS`.
        title: Title with the unit.
        times: Sample times [s], shape (n,).
        lines: Its series.
    """

    key: str
    title: str
    times: np.ndarray
    lines: tuple[Line, ...]

    def line(self, label: str) -> Line:
        """The line of a label.

        Raises:
            KeyError: No line has that label; the message lists the labels.
        """
        for line in self.lines:
            if line.label == label:
                return line
        raise KeyError(f"chart {self.key!r} has no line {label!r}: {[x.label for x in self.lines]}")


Plots = dict[str, Chart]
"""Charts by key, in the order of :data:`CHARTS`."""

MEASURED = "#d62728"
"""Colour of the measured speed and of infeasible QPs (the axes and grid are grey and black)."""
_LEFT, _RIGHT = "#1f77b4", "#d62728"  # sides, as ordered in the logs: left, right
_FAMILY_COLORS = (  # one per family of FAMILIES
    "#9467bd",
    "#e377c2",
    "#8c564b",
    "#17becf",
    "#bcbd22",
    "#ff7f0e",
    "#2ca02c",
    "#7f7f7f",
)


PUSH = "#ff00ff"
"""Colour of the push markers (the viewer's push arrows are this magenta too)."""


def push_markers(times: np.ndarray, at_s: np.ndarray, dv: np.ndarray) -> np.ndarray:
    """``‖Δv‖`` [m/s] at the sample each push started in (the largest if several), else NaN.

    Args:
        times: Chart times [s], shape (n,).
        at_s: Push starts [s], shape (P,).
        dv: Push velocity changes [m/s], shape (P, 2).
    """
    out = np.full(len(times), np.nan)
    rows = np.searchsorted(times, np.asarray(at_s, float) + 1e-9, side="right") - 1
    for row, speed in zip(rows, np.linalg.norm(np.reshape(dv, (-1, 2)), axis=1), strict=True):
        if 0 <= row < len(times):
            out[row] = np.fmax(out[row], speed)
    return out


def _constant(value: float, n: int) -> np.ndarray:
    return np.full(n, float(value))


def _closest(com: np.ndarray, pedestrians: np.ndarray) -> np.ndarray:
    """Distance from each CoM (n, 2) to its closest pedestrian (n, K, 2) [m]; NaN for K = 0."""
    if pedestrians.shape[1] == 0:
        return np.full(len(com), np.nan)
    return np.linalg.norm(pedestrians - com[:, None, :], axis=-1).min(axis=1)


def sole_margin(cop: np.ndarray, size: np.ndarray) -> np.ndarray:
    """How far CoPs (n, 2), in the sole's frame centred on the sole, are inside its edge [m].

    ``min(l/2 - |x|, w/2 - |y|)`` for a sole of ``size = (l, w)``: negative outside the sole,
    NaN where the CoP is (no load).
    """
    half = 0.5 * np.asarray(size, dtype=float)
    return np.min(half - np.abs(np.asarray(cop, dtype=float)), axis=-1)


def _speed_chart(times: np.ndarray, lines: list[Line]) -> Chart:
    return Chart("speed", "CoM speed [m/s]", times, tuple(lines))


def _infeasible_chart(times: np.ndarray, infeasible: np.ndarray, causes: list[set[str]]) -> Chart:
    lines = [Line("QP infeasible", np.where(infeasible, 0.0, np.nan), MEASURED, points=True)]
    for level, (family, color) in enumerate(zip(FAMILIES, _FAMILY_COLORS, strict=True), 1):
        hit = np.array([family in c for c in causes], dtype=bool)
        lines.append(Line(family, np.where(hit, float(level), np.nan), color, points=True))
    return Chart("infeasible", "Infeasible QPs (0) and their causes (1…8)", times, tuple(lines))


def _pedestrian_chart(times: np.ndarray, closest: np.ndarray, distance: float) -> Chart:
    lines = (
        Line("closest pedestrian", closest, "#ff7f0e"),
        Line("D", _constant(distance, len(times)), "#d62728", dash=True),
    )
    return Chart("pedestrian", "Closest pedestrian [m]", times, lines)


def walk_plots(a: dict[str, np.ndarray]) -> Plots:
    """The charts of a whole-body walk log (keys of :mod:`steprot.plants.wholebody.log`).

    Args:
        a: The log's arrays, as saved or from ``WalkLog.arrays()``; at least one MPC step.

    Returns:
        The charts by key: MPC-rate ones (speed, infeasible, pedestrian) on ``mpc_t``, IK-rate
        ones (foot yaw, CoP margin) on ``t``.
    """
    mpc_t, t = np.asarray(a["mpc_t"], float), np.asarray(a["t"], float)
    m = len(mpc_t)
    state = np.asarray(a["mpc_state"], float).reshape(m, 2, 3)
    speed = [Line("measured", np.linalg.norm(state[:, :, 1], axis=1), MEASURED)]
    for key, label, color in (
        ("mpc_reference", "reference ċ_ref", "#1f77b4"),
        ("mpc_desired", "desired", "#2ca02c"),
    ):
        if key in a and len(a[key]) == m:
            speed.append(Line(label, np.linalg.norm(a[key], axis=1), color, dash=True))
    if "push_t" in a and len(a["push_t"]):
        markers = push_markers(mpc_t, a["push_t"], a["push_dv"])
        speed.append(Line("push ‖Δv‖", markers, PUSH, points=True))
    causes = [set(str(c).split()) for c in a["mpc_causes"]] if "mpc_causes" in a else []
    causes += [set()] * (m - len(causes))
    feet, ref = np.asarray(a["feet"], float), np.asarray(a["feet_ref"], float)
    yaw = []
    for k, (side, color) in enumerate((("left", _LEFT), ("right", _RIGHT))):
        yaw.append(Line(side, np.degrees(np.unwrap(feet[:, k, 3])), color))
        yaw.append(Line(f"{side} target", np.degrees(np.unwrap(ref[:, k, 3])), color, dash=True))
    return {
        "speed": _speed_chart(mpc_t, speed),
        "infeasible": _infeasible_chart(mpc_t, ~np.asarray(a["mpc_feasible"], bool), causes),
        "foot_yaw": Chart("foot_yaw", "Foot yaw [deg]", t, tuple(yaw)),
        "pedestrian": _pedestrian_chart(
            mpc_t,
            _closest(state[:, :, 0], np.asarray(a["pedestrians"], float).reshape(m, -1, 2)),
            float(a["safety_distance"]),
        ),
        "cop_margin": _walk_cop_chart(a, t),
    }


def walk_support_side(a: dict[str, np.ndarray]) -> np.ndarray:
    """Row of the support sole in ``sole_cop`` at each IK step (0 left, 1 right), shape (T,).

    The support foot of the latest MPC step at or before the IK step (the first before it).
    """
    t, mpc_t = np.asarray(a["t"], float), np.asarray(a["mpc_t"], float)
    m = np.clip(np.searchsorted(mpc_t, t, side="right") - 1, 0, len(mpc_t) - 1)
    side = np.asarray(a["mpc_footsteps"], float)[m, 0, 3]  # +1 left, -1 right
    return np.where(side > 0.0, 0, 1)


def _walk_cop_chart(a: dict[str, np.ndarray], t: np.ndarray) -> Chart:
    sole = log_sole(a)
    cop = np.asarray(a["sole_cop"], float).reshape(len(t), 2, 2)
    support = cop[np.arange(len(t)), walk_support_side(a)]
    mpc_edge = float(np.min(0.5 * (sole - np.asarray(a["foot_size"], float))))
    lines = (
        Line("support sole", 1e3 * sole_margin(support, sole), "#9467bd"),
        Line("MPC sole edge", _constant(1e3 * mpc_edge, len(t)), "#7f7f7f", dash=True),
        Line("real sole edge", np.zeros(len(t)), "#d62728", dash=True),
    )
    return Chart("cop_margin", "CoP margin to the sole's edge [mm]", t, lines)


def reduced_plots(a: dict[str, np.ndarray]) -> Plots:
    """The charts of a reduced run (keys of :mod:`steprot.campaign.trajectory`).

    The saved run has no reference velocity, no QP causes (only the samples executed from an
    older plan because the MPC steps since were infeasible, ``fallback``) and no foot
    targets: those lines are left out; the feet are the landed footsteps.

    Args:
        a: The saved run's arrays.

    Returns:
        The charts by key, all on ``times``.
    """
    times = np.asarray(a["times"], float)
    n = len(times)
    com = np.asarray(a["com"], float)
    steps = np.asarray(a["footsteps"], float).reshape(-1, 5)  # x, y, yaw, side, start time
    support = np.asarray(a["support"], int)
    speed = [Line("measured", np.linalg.norm(a["com_velocity"], axis=1), MEASURED)]
    yaw = []
    for side, sign, color in (("left", 1.0, _LEFT), ("right", -1.0, _RIGHT)):
        yaw.append(Line(f"{side} landed", _landed_yaw(steps, support, sign), color))
    s = steps[support]  # (n, 5) the support footstep of each sample
    c, si = np.cos(s[:, 2]), np.sin(s[:, 2])
    d = np.asarray(a["cop"], float) - s[:, :2]
    local = np.stack([c * d[:, 0] + si * d[:, 1], -si * d[:, 0] + c * d[:, 1]], axis=1)
    cop = (
        Line("support foot", 1e3 * sole_margin(local, a["foot_size"]), "#9467bd"),
        Line("sole edge", np.zeros(n), "#d62728", dash=True),
    )
    return {
        "speed": _speed_chart(times, speed),
        "infeasible": _infeasible_chart(times, np.asarray(a["fallback"], bool), [set()] * n),
        "foot_yaw": Chart("foot_yaw", "Foot yaw [deg]", times, tuple(yaw)),
        "pedestrian": _pedestrian_chart(
            times,
            _closest(com, np.asarray(a["pedestrians"], float).reshape(n, -1, 2)),
            float(a["safety_distance"]),
        ),
        "cop_margin": Chart("cop_margin", "CoP margin to the sole's edge [mm]", times, cop),
    }


def recording_plots(rec: Recording) -> Plots:
    """The charts of a saved run of either format."""
    return walk_plots(rec.arrays) if rec.kind == "walk" else reduced_plots(rec.arrays)


def _landed_yaw(steps: np.ndarray, support: np.ndarray, sign: float) -> np.ndarray:
    """Yaw [deg] of the last footstep of a side landed by each sample (NaN: none yet)."""
    out = np.full(len(support), np.nan)
    rows = np.flatnonzero(steps[:, 3] == sign)
    for i, last in enumerate(support):
        landed = rows[rows <= last]
        if len(landed):
            out[i] = np.degrees(steps[landed[-1], 2])
    return out


__all__ = [
    "CHARTS",
    "FAMILIES",
    "Chart",
    "Line",
    "Plots",
    "recording_plots",
    "reduced_plots",
    "sole_margin",
    "push_markers",
    "walk_plots",
    "walk_support_side",
]
