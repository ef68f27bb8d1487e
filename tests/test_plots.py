"""The viewer's charts as data: each series equals what the log or saved run holds.

Also: old files (``tests/data``, written by the code before the charts existed) still open
in ``steprot view``: recording, replay with its charts, and the ``--html`` export.
"""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import numpy as np
import pytest
from robot_fixtures import TALOS

from steprot.loop import Observer, Tick
from steprot.plants.wholebody.log import WalkLog
from steprot.plants.wholebody.session import WalkRunner, case_from_scenario
from steprot.scenario import load_scenario
from steprot.viewer.plots import (
    CHARTS,
    FAMILIES,
    reduced_plots,
    sole_margin,
    walk_plots,
    walk_support_side,
)
from steprot.viewer.recording import load_recording
from steprot.viewer.server import ViewerSettings

DATA = Path(__file__).parent / "data"
OLD_WALK = DATA / "old_walk.npz"
OLD_RUN = DATA / "old_reduced_run.npz"


class _Ticks(Observer):
    def __init__(self) -> None:
        self.ticks: list[Tick] = []

    def on_tick(self, tick: Tick) -> None:
        self.ticks.append(tick)


@pytest.fixture(scope="module")
def walk(walk_runner: WalkRunner) -> tuple[dict[str, np.ndarray], list[Tick]]:
    """A 1.6 s walk through scenario A's crowd 2: its log's arrays and the loop's ticks."""
    case = case_from_scenario(load_scenario("scenario_a"), crowd_id=2)
    case = dataclasses.replace(case, duration=1.6, speed=0.3)
    log, ticks = WalkLog(), _Ticks()
    result = walk_runner.run(case, observers=[log, ticks])
    return log.arrays(result), ticks.ticks


def test_the_log_holds_the_references_and_the_sole(
    walk: tuple[dict[str, np.ndarray], list[Tick]],
) -> None:
    a, ticks = walk
    assert len(ticks) == len(a["mpc_t"]) > 10
    np.testing.assert_array_equal(a["mpc_reference"], [t.reference for t in ticks])
    np.testing.assert_array_equal(a["mpc_desired"], [t.desired for t in ticks])
    # The MuJoCo sole box is the sole TALOS.sole measures from the collision mesh.
    np.testing.assert_allclose(a["sole_size"], [TALOS.sole.length, TALOS.sole.width], atol=1e-9)


def test_walk_charts_are_the_log_series(walk: tuple[dict[str, np.ndarray], list[Tick]]) -> None:
    a, _ = walk
    plots = walk_plots(a)
    assert tuple(plots) == CHARTS
    speed = plots["speed"]
    np.testing.assert_array_equal(speed.times, a["mpc_t"])
    np.testing.assert_allclose(speed.line("measured").values, np.hypot(*a["mpc_state"][:, :, 1].T))
    np.testing.assert_allclose(
        speed.line("reference ċ_ref").values, np.hypot(*a["mpc_reference"].T)
    )
    np.testing.assert_allclose(speed.line("desired").values, np.hypot(*a["mpc_desired"].T))
    assert speed.line("desired").values == pytest.approx(0.3)  # the case's speed

    yaw = plots["foot_yaw"]
    np.testing.assert_array_equal(yaw.times, a["t"])
    for k, side in enumerate(("left", "right")):
        np.testing.assert_allclose(yaw.line(side).values, np.degrees(a["feet"][:, k, 3]))
        target = yaw.line(f"{side} target").values
        np.testing.assert_allclose(target, np.degrees(a["feet_ref"][:, k, 3]))

    near = plots["pedestrian"]
    i = int(np.argmin(near.line("closest pedestrian").values))
    distances = [math.dist(a["mpc_state"][i, :, 0], p) for p in a["pedestrians"][i]]
    assert near.line("closest pedestrian").values[i] == pytest.approx(min(distances))
    assert near.line("D").values == pytest.approx(float(a["safety_distance"]))

    cop = plots["cop_margin"]
    support = walk_support_side(a)
    for i in range(0, len(a["t"]), 37):
        side = support[i]
        m = int(np.searchsorted(a["mpc_t"], a["t"][i], side="right")) - 1
        assert a["mpc_footsteps"][max(m, 0), 0, 3] == (1.0 if side == 0 else -1.0)
        x, y = a["sole_cop"][i, side]
        expected = 1e3 * min(0.5 * a["sole_size"][0] - abs(x), 0.5 * a["sole_size"][1] - abs(y))
        assert cop.line("support sole").values[i] == pytest.approx(expected, nan_ok=True)
    # A contact CoP lies on the sole (contact points sit on the box, to round-off).
    loaded = cop.line("support sole").values[np.isfinite(cop.line("support sole").values)]
    assert len(loaded) > 0.9 * len(a["t"]) and loaded.min() > -0.1
    mpc_edge = 1e3 * min(0.5 * (a["sole_size"] - a["foot_size"]))
    assert cop.line("MPC sole edge").values == pytest.approx(mpc_edge)


def test_infeasible_chart_marks_each_cause() -> None:
    """Levels: 0 where a QP was infeasible, ``1 + FAMILIES.index(f)`` where ``f`` was a cause."""
    with np.load(OLD_WALK) as data:
        a = {k: data[k] for k in data.files}
    chart = walk_plots(a)["infeasible"]
    infeasible = ~a["mpc_feasible"]
    assert infeasible.sum() == 1  # this walk has one, from the foot-crossing rows
    np.testing.assert_array_equal(np.isfinite(chart.line("QP infeasible").values), infeasible)
    for level, family in enumerate(FAMILIES, 1):
        hits = np.array([family in str(c).split() for c in a["mpc_causes"]])
        values = chart.line(family).values
        np.testing.assert_array_equal(np.isfinite(values), hits)
        assert (values[hits] == level).all()
    assert np.isfinite(chart.line("crossing").values).sum() == 1


def test_reduced_charts_are_the_run_series() -> None:
    with np.load(OLD_RUN) as data:
        a = {k: data[k] for k in data.files}
    plots = reduced_plots(a)
    assert tuple(plots) == CHARTS
    np.testing.assert_allclose(
        plots["speed"].line("measured").values, np.hypot(*a["com_velocity"].T)
    )
    assert [x.label for x in plots["speed"].lines] == ["measured"]  # a run saves no reference
    near = plots["pedestrian"].line("closest pedestrian").values
    brute = [
        min(math.dist(c, p) for p in ps) for c, ps in zip(a["com"], a["pedestrians"], strict=True)
    ]
    np.testing.assert_allclose(near, brute)
    # The saved run's labels hold the CoP in the rotated support foot (up to their tolerance),
    # so the margin in the support foot's frame is never below minus that tolerance.
    assert str(a["outcome"]) == "completed"
    margin = plots["cop_margin"].line("support foot").values
    assert margin.min() >= -1e3 * float(a["violation_tolerance"])
    assert margin.max() <= 1e3 * 0.5 * min(a["foot_size"])
    last = plots["foot_yaw"]
    steps = a["footsteps"][: int(a["support"][-1]) + 1]
    for side, sign in (("left", 1.0), ("right", -1.0)):
        landed = steps[steps[:, 3] == sign]
        assert last.line(f"{side} landed").values[-1] == pytest.approx(np.degrees(landed[-1, 2]))


def test_sole_margin() -> None:
    size = np.array([0.2, 0.1])
    cop = np.array([[0.0, 0.0], [0.09, 0.0], [0.0, -0.06], [np.nan, np.nan]])
    np.testing.assert_allclose(sole_margin(cop, size), [0.05, 0.01, -0.01, np.nan])


@pytest.mark.parametrize("path", [OLD_WALK, OLD_RUN], ids=["walk-log", "reduced-run"])
def test_old_files_open_in_steprot_view(path: Path, tmp_path: Path) -> None:
    """Files written before the charts existed: replay with its charts, and the export."""
    from steprot.cli import main
    from steprot.viewer.plots import recording_plots
    from steprot.viewer.replay import ReplayViewer

    rec = load_recording(path)
    plots = recording_plots(rec)
    viewer = ReplayViewer(rec, ViewerSettings.lite(port=0))
    try:
        assert viewer.scene.node_names  # the scene was drawn
        assert set(viewer.plots.handles) == set(CHARTS)
        for key in CHARTS:
            sent = viewer.plots.data(key)
            np.testing.assert_array_equal(sent[0], plots[key].times)
            for values, line in zip(sent[1:], plots[key].lines, strict=True):
                np.testing.assert_array_equal(values, line.values)
        assert np.isfinite(viewer.plots.data("speed")[1]).all()
    finally:
        viewer.close()
    out = tmp_path / "old.html"
    assert main(["view", str(path), "--html", str(out), "--fps", "4", "--lite"]) == 0
    assert out.stat().st_size > 100_000
