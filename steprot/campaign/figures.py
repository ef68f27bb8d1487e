"""The paper's figures: Fig. 4 (footsteps in a crowd) and Fig. 5 (rates vs Δθ); the envelope.

Figures are drawn on matplotlib ``Figure`` objects, without pyplot, so importing this module
never switches the user's backend; they come back as PNG bytes, written atomically by the
caller.
"""

from __future__ import annotations

import io
import math
from collections.abc import Sequence
from typing import Any

import matplotlib
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.patches import Circle, Polygon

from steprot.campaign.summary import GroupSummary
from steprot.geometry.constraints import Side
from steprot.mpc.settings import MPCSettings
from steprot.plants.reduced import ReducedRun


def _png(fig: Figure, dpi: int) -> bytes:
    buffer = io.BytesIO()
    fig.savefig(buffer, format="png", dpi=dpi)
    return buffer.getvalue()


def fig5(groups: Sequence[GroupSummary], *, title: str = "", dpi: int = 110) -> bytes:
    """Fig. 5: infeasible iterations, collision, failure and footprint-overlap rates vs Δθ.

    A line per (method, I), dotted for a navigator's runs; the fourth panel is not in the
    paper (:mod:`steprot.campaign.summary`).

    Args:
        groups: Summary rows.
        title: Figure title.
        dpi: Resolution.

    Returns:
        PNG bytes. Error bars are the 95 % Wilson intervals.
    """
    panels = (
        ("infeasible_iteration", "infeasible iterations"),
        ("collision", "collision rate"),
        ("failure", "failure rate (non-previewed)"),
        ("footprint_overlap", "runs with footprint overlaps"),
    )
    fig = Figure(figsize=(15, 3.8), layout="constrained")
    axes = fig.subplots(1, 4)
    lines = sorted({(g.navigation != "none", g.navigation, g.method, g.iterations) for g in groups})
    styles = {"safe": "-", "sqp": "--"}
    markers = {"safe": "o", "sqp": "s"}
    for ax, (name, label) in zip(axes, panels, strict=True):
        for _, navigation, method, iterations in lines:
            line = (navigation, method, iterations)
            rows = sorted(
                (g for g in groups if (g.navigation, g.method, g.iterations) == line),
                key=lambda g: g.dtheta_deg,
            )
            x = np.array([g.dtheta_deg for g in rows])
            y = np.array([getattr(g, f"{name}_rate") for g in rows])
            lo = np.array([getattr(g, f"{name}_ci_low") for g in rows])
            hi = np.array([getattr(g, f"{name}_ci_high") for g in rows])
            shift = (iterations - 3) * 0.6 + (0.25 if method == "sqp" else -0.25)
            nav = "" if navigation == "none" else f", {navigation}"
            ax.errorbar(
                x + shift,
                100 * y,
                yerr=100 * np.vstack([y - lo, hi - y]),
                linestyle=styles.get(method, "-") if navigation == "none" else ":",
                marker=markers.get(method, "o"),
                markersize=4,
                capsize=2,
                linewidth=1.2,
                label=f"{method}, I = {iterations}{nav}",
            )
        ax.set_xlabel("Δθ [deg]")
        ax.set_ylabel(f"{label} [%]")
        ax.set_xticks(sorted({g.dtheta_deg for g in groups}))
        ax.grid(alpha=0.3)
    axes[0].legend(fontsize=8)
    if title:
        fig.suptitle(title)
    return _png(fig, dpi)


def _rectangle(centre: np.ndarray, yaw: float, length: float, width: float) -> np.ndarray:
    c, s = math.cos(yaw), math.sin(yaw)
    corners = np.array([[1, 1], [-1, 1], [-1, -1], [1, -1]]) * 0.5 * np.array([length, width])
    return centre + corners @ np.array([[c, s], [-s, c]])


def fig4(
    run: ReducedRun,
    settings: MPCSettings,
    *,
    title: str = "",
    pedestrian_radius: float = 0.25,
    dpi: int = 110,
) -> bytes:
    """Fig. 4: every footstep as a rotated rectangle, the CoM path and the pedestrians' paths.

    Args:
        run: The executed run.
        settings: Its MPC settings (foot size).
        title: Figure title.
        pedestrian_radius: Drawn radius of a pedestrian at its final position [m].
        dpi: Resolution.

    Returns:
        PNG bytes.
    """
    fig = Figure(figsize=(10, 5.6), layout="constrained")
    ax = fig.subplots()
    _draw_crowd(ax, run, pedestrian_radius)
    colours = {Side.LEFT: "tab:blue", Side.RIGHT: "tab:red"}
    r = settings.robot
    for step in run.extras.steps:
        poly = _rectangle(step.position, step.yaw, r.foot_length, r.foot_width)
        ax.add_patch(
            Polygon(
                poly,
                closed=True,
                facecolor=colours[step.side],
                alpha=0.6,
                edgecolor=colours[step.side],
                linewidth=0.8,
                zorder=5,
            )
        )
    ax.plot(
        run.extras.com[:, 0], run.extras.com[:, 1], color="k", linewidth=1.0, label="CoM", zorder=6
    )
    ax.plot(
        [],
        [],
        color="0.7",
        label="pedestrians (x: start; discs and CoM dots every 4 s, dark to light)",
    )
    ax.add_patch(Polygon(np.zeros((3, 2)), facecolor="tab:blue", alpha=0.35, label="left foot"))
    ax.add_patch(Polygon(np.zeros((3, 2)), facecolor="tab:red", alpha=0.35, label="right foot"))
    ax.set_aspect("equal")
    xs = np.concatenate([run.extras.com[:, 0], [s.position[0] for s in run.extras.steps]])
    # The crowd's area (x up to 12 m, |y| <= 4 m) and the robot's path; paths leaving it
    # sideways are clipped.
    ax.set_xlim(min(-0.5, xs.min() - 1.0), max(xs.max() + 1.5, 12.5))
    ys = np.concatenate([run.extras.com[:, 1], [s.position[1] for s in run.extras.steps]])
    ax.set_ylim(min(-4.5, ys.min() - 1.0), max(4.5, ys.max() + 1.0))
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.grid(alpha=0.3)
    ax.legend(loc="lower center", bbox_to_anchor=(0.5, 1.06), ncol=4, fontsize=8)
    if title:
        ax.set_title(title)
    return _png(fig, dpi)


def _draw_crowd(ax: Axes, run: ReducedRun, pedestrian_radius: float) -> None:
    """The pedestrians' paths, and where everybody was every 4 s in matching colours."""
    peds = run.extras.pedestrians  # (T + 1, K, 2)
    for k in range(peds.shape[1]):
        ax.plot(peds[:, k, 0], peds[:, k, 1], color="0.7", linewidth=0.8, zorder=1)
        ax.plot(*peds[0, k], marker="x", color="0.5", markersize=4, zorder=1)
    # Who passed whom, and when.
    every = (
        max(1, int(round(4.0 / (run.extras.times[1] - run.extras.times[0]))))
        if len(run.extras.times) > 1
        else 1
    )
    marks = np.arange(0, len(run.extras.times), every)
    colours_t = matplotlib.colormaps["viridis"](np.linspace(0, 1, len(marks)))
    for i, colour in zip(marks, colours_t, strict=True):
        for k in range(peds.shape[1]):
            ax.add_patch(
                Circle(
                    tuple(peds[i, k]),
                    pedestrian_radius,
                    color=colour,
                    alpha=0.4,
                    zorder=2,
                    linewidth=0,
                )
            )
        ax.plot(
            *run.extras.com[i],
            marker="o",
            color=colour,
            markeredgecolor="k",
            markersize=6,
            zorder=7,
        )


def envelope_figure(data: dict[str, Any], *, dpi: int = 110) -> bytes:
    """Asked against achieved motion of ``steprot envelope`` (its ``--json`` object).

    Left, the planar cells in the heading frame: an arrow from each asked (vx, vy) to what
    was achieved (green within tolerance, red not, a cross for a fall) and the envelope's
    polygon; right, the turn rates achieved against asked.

    Args:
        data: The ``{model, robot_profile, cells, envelope}`` object.
        dpi: Resolution of the PNG.
    """
    fig = Figure(figsize=(11.0, 5.0))
    plane, turns = fig.subplots(1, 2, gridspec_kw={"width_ratios": [3, 2]})
    for cell in data["cells"]:
        ax_, ay, aw = cell["asked"]
        vx, vy, wz = cell["achieved"]
        colour = "tab:green" if cell["within"] else "tab:red"
        if aw == 0.0:
            plane.annotate(
                "",
                xy=(vy, vx),
                xytext=(ay, ax_),
                arrowprops={"arrowstyle": "->", "color": colour, "lw": 1.0},
            )
            plane.plot([ay], [ax_], "o", color=colour, ms=3)
            if cell["fell"]:
                plane.plot([vy], [vx], "x", color="k", ms=6)
        if ax_ == 0.0 and ay == 0.0:
            turns.plot([aw], [wz], "o", color=colour)
        elif aw != 0.0:
            turns.plot([aw], [wz], "s", color=colour)
    envelope = data.get("envelope")
    if envelope and "tracked_mps" in envelope:  # the navigated gait: two speeds ahead
        plane.axhline(envelope["tracked_mps"], color="tab:blue", lw=1.5)
        plane.axhline(envelope["walked_mps"], color="tab:blue", lw=1.0, ls="--")
    elif envelope:
        angles = np.radians(envelope["directions_deg"])
        reach = np.asarray(envelope["reach_mps"])
        xs, ys = reach * np.cos(angles), reach * np.sin(angles)
        plane.add_patch(
            Polygon(np.column_stack([ys, xs]), closed=True, fill=False, ec="tab:blue", lw=1.5)
        )
    plane.set_xlabel("left [m/s] (asked: dot, achieved: arrow head)")
    plane.set_ylabel("forward [m/s]")
    plane.invert_xaxis()  # left on the left, as seen from behind the robot
    plane.set_aspect("equal")
    plane.grid(alpha=0.3)
    plane.set_title("planar cells; blue: the envelope")
    rates = [abs(c["asked"][2]) for c in data["cells"]] or [1.0]
    top = max(rates) * 1.2
    turns.plot([-top, top], [-top, top], "k:", lw=0.8)
    turns.set_xlabel("asked turn rate [°/s] (dot: on the spot, square: walking)")
    turns.set_ylabel("achieved [°/s]")
    turns.grid(alpha=0.3)
    gait = data.get("gait", "script")
    fig.suptitle(f"steprot envelope: {data['model']}, {data['robot_profile']} profile, {gait} gait")
    fig.tight_layout()
    return _png(fig, dpi)


def pushes_figure(data: dict[str, Any], *, dpi: int = 110) -> bytes:
    """The push-recovery table of ``steprot pushes`` (its ``--json`` object), polar.

    The largest ``Δv`` walked out of, by push direction relative to the robot (forward up,
    left, i.e. outward of a right stance, to the left): one line per phase of the single
    support, and the standing cells.

    Args:
        data: The ``{speed, cells}`` object (``model`` ``"reduced"``: said in the title).
        dpi: Resolution of the PNG.
    """
    angles = {
        "forward": 0.0,
        "outward": 90.0,
        "left": 90.0,
        "backward": 180.0,
        "inward": 270.0,
        "right": 270.0,
    }
    fig = Figure(figsize=(6.0, 6.0))
    ax: Any = fig.add_subplot(projection="polar")  # a PolarAxes
    ax.set_theta_zero_location("N")
    phases: dict[str, list[tuple[float, float]]] = {}
    for cell in data["cells"]:
        value = cell["max_dv"]
        theta = math.radians(angles[cell["direction"]])
        phases.setdefault(cell["phase"], []).append((theta, math.nan if value is None else value))
    for phase, points in phases.items():
        points.sort()
        thetas = [p[0] for p in points] + [points[0][0]]
        radii = [p[1] for p in points] + [points[0][1]]
        style = "--" if phase == "standing" else "-"
        ax.plot(thetas, radii, style, marker="o", label=phase)
    ax.set_xticks(np.radians([0, 90, 180, 270]))
    ax.set_xticklabels(["forward", "outward\n(left)", "backward", "inward\n(right)"])
    ax.set_ylim(0.0, 1.5)
    model = "\nthe MPC alone (reduced model)" if data.get("model") == "reduced" else ""
    ax.set_title(f"largest Δv walked out of [m/s], walking {data['speed']:g} m/s{model}")
    ax.legend(loc="lower left", bbox_to_anchor=(-0.12, -0.12), fontsize=8)
    return _png(fig, dpi)
